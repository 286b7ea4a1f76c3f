# The coach study server as a container (see docker/README.md).
# Build from the repository root:  docker build -f docker/Dockerfile -t coach .
# Needs BuildKit (the default builder since Docker Engine 23; older engines: DOCKER_BUILDKIT=1) for
# the cache mounts below. There is deliberately no `# syntax=` line: the built-in Dockerfile frontend
# handles `RUN --mount=type=cache`, and a `syntax` line would make every build fetch a frontend image
# from a registry. The only registry fetches are the two base images.
# The build context must be the repository root: the build copies Cargo.toml, Cargo.lock, crates/,
# layouts/ (embedded by crates/layouts/build.rs) and web/ (embedded by crates/server/build.rs).

# The toolchain the project is tested with; the workspace's rust-version is the floor.
ARG RUST_VERSION=1.95

FROM rust:${RUST_VERSION}-bookworm AS builder
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY crates ./crates
COPY layouts ./layouts
COPY web ./web
# --locked: build exactly the committed dependency versions. The caches only speed up rebuilds;
# the binary is copied out of the cached target dir before the layer ends. The release profile
# (root Cargo.toml) strips debug info (165.7 MB -> 34.4 MB measured).
RUN --mount=type=cache,target=/usr/local/cargo/registry \
    --mount=type=cache,target=/src/target \
    cargo build --release --locked --bin coach \
 && install -m 0755 target/release/coach /usr/local/bin/coach

FROM debian:bookworm-slim AS runtime
# curl is only for the health check; ca-certificates for any https the server may call.
RUN apt-get update \
 && apt-get install -y --no-install-recommends ca-certificates curl \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --user-group --home-dir /app --shell /usr/sbin/nologin coach \
 && mkdir -p /app /data \
 && chown coach:coach /data
WORKDIR /app
COPY --from=builder /usr/local/bin/coach /usr/local/bin/coach
# The server serves ./web and finds layouts in ./layouts (both are also embedded in the binary;
# the copies on disk let an operator swap a layout or a page by mounting over them).
COPY web ./web
COPY layouts ./layouts
USER coach
# Every participant's records and session logs; back it up (see docker/README.md). A bind-mounted
# host directory must be writable by uid 10001: `sudo chown -R 10001:10001 ./coach-data`.
VOLUME ["/data"]
EXPOSE 8080
ENV RUST_LOG=info
HEALTHCHECK --interval=30s --timeout=3s --start-period=10s --retries=3 \
    CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
# SIGTERM: the server ends every game with reason `shutdown` and writes its end record first.
# Give it time: `docker run --stop-timeout 30` / compose's `stop_grace_period: 30s` (default is 10 s).
STOPSIGNAL SIGTERM
ENTRYPOINT ["coach"]
CMD ["serve", "--addr", "0.0.0.0:8080", "--data", "/data"]
