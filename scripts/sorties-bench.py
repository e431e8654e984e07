#!/usr/bin/env python3
"""Benchmark of a farm-sized spraying job: a 100 ha field of irregular shape
with three holes on the bundled DEM (Christmas Island), cut into sorties for
a fleet of three DJI Agras T10s (the default profile) with two refill
points. Prints the wall time and peak memory of `scarab cover` (best of
--runs), the job's figures and the table against the lower bounds and the
naive split. A figure, not a timed test.

    scripts/sorties-bench.py [--runs 3] [--count 3] [--scarab target/release/scarab]
    scripts/sorties-bench.py --docs    # the table of docs/SPRAYING.md (examples and this field)
"""
import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEM = os.path.join(ROOT, "assets", "ChrismasTerrain.tif")
# A window of the DEM where slopes stay under 26 degrees (MGA 48 metres, on
# the DEM's pixel centres).
E0, N0 = 570412.5, 8840712.5
SIZE = 1400.0


def field():
    """An irregular 13-gon of about 100 ha with three holes (a pond, a barn,
    a copse), in MGA 48."""
    cx, cy = E0 + SIZE / 2, N0 + SIZE / 2
    radii = [585, 640, 615, 545, 630, 670, 585, 525, 605, 650, 630, 565, 595]
    ring = [(cx + r * math.cos(2 * math.pi * k / len(radii)), cy + 0.92 * r * math.sin(2 * math.pi * k / len(radii)))
            for k, r in enumerate(radii)]
    holes = []
    for hx, hy, hr in ((-180, 120, 35), (220, -140, 25), (60, 260, 40)):
        holes.append([(cx + hx + hr * math.cos(t / 8 * math.pi), cy + hy + 0.8 * hr * math.sin(t / 8 * math.pi))
                      for t in range(16)])
    close = lambda r: [list(p) for p in r] + [list(r[0])]
    return {"type": "Feature", "properties": {"kind": "field", "name": "farm-100ha"},
            "geometry": {"type": "Polygon", "coordinates": [close(ring)] + [close(h) for h in holes]}}


def area(ring):
    return abs(sum(ring[i][0] * ring[i + 1][1] - ring[i + 1][0] * ring[i][1] for i in range(len(ring) - 1))) / 2


def row(name, count, j):
    f = j["figures"]
    bound = max(f["sorties_bound_tank"], f["sorties_bound_energy"])
    return (f"| {name} | {count} | {f['sorties']} ({bound}) | {f['litres']:.1f} | {f['energy_wh'] / 1000:.2f} | "
            f"{f['job_time_s'] / 60:.1f} ({f['job_time_bound_s'] / 60:.1f}) | {f['makespan_s'] / 60:.1f} | "
            f"{f['naive_sorties']}, {f['naive_job_time_s'] / 60:.1f} | {f['job_time_estimate_s'] / 60:.1f} |")


def docs(a, tp, rp):
    """Writes the table between the sorties-table markers of docs/SPRAYING.md."""
    lines = ["| job | aircraft | sorties (lower bound) | litres | energy kWh | flights + refills min (lower bound) "
             "| makespan min | naive split: sorties, min (estimate) | this split, min (estimate) |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    tmp = tempfile.mkdtemp(prefix="scarab-docs-")
    jobs = [(f, os.path.join(ROOT, "examples", "fields", f + ".toml"), []) for f in ("slope", "l-shape", "hole")]
    jobs.append(("farm 100 ha (2 refill points)", tp, ["--refill", rp]))
    for name, scen, extra in jobs:
        for n in (1, 3):
            od = os.path.join(tmp, f"{len(lines)}")
            r = subprocess.run([a.scarab, "cover", "--scenario", scen, "--aircraft-count", str(n), *extra,
                                "--out", od, "--json"], capture_output=True, text=True)
            if r.returncode != 0:
                print(r.stderr[-2000:])
                sys.exit(1)
            lines.append(row(name, n, json.loads(r.stdout)))
    doc = os.path.join(ROOT, "docs", "SPRAYING.md")
    text = open(doc).read()
    a0, a1 = "<!-- sorties-table: written by scripts/sorties-bench.py --docs -->", "<!-- /sorties-table -->"
    i, j = text.index(a0) + len(a0), text.index(a1)
    open(doc, "w").write(text[:i] + "\n" + "\n".join(lines) + "\n" + text[j:])
    print("\n".join(lines))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--count", type=int, default=3)
    ap.add_argument("--scarab", default=os.path.join(ROOT, "target", "release", "scarab"))
    ap.add_argument("--docs", action="store_true", help="write the table of docs/SPRAYING.md")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="scarab-bench-")
    f = field()
    rings = f["geometry"]["coordinates"]
    ha = (area(rings[0]) - sum(area(r) for r in rings[1:])) / 1e4
    fp = os.path.join(tmp, "farm.geojson")
    json.dump(f, open(fp, "w"))
    refill = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {}, "geometry": {"type": "Point", "coordinates": [E0 + 20, N0 + 20]}},
        {"type": "Feature", "properties": {}, "geometry": {"type": "Point", "coordinates": [E0 + SIZE - 20, N0 + SIZE - 20]}}]}
    rp = os.path.join(tmp, "refill.geojson")
    json.dump(refill, open(rp, "w"))
    tp = os.path.join(tmp, "farm.toml")
    open(tp, "w").write("\n".join([
        'name = "farm-100ha"', f'dem = "{DEM}"',
        f"crop = [{E0 - 50}, {N0 - 50}, {E0 + SIZE + 50}, {N0 + SIZE + 50}]", "waypoints = 6",
        "[start]", f"e = {E0 + 20}", f"n = {N0 + 20}", "agl = 30",
        "[goal]", f"e = {E0 + SIZE - 20}", f"n = {N0 + SIZE - 20}", "agl = 30",
        "[limits]", "leg_min = 20",
        "[coverage]", 'field = "farm.geojson"', "swath = 6", "height = 3"]) + "\n")
    if a.docs:
        docs(a, tp, rp)
        return
    best, rss, out = math.inf, 0, None
    for k in range(a.runs):
        od = os.path.join(tmp, f"o{k}")
        t0 = time.perf_counter()
        r = subprocess.run([a.scarab, "cover", "--scenario", tp, "--aircraft-count", str(a.count), "--refill", rp,
                            "--out", od, "--json"], capture_output=True, text=True)
        dt = time.perf_counter() - t0
        if r.returncode not in (0,):
            print(r.stderr[-2000:])
            sys.exit(1)
        best = min(best, dt)
        rss = max(rss, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
        out = json.loads(r.stdout)
    fg = out["figures"]
    print(f"field {ha:.1f} ha (3 holes), {a.count} aircraft ({out['aircraft']['name']}), 2 refill points")
    print(f"scarab cover: best of {a.runs} {best:.2f} s wall, peak memory {rss / 1024:.0f} MiB")
    print(f"sorties {fg['sorties']} (lower bound {max(fg['sorties_bound_tank'], fg['sorties_bound_energy'])}: "
          f"tank {fg['sorties_bound_tank']}, battery {fg['sorties_bound_energy']}), {fg['litres']:.1f} L, "
          f"{fg['energy_wh'] / 1000:.2f} kWh")
    print(f"job time (one aircraft) {fg['job_time_s'] / 3600:.2f} h, lower bound {fg['job_time_bound_s'] / 3600:.2f} h; "
          f"makespan {fg['makespan_s'] / 3600:.2f} h with {a.count}")
    print(f"naive split {fg['naive_sorties']} sorties, {fg['naive_job_time_s'] / 3600:.2f} h by the estimate; "
          f"this split {fg['sorties']} sorties, {fg['job_time_estimate_s'] / 3600:.2f} h by the same estimate")
    if fg.get("least_separation_m") is not None:
        print(f"least separation between aircraft {fg['least_separation_m']:.1f} m")


if __name__ == "__main__":
    main()
