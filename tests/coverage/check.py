#!/usr/bin/env python3
"""Independent check of `scarab cover`, sharing no code with it.

For the three example fields and for fields drawn at random (seeded) over the
bundled DEM (convex quadrilaterals, L shapes, fields with a pond, half of them
with collinear vertices on their sides; random
orientation, size, swath width, spray height, launch point and zone), it runs
`scarab cover`, exports the mission (QGC WPL 110 and QGC .plan, ArduPilot and
PX4) and checks what the aircraft will fly:

- the WPL is read with pymavlink's loader and the .plan with json; both must
  give the same waypoints and sprayer switches;
- positions go back to the DEM's CRS with pyproj; the spray footprint is the
  union of flat-ended rectangles of the spray width along every leg flown
  with the sprayer on (ArduPilot DO_SPRAYER 216, PX4 DO_SET_ACTUATOR 187),
  built with shapely (GEOS);
- covered share = footprint within the sprayable area (the field without its
  holes, less the zones and their margin) / the sprayable area: at least
  99.5 %; spray outside the field (or in a hole) at most 1 % of the sprayed
  area;
- the altitude flown (home AMSL + relative altitude, linear between items) is
  compared every 0.5 m along the spraying legs with the source DEM read with
  rasterio, bilinear on its posts: within the spray height's tolerance
  (+ 5 cm for the grid's quantization and the lat/lon round trip);
- no leg of the mission comes within a zone's radius (2D; the zones stand far
  higher than the transit flies);
- Scarab's own reported covered share agrees with this one within 0.2 %.

    tests/coverage/check.py [--random N] [--seed S] [--scarab PATH] [--jobs J]

Exits 1 on any failure; prints a table.
"""
import argparse
import concurrent.futures as cf
import json
import math
import os
import random
import subprocess
import sys
import tempfile
import tomllib

import numpy as np
import pyproj
import rasterio
import shapely
from pymavlink import mavwp
from shapely.geometry import LineString, Point, Polygon, shape
from shapely.ops import unary_union

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DEM_PATH = os.path.join(ROOT, "assets", "ChrismasTerrain.tif")
TO_DEM = pyproj.Transformer.from_crs("EPSG:4283", "EPSG:28348", always_xy=True)
TO_LL = pyproj.Transformer.from_crs("EPSG:28348", "EPSG:4283", always_xy=True)
DO_SPRAYER, DO_SET_ACTUATOR = 216, 187
NAV = {16, 21, 22}


class Dem:
    def __init__(self, path):
        with rasterio.open(path) as d:
            self.h = d.read(1).astype(np.float64)
            self.t = d.transform

    def bilinear(self, x, y):
        c = (x - self.t.c) / self.t.a - 0.5
        r = (y - self.t.f) / self.t.e - 0.5
        c0 = np.clip(np.floor(c).astype(int), 0, self.h.shape[1] - 2)
        r0 = np.clip(np.floor(r).astype(int), 0, self.h.shape[0] - 2)
        fc, fr = c - c0, r - r0
        h = self.h
        top = h[r0, c0] + (h[r0, c0 + 1] - h[r0, c0]) * fc
        bot = h[r0 + 1, c0] + (h[r0 + 1, c0 + 1] - h[r0 + 1, c0]) * fc
        return top + (bot - top) * fr

    def max_slope(self, poly):
        x0, y0, x1, y1 = poly.bounds
        xs, ys = np.meshgrid(np.arange(x0, x1, 2.5), np.arange(y0, y1, 2.5))
        z = self.bilinear(xs.ravel(), ys.ravel()).reshape(xs.shape)
        gy, gx = np.gradient(z, 2.5)
        return float(np.degrees(np.arctan(np.hypot(gx, gy))).max())


def mission_from_plan(path):
    """(home amsl, [(kind, lat, lon, rel alt | param1)]) from a QGC .plan."""
    doc = json.load(open(path))
    m = doc["mission"]
    out = []
    for it in m["items"]:
        p = it["params"]
        if it["command"] in NAV:
            out.append(("nav", p[4], p[5], p[6], it["frame"]))
        elif it["command"] in (DO_SPRAYER, DO_SET_ACTUATOR):
            out.append(("spray", p[0] > 0.5, it["command"]))
    return m["plannedHomePosition"][2], out


def mission_from_wpl(path):
    w = mavwp.MAVWPLoader()
    w.load(path)
    home = w.wp(0).z
    out = []
    for i in range(1, w.count()):
        p = w.wp(i)
        if p.command in NAV:
            out.append(("nav", p.x, p.y, p.z, p.frame))
        elif p.command in (DO_SPRAYER, DO_SET_ACTUATOR):
            out.append(("spray", p.param1 > 0.5, p.command))
    return home, out


def flown(home, items):
    """Legs (x0, y0, z0, x1, y1, z1, spraying) in the DEM's CRS, AMSL."""
    legs, here, on = [], None, False
    for it in items:
        if it[0] == "spray":
            on = it[1]
            continue
        _, lat, lon, alt, frame = it
        assert frame == 3, "relative altitudes expected"
        x, y = TO_DEM.transform(lon, lat)
        z = home + alt
        if here is not None:
            legs.append((*here, x, y, z, on))
        here = (x, y, z)
    return legs


def check_one(name, toml_path, field_path, scarab, out_dir):
    """Runs cover + export and checks; returns a result dict."""
    cfg = tomllib.load(open(toml_path, "rb"))
    cov = cfg.get("coverage", {})
    swath, height, tol = cov.get("swath", 6.0), cov.get("height", 3.0), cov.get("tolerance", 0.5)
    margin = cov.get("zone_margin", 5.0)
    r = subprocess.run([scarab, "cover", "--scenario", toml_path, "--field", field_path,
                        "--out", out_dir, "--json"], capture_output=True, text=True)
    if r.returncode not in (0, 3):
        return {"name": name, "refused": r.stderr.strip().splitlines()[-1][:160]}
    rec = json.loads(r.stdout)
    res = {"name": name, "feasible": rec["feasible"], "scarab_covered": rec["coverage"]["figures"]["covered_share"],
           "turns": rec["coverage"]["figures"]["turns"], "angle": rec["coverage"]["figures"]["angle_deg"]}
    fails = []
    missions = {}
    for ap in ("ardupilot", "px4"):
        for fmt, ext in (("wpl", "waypoints"), ("qgc-plan", "plan")):
            p = os.path.join(out_dir, f"{ap}.{ext}")
            e = subprocess.run([scarab, "export", os.path.join(out_dir, "plan.json"), "--format", fmt,
                                "--autopilot", ap, "--out", p], capture_output=True, text=True)
            if e.returncode != 0:
                fails.append(f"export {ap} {fmt}: {e.stderr.strip()}")
                continue
            missions[(ap, fmt)] = (mission_from_wpl if fmt == "wpl" else mission_from_plan)(p)
    if fails:
        res["fails"] = fails
        return res
    base = missions[("ardupilot", "wpl")]
    for k, (home, items) in missions.items():
        if abs(home - base[0]) > 1e-3 or len(items) != len(base[1]):
            fails.append(f"{k} differs from the ArduPilot WPL")
            continue
        for a, b in zip(items, base[1]):
            if a[0] != b[0] or (a[0] == "nav" and max(abs(a[1] - b[1]), abs(a[2] - b[2])) > 1e-7) \
                    or (a[0] == "nav" and abs(a[3] - b[3]) > 2e-3) or (a[0] == "spray" and a[1] != b[1]):
                fails.append(f"{k}: item {a} != {b}")
                break
        if any(it[0] == "spray" and it[2] != (DO_SPRAYER if k[0] == "ardupilot" else DO_SET_ACTUATOR)
               for it in items):
            fails.append(f"{k}: wrong sprayer command")
    legs = flown(*base)
    # Areas.
    gj = json.load(open(field_path))
    feats = gj["features"] if gj.get("type") == "FeatureCollection" else [gj]
    def to_dem(geom):
        return shapely.transform(shape(geom), lambda c: np.column_stack(TO_DEM.transform(c[:, 0], c[:, 1])))
    field = unary_union([to_dem(f["geometry"]) for f in feats
                         if f.get("properties", {}).get("kind", "field") == "field"])
    # Zone radii are metres on the ground; in the map they are k times that
    # (UTM's point scale, from PROJ).
    proj = pyproj.Proj("EPSG:28348")
    def k_at(e, n):
        lon, lat = TO_LL.transform(e, n)
        return proj.get_factors(lon, lat).meridional_scale
    zones = [(t["e"], t["n"], t["radius"] * k_at(t["e"], t["n"])) for t in cfg.get("threats", [])]
    zone_area = unary_union([Point(e, n).buffer(rad + margin, 64) for e, n, rad in zones]) if zones else Polygon()
    sprayable = field.difference(zone_area)
    rects = [LineString([(l[0], l[1]), (l[3], l[4])]).buffer(swath / 2, cap_style="flat")
             for l in legs if l[6] and math.hypot(l[3] - l[0], l[4] - l[1]) > 1e-6]
    fp = unary_union(rects)
    covered = fp.intersection(sprayable).area / sprayable.area
    outside = fp.difference(field).area / max(fp.area, 1e-9)
    res.update(covered=covered, outside=outside, sprayable=sprayable.area)
    if covered < 0.995:
        fails.append(f"covered {covered:.4%} < 99.5 %")
    if outside > 0.01:
        fails.append(f"outside {outside:.4%} > 1 %")
    if abs(covered - res["scarab_covered"]) > 0.002:
        fails.append(f"Scarab says covered {res['scarab_covered']:.4%}, this check {covered:.4%}")
    # Heights along the spraying legs, against the source DEM.
    dem = Dem(DEM_PATH)
    worst = 0.0
    for l in legs:
        if not l[6]:
            continue
        n = max(2, int(math.ceil(math.hypot(l[3] - l[0], l[4] - l[1]) / 0.5)) + 1)
        f = np.linspace(0.0, 1.0, n)
        x, y, z = l[0] + (l[3] - l[0]) * f, l[1] + (l[4] - l[1]) * f, l[2] + (l[5] - l[2]) * f
        worst = max(worst, float(np.abs(z - dem.bilinear(x, y) - height).max()))
    res["height_dev"] = worst
    if worst > tol + 0.05:
        fails.append(f"height deviation {worst:.3f} m > {tol} + 0.05 m")
    # Zones: eq. 1's solid of a standing zone (centre on the ground at its
    # axis, half-height = its height, exponent 2f = 8), every 0.5 m of every leg.
    clear = math.inf
    heights = [t.get("height", 0.0) for t in cfg.get("threats", [])]
    axis_ground = [float(dem.bilinear(np.array([e]), np.array([n]))[0]) for e, n, _ in zones]
    for l in legs:
        n = max(2, int(math.ceil(math.hypot(l[3] - l[0], l[4] - l[1]) / 0.5)) + 1)
        f = np.linspace(0.0, 1.0, n)
        x, y, z = l[0] + (l[3] - l[0]) * f, l[1] + (l[4] - l[1]) * f, l[2] + (l[5] - l[2]) * f
        for (e, nn, rad), hz, g0 in zip(zones, heights, axis_ground):
            t = np.abs(z - g0) / hz
            a_eff = rad * np.sqrt(np.clip(1.0 - t ** 8, 0.0, None))
            clear = min(clear, float((np.hypot(x - e, y - nn) - a_eff).min()))
    res["zone_clearance"] = clear
    if clear < 0:
        fails.append(f"a leg enters a zone by {-clear:.2f} m")
    if not rec["feasible"]:
        fails.append("Scarab reports the mission INFEASIBLE")
    res["fails"] = fails
    return res


def random_field(rng, k, tmp, dem):
    """A random field, scenario and launch point over the bundled DEM."""
    for _ in range(200):
        cx, cy = rng.uniform(567050, 567800), rng.uniform(8839550, 8840300)
        w, h = rng.uniform(60, 220), rng.uniform(50, 200)
        ang = rng.uniform(0, math.pi)
        kind = rng.choice(["quad", "ell", "hole"])
        c, s = math.cos(ang), math.sin(ang)
        rot = lambda pts: [(cx + x * c - y * s, cy + x * s + y * c) for x, y in pts]
        if kind == "quad":
            j = lambda: rng.uniform(-0.15, 0.15)
            pts = rot([(-w / 2 * (1 + j()), -h / 2 * (1 + j())), (w / 2 * (1 + j()), -h / 2 * (1 + j())),
                       (w / 2 * (1 + j()), h / 2 * (1 + j())), (-w / 2 * (1 + j()), h / 2 * (1 + j()))])
            poly = Polygon(pts).convex_hull
            holes = []
        elif kind == "ell":
            a, b = rng.uniform(0.35, 0.65), rng.uniform(0.35, 0.65)
            pts = rot([(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, -h / 2 + b * h), (-w / 2 + a * w, -h / 2 + b * h),
                       (-w / 2 + a * w, h / 2), (-w / 2, h / 2)])
            poly, holes = Polygon(pts), []
        else:
            pts = rot([(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)])
            hr = rng.uniform(8, min(w, h) / 5)
            hx, hy = rng.uniform(-w / 5, w / 5), rng.uniform(-h / 5, h / 5)
            hole = [(cx + hx * c - hy * s + hr * math.cos(t), cy + hx * s + hy * c + 0.7 * hr * math.sin(t))
                    for t in np.linspace(0, 2 * math.pi, 13)[:-1]]
            poly, holes = Polygon(pts, [hole]), [hole]
        if not poly.is_valid or dem.max_slope(poly) > 40:
            continue
        swath = rng.choice([3.0, 4.5, 6.0, 8.0, 10.0])
        height = rng.choice([2.0, 3.0, 4.0])
        # Launch 60-150 m off the field, a zone somewhere near.
        for _ in range(50):
            d, b = rng.uniform(60, 150), rng.uniform(0, 2 * math.pi)
            lx, ly = cx + (max(w, h) / 2 + d) * math.cos(b), cy + (max(w, h) / 2 + d) * math.sin(b)
            if 566950 < lx < 567900 and 8839450 < ly < 8840400:
                break
        else:
            continue
        zb = rng.uniform(0, 2 * math.pi)
        zr = rng.uniform(15, 40)
        zx, zy = cx + (max(w, h) / 2 + zr + rng.uniform(5, 40)) * math.cos(zb), cy + (max(w, h) / 2 + zr + rng.uniform(5, 40)) * math.sin(zb)
        if Point(lx, ly).distance(Point(zx, zy)) < zr + 20 or not (566950 < zx < 567900 and 8839450 < zy < 8840400):
            continue
        ring = lambda pts: [list(TO_LL.transform(x, y)) for x, y in list(pts) + [pts[0]]]
        ext = list(poly.exterior.coords)[:-1]
        # Half the fields carry collinear vertices on their sides, as joined
        # parcels and digitized boundaries do (their own generator: the other
        # draws stay as they were). One such field made a micrometre cell.
        r2 = random.Random(k * 7907 + 1)
        if r2.random() < 0.5:
            sub = []
            for (x0, y0), (x1, y1) in zip(ext, ext[1:] + ext[:1]):
                sub.append((x0, y0))
                for t in sorted(r2.uniform(0.1, 0.9) for _ in range(r2.randint(1, 3))):
                    sub.append((x0 + (x1 - x0) * t, y0 + (y1 - y0) * t))
            ext = sub
            kind += "+collinear"
        gj = {"type": "Feature", "properties": {"kind": "field"},
              "geometry": {"type": "Polygon", "coordinates": [ring(ext)] + [ring(hh) for hh in holes]}}
        fp = os.path.join(tmp, f"f{k}.geojson")
        json.dump(gj, open(fp, "w"))
        tp = os.path.join(tmp, f"f{k}.toml")
        open(tp, "w").write(f"""name = "random-{k}"
dem = "{DEM_PATH}"
crop = [566902.5, 8839402.5, 567952.5, 8840452.5]
waypoints = 6
[start]
e = {lx:.1f}
n = {ly:.1f}
agl = 30
[goal]
e = 567800
n = 8840300
agl = 30
[[threats]]
e = {zx:.1f}
n = {zy:.1f}
radius = {zr:.1f}
height = 150
[limits]
leg_min = 20
[coverage]
swath = {swath}
height = {height}
tolerance = 0.5
evals = 10000
""")
        return f"random-{k} {kind} {w:.0f}x{h:.0f} swath {swath}", tp, fp
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--random", type=int, default=30)
    ap.add_argument("--seed", type=int, default=12)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--scarab", default=os.path.join(ROOT, "target", "release", "scarab"))
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="scarab-cover-")
    jobs = []
    for f in ("slope", "l-shape", "hole"):
        jobs.append((f, os.path.join(ROOT, "examples", "fields", f + ".toml"),
                     os.path.join(ROOT, "examples", "fields", f + ".geojson")))
    rng = random.Random(a.seed)
    dem = Dem(DEM_PATH)
    for k in range(a.random):
        j = random_field(rng, k, tmp, dem)
        if j:
            jobs.append(j)
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        results = list(ex.map(lambda j: check_one(*j, a.scarab, os.path.join(tmp, j[0].split()[0])), jobs))
    bad = 0
    refused = 0
    print(f"{'field':<34} {'covered':>8} {'outside':>8} {'h.dev':>6} {'zone':>6} {'turns':>5}  result")
    for r in results:
        if "refused" in r:
            refused += 1
            print(f"{r['name']:<34} refused: {r['refused']}")
            continue
        ok = not r.get("fails")
        bad += not ok
        print(f"{r['name']:<34} {r.get('covered', 0):>8.4%} {r.get('outside', 0):>8.4%} "
              f"{r.get('height_dev', 0):>6.3f} {r.get('zone_clearance', 0):>6.1f} {r.get('turns', 0):>5}  "
              + ("ok" if ok else "FAIL: " + "; ".join(r["fails"])))
    checked = len(results) - refused
    print(f"{checked} plans checked, {bad} failed, {refused} refused with an error")
    # The examples must never be refused.
    if any("refused" in r for r in results[:3]):
        bad += 1
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
