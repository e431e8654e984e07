#!/usr/bin/env bash
# Shows that the independent sortie check (tests/sorties/check.py) fails on
# deliberately broken builds: each mutation below is applied to a copy of
# this checkout (a git worktree of HEAD), built there, and checked; the
# check must fail on every one.
#
#   scripts/sorties-broken.sh [RANDOM_FIELDS]     (default 12)
#
# Mutations: the tank let 50 % over (split.rs), the battery's reserve
# ignored in what a sortie may use (mod.rs), every sortie starting one cut
# point (up to 5 m) past where the last stopped (mod.rs), the fleet's schedule not
# held apart (fleet.rs).
set -euo pipefail
cd "$(dirname "$0")/.."
N=${1:-12}
WT=$(mktemp -d /tmp/scarab-broken-XXXX)
trap 'git worktree remove --force "$WT" >/dev/null 2>&1 || true' EXIT
git worktree add -q --detach "$WT" HEAD
# The dependencies' builds are reused; only Scarab's crates build again.
mkdir -p "$WT/target" && cp -a target/release "$WT/target/" 2>/dev/null || true
caught=0
run() {
  local what=$1 file=$2 from=$3 to=$4
  (cd "$WT" && git checkout -q -- host-tools/src/sortie)
  grep -qF -- "$from" "$WT/$file" || { echo "mutation '$what': '$from' is not in $file" >&2; exit 1; }
  python3 - "$WT/$file" "$from" "$to" <<'PY'
import sys
p, a, b = sys.argv[1:]
s = open(p).read()
open(p, "w").write(s.replace(a, b, 1))
PY
  (cd "$WT" && cargo build --release -q -p scarab-host)
  echo "== broken: $what"
  if python3 tests/sorties/check.py --random "$N" --broken --scarab "$WT/target/release/scarab" | tail -3; then
    caught=$((caught + 1))
  fi
}
run "tank 50 % over" host-tools/src/sortie/split.rs \
  "if l > self.a.tank_l || e > self.cap_j" "if l > 1.5 * self.a.tank_l || e > self.cap_j"
run "reserve ignored" host-tools/src/sortie/mod.rs \
  "let usable_j = a.battery_wh * (1.0 - a.reserve) * 3600.0;" "let usable_j = a.battery_wh * 3600.0;"
run "each sortie resumes one cut (up to 5 m) late" host-tools/src/sortie/mod.rs \
  "(&track.cuts[l.from], &track.cuts[l.to])," "(&track.cuts[(l.from + 1).min(l.to - 1)], &track.cuts[l.to]),"
run "fleet not held apart" host-tools/src/sortie/fleet.rs \
  ".is_some_and(|d| d < f.separation_m)" ".is_some_and(|d| d < 0.0)"
echo "== $caught of 4 mutations caught"
[ "$caught" = 4 ]
