#!/usr/bin/env bash
# Regenerates the typed models of src/nullspace/generated from api/openapi.json, or with --check
# fails when the committed copy is not what the generator makes of the current spec.
# Usage: clients/python/generate.sh [--check] VENV
# VENV is a venv with pip; the pinned generator and formatter are installed into it (the output
# depends on both versions).
set -euo pipefail
cd "$(dirname "$0")"
check=false
if [ "${1:-}" = "--check" ]; then
  check=true
  shift
fi
venv=${1:?usage: generate.sh [--check] VENV}
venv=$(cd "$venv" && pwd)
"$venv/bin/pip" install --quiet --disable-pip-version-check openapi-python-client==0.29.1 ruff==0.17.8
work=../../target/ci/pygen
rm -rf "$work" && mkdir -p "$work"
# The post hooks call `ruff` by name.
PATH="$venv/bin:$PATH" "$venv/bin/openapi-python-client" generate --path ../../api/openapi.json \
  --meta none --config generator.yaml --output-path "$work/generated" >"$work/log" 2>&1 \
  || { cat "$work/log"; exit 1; }
if grep -q "Warning\|Error" "$work/log"; then
  cat "$work/log"
  exit 1
fi
"$venv/bin/python" fix_generated.py "$work/generated"
committed=src/nullspace/generated
if $check; then
  diff -r -x __pycache__ -x .ruff_cache "$committed" "$work/generated" >"$work/diff" || {
    head -n 60 "$work/diff"
    echo "clients/python: $committed is not what api/openapi.json generates;" \
      "run clients/python/generate.sh VENV and commit the result" >&2
    exit 1
  }
  echo "clients/python: the generated models match api/openapi.json"
else
  rm -rf "$committed"
  cp -r "$work/generated" "$committed"
  echo "clients/python: regenerated $committed"
fi
