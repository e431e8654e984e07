#!/usr/bin/env python3
"""Plans at 16 bearings x 3 seeds across one 1 km crop of the bundled DEM with
the default `scarab plan` settings, and prints the feasible share and the
length over the straight line per bearing (issue 9's table).

    scripts/bearings.py [--scarab PATH] [--seeds 1,2,3] [--algo A] [--out DIR]

The straight line is judged free when `scarab eval` of a waypoint on it is
FEASIBLE (no zone on this crop, so: inside the band and clear of the ground).
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CENTRE = (567500.0, 8840000.0)
HALF = 450.0


def toml(start, goal, name):
    return f"""name = "{name}"
dem = "{ROOT}/assets/ChrismasTerrain.tif"
crop = [567000, 8839500, 568000, 8840500]
cell = 10.0
waypoints = 10
[start]
e = {start[0]:.3f}
n = {start[1]:.3f}
agl = 30
[goal]
e = {goal[0]:.3f}
n = {goal[1]:.3f}
agl = 30
[limits]
z_min = 10
z_max = 120
length_max = 3000
"""


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode not in (0, 3):
        sys.exit(f"{' '.join(cmd)} failed:\n{p.stderr}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scarab", default=os.path.join(ROOT, "target/release/scarab"))
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--algo", default=None, help="default: scarab plan's default")
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    seeds = [int(s) for s in a.seeds.split(",")]
    out = a.out or tempfile.mkdtemp(prefix="scarab-bearings-")
    os.makedirs(out, exist_ok=True)
    print("| bearing | straight line free | feasible | length / straight (mean, max) |")
    print("|---|---|---|---|")
    worst_free = 0.0
    total_feasible = 0
    for k in range(16):
        b = math.radians(22.5 * k)
        d = (math.sin(b), math.cos(b))
        start = (CENTRE[0] - HALF * d[0], CENTRE[1] - HALF * d[1])
        goal = (CENTRE[0] + HALF * d[0], CENTRE[1] + HALF * d[1])
        f = os.path.join(out, f"b{k:02}.toml")
        with open(f, "w") as fh:
            fh.write(toml(start, goal, f"bearing-{22.5 * k:05.1f}"))
        # The straight line: a waypoint at its middle, at the line's altitude.
        probe = os.path.join(out, f"b{k:02}-probe.json")
        with open(probe, "w") as fh:
            json.dump({"waypoints": [[100.0, 100.0, 30.0]]}, fh)
        p = run([a.scarab, "eval", "--scenario", f, "--path", probe, "--json"])["path"]
        mid = [(p[0]["x"] + p[2]["x"]) / 2.0, (p[0]["y"] + p[2]["y"]) / 2.0]
        with open(probe, "w") as fh:
            json.dump({"waypoints": [[mid[0], mid[1], 30.0]]}, fh)
        r = run([a.scarab, "eval", "--scenario", f, "--path", probe, "--json"])
        p = r["path"]
        line_alt = (p[0]["z_abs"] + p[2]["z_abs"]) / 2.0
        with open(probe, "w") as fh:
            json.dump({"waypoints": [[p[1]["x"], p[1]["y"], line_alt - p[1]["ground"]]]}, fh)
        r = run([a.scarab, "eval", "--scenario", f, "--path", probe, "--json"])
        free = r["feasible"]
        straight = r["length"]
        feas, ratios = 0, []
        for s in seeds:
            cmd = [a.scarab, "plan", "--scenario", f, "--seed", str(s), "--json",
                   "--out", os.path.join(out, f"b{k:02}-s{s}")]
            if a.algo:
                cmd += ["--algo", a.algo]
            r = run(cmd)
            if r["feasible"]:
                feas += 1
                ratios.append(r["length"] / straight)
        total_feasible += feas
        if free and ratios:
            worst_free = max(worst_free, max(ratios))
        rs = f"{sum(ratios) / len(ratios):.3f}, {max(ratios):.3f}" if ratios else "-"
        print(f"| {22.5 * k:5.1f} | {'yes' if free else 'no'} | {feas}/{len(seeds)} | {rs} |")
    print()
    print(f"feasible plans: {total_feasible}/{16 * len(seeds)}; "
          f"worst length ratio where the straight line is free: {worst_free:.3f}")


if __name__ == "__main__":
    main()
