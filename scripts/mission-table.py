#!/usr/bin/env python3
"""Plans the example scenario, exports it as QGC WPL 110 (relative altitudes),
reads the file back with pymavlink's waypoint loader and prints, for each
item, the altitude in the file and the height above the grid's ground the
autopilot will fly there, next to the plan's own (issue 9's mission table).

    scripts/mission-table.py [--scenario FILE] [--scarab PATH]

Needs pymavlink (pip install -r tests/safety/requirements.txt).
"""
import argparse
import json
import os
import subprocess
import tempfile

from pymavlink import mavwp

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NAMES = {16: "WAYPOINT", 21: "LAND", 22: "TAKEOFF", 20: "RTL"}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default=os.path.join(ROOT, "examples", "christmas-ridge.toml"))
    ap.add_argument("--scarab", default=os.path.join(ROOT, "target", "release", "scarab"))
    a = ap.parse_args()
    out = tempfile.mkdtemp(prefix="scarab-mission-")
    p = subprocess.run([a.scarab, "plan", "--scenario", a.scenario, "--json", "--out", out],
                       capture_output=True, text=True, check=True)
    rec = json.loads(p.stdout.strip().splitlines()[-1])
    wpl = os.path.join(out, "mission.waypoints")
    # One item per planned point (no intermediate waypoints on long legs), so
    # that each row has the plan's own height above ground beside it.
    subprocess.run([a.scarab, "export", os.path.join(out, "plan.json"), "--format", "wpl",
                    "--out", wpl, "--max-leg", "1e9"], capture_output=True, text=True, check=True)
    loader = mavwp.MAVWPLoader()
    n = loader.load(wpl)
    items = [loader.wp(i) for i in range(n)]
    home = items[0].z
    path = rec["path"]
    print(f"plan: {rec['scenario']}, {rec['algorithm']}, FEASIBLE {rec['feasible']}, "
          f"terrain excess {rec['terrain_excess']:.4f} m; pymavlink read {n} items")
    print(f"home (WPL line 0, frame {items[0].frame}): {home:.3f} m AMSL; "
          f"the grid's ground at the start {path[0]['ground']:.3f} m")
    print()
    print("| item | command | frame | altitude in file | flown AMSL | ground | flown AGL | planned AGL |")
    print("|---|---|---|---|---|---|---|---|")
    k = 0
    for i, it in enumerate(items[1:], start=1):
        if it.command in (22, 16):
            pt = path[k]
            amsl = home + it.z
            print(f"| {i} | {NAMES.get(it.command, it.command)} | {it.frame} | {it.z:.3f} | {amsl:.3f} | "
                  f"{pt['ground']:.3f} | {amsl - pt['ground']:.3f} | {pt['z_agl']:.3f} |")
            k += 1
        else:
            print(f"| {i} | {NAMES.get(it.command, it.command)} | {it.frame} | {it.z:.3f} | - | - | - | - |")


if __name__ == "__main__":
    main()
