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
rm -rf "$OUT/settings" "$OUT/pop"
ALL=dbo,sdbo,emsdbo,emsdbo-refined,pso,spso,gwo,woa,de

$S experiment --scenario spso --algos $ALL --runs 30 --evals 33500 --pop 100 --out $OUT/spso-33500 > /dev/null
$S experiment --scenario spso --algos $ALL --runs 30 --evals 100500 --pop 100 --out $OUT/spso-100500 > /dev/null
$S experiment --scenario spso --algos emsdbo,emsdbo-offset,emsdbo-spiral,emsdbo-qobl,emsdbo-mutation \
  --runs 30 --evals 33500 --pop 100 --out $OUT/ablation-spso > /dev/null
# EMSDBO's four settings, each set back to the paper's alone, on seeds the
# tables above do not use.
SETTINGS=("" "model-mutation=0" "offset-centre=paper" "shares=0.2/0.2/0.2333333" "ordered-breeding-bounds=false")
for pop in 100 150; do
  for i in "${!SETTINGS[@]}"; do
    p=${SETTINGS[$i]}
    $S experiment --scenario spso --algos emsdbo --runs 200 --first-seed 1001 --evals 33500 --pop $pop \
      ${p:+--param $p} --no-pictures --out $OUT/settings/$pop-$i > /dev/null
  done
done
# The population each algorithm is run with.
for pop in 30 60 100 150 200; do
  $S experiment --scenario spso --algos emsdbo,gwo,pso,de --runs 30 --evals 33500 --pop $pop \
    --no-pictures --out $OUT/pop/$pop > /dev/null
done
# Every peer at its own best population from the sweep above (median), side by side.
rm -rf "$OUT/best-pop"
python3 - "$OUT/pop" <<'PY' > /tmp/scarab-best-pops
import json, sys, os
root = sys.argv[1]
best = {}
for p in sorted(int(x) for x in os.listdir(root)):
    for c in json.load(open(os.path.join(root, str(p), "summary.json")))["cells"]:
        if c["algorithm"] not in best or c["median"] < best[c["algorithm"]][1]:
            best[c["algorithm"]] = (p, c["median"])
for a, (p, _) in best.items():
    print(a, p)
PY
while read -r algo pop; do
  $S experiment --scenario spso --algos $algo --runs 30 --evals 33500 --pop $pop --no-pictures \
    --out $OUT/best-pop/$algo > /dev/null
done < /tmp/scarab-best-pops
$S experiment --suite classic --algos dbo,emsdbo --runs 30 --evals 15030 --pop 30 --out $OUT/classic > /dev/null
$S experiment --suite shifted --algos dbo,emsdbo --runs 30 --evals 15030 --pop 30 --no-pictures --out $OUT/shifted > /dev/null
# SPSO at its own setting: 500 particles x 200 iterations, its inertia damping.
$S experiment --scenario spso --algos spso,emsdbo --runs 30 --evals 100500 --pop 500 --no-pictures \
  --out $OUT/spso-own > /dev/null
# The refinement stage on its tuning seeds, and everything on generated scenarios.
$S experiment --scenario spso --algos emsdbo,emsdbo-refined --runs 30 --first-seed 101 --evals 33500 --pop 100 \
  --no-pictures --out $OUT/refine-tuning > /dev/null
$S experiment --scenario spso --algos emsdbo-refined --runs 30 --first-seed 101 --evals 33500 --pop 100 \
  --param refine-jumps=0 --param refine-nudges=0 --no-pictures --out $OUT/refine-steps-only > /dev/null
$S experiment --scenario spso --algos emsdbo-refined,emsdbo --runs 30 --evals 33500 --pop 200 \
  --no-pictures --out $OUT/refine-report-200 > /dev/null
python3 scripts/generated.py --scenarios 30 --out target/generated > $OUT/generated.md
NUMBA=$(python3 scripts/numba-bench.py --seconds 1 2>&1 || echo "(numba not installed: pip install numba)")
$S experiment --scenario paper --algos emsdbo,emsdbo-offset,emsdbo-spiral,emsdbo-qobl,emsdbo-mutation,dbo \
  --runs 30 --evals 30000 --pop 50 --out $OUT/ablation-paper > /dev/null
BENCH=$($S bench --seconds 1)
PROCESS=$(python3 - "$S" <<'PY'
import subprocess, sys, time
cmd = [sys.argv[1], "plan", "--scenario", "spso", "--evals", "100500", "--json"]
subprocess.run(cmd, stdout=subprocess.DEVNULL, check=True)
t0 = time.perf_counter()
for _ in range(10):
    subprocess.run(cmd, stdout=subprocess.DEVNULL, check=True)
print(f"{(time.perf_counter() - t0) / 10:.3f}")
PY
)

cpu=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')
{
  echo "# Results"
  echo
  echo "Produced by \`./scripts/results.sh\` on $(date -u +%Y-%m-%d), $(nproc) cores ($cpu),"
  echo "$(rustc --version). Every run is reproducible from its seed (seeds 1..30 unless a section says otherwise);"
  echo "the statistics, the rank-sum p-values and the pictures come from \`scarab experiment\`"
  echo "(full data in each directory's \`summary.json\`)."
  echo
  echo "## SPSO's scenario and cost, 33,500 evaluations"
  echo
  echo "SPSO's MATLAB code reaches 4702.19 and 4741.02 with 100,500 evaluations (500 particles"
  echo "x 200 iterations, about 475 CPU seconds per run under Octave). Population 100 for every"
  echo "algorithm (\`scarab experiment\`'s default on a scenario; the population table below"
  echo "gives the others); spherical encoding."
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
  echo "## Population on SPSO's scenario, 33,500 evaluations"
  echo
  echo "Median of 30 runs (seeds 1..30) at each population."
  echo
  echo '```'
  echo "scarab experiment --scenario spso --algos emsdbo,gwo,pso,de --runs 30 --evals 33500 --pop N"
  echo '```'
  echo
  python3 - "$OUT/pop" <<'PY'
import json, sys, os
root = sys.argv[1]
pops = sorted(int(p) for p in os.listdir(root))
rows = {}
for p in pops:
    for c in json.load(open(os.path.join(root, str(p), "summary.json")))["cells"]:
        rows.setdefault(c["algorithm"], {})[p] = c["median"]
print("| algorithm | " + " | ".join(f"pop {p}" for p in pops) + " |")
print("|---|" + "---|" * len(pops))
for a, m in rows.items():
    print(f"| {a} | " + " | ".join(f"{m[p]:.1f}" for p in pops) + " |")
PY
  echo
  echo "## Every algorithm at its best population"
  echo
  echo "Each algorithm of the population table at the population where its median is lowest"
  echo "there; the same seeds 1..30 and 33,500 evaluations."
  echo
  python3 - "$OUT/best-pop" <<'PY'
import json, sys, os
root = sys.argv[1]
print("| algorithm | population | best | mean | median | feasible |")
print("|---|---|---|---|---|---|")
for a in sorted(os.listdir(root)):
    s = json.load(open(os.path.join(root, a, "summary.json")))
    c = s["cells"][0]
    print(f"| {a} | {s['pop']} | {c['best']:.1f} | {c['mean']:.1f} | {c['median']:.1f} | {100 * c['feasible_rate']:.0f} % |")
PY
  echo
  echo "## Ablation on SPSO's scenario"
  echo
  echo "\`emsdbo-S\` is EMSDBO without strategy S. Population 100, 33,500 evaluations, 30 seeds."
  echo
  echo '```'
  echo "scarab experiment --scenario spso --algos emsdbo,emsdbo-offset,emsdbo-spiral,emsdbo-qobl,emsdbo-mutation --runs 30 --evals 33500 --pop 100"
  echo '```'
  echo
  tail -n +3 $OUT/ablation-spso/summary.md
  echo
  echo "## EMSDBO's settings"
  echo
  echo "EMSDBO departs from the printed equations in four settings (docs/MODEL.md gives the"
  echo "reasons). Each row sets one back to the paper's; seeds 1001..1200, so that the choice"
  echo "is not fitted to the seeds of the tables above. 33,500 evaluations; medians (means)."
  echo "The settings were chosen at population 150."
  echo
  echo '```'
  echo "scarab experiment --scenario spso --algos emsdbo --runs 200 --first-seed 1001 --evals 33500 --pop 100|150 [--param KEY=VALUE]"
  echo '```'
  echo
  python3 - "$OUT/settings" "${SETTINGS[@]}" <<'PY'
import json, sys, os
root, settings = sys.argv[1], sys.argv[2:]
pops = (100, 150)
print("| setting | " + " | ".join(f"pop {p}" for p in pops) + " | feasible |")
print("|---|" + "---|" * len(pops) + "---|")
for i, p in enumerate(settings):
    cells = [json.load(open(os.path.join(root, f"{q}-{i}", "summary.json")))["cells"][0] for q in pops]
    name = f"`--param {p}`" if p else "EMSDBO as shipped"
    feas = min(c["feasible_rate"] for c in cells)
    print(f"| {name} | " + " | ".join(f"{c['median']:.1f} ({c['mean']:.1f})" for c in cells) + f" | {100 * feas:.0f} % |")
PY
  echo
  echo "## SPSO at its own setting"
  echo
  echo "SPSO's MATLAB setting is 500 particles x 200 iterations (100,500 evaluations) with its"
  echo "inertia damping 0.98; the peer \`spso\` runs exactly that, next to EMSDBO at the same"
  echo "population and budget."
  echo
  echo '```'
  echo "scarab experiment --scenario spso --algos spso,emsdbo --runs 30 --evals 100500 --pop 500"
  echo '```'
  echo
  tail -n +3 $OUT/spso-own/summary.md
  echo
  echo "## The refinement stage (\`emsdbo-refined\`)"
  echo
  echo "EMSDBO on 80 % of the budget (its whole schedule), then a (1+1)-CMA-ES from its best on"
  echo "the rest (\`crates/core/src/optim/refine.rs\`), stepping in the waypoint chart (the free"
  echo "waypoints rather than SPSO's spherical legs, where every angle moves every later waypoint),"
  echo "with part of the trials discrete chart moves: a waypoint merged exactly into a neighbour or"
  echo "slid onto the line between them and sideways (40 %), one waypoint stepped with those stacked"
  echo "on it (60 % of the rest). Good \`spso\` paths stack their waypoints on four to seven corners,"
  echo "where a step of every coordinate pulls stacked points apart into sharp turns (docs/MODEL.md)."
  echo "Issue 13's target was a median of at most 4665 on \`spso\` at 33,500 evaluations over 30"
  echo "seeds, every run feasible: **met** on the report seeds 1-30 (the first table's row"
  echo "\`emsdbo-refined\`, pop 100, and pop 200 below). The shares, the sideways spread (1 % of the"
  echo "box) and pop 200 were chosen on tuning seeds 101-130 and 201-230. About a fifth of the runs"
  echo "at pop 100 still end in another basin (above 5,400), fewer at pop 200. Tuning seeds, with"
  echo "the moves and with steps alone:"
  echo
  echo '```'
  echo "scarab experiment --scenario spso --algos emsdbo,emsdbo-refined --runs 30 --first-seed 101 --evals 33500 --pop 100"
  echo "scarab experiment --scenario spso --algos emsdbo-refined --param refine-jumps=0 --param refine-nudges=0 ...   # steps alone"
  echo '```'
  echo
  tail -n +3 $OUT/refine-tuning/summary.md | sed '/^$/d'
  grep '^| emsdbo-refined' $OUT/refine-steps-only/summary.md | sed 's/^| emsdbo-refined |/| emsdbo-refined, steps alone |/'
  echo
  echo "Report seeds 1-30 at pop 200:"
  echo
  echo '```'
  echo "scarab experiment --scenario spso --algos emsdbo-refined,emsdbo --runs 30 --evals 33500 --pop 200"
  echo '```'
  echo
  tail -n +3 $OUT/refine-report-200/summary.md
  echo
  echo "Report seeds 1-30 are in the first table (row \`emsdbo-refined\`). On scenarios generated"
  echo "at random over the four real DEMs (the safety check's generator: crops, bearings, bands,"
  echo "0-8 standing and floating zones, limits; the paper cost), wins/ties/losses of"
  echo "\`emsdbo-refined\` by rank-sum (p < 0.05) against each algorithm, and each scenario's"
  echo "medians (feasible share):"
  echo
  echo '```'
  echo "python3 scripts/generated.py --scenarios 30"
  echo '```'
  echo
  cat $OUT/generated.md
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
  echo "## F1-F13 shifted"
  echo
  echo "The same functions with the optimum moved by a random vector (each coordinate uniform in"
  echo "80 % of the box, F8 within +-50; fixed per seed, the same for both algorithms), so that"
  echo "moves drawn towards the origin cannot help. D = 30, population 30, 15,030 evaluations."
  echo "DBO's near-zero figures on F1-F4 and F9-F11 above come from its breeding clamp pinning"
  echo "beetles to \`X* (1 + R)\` where \`X* < 0\`: a pull towards the origin. Shifted, that pull"
  echo "is gone and EMSDBO is ahead on every function."
  echo
  echo '```'
  echo "scarab experiment --suite shifted --algos dbo,emsdbo --runs 30 --evals 15030 --pop 30"
  echo '```'
  echo
  tail -n +3 $OUT/shifted/summary.md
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
  echo
  echo "The SPSO cost against a numba port of it (\`scripts/numba-bench.py\`: the same 256"
  echo "vectors, the decode and J1-J4 ported to numba in f64, checked against Scarab's costs,"
  echo "the loop compiled too; measured right after \`scarab bench --dump\` in the same run):"
  echo
  echo '```'
  echo "$NUMBA"
  echo '```'
  echo
  RATE=$(echo "$BENCH" | awk '$1 == "spso" && $2 == "spherical-spso" && $3 == "spso" {print $4; exit}')
  if [ "${RATE:-0}" -ge 2000000 ]; then VERDICT="reached"; else VERDICT="not reached"; fi
  echo "Issue 13's target of 2 M SPSO-cost evaluations/s single-threaded: $VERDICT in this run"
  echo "($RATE evaluations/s, the \`spso spherical-spso spso\` row above)."
  echo
  echo "A 100,500-evaluation \`spso\` plan as a whole process (blob load, plan, JSON out; the"
  echo "scenario's default algorithm and population), mean of 10 runs: $PROCESS s."
} > docs/RESULTS.md
echo "wrote docs/RESULTS.md"
