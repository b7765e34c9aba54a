#!/usr/bin/env bash
# Stock roslibpy (PyPI) against the server's rosbridge v2 subset (docs/rosbridge.md): topics
# listed, each kind of topic received, an obstacle moved by a published PoseStamped, errors
# answered with status messages (ci/rosbridge_check.py). Usage: ci/rosbridge_check.sh VENV
# (a venv with pip; the binary is built with `cargo build`).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=$1
"$venv/bin/pip" install --quiet --disable-pip-version-check roslibpy==2.1.0 websockets==17.4
token=rosbridge-$$
log=target/ci/rosbridge-server.log
mkdir -p target/ci
cargo build --quiet
target/debug/nullspace serve --addr 127.0.0.1:0 --no-demo --no-persist --token "$token" >"$log" 2>&1 &
server=$!
trap 'kill $server 2>/dev/null || true' EXIT
for _ in $(seq 100); do
  addr=$(sed -n 's/^nullspace listening on \([^;]*\);.*/\1/p' "$log")
  [ -n "$addr" ] && break
  sleep 0.1
done
[ -n "$addr" ] || { cat "$log"; echo "the server did not start" >&2; exit 1; }
"$venv/bin/python" ci/rosbridge_check.py "$addr" "$token"
