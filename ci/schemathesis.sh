#!/usr/bin/env bash
# schemathesis over every operation of a live server: every check, the stateful phase (links
# from api/openapi.json), the cross-field rules repaired by ci/schemathesis_hooks.py; 0 failures.
# Usage: ci/schemathesis.sh VENV [SECONDS]   (the server binary must be built: cargo build)
set -euo pipefail
cd "$(dirname "$0")/.."
venv=$1
seconds=${2:-120}
mkdir -p target/ci
"$venv/bin/pip" install --quiet --disable-pip-version-check schemathesis==4.32.5
port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
target/debug/nullspace serve --addr "127.0.0.1:$port" --no-persist --no-demo >target/ci/schemathesis-server.log 2>&1 &
server=$!
trap 'kill $server 2>/dev/null || true' EXIT
for _ in $(seq 100); do
  curl -fsS "http://127.0.0.1:$port/healthz" >/dev/null 2>&1 && break
  sleep 0.1
done
# The WebSocket upgrades are not HTTP operations schemathesis can call (tests/server_ws.rs,
# ci/rosbridge_check.sh).
# A step request may take up to 100,000 ticks, and commands to its session wait for it (issue
# #19): the response-time check allows 300 s, not its default of 10.
PYTHONPATH=. SCHEMATHESIS_HOOKS=ci.schemathesis_hooks "$venv/bin/schemathesis" run \
  "http://127.0.0.1:$port/api/v1/openapi.json" \
  --checks all --max-time "$seconds" --workers 2 --seed 20261224 --request-timeout 300 --max-response-time 300 \
  --exclude-path-regex '/(stream|rosbridge)$' >target/ci/schemathesis.txt 2>&1 && status=0 || status=$?
# On a failure the whole report (each failing request and a curl line to replay it); otherwise
# its summary.
if [ "$status" -ne 0 ]; then cat target/ci/schemathesis.txt; exit "$status"; fi
tail -n 25 target/ci/schemathesis.txt
# At least 2,000 cases, whatever the host's speed.
cases=$(sed -nE 's/^ *([0-9]+) generated.*/\1/p' target/ci/schemathesis.txt | tail -n 1)
echo "schemathesis: ${cases:-0} cases"
[ "${cases:-0}" -ge 2000 ] || { echo "schemathesis: fewer than 2,000 cases in ${seconds} s" >&2; exit 1; }
