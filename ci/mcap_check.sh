#!/usr/bin/env bash
# MCAP recordings read back with the Python `mcap` reader, `jsonschema` and `rosbags`
# (ci/mcap_check.py): one from `nullspace simulate --mcap`, one from a live session's
# `GET /sessions/{id}/recording.mcap`. Usage: ci/mcap_check.sh VENV (a venv with pip; the binary
# is built with `cargo build`).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=$1
"$venv/bin/pip" install --quiet --disable-pip-version-check \
  mcap==1.6.0 rosbags==0.11.9 jsonschema==4.26.0
out=target/ci/mcap
rm -rf "$out" && mkdir -p "$out"
cargo build --quiet

# simulate: 20 s of the stress crossing (2,000 ticks), against its trace.jsonl.
"$venv/bin/python" - "$out/scenario.json" <<'EOF'
import json, sys
s = json.load(open("api/examples/stress-crossing.json"))
s["duration"] = 20
json.dump(s, open(sys.argv[1], "w"))
EOF
target/debug/nullspace simulate "$out/scenario.json" --out "$out/run" --mcap "$out/run.mcap" --quiet
"$venv/bin/python" ci/mcap_check.py trace "$out/run/trace.jsonl" "$out/run.mcap"

# A live session past its history's capacity.
token=mcap-check-$$
log=$out/server.log
target/debug/nullspace serve --addr 127.0.0.1:0 --no-demo --no-persist --token "$token" >"$log" 2>&1 &
server=$!
trap 'kill $server 2>/dev/null || true' EXIT
addr=
for _ in $(seq 100); do
  addr=$(sed -n 's/^nullspace listening on \([^;]*\);.*/\1/p' "$log")
  [ -n "$addr" ] && break
  sleep 0.1
done
[ -n "$addr" ] || { cat "$log"; echo "the server did not start" >&2; exit 1; }
"$venv/bin/python" ci/mcap_check.py server "http://$addr" "$token"
