#!/usr/bin/env bash
# Runs every cargo-fuzz target in fuzz/ (libFuzzer, nightly toolchain) from the
# committed seeds and prints the executions per target, the crashes and the
# total. Installs cargo-fuzz when it is missing.
#
#   scripts/fuzz.sh [--runs N] [--target NAME]
#
# Without --runs each target gets its default share of 12.1 million
# executions; --runs N gives every target N. A crash stops the run and
# leaves its input in fuzz/artifacts/TARGET/ (exit 1).
set -euo pipefail
cd "$(dirname "$0")/.."

declare -A RUNS=(
  [blob_decode]=2500000
  [deframer]=2500000
  [request_decode]=3000000
  [scenario_plan]=1250000
  [blob_roundtrip]=1250000
  [service_requests]=300000
  [companion_mavlink]=1000000
  [host_readers]=300000
)
ORDER=(blob_decode deframer request_decode scenario_plan blob_roundtrip service_requests companion_mavlink host_readers)
only=""
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) for t in "${ORDER[@]}"; do RUNS[$t]=$2; done; shift 2 ;;
    --target) only=$2; shift 2 ;;
    *) echo "usage: scripts/fuzz.sh [--runs N] [--target NAME]" >&2; exit 2 ;;
  esac
done

if ! rustup toolchain list | grep -q '^nightly'; then
  echo "== installing the nightly toolchain (cargo-fuzz needs it)"
  rustup toolchain install nightly --profile minimal
fi
if ! cargo fuzz --version >/dev/null 2>&1; then
  echo "== installing cargo-fuzz"
  cargo install cargo-fuzz --locked
fi
echo "== building the fuzz targets"
cargo +nightly fuzz build -O >/dev/null

total=0
crashes=0
printf '%-16s %14s %10s %8s\n' target executions exec/s crashes
for t in "${ORDER[@]}"; do
  [ -n "$only" ] && [ "$only" != "$t" ] && continue
  corpus=$(mktemp -d)
  log=$(mktemp)
  rc=0
  t0=$(date +%s.%N)
  cargo +nightly fuzz run -O "$t" "$corpus" "fuzz/seeds/$t" -- \
    -runs="${RUNS[$t]}" -print_final_stats=1 -rss_limit_mb=2048 >"$log" 2>&1 || rc=$?
  n=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | awk '{print $2}' | tail -1)
  t1=$(date +%s.%N)
  rate=$(awk -v n="${n:-0}" -v a="$t0" -v b="$t1" 'BEGIN { printf "%.0f", n / (b - a) }')
  c=0
  if [ "$rc" -ne 0 ]; then
    c=1
    crashes=$((crashes + 1))
    grep -E 'panicked|ERROR|Test unit written' "$log" | head -5 >&2
  fi
  printf '%-16s %14s %10s %8s\n' "$t" "${n:-0}" "${rate:-0}" "$c"
  total=$((total + ${n:-0}))
  rm -rf "$corpus" "$log"
done
printf '%-16s %14s %10s %8s\n' total "$total" "" "$crashes"
[ "$crashes" -eq 0 ]
