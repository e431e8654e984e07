#!/usr/bin/env python3
"""Compares algorithms on scenarios generated at random over the real DEMs
(the independent safety check's generator: random crops, bearings, bands,
0-8 standing and floating zones, limits), so that a setting is not judged
on `spso` alone.

For each of N scenarios it runs `scarab experiment` with the algorithms at
the same budget and seeds, and counts, for the first algorithm against each
other, the scenarios where the rank-sum test (p < 0.05) finds it better
(win), worse (loss), or neither (tie). Prints a markdown table.

    python3 scripts/generated.py [--scenarios 30] [--seed 5] [--runs 10] [--evals 33500]
                                 [--algos emsdbo-refined,emsdbo,gwo,pso,de] [--pop 100]
"""
import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "safety"))
import check as gen  # noqa: E402  (the safety check's scenario generator)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenarios", type=int, default=30)
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--evals", type=int, default=33500)
    ap.add_argument("--pop", type=int, default=100)
    ap.add_argument("--algos", default="emsdbo-refined,emsdbo,gwo,pso,de")
    ap.add_argument("--out", default=os.path.join(ROOT, "target", "generated"))
    a = ap.parse_args()
    scarab = os.path.join(ROOT, "target", "release", "scarab")
    algos = a.algos.split(",")
    os.makedirs(a.out, exist_ok=True)
    dems = {s[0]: gen.Dem(s[1], s[2]) for s in gen.SOURCES}
    tally = {o: [0, 0, 0] for o in algos[1:]}
    rows = []
    k = 0
    made = 0
    while made < a.scenarios and k < 10 * a.scenarios:
        src, sc, _ = gen.scenario(a.seed, k, dems, tries=1)
        k += 1
        if not sc:
            continue
        d = os.path.join(a.out, f"g{k:03}")
        os.makedirs(d, exist_ok=True)
        toml = os.path.join(d, "scenario.toml")
        open(toml, "w").write(sc["toml"])
        r = subprocess.run([scarab, "experiment", "--scenario", toml, "--algos", a.algos, "--baseline", algos[0],
                            "--runs", str(a.runs), "--evals", str(a.evals), "--pop", str(a.pop),
                            "--no-pictures", "--out", d], capture_output=True, text=True)
        if r.returncode != 0:
            print(f"skipped {toml}: {r.stderr.strip().splitlines()[-1:]}", file=sys.stderr)
            continue
        made += 1
        cells = {c["algorithm"]: c for c in json.load(open(os.path.join(d, "summary.json")))["cells"]}
        base = cells[algos[0]]
        line = [f"g{k:03} ({src[0]}, {len(sc['zones'])} zones)"]
        for o in algos:
            c = cells[o]
            line.append(f"{c['median']:.5g} ({100 * c['feasible_rate']:.0f} %)")
        rows.append(line)
        for o in algos[1:]:
            c = cells[o]
            p = c.get("p_vs_baseline")
            if p is not None and p < 0.05:
                # Feasible share first, then the median.
                better = (base["feasible_rate"], -base["median"]) > (c["feasible_rate"], -c["median"])
                tally[o][0 if better else 2] += 1
            else:
                tally[o][1] += 1
    print(f"{made} generated scenarios (seed {a.seed}), {a.runs} runs each, {a.evals} evaluations, pop {a.pop}.")
    print()
    print(f"| {algos[0]} against | wins | ties | losses |")
    print("|---|---|---|---|")
    for o, (w, t, l) in tally.items():
        print(f"| {o} | {w} | {t} | {l} |")
    print()
    print("| scenario | " + " | ".join(algos) + " |")
    print("|---|" + "---|" * len(algos))
    for r in rows:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()
