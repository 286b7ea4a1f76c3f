#!/usr/bin/env bash
# Issue 10's probes against one `coach` build, driven by another build's `coach loadtest`
# (so "before" and "after" servers see exactly the same traffic). Prints one line per probe.
#
#   tests/probes/issue10.sh SERVER_COACH DRIVER_COACH [WORKDIR]
#
# SERVER_COACH: the build under test (e.g. a release build of 33b17f2, or of this branch).
# DRIVER_COACH: a build whose `coach loadtest` has the abuse modes (this branch's).
# Every client is 127.0.0.1: for a build with per-address limits, set PROBE_CONFIG=after.toml
# (this folder), which raises them; a build without them (33b17f2) runs with no config. The 2,000-socket probe runs
# the server under `ulimit -n 1024` (soft and hard), as a small machine or container would.
set -uo pipefail
srv="$(realpath "$1")"; drv="$(realpath "$2")"
work="${3:-$(mktemp -d)}"; mkdir -p "$work"
here="$(cd "$(dirname "$0")" && pwd)"
port=18610
addr="127.0.0.1:$port"

CFG="${PROBE_CONFIG:+--config $(realpath "$PROBE_CONFIG")}"

start() { # start [ulimit] [serve args...]: starts the server, sets $pid
  local lim="$1"; shift
  ( ulimit -n "$lim"; exec "$srv" serve $CFG --addr "$addr" "$@" ) >"$work/server.log" 2>&1 &
  pid=$!
  for _ in $(seq 100); do
    curl -s -o /dev/null "http://$addr/healthz" && return 0
    sleep 0.1
  done
  echo "server did not start: $(tail -3 "$work/server.log")"; return 1
}
stop() { kill -TERM "$pid" 2>/dev/null; wait "$pid" 2>/dev/null; }

echo "# server: $srv ($("$srv" --version 2>/dev/null))  config: ${CFG:-none}"

# 1. Session flood (4,100 anonymous posts) against a study server; can a new participant play?
rm -rf "$work/flood"; start 20000 --data "$work/flood" || exit 1
"$drv" loadtest --addr "$addr" --games 0 --sessions 4100 --seconds 12 --participant --pid "$pid" \
  >"$work/flood.json" 2>"$work/flood.err"
stop
python3 - "$work/flood.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
a, p = r["abuse"], r["participant"]
print(f"flood: sessions made {a['sessions']['accepted']}/{a['sessions']['tried']}; "
      f"participant plays: {'yes' if p['plays'] else 'no (' + p['why'][:90] + ')'}; "
      f"healthz p99 {a['healthz']['p99_ms']} ms, failed {a['healthz']['failed']}")
PY

# 2. 2,000 idle sockets (and 10 games) under a 1,024-descriptor limit: does /healthz answer?
rm -rf "$work/idle"; start 1024 --game-only --data "$work/idle" || exit 1
# A server that has stopped serving never answers the driver: give it 90 s in all.
timeout 90 "$drv" loadtest --addr "$addr" --games 10 --idle 2000 --seconds 20 --pid "$pid" \
  >"$work/idle.json" 2>"$work/idle.err"
status=$?
cpu=$(ps -o time= -p "$pid" 2>/dev/null | tr -d ' ')
stop
python3 - "$work/idle.json" "$status" "$cpu" "$work/idle.err" <<'PY'
import json, sys
try:
    r = json.load(open(sys.argv[1]))
except Exception:
    why = "killed after 90 s: the server never answered" if sys.argv[2] == "124" else open(sys.argv[4]).read().strip()[:200]
    print(f"idle: loadtest failed (exit {sys.argv[2]}): {why}"); sys.exit()
a = r["abuse"]; h = a["healthz"]; f = r["open_fds"]
print(f"idle: sockets opened {a['idle']['accepted']}/2000, closed by server {a['idle']['closed_by_server']}; "
      f"healthz ok {h['ok']} failed {h['failed']} p50 {h['p50_ms']} ms p99 {h['p99_ms']} ms; "
      f"games completed {r['games_completed']}, errors {r['errors']}; fds {f}; server cpu {sys.argv[3]}")
PY

# 3. kill -9 during 20 games: do the logs verify, how many records are lost?
rm -rf "$work/kill"; start 20000 --game-only --data "$work/kill" || exit 1
"$drv" loadtest --addr "$addr" --games 20 --seconds 6 --ramp-ms 200 >/dev/null 2>&1 &
lt=$!
sleep 4; kill -9 "$pid"; wait "$pid" 2>/dev/null; wait "$lt" 2>/dev/null
ok=0; bad=0; cut=0
for f in "$work"/kill/games/*.jsonl; do
  out=$("$drv" replay "$f" 2>&1); rc=$?
  if [ $rc -eq 0 ]; then ok=$((ok+1)); echo "$out" | grep -qi "incomplete\|cut" && cut=$((cut+1)); else bad=$((bad+1)); fi
done
echo "kill -9: logs $((ok+bad)), verified $ok (cut off mid-game $cut), failing $bad"

# 4. One corrupt participant record among 5: what does the export write?
rm -rf "$work/corrupt"; start 20000 --data "$work/corrupt" || exit 1
for i in 1 2 3 4 5; do "$drv" loadtest --addr "$addr" --games 0 --seconds 1 --participant --seed $i >/dev/null 2>&1; done
stop
victim=$(ls -d "$work"/corrupt/participants/*/ | head -1)
size=$(stat -c %s "$victim/study.json"); head -c $((size/2)) "$victim/study.json" >"$victim/cut" && mv "$victim/cut" "$victim/study.json"
rm -rf "$work/export"
if "$srv" study export "$work/corrupt" "$work/export" >"$work/export.log" 2>&1; then
  rows=$(($(wc -l <"$work/export/participants.csv") - 1))
  echo "corrupt record: export ok; tables $(ls "$work/export" | tr '\n' ' '); participants rows $rows"
else
  echo "corrupt record: export failed: $(tail -1 "$work/export.log" | cut -c1-160)"
fi
