#!/usr/bin/env bash
# A client generated from api/openapi.json by openapi-python-client drives a live server through
# every operation and every enum value (ci/python_client.py). Usage: ci/python_client.sh VENV
# (a venv with pip; the binary is built with `cargo build`).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=$1
"$venv/bin/pip" install --quiet --disable-pip-version-check openapi-python-client==0.29.1
out=target/ci/pyclient
rm -rf "$out" && mkdir -p "$out"
"$venv/bin/openapi-python-client" generate --path api/openapi.json --meta none \
  --output-path "$out/nullspace_client" >"$out.log" 2>&1 || { cat "$out.log"; exit 1; }
"$venv/bin/python" clients/python/fix_generated.py "$out/nullspace_client"
token=python-client-$$
log=target/ci/python-client-server.log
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
PYTHONPATH="$out" "$venv/bin/python" ci/python_client.py "http://$addr" "$token"
