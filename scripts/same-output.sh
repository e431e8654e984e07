#!/usr/bin/env bash
# Do two builds of scarab give the same bytes for the same seeds? Runs a
# fixed set of plans (built-in, scenario file, SPSO), a coverage job and
# exports with each binary and compares every file they write, the
# measured times (elapsed_ms, "N ms", progress stamps) and paths aside.
#
#   scripts/same-output.sh OLD_SCARAB NEW_SCARAB
#
# Build the old one from a worktree, e.g.
#   git worktree add /tmp/old <commit> && CARGO_TARGET_DIR=/tmp/old-target \
#     cargo build --release -p scarab-host --manifest-path /tmp/old/Cargo.toml
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -eq 2 ] || { echo "usage: scripts/same-output.sh OLD_SCARAB NEW_SCARAB" >&2; exit 2; }
work=$(mktemp -d)
run() {
  local b=$1 o=$2
  mkdir -p "$o"
  "$b" plan --out "$o/p1" --json --pictures > "$o/p1.stdout" 2>&1
  "$b" plan --scenario examples/christmas-ridge.toml --seed 3 --evals 8000 --out "$o/p2" > "$o/p2.stdout" 2>&1
  "$b" plan --scenario spso --algo dbo --evals 5000 --out "$o/p3" --json > "$o/p3.stdout" 2>&1
  "$b" cover --scenario examples/fields/hole.toml --out "$o/c1" > "$o/c1.stdout" 2>&1
  "$b" export "$o/c1/plan.json" --format qgc-plan --out "$o/c1/mission.plan" > "$o/e1.stdout" 2>&1
  "$b" export "$o/p2/plan.json" --format wpl --out "$o/p2/mission.waypoints" > "$o/e2.stdout" 2>&1
  "$b" eval --path "$o/p2/plan.json" --json > "$o/v1.stdout" 2>&1
}
run "$1" "$work/a"
run "$2" "$work/b"
# Times and the output folder's name are the only things allowed to differ.
norm() { sed -E -e 's/"elapsed_ms": ?[0-9.e+-]+/"elapsed_ms":T/g' -e 's/[0-9]+ ms/T ms/g' \
  -e 's/\[ *[0-9.]+ s\]/[T]/g' -e "s#$work/[ab]#OUT#g" "$1"; }
bad=0
while IFS= read -r f; do
  rel=${f#"$work/a/"}
  if ! cmp -s <(norm "$f") <(norm "$work/b/$rel"); then
    echo "differs: $rel"; bad=1
  fi
done < <(find "$work/a" -type f | sort)
n=$(find "$work/a" -type f | wc -l)
if [ "$bad" = 0 ]; then echo "same bytes in all $n files (times aside)"; fi
rm -rf "$work"
exit $bad
