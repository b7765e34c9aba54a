#!/usr/bin/env bash
# Runs one cargo-fuzz target for a while: fuzz/run.sh <scenario|ws_message> <seconds>.
# Seeds: the example scenarios (api/examples) or fuzz/seeds/ws_message, into fuzz/corpus/<target>
# (kept between runs, not committed). Prints libFuzzer's final figures; a crash fails the run and
# leaves its input in fuzz/artifacts/<target>/.
set -euo pipefail
cd "$(dirname "$0")/.."
target=${1:?target: scenario or ws_message}
seconds=${2:-60}
if ! cargo +nightly --version >/dev/null 2>&1; then
  echo "fuzz: the nightly toolchain is needed (rustup toolchain install nightly)" >&2
  exit 1
fi
if ! cargo +nightly fuzz --version >/dev/null 2>&1; then
  echo "fuzz: cargo-fuzz is needed (cargo install cargo-fuzz --locked)" >&2
  exit 1
fi
corpus=fuzz/corpus/$target
mkdir -p "$corpus"
case $target in
  scenario) cp api/examples/*.json api/examples/adversarial/*.json "$corpus"/ ;;
  ws_message) cp fuzz/seeds/ws_message/*.json "$corpus"/ ;;
  *) echo "fuzz: unknown target $target" >&2; exit 1 ;;
esac
# No sanitizer: the parsers are safe Rust (the unsafe SIMD kernels of geometry are not reached).
# The workspace's dev profile (opt-level 1; overflow checks and debug assertions on): fuzz/Cargo.toml.
exec cargo +nightly fuzz run --dev --sanitizer none "$target" "$corpus" -- \
  -max_total_time="$seconds" -dict=fuzz/dict/json.dict -max_len=65536 -print_final_stats=1
