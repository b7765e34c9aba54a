#!/usr/bin/env bash
# The Python package clients/python against a live server: its generated models are what
# api/openapi.json generates now, it lints, it installs with pip, its worked example runs, and
# its tests cover create, step, patch, stream and the DataFrame (clients/python/tests).
# Usage: ci/python_package.sh VENV (a venv with pip; the binary is built with `cargo build`).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=$(cd "$1" && pwd)
mkdir -p target/ci
clients/python/generate.sh --check "$venv"
"$venv/bin/ruff" check --quiet --no-cache clients/python
"$venv/bin/ruff" format --quiet --no-cache --check clients/python
"$venv/bin/pip" install --quiet --disable-pip-version-check "./clients/python[test]"
token=python-package-$$
log=target/ci/python-package-server.log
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
# From outside the source tree, so that the installed package is the one imported.
cd target/ci
"$venv/bin/python" ../../clients/python/examples/ground_station.py "http://$addr" --token "$token"
NULLSPACE_URL="http://$addr" NULLSPACE_TOKEN="$token" \
  "$venv/bin/pytest" -q -p no:cacheprovider --rootdir ../../clients/python ../../clients/python/tests
