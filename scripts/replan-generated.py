#!/usr/bin/env python3
"""Replanning away from the benchmarks: `scarab replan-bench` (warm against
cold, 20 events each, through `scarab serve`) on scenarios drawn at random
over four real DEMs by the safety check's own generator
(`tests/safety/check.py`, the same seed and draws, cut to the board's
capacities), not on `field` or the examples.

    scripts/replan-generated.py [--scenarios N] [--seed S] [--algo dbo|emsdbo]
                                [--evals N] [--scarab PATH] [--out DIR]

Prints one markdown row per scenario and the median of the per-event ratios
(warm's evaluations to a first feasible plan over cold's, on events where
both got one). A ratio of 1.00 with both at 30 means cold's initial
population was already feasible: nothing to gain there.
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "safety"))
import check  # noqa: E402  (the generator, shared with the safety check)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenarios", type=int, default=8)
    ap.add_argument("--seed", type=int, default=9)
    ap.add_argument("--algo", default="emsdbo")
    ap.add_argument("--evals", type=int, default=3030)
    ap.add_argument("--scarab", default=os.path.join(ROOT, "target", "release", "scarab"))
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    out = a.out or tempfile.mkdtemp(prefix="scarab-replan-generated-")
    os.makedirs(out, exist_ok=True)
    dems = {s[0]: check.Dem(s[1], s[2]) for s in check.SOURCES}
    print(f"`scarab replan-bench --algo {a.algo} --evals {a.evals}` on scenarios {a.seed}/0.."
          f"{a.scenarios - 1} of tests/safety/check.py (files in {out})\n")
    print("| scenario | feasible warm / cold | first feasible, median warm / cold "
          "| per event | events with cold feasible at 30 |")
    print("|---|---|---|---|---|")
    ratios = []
    for k in range(a.scenarios):
        src, sc, _ = check.scenario(a.seed, k, dems)
        if not sc:
            continue
        f = os.path.join(out, f"{src[0]}-{k}.toml")
        with open(f, "w") as fh:
            fh.write(check.board_toml(sc))
        p = subprocess.run([a.scarab, "replan-bench", "--scenario", f, "--algo", a.algo,
                            "--evals", str(a.evals)], capture_output=True, text=True)
        if p.returncode != 0:
            print(f"| {src[0]}-{k} | refused: {p.stderr.strip().splitlines()[-1:]} | | | |")
            continue
        t = p.stdout
        m1 = re.search(r"(\d+) events, \d+ evaluations each: warm feasible (\d+)/\d+, cold (\d+)/\d+", t)
        m2 = re.search(r"median warm (\d+), cold (\d+)", t)
        m3 = re.search(r"median of warm/cold per event ([0-9.]+)", t)
        rows = [r.split("|") for r in t.splitlines() if r.startswith("| ") and r.count("|") >= 9]
        at30 = sum(1 for r in rows if r[8].strip() == "30")
        ratio = float(m3.group(1)) if m3 else float("nan")
        if m3:
            ratios.append(ratio)
        n = m1.group(1) if m1 else "?"
        print(f"| {src[0]}-{k} | {m1.group(2)}/{n} / {m1.group(3)}/{n} | {m2.group(1)} / {m2.group(2)} "
              f"| {ratio:.2f} | {at30} |" if m1 and m2 else f"| {src[0]}-{k} | (no summary) | | | |")
    if ratios:
        print(f"\nmedian over scenarios of the per-event ratio: {statistics.median(ratios):.2f}"
              f" ({sum(r <= 1 / 3 for r in ratios)} of {len(ratios)} at or under a third)")


if __name__ == "__main__":
    main()
