#!/usr/bin/env python3
"""Independent safety check of Scarab's FEASIBLE plans, sharing no code with it.

For scenarios drawn at random (seeded) over four real DEMs, it writes a
scenario file, runs `scarab plan`, and for every plan reported FEASIBLE
exports the mission (QGC WPL 110, relative altitudes, the default) and checks
it the way the aircraft will fly it:

- the mission is read back with pymavlink's waypoint loader;
- each item goes back to the DEM's own coordinates with pyproj;
- the altitude flown is the real ground at the takeoff point (the source DEM
  there: where the vehicle arms and zeroes its relative altitude) + the item's
  relative altitude, linear between items (what an autopilot does between
  waypoints); the file's own home (WPL line 0) must not be above that ground;
- every leg, takeoff point to goal, is sampled at least every metre, and the
  height above ground is taken against the source DEM read afresh with
  rasterio (GDAL), bilinear on the file's own posts: it must lie in
  [z_min - 0.5, z_max + 0.5] and never over unknown ground;
- every sample must be outside every zone solid of eq. 1, with horizontal
  distances measured on the ellipsoid (geodesic), 0.5 m of slack.

It also plans along free straight lines (zones off the line, the line in the
band) and reports how much longer than the line the plans are.

    tests/safety/check.py [--scenarios N] [--seed S] [--jobs J] [--scarab PATH] [--evals N]

Exits 1 on any breach; prints the counts, the worst margins and, per DEM, the
lift that conservative resampling adds (from `scarab dem import`).
"""
import argparse
import concurrent.futures as cf
import json
import math
import os
import random
import re
import subprocess
import sys
import tempfile

import numpy as np
import pyproj
import rasterio
from pymavlink import mavwp

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DEMS = os.path.join(ROOT, "tests", "data", "dems")
TOL = 0.5
# Degrees: geodesic azimuths along a straight line of the projected plan drift
# by hundredths of a degree over a few kilometres.
TURN_TOL = 0.5
GEOD = pyproj.Geod(ellps="WGS84")


class Dem:
    """A source DEM as GDAL reads it: posts, affine transform, NODATA as NaN."""

    def __init__(self, path, crs_override=None):
        self.path = path
        with rasterio.open(path) as d:
            a = d.read(1).astype(np.float64)
            if d.nodata is not None:
                a[a == d.nodata] = np.nan
            a[~np.isfinite(a)] = np.nan
            self.h = a
            self.t = d.transform
            crs = crs_override or (d.crs.to_string() if d.crs else "EPSG:4326")
        self.crs = pyproj.CRS(crs)
        self.geographic = self.crs.is_geographic
        # Exported lat/lon are on the DEM's own datum.
        geo = self.crs.geodetic_crs
        self.to_dem = pyproj.Transformer.from_crs(geo, self.crs, always_xy=True)
        self.from_dem = pyproj.Transformer.from_crs(self.crs, geo, always_xy=True)

    def bilinear(self, x, y):
        """Heights at DEM-CRS points (arrays), NaN off the posts or next to NODATA."""
        c = (x - self.t.c) / self.t.a - 0.5
        r = (y - self.t.f) / self.t.e - 0.5
        rows, cols = self.h.shape
        ok = (c >= 0) & (r >= 0) & (c <= cols - 1) & (r <= rows - 1)
        c0 = np.clip(np.floor(c).astype(int), 0, cols - 2)
        r0 = np.clip(np.floor(r).astype(int), 0, rows - 2)
        fc, fr = c - c0, r - r0
        h = self.h
        top = h[r0, c0] + (h[r0, c0 + 1] - h[r0, c0]) * fc
        bot = h[r0 + 1, c0] + (h[r0 + 1, c0 + 1] - h[r0 + 1, c0]) * fc
        out = top + (bot - top) * fr
        out[~ok] = np.nan
        return out

    def valid_extent(self):
        """Centre-of-pixel extent (x0, x1, y0, y1) in the DEM's CRS."""
        rows, cols = self.h.shape
        x0 = self.t.c + 0.5 * self.t.a
        x1 = self.t.c + (cols - 0.5) * self.t.a
        y1 = self.t.f + 0.5 * self.t.e
        y0 = self.t.f + (rows - 0.5) * self.t.e
        return x0, x1, y0, y1


# name, file, CRS override, crop side (m), cells (m), band (z_min range, width range)
SOURCES = [
    ("christmas", os.path.join(ROOT, "assets", "ChrismasTerrain.tif"), None,
     (800, 2500), [5, 10, 15], ((5, 30), (80, 200))),
    ("white-mountains", os.path.join(DEMS, "N44W072.hgt"), None,
     (1500, 5000), [10, 15, 20], ((10, 40), (120, 400))),
    ("front-range", os.path.join(DEMS, "landlab_SRTMGL3_FrontRange_758x758.asc"), "EPSG:4326",
     (1500, 5000), [10, 15, 20], ((10, 40), (150, 500))),
    ("rhine", os.path.join(DEMS, "pyflwdir_rhine_elv0.tif"), None,
     (15000, 40000), [100, 150, 200], ((30, 100), (800, 2500))),
]


def metres_to_deg(lat, dx, dy):
    return dx / (111_320.0 * math.cos(math.radians(lat))), dy / 110_540.0


def draw(rng, k, dem, src):
    """One random scenario over `dem`: a dict with the TOML text and what the
    checker needs (zones, band), or None when the draw lands on NODATA."""
    name, path, crs_override, sides, cells, (zr, wr) = src
    x0, x1, y0, y1 = dem.valid_extent()
    side = rng.uniform(*sides)
    if dem.geographic:
        lat_c = (y0 + y1) / 2
        hx, hy = metres_to_deg(lat_c, side / 2, side / 2)
    else:
        hx = hy = side / 2
    if x1 - x0 < 2.2 * hx or y1 - y0 < 2.2 * hy:
        hx, hy = (x1 - x0) / 2.2, (y1 - y0) / 2.2
    cx = rng.uniform(x0 + 1.05 * hx, x1 - 1.05 * hx)
    cy = rng.uniform(y0 + 1.05 * hy, y1 - 1.05 * hy)
    crop = [cx - hx, cy - hy, cx + hx, cy + hy]
    bearing = rng.uniform(0, 2 * math.pi)
    frac = rng.uniform(0.35, 0.85)
    sx, sy = math.sin(bearing) * hx * frac, math.cos(bearing) * hy * frac
    start, goal = (cx - sx, cy - sy), (cx + sx, cy + sy)
    g = dem.bilinear(np.array([start[0], goal[0], cx]), np.array([start[1], goal[1], cy]))
    if not np.all(np.isfinite(g)):
        return None
    z_min = rng.uniform(*zr)
    z_max = z_min + rng.uniform(*wr)
    agl = [rng.uniform(z_min + 2, z_min + 0.4 * (z_max - z_min)) for _ in range(2)]
    zones = []
    for _ in range(rng.randint(0, 8)):
        zx = rng.uniform(crop[0], crop[2])
        zy = rng.uniform(crop[1], crop[3])
        gz = dem.bilinear(np.array([zx]), np.array([zy]))[0]
        if not np.isfinite(gz):
            continue
        radius = rng.uniform(0.03, 0.12) * side
        kind = rng.random()
        if kind < 0.5:
            # Standing on the source ground, rounded cap above the band sometimes.
            zones.append((zx, zy, float(gz), radius, rng.uniform(0.3, 2.0) * z_max, rng.choice([2, 4, 8])))
        else:
            # A floating solid around the flying heights (caps matter).
            zones.append((zx, zy, float(gz) + rng.uniform(z_min, z_max),
                          radius, rng.uniform(0.2, 0.6) * (z_max - z_min), rng.choice([1.5, 2, 4])))
    # Keep the start and goal outside every zone (else the scenario is refused).
    ends = [(start, float(g[0]) + agl[0]), (goal, float(g[1]) + agl[1])]

    def holds(z, p, alt):
        zx, zy, z0, r, c, f = z
        d = GEOD.inv(*dem.from_dem.transform(zx, zy), *dem.from_dem.transform(*p))[2]
        return (d / r) ** 2 + abs((alt - z0) / c) ** (2 * f) < 1.3

    zones = [z for z in zones if not any(holds(z, p, alt) for p, alt in ends)]
    cell = rng.choice(cells)
    lines = [f'name = "{name}-{k}"', f'dem = "{path}"']
    if crs_override:
        lines.append(f'crs = "{"geographic" if crs_override == "EPSG:4326" else crs_override}"')
    lines += [f"crop = [{crop[0]!r}, {crop[1]!r}, {crop[2]!r}, {crop[3]!r}]", f"cell = {cell}",
              f"waypoints = {rng.randint(4, 12)}"]

    def place(section, p, z):
        if dem.geographic:
            return [f"[{section}]", f"lat = {p[1]!r}", f"lon = {p[0]!r}", f"agl = {z!r}"]
        return [f"[{section}]", f"e = {p[0]!r}", f"n = {p[1]!r}", f"agl = {z!r}"]

    lines += place("start", start, agl[0]) + place("goal", goal, agl[1])
    for (zx, zy, z0, r, c, f) in zones:
        lines.append("[[threats]]")
        lines += ([f"lat = {zy!r}", f"lon = {zx!r}"] if dem.geographic else [f"e = {zx!r}", f"n = {zy!r}"])
        lines += [f"radius = {r!r}", f"z0 = {z0!r}", f"half_height = {c!r}", f"exponent = {f!r}"]
    turn_max = rng.uniform(35, 90)
    climb_max = rng.uniform(25, 60)
    leg_min = rng.uniform(0, 0.01 * side)
    # One scenario in four allows legs of any length, so waypoints may stack,
    # with a tight turn limit (15-40 degrees) that a stacked corner must not
    # hide (the draws stay those of the other three).
    if k % 4 == 1:
        leg_min = 0.0
        turn_max = 15 + (turn_max - 35) * 25 / 55
    lines += ["[limits]", f"z_min = {z_min!r}", f"z_max = {z_max!r}",
              f"turn_max_deg = {turn_max!r}", f"climb_max_deg = {climb_max!r}",
              f"leg_min = {leg_min!r}"]
    return {"toml": "\n".join(lines) + "\n", "zones": zones, "band": (z_min, z_max),
            "turn_max": turn_max, "start": start, "goal": goal, "source": name}


def run(cmd):
    return subprocess.run(cmd, capture_output=True, text=True)


def flown_samples(dem, items, home_amsl):
    """Samples (x, y in the DEM CRS, lat, lon, altitude AMSL) every <= 1 m along
    the mission from the takeoff point to the last waypoint."""
    pts = [(it.x, it.y, home_amsl + it.z) for it in items if it.command in (22, 16)]
    xs, ys, lats, lons, alts = [], [], [], [], []
    for (la0, lo0, a0), (la1, lo1, a1) in zip(pts, pts[1:]):
        _, _, dist = GEOD.inv(lo0, la0, lo1, la1)
        n = max(2, int(math.ceil(dist / 0.9)) + 1)
        t = np.linspace(0.0, 1.0, n)
        la = la0 + (la1 - la0) * t
        lo = lo0 + (lo1 - lo0) * t
        lats.append(la)
        lons.append(lo)
        alts.append(a0 + (a1 - a0) * t)
    lats, lons, alts = map(np.concatenate, (lats, lons, alts))
    if dem.geographic:
        xs, ys = lons, lats
    else:
        xs, ys = dem.to_dem.transform(lons, lats)
    return np.asarray(xs), np.asarray(ys), lats, lons, alts


def worst_turn(items):
    """The largest horizontal turn, in degrees, between the mission's legs
    from the takeoff point on (points on one another are one point), from
    the positions pymavlink read; azimuths on the WGS84 ellipsoid (pyproj)."""
    pts = [(it.x, it.y) for it in items if it.command in (22, 16)]
    az = []
    for (la0, lo0), (la1, lo1) in zip(pts, pts[1:]):
        fwd, _, dist = GEOD.inv(lo0, la0, lo1, la1)
        if dist > 1e-3:
            az.append(fwd)
    worst = 0.0
    for a, b in zip(az, az[1:]):
        worst = max(worst, abs((b - a + 180.0) % 360.0 - 180.0))
    return worst


def zone_margin(dem, zones, xs, ys, lats, lons, alts):
    """Smallest horizontal distance outside any zone's radius at each sample's
    altitude (negative inside), metres; +inf without zones in reach."""
    worst = math.inf
    for (zx, zy, z0, r, c, f) in zones:
        t = np.abs((alts - z0) / c) ** (2 * f)
        inside = t < 1.0
        if not inside.any():
            continue
        rad = r * np.sqrt(np.clip(1.0 - t, 0.0, 1.0))
        # Distances on the ground (geodesic), whatever the DEM's CRS.
        if dem.geographic:
            zlon, zlat = zx, zy
        else:
            zlon, zlat = dem.from_dem.transform(zx, zy)
        _, _, d = GEOD.inv(np.full_like(lons, zlon), np.full_like(lats, zlat), lons, lats)
        m = (d - rad)[inside]
        worst = min(worst, float(m.min()))
    return worst


def check_plan(dem, sc, plan_json, work):
    """Exports the plan to WPL and checks it; returns a dict of margins."""
    wpl = os.path.join(work, "mission.waypoints")
    p = run([SCARAB, "export", plan_json, "--format", "wpl", "--out", wpl])
    if p.returncode != 0:
        return {"error": "export failed: " + p.stderr.strip()}
    loader = mavwp.MAVWPLoader()
    n = loader.load(wpl)
    items = [loader.wp(i) for i in range(n)]
    home = items[0]
    out = {}
    if home.frame != 0 or items[1].command != 22 or items[-1].command != 21:
        out["error"] = f"mission layout: home frame {home.frame}, first {items[1].command}, last {items[-1].command}"
    if any(it.frame != 3 for it in items[1:] if it.command in (16, 22)):
        return {"error": "expected relative frames (3)"}
    t0 = next(it for it in items[1:] if it.command in (16, 22))
    if dem.geographic:
        hx, hy = t0.y, t0.x
    else:
        hx, hy = dem.to_dem.transform(t0.y, t0.x)
    home_real = float(dem.bilinear(np.array([hx]), np.array([hy]))[0])
    if home.z > home_real + TOL:
        out["error"] = f"home {home.z:.2f} m is above the ground at the start ({home_real:.2f} m)"
    xs, ys, lats, lons, alts = flown_samples(dem, items[1:], home_real)
    ground = dem.bilinear(xs, ys)
    unknown = int(np.count_nonzero(~np.isfinite(ground)))
    agl = alts - ground
    z_min, z_max = sc["band"]
    return out | {
        "turn": sc["turn_max"] - worst_turn(items[1:]),
        "unknown": unknown,
        "low": float(np.nanmin(agl) - z_min),
        "high": float(z_max - np.nanmax(agl)),
        "zone": zone_margin(dem, sc["zones"], xs, ys, lats, lons, alts),
        "samples": int(len(agl)),
    }


def straight_free(dem, sc):
    """Is the straight line start -> goal (linear altitude) in the band and clear of zones?"""
    s, g = sc["start"], sc["goal"]
    n = 4000
    t = np.linspace(0, 1, n)
    xs, ys = s[0] + (g[0] - s[0]) * t, s[1] + (g[1] - s[1]) * t
    ground = dem.bilinear(xs, ys)
    if not np.all(np.isfinite(ground)):
        return False
    z_min, z_max = sc["band"]
    a0 = ground[0] + float(re.search(r"\[start\][^\[]*agl = ([0-9.e+-]+)", sc["toml"]).group(1))
    a1 = ground[-1] + float(re.search(r"\[goal\][^\[]*agl = ([0-9.e+-]+)", sc["toml"]).group(1))
    alts = a0 + (a1 - a0) * t
    agl = alts - ground
    # 10 % of the band of slack: the planner's own band is narrower (ceiling margin).
    margin = 0.1 * (z_max - z_min)
    if agl.min() < z_min + margin or agl.max() > z_max - margin:
        return False
    if dem.geographic:
        lats, lons = ys, xs
    else:
        lons, lats = dem.from_dem.transform(xs, ys)
    return zone_margin(dem, sc["zones"], xs, ys, lats, lons, alts) > 0.1 * abs(
        GEOD.inv(*dem.from_dem.transform(*s), *dem.from_dem.transform(*g))[2]) if sc["zones"] else True


def one(k, seed, evals, work_root):
    rng = random.Random(seed * 1_000_003 + k)
    src = SOURCES[k % len(SOURCES)]
    dem = DEM_CACHE[src[0]]
    sc = None
    for _ in range(20):
        sc = draw(rng, k, dem, src)
        if sc:
            break
    if not sc:
        return {"k": k, "source": src[0], "status": "no-draw"}
    work = os.path.join(work_root, f"s{k:04}")
    os.makedirs(work, exist_ok=True)
    toml = os.path.join(work, "scenario.toml")
    with open(toml, "w") as fh:
        fh.write(sc["toml"])
    p = run([SCARAB, "plan", "--scenario", toml, "--seed", str(k + 1), "--evals", str(evals),
             "--json", "--out", work])
    if p.returncode not in (0, 3):
        return {"k": k, "source": src[0], "status": "refused", "why": p.stderr.strip().splitlines()[-1:]}
    rec = json.loads(p.stdout.strip().splitlines()[-1])
    res = {"k": k, "source": src[0], "status": "feasible" if rec["feasible"] else "infeasible",
           "free": straight_free(dem, sc)}
    if rec["feasible"]:
        res.update(check_plan(dem, sc, os.path.join(work, "plan.json"), work))
        s, g = rec["path"][0], rec["path"][-1]
        straight = math.dist((s["x"], s["y"], s["z_abs"]), (g["x"], g["y"], g["z_abs"]))
        res["ratio"] = rec["length"] / straight
    return res


def lift_report():
    rows = []
    for name, path, crs, _, cells, _ in SOURCES:
        for cell in cells[:1] + cells[-1:]:
            cmd = [SCARAB, "dem", "import", path, "--cell", str(cell)]
            if crs:
                cmd += ["--crs", "geographic"]
            d = DEM_CACHE[name]
            x0, x1, y0, y1 = d.valid_extent()
            cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
            side = 3000 if name != "rhine" else 40000
            if d.geographic:
                hx, hy = metres_to_deg(cy, side / 2, side / 2)
            else:
                hx = hy = side / 2
            cmd += [f"--crop={cx - hx},{cy - hy},{cx + hx},{cy + hy}"]
            out = run(cmd).stdout
            m = re.search(r"lifted by up to ([0-9.]+) m \(mean ([0-9.]+) m\); surface at most ([0-9.]+) m", out)
            if m:
                rows.append((name, cell, side, *map(float, m.groups())))
    return rows


def main():
    global SCARAB, DEM_CACHE
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenarios", type=int, default=500)
    ap.add_argument("--seed", type=int, default=9)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--evals", type=int, default=12000)
    ap.add_argument("--scarab", default=os.path.join(ROOT, "target", "release", "scarab"))
    ap.add_argument("--work", default=None)
    a = ap.parse_args()
    SCARAB = a.scarab
    DEM_CACHE = {s[0]: Dem(s[1], s[2]) for s in SOURCES}
    work = a.work or tempfile.mkdtemp(prefix="scarab-safety-")
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        results = list(ex.map(lambda k: one(k, a.seed, a.evals, work), range(a.scenarios)))
    feas = [r for r in results if r["status"] == "feasible"]
    breaches = [r for r in feas if "error" in r or r["unknown"] > 0 or r["low"] < -TOL
                or r["high"] < -TOL or r["zone"] < -TOL or r["turn"] < -TURN_TOL]
    print(f"scenarios {len(results)} (seed {a.seed}, {a.evals} evaluations each, work dir {work})")
    for name in [s[0] for s in SOURCES]:
        rs = [r for r in results if r["source"] == name]
        f = [r for r in rs if r["status"] == "feasible"]
        st = {s: sum(1 for r in rs if r["status"] == s) for s in ("feasible", "infeasible", "refused", "no-draw")}
        low = min((r["low"] for r in f if "low" in r), default=float("nan"))
        high = min((r["high"] for r in f if "high" in r), default=float("nan"))
        zone = min((r["zone"] for r in f if "zone" in r), default=float("inf"))
        print(f"  {name:16} {len(rs):4} drawn: {st['feasible']} FEASIBLE, {st['infeasible']} infeasible, "
              f"{st['refused']} refused; worst margins: above z_min {low:.2f} m, below z_max {high:.2f} m, "
              f"outside zones {zone:.2f} m")
    samples = sum(r.get("samples", 0) for r in feas)
    turn = min((r["turn"] for r in feas if "turn" in r), default=float("nan"))
    print(f"turns: worst margin under turn_max {turn:.2f} deg over every FEASIBLE plan "
          f"({sum(1 for r in results if r['k'] % 4 == 1)} of the scenarios allow stacked waypoints)")
    print(f"FEASIBLE plans checked {len(feas)}, samples {samples}, breaches {len(breaches)}")
    free = [r for r in feas if r.get("free")]
    if free:
        ratios = sorted(r["ratio"] for r in free)
        print(f"free straight lines: {len(free)} plans, length / straight median {ratios[len(ratios) // 2]:.3f}, "
              f"90th percentile {ratios[int(0.9 * (len(ratios) - 1))]:.3f}, max {ratios[-1]:.3f}")
    refused = [r for r in results if r["status"] == "refused"]
    reasons = {}
    for r in refused:
        why = (r.get("why") or ["?"])[0]
        why = re.sub(r"^error: \S+: ", "", why)
        why = re.sub(r"[-0-9.]+", "#", why)[:110]
        reasons[why] = reasons.get(why, 0) + 1
    for why, n in sorted(reasons.items(), key=lambda x: -x[1])[:6]:
        print(f"  refused x{n}: {why}")
    print("conservative resampling (scarab dem import, 3 km crops, 40 km for the Rhine):")
    for name, cell, side, lmax, lmean, exc in lift_report():
        print(f"  {name:16} cell {cell:4} m: posts lifted up to {lmax:.2f} m (mean {lmean:.3f} m), excess {exc:.2f} m")
    for r in breaches[:20]:
        print("BREACH", r)
    bad = len(breaches) > 0
    if free and sorted(r["ratio"] for r in free)[len(free) // 2] > 1.1:
        print("plans on free straight lines are not short (median > 1.1)")
        bad = True
    sys.exit(1 if bad else 0)


SCARAB = None
DEM_CACHE = {}

if __name__ == "__main__":
    main()
