#!/usr/bin/env python3
"""Hostile values in every file `scarab` reads, through the CLI as a user
runs it: each value of a scenario TOML (`scarab plan`), of a plan record and of a
coverage plan's record
(`scarab export`, WPL and QGC, relative and terrain frame, multirotor and fixed-wing), of a field's GeoJSON and
of a no-fly area in it (`scarab cover`; also shapes: a bowtie, one off or over all of the DEM, a
digitized 5,000-point circle) and of
a path (`scarab eval`) set in turn to NaN, infinities, huge, negative, zero,
a string or a list; DEM files (GeoTIFF, ESRI ASCII, SRTM) truncated and
with bytes overwritten (`scarab dem import`).

A run is bad when `scarab` panics or is killed (any exit code but 0, 1 and
3), runs past the timeout, or exports a mission with a non-finite number.
Prints the runs and the bad ones per input; exits 1 if any is bad.

    scripts/mutate-inputs.py [--only toml,record,coverage-record,geojson,eval,dem] [--seed S] [--scarab PATH]
"""
import argparse
import copy
import json
import math
import os
import random
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NUMBERS = ["nan", "inf", "-inf", "-1", "0", "1e30", "-1e30", "1e-30", "4294967296",
           "18446744073709551616", "\"x\"", "[]"]
JSON_VALUES = [float("nan"), float("inf"), -1.0, 0.0, 1e30, -1e30, None, "x", [], {}, 4294967296, -2**63]


class Runner:
    def __init__(self, scarab, work):
        self.scarab, self.work, self.runs, self.bad = scarab, work, 0, []

    def run(self, args, what, ok=(0, 1, 3), check_out=None):
        self.runs += 1
        try:
            p = subprocess.run([self.scarab] + args, capture_output=True, text=True, timeout=180)
            rc, err = p.returncode, p.stderr.strip().splitlines()[-1:]
        except subprocess.TimeoutExpired:
            rc, err = "timeout", []
        if rc not in ok:
            self.bad.append(f"{what}: exit {rc} {err}")
        elif rc == 0 and check_out and os.path.exists(check_out):
            text = open(check_out).read().lower()
            if re.search(r"\bnan\b|\binf\b|infinity", text):
                self.bad.append(f"{what}: a non-finite number in {os.path.basename(check_out)}")


def dumps(d):
    # serde_json reads neither NaN nor Infinity: they reach it as text it refuses, or as 1e999.
    return json.dumps(d).replace("Infinity", "1e999")


def json_paths(o, p=()):
    if isinstance(o, dict):
        for k, v in o.items():
            yield from json_paths(v, p + (k,))
    elif isinstance(o, list):
        for i, v in enumerate(o[:3]):
            yield from json_paths(v, p + (i,))
    if p:
        yield p


def set_at(d, path, v):
    d = copy.deepcopy(d)
    o = d
    for k in path[:-1]:
        o = o[k]
    o[path[-1]] = v
    return d


def toml_values(r, toml):
    text = open(toml).read()
    f = os.path.join(r.work, "m.toml")
    for m in re.finditer(r"(?<=[=\[,\s])-?\d+(\.\d+)?(e-?\d+)?(?=\s*[\],\n])", text):
        for v in NUMBERS:
            open(f, "w").write(text[:m.start()] + v + text[m.end():])
            line = text[:m.start()].count("\n") + 1
            r.run(["plan", "--scenario", f, "--evals", "200", "--pop", "10", "--json",
                   "--out", os.path.join(r.work, "o")], f"{os.path.basename(toml)} line {line} = {v}")


def record_values(r, rng, record):
    base = json.load(open(record))
    f = os.path.join(r.work, "p.json")
    for path in json_paths(base):
        for v in rng.sample(JSON_VALUES, 5):
            open(f, "w").write(dumps(set_at(base, path, v)))
            # The terrain frame and a fixed-wing (the ground under its turns)
            # also reload the scenario the record names.
            for fmt, mode, vehicle in (("wpl", "relative", "multirotor"), ("qgc-plan", "relative", "multirotor"),
                                       ("wpl", "terrain", "multirotor"), ("wpl", "relative", "fixed-wing")):
                out = os.path.join(r.work, "o." + fmt)
                if os.path.exists(out):
                    os.remove(out)
                r.run(["export", f, "--format", fmt, "--alt-mode", mode, "--vehicle", vehicle, "--out", out],
                      f"{path} = {v!r} ({fmt}, {mode}, {vehicle})", ok=(0, 1), check_out=out)


def geojson_values(r, scenario, field):
    base = json.load(open(field))
    ring = base["features"][0]["geometry"]["coordinates"][0]
    f = os.path.join(r.work, "f.geojson")
    cases = []
    for i in range(len(ring)):
        for j in range(2):
            for v in [float("nan"), float("inf"), -1e30, 1e30, 0.0, 400.0, -91.0, None, "x"]:
                cases.append((f"ring[{i}][{j}] = {v!r}", set_at(base, ("features", 0, "geometry", "coordinates", 0, i, j), v)))
    geometry = ("features", 0, "geometry", "coordinates")
    for what, rings in [("2 points", [ring[:2]]), ("unclosed", [ring[:-1]]),
                        ("bowtie", [[ring[0], ring[2], ring[1], ring[3], ring[0]]]),
                        ("one point 5 times", [[ring[0]] * 5]), ("no rings", []),
                        ("a hole equal to the outer ring", [ring, ring])]:
        cases.append((what, set_at(base, geometry, rings)))
    cases.append(("no features", set_at(base, ("features",), [])))
    cases.append(("a Point", set_at(base, ("features", 0, "geometry"), {"type": "Point", "coordinates": ring[0]})))
    # A no-fly area in the field (a square on the ring's first corner), its
    # values and its shape mutated: NaN and huge vertices, a bowtie, one far
    # off the DEM, one covering all of it, a digitized 5,000-point circle.
    (x0, y0), (x1, y1) = ring[0], ring[2]
    sq = lambda cx, cy, h: [[cx - h, cy - h], [cx + h, cy - h], [cx + h, cy + h], [cx - h, cy + h], [cx - h, cy - h]]
    h = abs(x1 - x0) / 8
    nofly = {"type": "Feature", "properties": {"kind": "no-fly"},
             "geometry": {"type": "Polygon", "coordinates": [sq((x0 + x1) / 2, (y0 + y1) / 2, h)]}}
    with_nf = copy.deepcopy(base)
    with_nf["features"].append(nofly)
    k = len(with_nf["features"]) - 1
    nf_ring = ("features", k, "geometry", "coordinates")
    for i in range(5):
        for j in range(2):
            for v in [float("nan"), float("inf"), 1e30, -1e30, None, "x"]:
                cases.append((f"no-fly ring[{i}][{j}] = {v!r}", set_at(with_nf, nf_ring + (0, i, j), v)))
    n = 5000
    circle = [[(x0 + x1) / 2 + h * math.cos(2 * math.pi * t / n), (y0 + y1) / 2 + h * math.sin(2 * math.pi * t / n)]
              for t in range(n)]
    c = nofly["geometry"]["coordinates"][0]
    for what, rings in [("a bowtie", [[c[0], c[2], c[1], c[3], c[0]]]),
                        ("far off the DEM", [sq(x0 + 50, y0 - 30, h)]),
                        ("over all of the DEM", [sq((x0 + x1) / 2, (y0 + y1) / 2, 5.0)]),
                        ("no area", [[c[0], c[1], c[0], c[1]]]),
                        ("a digitized 5,000-point circle", [circle + [circle[0]]])]:
        cases.append((f"no-fly {what}", set_at(with_nf, nf_ring, rings)))
    for what, d in cases:
        open(f, "w").write(dumps(d))
        r.run(["cover", "--scenario", scenario, "--field", f, "--evals", "2000", "--json",
               "--out", os.path.join(r.work, "cv")], f"field {what}")


def eval_values(r):
    base = {"waypoints": [[100, 100, 50], [200, 200, 60], [300, 300, 70]]}
    f = os.path.join(r.work, "e.json")
    cases = [set_at(base, ("waypoints", i, j), v) for i in range(3) for j in range(3)
             for v in [float("nan"), float("inf"), -1e30, 1e30, 0, -5, None, "x", [], 4294967296]]
    cases += [{"waypoints": []}, {"waypoints": [[1, 2]]}, {"waypoints": [[0, 0, 0]] * 100000},
              {"x": [1, 2], "y": [1], "z_rel": [1, 2]}, {}, [], "x"]
    for d in cases:
        open(f, "w").write(dumps(d))
        for sc in ("field", "spso"):
            r.run(["eval", "--scenario", sc, "--path", f, "--json"], f"path {dumps(d)[:60]} on {sc}")


def dem_bytes(r, rng):
    dems = os.path.join(ROOT, "tests", "data", "dems")
    sources = {"tif": "pyflwdir_rhine_elv0.tif", "asc": "landlab_SRTMGL3_FrontRange_758x758.asc",
               "hgt": "N44W072.hgt"}
    os.makedirs(os.path.join(r.work, "hgt"), exist_ok=True)
    for ext, name in sources.items():
        data = open(os.path.join(dems, name), "rb").read()
        # An SRTM tile's name is its position: keep it.
        f = os.path.join(r.work, "hgt", name) if ext == "hgt" else os.path.join(r.work, "m." + ext)
        for trial in range(60):
            b = bytearray(data)
            if trial % 3 == 0:
                b = b[:rng.randrange(len(b))]
            else:
                head = len(b) if ext == "hgt" else 4096
                for _ in range(rng.randint(1, 20 if trial % 3 == 1 else 200)):
                    b[rng.randrange(min(len(b), head))] = rng.randrange(256)
            open(f, "wb").write(b)
            args = ["dem", "import", f, "--out", os.path.join(r.work, "o.dem")]
            r.run(args + (["--cell", "90"] if trial % 2 else []), f"{name} corrupted ({trial})", ok=(0, 1))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", default="toml,record,coverage-record,geojson,eval,dem")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--scarab", default=os.path.join(ROOT, "target", "release", "scarab"))
    a = ap.parse_args()
    work = tempfile.mkdtemp(prefix="scarab-mutate-")
    rng = random.Random(a.seed)
    only = a.only.split(",")
    total_bad = 0
    ridge = os.path.join(ROOT, "examples", "christmas-ridge.toml")
    hole = os.path.join(ROOT, "examples", "fields", "hole")
    jobs = {
        "toml": lambda r: toml_values(r, ridge),
        "record": lambda r: (
            r.run(["plan", "--scenario", ridge, "--evals", "3000", "--json", "--out", os.path.join(work, "pl")], "plan"),
            record_values(r, rng, os.path.join(work, "pl", "plan.json"))),
        # A coverage plan's record: the export rechecks it against its scenario.
        "coverage-record": lambda r: (
            r.run(["cover", "--scenario", hole + ".toml", "--out", os.path.join(work, "cv")], "cover"),
            record_values(r, rng, os.path.join(work, "cv", "plan.json"))),
        "geojson": lambda r: geojson_values(r, hole + ".toml", hole + ".geojson"),
        "eval": eval_values,
        "dem": lambda r: dem_bytes(r, rng),
    }
    for name in only:
        r = Runner(a.scarab, work)
        jobs[name](r)
        print(f"{name:8} {r.runs:5} runs, {len(r.bad)} bad")
        for b in r.bad[:10]:
            print("   ", b)
        total_bad += len(r.bad)
    sys.exit(1 if total_bad else 0)


if __name__ == "__main__":
    main()
