#!/usr/bin/env bash
# Regenerates docs/RESULTS.md and the pictures under docs/results/ from the
# experiments issue 3 asks for. Takes a few minutes on 2 cores.
#   ./scripts/results.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p scarab-host
S=./target/release/scarab
OUT=docs/results
mkdir -p "$OUT"
ALL=dbo,sdbo,emsdbo,pso,spso,gwo,woa,de

$S experiment --scenario spso --algos $ALL --runs 30 --evals 33500 --pop 100 --out $OUT/spso-33500 > /dev/null
$S experiment --scenario spso --algos $ALL --runs 30 --evals 100500 --pop 100 --out $OUT/spso-100500 > /dev/null
$S experiment --suite classic --algos dbo,emsdbo --runs 30 --evals 15030 --pop 30 --out $OUT/classic > /dev/null
$S experiment --scenario paper --algos emsdbo,emsdbo-offset,emsdbo-spiral,emsdbo-qobl,emsdbo-mutation,dbo \
  --runs 30 --evals 30000 --pop 50 --out $OUT/ablation-paper > /dev/null
BENCH=$($S bench --seconds 1)

cpu=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')
{
  echo "# Results"
  echo
  echo "Produced by \`./scripts/results.sh\` on $(date -u +%Y-%m-%d), $(nproc) cores ($cpu),"
  echo "$(rustc --version). Every run is reproducible from its seed (seeds 1..30);"
  echo "the statistics, the rank-sum p-values and the pictures come from \`scarab experiment\`"
  echo "(full data in each directory's \`summary.json\`)."
  echo
  echo "## SPSO's scenario and cost, 33,500 evaluations"
  echo
  echo "SPSO's MATLAB code reaches 4702.19 and 4741.02 with 100,500 evaluations (500 particles"
  echo "x 200 iterations, about 475 CPU seconds per run under Octave). Population 100 for every"
  echo "algorithm; spherical encoding."
  echo
  echo '```'
  echo "scarab experiment --scenario spso --algos $ALL --runs 30 --evals 33500 --pop 100"
  echo '```'
  echo
  tail -n +3 $OUT/spso-33500/summary.md
  echo "![convergence](results/spso-33500/convergence-spso.svg)"
  echo
  echo "![paths](results/spso-33500/paths-spso.svg)"
  echo
  echo "![paths 3d](results/spso-33500/paths3d-spso.svg)"
  echo
  echo "## SPSO's scenario, 100,500 evaluations"
  echo
  echo '```'
  echo "scarab experiment --scenario spso --algos $ALL --runs 30 --evals 100500 --pop 100"
  echo '```'
  echo
  tail -n +3 $OUT/spso-100500/summary.md
  echo "![convergence](results/spso-100500/convergence-spso.svg)"
  echo
  echo "## The classical suite F1-F23, DBO against EMSDBO"
  echo
  echo "F1-F13 at D = 30, F14-F23 at their own dimensions, population 30, 15,030 evaluations"
  echo "(the reference \`main.m\`'s 500 iterations of DBO), 30 seeds."
  echo
  echo '```'
  echo "scarab experiment --suite classic --algos dbo,emsdbo --runs 30 --evals 15030 --pop 30"
  echo '```'
  echo
  tail -n +3 $OUT/classic/summary.md
  echo
  echo "## Ablation on the paper's scenario"
  echo
  echo "\`emsdbo-S\` is EMSDBO without strategy S. Population 50, 30,000 evaluations, 30 seeds."
  echo
  echo '```'
  echo "scarab experiment --scenario paper --algos emsdbo,emsdbo-offset,emsdbo-spiral,emsdbo-qobl,emsdbo-mutation,dbo --runs 30 --evals 30000 --pop 50"
  echo '```'
  echo
  tail -n +3 $OUT/ablation-paper/summary.md
  echo "![convergence](results/ablation-paper/convergence-paper.svg)"
  echo
  echo "![paths](results/ablation-paper/paths-paper.svg)"
  echo
  echo "![paths 3d](results/ablation-paper/paths3d-paper.svg)"
  echo
  echo "## Speed"
  echo
  echo '```'
  echo "scarab bench"
  echo "$BENCH"
  echo '```'
} > docs/RESULTS.md
echo "wrote docs/RESULTS.md"
