# The study server, its data volume, and (profile "https") Caddy in front of it with automatic TLS.
#   docker compose -f docker/compose.yaml up -d --build                 # HTTP on 127.0.0.1:8080
#   COACH_DOMAIN=study.example.org docker compose -f docker/compose.yaml --profile https up -d --build
# Needs Docker Compose v2 (the `docker compose` plugin; the old `docker-compose` v1 is not supported)
# and BuildKit (the default builder of Docker Engine 23 and later). See docker/README.md.
name: coach

services:
  coach:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: coach:latest
    restart: unless-stopped
    # Only this host reaches the server directly; participants come in through Caddy.
    ports:
      - "127.0.0.1:8080:8080"
    volumes:
      - coach-data:/data
      # trusted_proxies = Caddy's address below (docker/README.md, "Behind Caddy").
      - ./server.toml:/app/server.toml:ro
    command: ["serve", "--config", "/app/server.toml", "--addr", "0.0.0.0:8080", "--data", "/data"]
    networks:
      coach-net:
    environment:
      RUST_LOG: ${RUST_LOG:-info}
      COACH_ADMIN_TOKEN: ${COACH_ADMIN_TOKEN:-}
      # The study secret, for `[links] signed` / `per_participant_codes` (docs/study-config.md).
      COACH_STUDY_SECRET: ${COACH_STUDY_SECRET:-}
    # Time for every running game to write its end record after SIGTERM.
    stop_grace_period: 30s
    healthcheck:
      test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8080/healthz"]
      interval: 30s
      timeout: 3s
      retries: 3
      start_period: 10s

  caddy:
    image: caddy:2
    profiles: ["https"]
    restart: unless-stopped
    ports:
      - "80:80"
      - "443:443"
      - "443:443/udp"
    environment:
      COACH_DOMAIN: ${COACH_DOMAIN:-localhost}
    # A fixed address: the one server.toml trusts to say who the client is.
    networks:
      coach-net:
        ipv4_address: 172.28.0.10
    volumes:
      - ./Caddyfile:/etc/caddy/Caddyfile:ro
      - caddy-data:/data
      - caddy-config:/config
    depends_on:
      coach:
        condition: service_healthy

networks:
  # A fixed subnet, so Caddy's address (trusted in server.toml) is known in advance.
  coach-net:
    ipam:
      config:
        - subnet: 172.28.0.0/24

volumes:
  # A fixed name (compose would otherwise call it `coach_coach-data`): the README's `docker run`
  # and backup commands use the same volume as compose.
  coach-data:
    name: coach-data
  caddy-data:
  caddy-config:
