#!/usr/bin/env python3
"""Independent check of `scarab cover`, sharing no code with it.

For the three example fields and for fields drawn at random (seeded) over the
bundled DEM and, with `--geographic`, over the White Mountains SRTM tile
(geographic WGS84, which Scarab projects to UTM and resamples onto 2 m
cells, so its grid stands above the source; convex quadrilaterals, L
shapes, fields with a pond, half of them with collinear vertices on their
sides; random orientation, size, swath width, spray height, launch point
and zone), it runs
`scarab cover`, exports the mission (QGC WPL 110 and QGC .plan, ArduPilot and
PX4) and checks what the aircraft will fly:

- the WPL is read with pymavlink's loader and the .plan with json; both must
  give the same waypoints and sprayer switches;
- positions go back to the DEM's CRS with pyproj; the spray footprint is the
  union of flat-ended rectangles of the spray width along every leg flown
  with the sprayer on (ArduPilot DO_SPRAYER 216, PX4 DO_SET_ACTUATOR 187),
  built with shapely (GEOS);
- covered share = footprint within the sprayable area (the field without its
  holes, less the zones and their margin) / the sprayable area, and the same
  within what a swath can reach without spraying past the sprayable area
  (its opening by the swath width: a strip narrower than the swath, between
  a hole and the boundary, is left dry, and within a swath of such a strip
  the headland's pinched corners are not lengthened past the sprayable area,
  so that is not demanded either): at least 99.5 % of the latter;
  spray outside the field (or in a hole) at most 1 % of the sprayed area;
- the altitude flown (the source DEM's ground under the home, where the
  autopilot arms and zeroes its relative altitude, + the relative altitude,
  linear between items; the file's home must not be above that ground) is
  compared every 0.5 m along the spraying legs with the source DEM read with
  rasterio, bilinear on its posts: within the spray height's tolerance
  (+ 5 cm for the grid's quantization and the lat/lon round trip); every
  other leg (transits, turns, links, climbs; not the landing) no lower than
  the spray band's floor;
- no leg of the mission comes within a zone's disc under its top (a zone given a height is a wall from the ground up; the zones stand far
  higher than the transit flies);
- a patch Scarab leaves out as too steep (when no swath angle flies the
  whole field) holds ground steeper than 80 % of the climb limit by the
  source DEM (Scarab's grid, lifted above it, may be steeper), and is not
  demanded;
- every point of the record's turns and links lies inside the field's outer
  boundary grown by the plan's boundary margin (0 unless drawn; 2 cm for
  the two projections' difference);
- with `--keep-off N` (and `--keep-off-geographic N` over the SRTM tile),
  fields with a no-fly area across them (cutting them in
  two), on the way from the launch point or over a side, and half of them a
  no-spray patch: no leg of any kind, transits included, enters a no-fly
  area; the sprayable area is then also less the no-fly areas grown by the
  zones' margin (4 % more, as Scarab's simplified outline may) and less the
  no-spray ones, and at most 1 % of the sprayed area falls on no-spray areas;
- with `--variants N`, fields planned with drawn settings (overlap, headland
  width, Dubins turn radius and a boundary margin, order, objective, a fixed
  angle, speed); with no
  headland the swaths' ends spray past slanted edges by design, and there
  the spray outside the field and on no-spray areas must instead agree with
  Scarab's own figures and its warning;
- with `--hard N`, strips narrower than two headlands (the inner rings do
  not fit) and fields under a low climb limit (swath angles the ground is
  too steep for are skipped; refused only by name);
- Scarab's own reported covered share agrees with this one within 0.2 %;
- a field Scarab refuses must be refused with a typed error (exit 1,
  `error: ...`): a crash fails the check;
- a plan Scarab calls INFEASIBLE (exit 3: a transit found no feasible way,
  e.g. from a launch point a few metres outside a zone) promises nothing: it
  is counted, and the export must refuse it by name.

    tests/coverage/check.py [--random N] [--geographic N] [--keep-off N] [--keep-off-geographic N]
                            [--variants N] [--hard N] [--seed S] [--scarab PATH] [--jobs J]

Exits 1 on any failure; prints a table.
"""
import argparse
import concurrent.futures as cf
import json
import math
import os
import random
import shutil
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
WM_PATH = os.path.join(ROOT, "tests", "data", "dems", "N44W072.hgt")


class Place:
    """Where fields are drawn: the DEM, its CRS, its geographic CRS (the
    GeoJSON's and the mission's longitudes and latitudes) and the metric
    CRS the geometry is measured in (the DEM's own when it is projected,
    else the UTM zone Scarab projects it to)."""

    def __init__(self, name, path, dem_crs, geog, metric):
        self.name, self.path = name, path
        self.projected = pyproj.CRS(dem_crs).is_projected and dem_crs != metric
        self.to_m = pyproj.Transformer.from_crs(geog, metric, always_xy=True)
        self.to_ll = pyproj.Transformer.from_crs(metric, geog, always_xy=True)
        self.m_to_dem = None if dem_crs == metric else pyproj.Transformer.from_crs(metric, dem_crs, always_xy=True)
        self.proj = pyproj.Proj(metric)
        self.dem = Dem(path, self.m_to_dem)


DO_SPRAYER, DO_SET_ACTUATOR = 216, 187
# How much wider than its disc the solid of a zone given a height is.
WALL_WIDE = 1.0 / math.sqrt(1.0 - 0.8 ** 16)
NAV = {16, 21, 22}


class Dem:
    """The source DEM as GDAL reads it; heights bilinear on its own posts at
    metric points (moved to the DEM's CRS first when it is another)."""

    def __init__(self, path, m_to_dem=None):
        with rasterio.open(path) as d:
            self.h = d.read(1).astype(np.float64)
            self.t = d.transform
        self.m_to_dem = m_to_dem

    def bilinear(self, x, y):
        if self.m_to_dem is not None:
            x, y = self.m_to_dem.transform(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        c = (x - self.t.c) / self.t.a - 0.5
        r = (y - self.t.f) / self.t.e - 0.5
        c0 = np.clip(np.floor(c).astype(int), 0, self.h.shape[1] - 2)
        r0 = np.clip(np.floor(r).astype(int), 0, self.h.shape[0] - 2)
        fc, fr = c - c0, r - r0
        h = self.h
        top = h[r0, c0] + (h[r0, c0 + 1] - h[r0, c0]) * fc
        bot = h[r0 + 1, c0] + (h[r0 + 1, c0 + 1] - h[r0 + 1, c0]) * fc
        return top + (bot - top) * fr

    def max_slope(self, poly, step=2.5):
        x0, y0, x1, y1 = poly.bounds
        xs, ys = np.meshgrid(np.arange(x0, x1, step), np.arange(y0, y1, step))
        z = self.bilinear(xs.ravel(), ys.ravel()).reshape(xs.shape)
        gy, gx = np.gradient(z, step)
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


def flown(home, items, place):
    """Legs (x0, y0, z0, x1, y1, z1, spraying) in the DEM's CRS, AMSL."""
    legs, here, on = [], None, False
    for it in items:
        if it[0] == "spray":
            on = it[1]
            continue
        _, lat, lon, alt, frame = it
        assert frame == 3, "relative altitudes expected"
        x, y = place.to_m.transform(lon, lat)
        z = home + alt
        if here is not None:
            legs.append((*here, x, y, z, on))
        here = (x, y, z)
    return legs


def check_one(name, toml_path, field_path, scarab, out_dir, place, extra=()):
    """Runs cover (with the options `extra`) + export and checks; returns a
    result dict."""
    cfg = tomllib.load(open(toml_path, "rb"))
    cov = cfg.get("coverage", {})
    swath, height, tol = cov.get("swath", 6.0), cov.get("height", 3.0), cov.get("tolerance", 0.5)
    margin = cov.get("zone_margin", 5.0)
    r = subprocess.run([scarab, "cover", "--scenario", toml_path, "--field", field_path,
                        "--out", out_dir, "--json", *extra], capture_output=True, text=True)
    if r.returncode not in (0, 3):
        last = (r.stderr.strip().splitlines() or ["(nothing on stderr)"])[-1]
        # A refusal is a typed error (exit 1, "error: ..."); anything else
        # (a panic's 101, a signal) is a failure.
        if r.returncode != 1 or not last.startswith("error: ") or "panicked" in r.stderr:
            return {"name": name, "fails": [f"scarab cover crashed (exit {r.returncode}): {last[:160]}"]}
        return {"name": name, "refused": last[:160]}
    rec = json.loads(r.stdout)
    if (r.returncode == 3) != (not rec["feasible"]):
        return {"name": name, "fails": [f"exit {r.returncode} for a record that says feasible={rec['feasible']}"]}
    if not rec["feasible"]:
        # No promise is made (a transit found no feasible way, named by its
        # violations): the export must refuse it by name.
        e = subprocess.run([scarab, "export", os.path.join(out_dir, "plan.json"), "--format", "wpl",
                            "--out", os.path.join(out_dir, "refused.waypoints")], capture_output=True, text=True)
        last = (e.stderr.strip().splitlines() or [""])[-1]
        if e.returncode != 1 or "INFEASIBLE" not in e.stderr or "panicked" in e.stderr:
            return {"name": name, "fails": [f"an INFEASIBLE record was not refused by the export: {last[:160]}"]}
        return {"name": name, "infeasible": ", ".join(f"{k} {v:.4f}" for k, v in rec["violations"].items())}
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
    # The autopilot's relative altitudes start at the real ground where it
    # arms (the source DEM under the home), not at the file's home altitude.
    _, items0 = base
    hlon, hlat = None, None
    w = mavwp.MAVWPLoader()
    w.load(os.path.join(out_dir, "ardupilot.waypoints"))
    hx, hy = place.to_m.transform(w.wp(0).y, w.wp(0).x)
    home_real = float(place.dem.bilinear(np.array([hx]), np.array([hy]))[0])
    if base[0] > home_real + 0.05:
        fails.append(f"home {base[0]:.2f} m is above the ground at the launch point ({home_real:.2f} m)")
    legs = flown(home_real, items0, place)
    # Areas.
    gj = json.load(open(field_path))
    feats = gj["features"] if gj.get("type") == "FeatureCollection" else [gj]
    def to_dem(geom):
        return shapely.transform(shape(geom), lambda c: np.column_stack(place.to_m.transform(c[:, 0], c[:, 1])))
    kind = lambda f: (f.get("properties") or {}).get("kind", "field").replace("_", "-")
    field = unary_union([to_dem(f["geometry"]) for f in feats if kind(f) == "field"])
    no_fly = [to_dem(f["geometry"]) for f in feats if kind(f) == "no-fly"]
    no_spray = unary_union([to_dem(f["geometry"]) for f in feats if kind(f) == "no-spray"])
    # Zone radii are metres on the ground; in the map they are k times that
    # (UTM's point scale, from PROJ).
    def k_at(e, n):
        lon, lat = place.to_ll.transform(e, n)
        return place.proj.get_factors(lon, lat).meridional_scale

    def axis(t):
        return place.to_m.transform(t["lon"], t["lat"]) if "lat" in t else (t["e"], t["n"])
    # A zone given a height is a wall, held by a solid whose radius is the
    # disc's widened by 1 / sqrt(1 - 0.8^16) (docs/MODEL.md): the field is
    # sprayed to that radius and the margin.
    zones = [(*axis(t), t["radius"] * k_at(*axis(t)) * (WALL_WIDE if "height" in t else 1.0))
             for t in cfg.get("threats", [])]
    zone_area = unary_union([Point(e, n).buffer(rad + margin, 64) for e, n, rad in zones]) if zones else Polygon()
    # A no-fly area keeps the zones' margin too (Scarab simplifies its
    # outline outwards, which may grow it by up to 4 % more); a no-spray one
    # is only not sprayed.
    # Patches Scarab left out as too steep to fly (holes of its field): each
    # must hold ground steeper than 80 % of the climb limit by the source
    # DEM, and is then not demanded. Scarab measures its grid, which a
    # conservative resampling lifts above the source (up to its excess), so
    # the grid's slopes can be steeper than the source's: 88 % of the limit
    # was the least found (hard fields over the bundled DEM).
    g = rec["georef"]
    climb = cfg.get("limits", {}).get("climb_max_deg", 45.0)
    left = [Polygon([(g["e0"] + g["ex"] * x, g["n0"] + g["ny"] * y) for x, y in lo["outline"]])
            for lo in rec["coverage"].get("left_out", [])]
    for k, lp in enumerate(left):
        s = place.dem.max_slope(lp.buffer(1.0), step=0.5)
        if s < 0.8 * climb:
            fails.append(f"left-out patch {k + 1} ({lp.area:.0f} m^2) is at most {s:.1f} degrees steep, "
                         f"under the climb limit of {climb:g}")
    res["left_out"] = sum(lp.area for lp in left)
    if left:
        field = field.difference(unary_union(left))
    sprayable = field.difference(zone_area).difference(unary_union([a.buffer(1.04 * margin, 64) for a in no_fly])) \
        .difference(no_spray)
    rects = [LineString([(l[0], l[1]), (l[3], l[4])]).buffer(swath / 2, cap_style="flat")
             for l in legs if l[6] and math.hypot(l[3] - l[0], l[4] - l[1]) > 1e-6]
    fp = unary_union(rects)
    covered = fp.intersection(sprayable).area / sprayable.area
    outside = fp.difference(field).area / max(fp.area, 1e-9)
    on_no_spray = fp.intersection(no_spray).area / max(fp.area, 1e-9)
    # What a swath can reach without spraying past the sprayable area: a
    # strip narrower than the swath (a hole close to the boundary) cannot
    # be sprayed without spraying outside, and is left dry.
    reach = sprayable.buffer(-swath / 2 + 1e-3).buffer(swath / 2 - 1e-3).intersection(sprayable)
    # Next to such a strip (a swath on either side of it) the headland ring
    # pinches and turns sharply; its corners are not lengthened past the
    # sprayable area there, which leaves some of it dry: not demanded.
    # Only real pieces count: the 1 mm the opening is shrunk by leaves a
    # sliver along the whole boundary, whose buffer took every field's
    # boundary band out of what was demanded; and a corner of 75 degrees or
    # more, which the opening rounds off (under 0.1 swath^2), is not narrow.
    narrow = sprayable.difference(reach).buffer(-0.01).buffer(0.01)
    narrow = unary_union([p for p in getattr(narrow, "geoms", [narrow])
                          if p.area >= 0.1 * swath * swath])
    if narrow.area > 1e-3 * sprayable.area:
        reach = reach.difference(narrow.buffer(swath))
    reachable = fp.intersection(reach).area / max(reach.area, 1e-9)
    res.update(covered=covered, outside=outside, sprayable=sprayable.area, reachable=reachable,
               narrow=1.0 - reach.area / sprayable.area)
    if reachable < 0.995:
        fails.append(f"covered {reachable:.4%} of what a swath can reach < 99.5 % "
                     f"({covered:.4%} of the sprayable area)")
    res["on_no_spray"] = on_no_spray
    figs = rec["coverage"]["figures"]
    if rec["coverage"]["spec"]["headland"] > 0:
        if outside > 0.01:
            fails.append(f"outside {outside:.4%} > 1 %")
        if on_no_spray > 0.01:
            fails.append(f"on no-spray areas {on_no_spray:.4%} of the sprayed area > 1 %")
    else:
        # Without a headland the swaths' ends spray past slanted edges by
        # design (Scarab warns): what it says must be what it flies.
        dry_m2 = fp.intersection(no_spray).area
        if abs(outside - figs["outside_share"]) > 0.002:
            fails.append(f"Scarab says {figs['outside_share']:.4%} outside, this check {outside:.4%}")
        if abs(dry_m2 - figs["no_spray_m2"]) > max(1.0, 0.01 * dry_m2):
            fails.append(f"Scarab says {figs['no_spray_m2']:.1f} m^2 on no-spray areas, this check {dry_m2:.1f}")
        if (outside > 0.01 or dry_m2 > 0.1) and "warning: with no headland" not in r.stderr:
            fails.append("no overspray warning")
    # No leg of any kind enters a no-fly area (touching its edge is not
    # entering; the plan keeps the margin, this asks for none).
    nf_clear = math.inf
    for l in legs:
        seg = LineString([(l[0], l[1]), (l[3], l[4])]) if math.hypot(l[3] - l[0], l[4] - l[1]) > 1e-9 \
            else Point(l[0], l[1])
        for k, a in enumerate(no_fly):
            nf_clear = min(nf_clear, seg.distance(a))
            inside = seg.intersection(a.buffer(-1e-6)).length if seg.geom_type == "LineString" \
                else float(a.buffer(-1e-6).contains(seg))
            if inside > 1e-6:
                fails.append(f"a leg enters no-fly area {k + 1} for {inside:.2f} m")
    res["no_fly_clearance"] = nf_clear
    # Turns and links (the record's pieces so labelled, whose points the
    # mission flies) stay inside the field's outer boundary grown by the
    # boundary margin: a turn at the edge must not swing out over the
    # neighbour's trees. Transits (outside the field by nature) are not held.
    bm = rec["coverage"]["spec"].get("boundary_margin", 0.0)
    outer = unary_union([Polygon(q.exterior) for q in getattr(field, "geoms", [field])])
    past = 0.0
    path, kinds = rec["path"], rec["coverage"]["kinds"]
    for i, kd in enumerate(kinds):
        if kd in ("turn", "link"):
            for j in (i, i + 1):
                q = Point(g["e0"] + g["ex"] * path[j]["x"], g["n0"] + g["ny"] * path[j]["y"])
                if not outer.covers(q):
                    past = max(past, outer.distance(q))
    res["past_boundary"] = past
    if past > bm + 0.02:
        fails.append(f"a turn or link goes {past:.2f} m past the field's boundary (boundary margin {bm:g} m)")
    if abs(covered - res["scarab_covered"]) > 0.002:
        fails.append(f"Scarab says covered {res['scarab_covered']:.4%}, this check {covered:.4%}")
    # Heights along the spraying legs, against the source DEM.
    dem = place.dem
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
    # Every other leg (transits, climbs, turns, links): never lower above the
    # ground than the spray band's floor; a vertical leg down to the ground
    # at the end (LAND) is the landing.
    lowest = math.inf
    for i, l in enumerate(legs):
        if l[6]:
            continue
        horiz = math.hypot(l[3] - l[0], l[4] - l[1])
        if i == len(legs) - 1 and horiz < 0.5:
            continue
        n = max(2, int(math.ceil(horiz / 0.5)) + 1)
        f = np.linspace(0.0, 1.0, n)
        x, y, z = l[0] + (l[3] - l[0]) * f, l[1] + (l[4] - l[1]) * f, l[2] + (l[5] - l[2]) * f
        lowest = min(lowest, float((z - dem.bilinear(x, y)).min()))
    res["lowest_other"] = lowest
    if lowest < height - tol - 0.05:
        fails.append(f"a leg that does not spray flies {lowest:.2f} m above the ground, under the "
                     f"spray band's {height - tol:.2f} m")
    # Zones: a zone given a height is a wall (docs/MODEL.md): no sample of any
    # leg within its disc (the radius as given) under its top, the height
    # above the ground at its axis; every 0.5 m of every leg.
    clear = math.inf
    heights = [t.get("height", 0.0) for t in cfg.get("threats", [])]
    radii = [t["radius"] * k_at(*axis(t)) for t in cfg.get("threats", [])]
    axis_ground = [float(dem.bilinear(np.array([e]), np.array([n]))[0]) for e, n, _ in zones]
    for l in legs:
        n = max(2, int(math.ceil(math.hypot(l[3] - l[0], l[4] - l[1]) / 0.5)) + 1)
        f = np.linspace(0.0, 1.0, n)
        x, y, z = l[0] + (l[3] - l[0]) * f, l[1] + (l[4] - l[1]) * f, l[2] + (l[5] - l[2]) * f
        for (e, nn, _), rad, hz, g0 in zip(zones, radii, heights, axis_ground):
            under = z < g0 + hz
            if under.any():
                clear = min(clear, float((np.hypot(x - e, y - nn) - rad)[under].min()))
    res["zone_clearance"] = clear
    if clear < 0:
        fails.append(f"a leg enters a zone by {-clear:.2f} m")
    if not rec["feasible"]:
        fails.append("Scarab reports the mission INFEASIBLE")
    res["fails"] = fails
    return res


# The bundled DEM's window where fields are drawn (MGA 48 metres): field
# centres, and the bounds of the launch point and the zone.
CHRISTMAS_BOX = ((567050, 567800), (8839550, 8840300), (566950, 567900, 8839450, 8840400))


def random_field(rng, k, tmp, place, box=CHRISTMAS_BOX):
    """A random field, scenario and launch point over `place` (the bundled
    DEM, or a window `box` of another one: see `wm_field`)."""
    dem = place.dem
    (cx0, cx1), (cy0, cy1), (bx0, bx1, by0, by1) = box
    for _ in range(200):
        cx, cy = rng.uniform(cx0, cx1), rng.uniform(cy0, cy1)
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
            if bx0 < lx < bx1 and by0 < ly < by1:
                break
        else:
            continue
        zb = rng.uniform(0, 2 * math.pi)
        zr = rng.uniform(15, 40)
        zx, zy = cx + (max(w, h) / 2 + zr + rng.uniform(5, 40)) * math.cos(zb), cy + (max(w, h) / 2 + zr + rng.uniform(5, 40)) * math.sin(zb)
        if Point(lx, ly).distance(Point(zx, zy)) < zr + 20 or not (bx0 < zx < bx1 and by0 < zy < by1):
            continue
        ring = lambda pts: [list(place.to_ll.transform(x, y)) for x, y in list(pts) + [pts[0]]]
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
        open(tp, "w").write(scenario_toml(place, k, box, (lx, ly), (zx, zy, zr), swath, height))
        label = "random" if place.name == "christmas" else place.name
        return f"{label}-{k} {kind} {w:.0f}x{h:.0f} swath {swath}", tp, fp
    return None


# Cells of the grid Scarab makes of a geographic DEM for spraying: its
# conservative resampling lifts the ground by about a tenth of the cell
# here, and `scarab cover` keeps the band that much lower (twice: the
# ground and the home) and refuses when it would not fit.
GEOGRAPHIC_CELL = 2.0


def scenario_toml(place, k, box, launch, zone, swath, height):
    """The scenario of a random field: on the bundled DEM its fixed window on
    the DEM's pixel centres (no resampling) and positions in MGA 48; on a
    geographic DEM the window `box` on GEOGRAPHIC_CELL cells and positions
    in latitude/longitude."""
    if place.name == "christmas":
        head = [f'name = "random-{k}"', f'dem = "{DEM_PATH}"',
                "crop = [566902.5, 8839402.5, 567952.5, 8840452.5]"]
        pos = lambda x, y: [f"e = {x:.1f}", f"n = {y:.1f}"]
        goal = (567800, 8840300)
    else:
        _, _, (bx0, bx1, by0, by1) = box
        # The crop is in the DEM's own units: degrees, or a national grid's
        # metres (the four corners' bounds, which hold the window).
        to_crop = place.m_to_dem if place.projected else place.to_ll
        corners = [to_crop.transform(x, y) for x in (bx0 - 50, bx1 + 50) for y in (by0 - 50, by1 + 50)]
        xs, ys = [c[0] for c in corners], [c[1] for c in corners]
        head = [f'name = "{place.name}-{k}"', f'dem = "{place.path}"',
                f"crop = [{min(xs)!r}, {min(ys)!r}, {max(xs)!r}, {max(ys)!r}]",
                f"cell = {GEOGRAPHIC_CELL}"]

        def pos(x, y):
            lo, la = place.to_ll.transform(x, y)
            return [f"lat = {la!r}", f"lon = {lo!r}"]
        goal = (bx1 - 20, by1 - 20)
    lines = head + ["waypoints = 6", "[start]", *pos(*launch), "agl = 30", "[goal]", *pos(*goal), "agl = 30",
                    "[[threats]]", *pos(zone[0], zone[1]), f"radius = {zone[2]:.1f}", "height = 150",
                    "[limits]", "leg_min = 20", "[coverage]", f"swath = {swath}", f"height = {height}",
                    "tolerance = 0.5", "evals = 10000"]
    return "\n".join(lines) + "\n"


def wm_field(rng, k, tmp, place):
    """A random field over the White Mountains tile (geographic WGS84,
    projected to UTM 19 N by Scarab) in a 1 km window placed at random."""
    lon, lat = rng.uniform(-71.9, -71.1), rng.uniform(44.1, 44.9)
    cx, cy = place.to_m.transform(lon, lat)
    box = ((cx - 350, cx + 350), (cy - 350, cy + 350), (cx - 500, cx + 500, cy - 500, cy + 500))
    return random_field(rng, k, tmp, place, box)


# The White Mountains heights moved onto the British National Grid (OSGB
# 1936 on Airy; 90 m posts, about the tile's own, from BNG 270000, 336000 in
# mid-Wales), written at run time: a projection that is not UTM, which Scarab
# resamples onto UTM 30 N with proj4rs and a Helmert shift to WGS84. The
# fields are drawn in UTM 30 N and given in WGS84 longitude/latitude; the
# source heights are read at UTM points moved to the grid by pyproj. (At 30 m
# posts the tile's slopes triple, and the creases between source cells, which
# cross the 2 m cells at the grid's convergence, lift the grid 0.5-4 m: more
# than a spray tolerance of 0.5 m, and every field was refused for it.)
BNG_WEST, BNG_NORTH, BNG_POST = 270_000.0, 336_000.0, 90.0


def bng_dem(tmp):
    """Writes the British National Grid DEM into `tmp`; returns its path."""
    path = os.path.join(tmp, "wales-bng.tif")
    with rasterio.open(WM_PATH) as d:
        h = d.read(1).astype(np.float32)
    t = rasterio.transform.from_origin(BNG_WEST - BNG_POST / 2, BNG_NORTH + BNG_POST / 2, BNG_POST, BNG_POST)
    with rasterio.open(path, "w", driver="GTiff", height=h.shape[0], width=h.shape[1], count=1,
                       dtype="float32", crs="EPSG:27700", transform=t, nodata=-32768.0) as out:
        out.write(h, 1)
    return path


def bng_field(rng, k, tmp, place):
    """A random field over the British National Grid DEM in a 1 km window
    placed at random inside it."""
    side = BNG_POST * 1200
    x = rng.uniform(BNG_WEST + 2000, BNG_WEST + side - 2000)
    y = rng.uniform(BNG_NORTH - side + 2000, BNG_NORTH - 2000)
    lon, lat = pyproj.Transformer.from_crs("EPSG:27700", "EPSG:4326", always_xy=True).transform(x, y)
    cx, cy = place.to_m.transform(lon, lat)
    box = ((cx - 350, cx + 350), (cy - 350, cy + 350), (cx - 500, cx + 500, cy - 500, cy + 500))
    return random_field(rng, k, tmp, place, box)


def keep_off_field(rng, k, tmp, place, base=None):
    """A random field (`random_field`) with areas to keep off added: a no-fly
    strip across it that cuts it in two ("split", so the route must leave
    the field and go round the strip), a no-fly block on the way from the
    launch point ("between") or over a side of the field ("notch"); and half
    of the time a no-spray patch inside it."""
    j = (base or random_field)(rng, k, tmp, place)
    if j is None:
        return None
    name, tp, fp = j
    gj = json.load(open(fp))
    ring = [place.to_m.transform(lo, la) for lo, la in gj["geometry"]["coordinates"][0]]
    field = Polygon(ring)
    cfg = tomllib.load(open(tp, "rb"))
    at = lambda t: place.to_m.transform(t["lon"], t["lat"]) if "lat" in t else (t["e"], t["n"])
    launch = Point(*at(cfg["start"]))
    zone = Point(*at(cfg["threats"][0])).buffer(cfg["threats"][0]["radius"] + 5.0)
    c = field.centroid
    extra = []
    for _ in range(100):
        what = rng.choice(["split", "between", "notch"])
        if what == "split":
            ang = rng.uniform(0, math.pi)
            width = rng.uniform(8, 30)
            reach = math.sqrt(field.area) * 3
            d = (math.cos(ang) * reach, math.sin(ang) * reach)
            off = rng.uniform(-0.2, 0.2) * math.sqrt(field.area)
            ctr = (c.x - math.sin(ang) * off, c.y + math.cos(ang) * off)
            line = LineString([(ctr[0] - d[0], ctr[1] - d[1]), (ctr[0] + d[0], ctr[1] + d[1])])
            # Cut to the field and 15 m past it, so the strip splits it.
            area = line.buffer(width / 2, cap_style="flat").intersection(field.buffer(15, join_style="mitre"))
        elif what == "between":
            t = rng.uniform(0.35, 0.65)
            m = (launch.x + (c.x - launch.x) * t, launch.y + (c.y - launch.y) * t)
            area = Point(m).buffer(rng.uniform(12, 35), 3)
        else:
            b = field.exterior.interpolate(rng.uniform(0, field.exterior.length))
            area = Point(b.x, b.y).buffer(rng.uniform(10, 30), 2)
        if area.geom_type != "Polygon" or area.is_empty or area.distance(launch) < 12 or area.intersects(zone):
            continue
        rest = field.difference(area.buffer(5))
        if rest.area < 0.4 * field.area:
            continue
        extra.append(("no-fly", area))
        break
    else:
        return None
    if rng.random() < 0.5:
        p = field.representative_point()
        patch = Point(p.x, p.y).buffer(rng.uniform(8, 20), 2).intersection(field)
        if patch.geom_type == "Polygon" and not patch.intersects(extra[0][1].buffer(5)):
            extra.append(("no-spray", patch))
    feats = [gj] + [{"type": "Feature", "properties": {"kind": kd},
                     "geometry": {"type": "Polygon", "coordinates": [
                         [list(place.to_ll.transform(x, y)) for x, y in a.exterior.coords]]}}
                    for kd, a in extra]
    json.dump({"type": "FeatureCollection", "features": feats}, open(fp, "w"))
    return f"{name.replace('random', 'keep-off', 1).replace(place.name, place.name + '-keep-off', 1)} {'+'.join(kd + ':' + what if kd == 'no-fly' else kd for kd, _ in extra)}", tp, fp


def variant_field(rng, k, tmp, place):
    """A random field (`random_field`, or `keep_off_field` every other one)
    planned with other settings than the defaults, drawn: overlap, headland
    width (none included), Dubins turns of a radius, swath order, objective,
    a fixed angle, spraying speed."""
    j = (keep_off_field if k % 2 else random_field)(rng, k, tmp, place)
    if j is None:
        return None
    name, tp, fp = j
    swath = tomllib.load(open(tp, "rb"))["coverage"]["swath"]
    extra = []
    if rng.random() < 0.5:
        extra += ["--overlap", f"{rng.choice([0.1, 0.2, 0.35]):g}"]
    if rng.random() < 0.4:
        extra += ["--headland", f"{rng.choice([0.0, swath, 2 * swath]):g}"]
    if rng.random() < 0.5:
        extra += ["--turn-radius", f"{rng.choice([1.5, 3.0, 5.0, 8.0]):g}"]
        if rng.random() < 0.4:
            extra += ["--boundary-margin", f"{rng.choice([2.0, 10.0]):g}"]
    if rng.random() < 0.5:
        extra += ["--order", rng.choice(["boustrophedon", "snake", "optimized"])]
    if rng.random() < 0.4:
        extra += ["--objective", rng.choice(["turns", "length"])]
    if rng.random() < 0.3:
        extra += ["--angle", f"{rng.uniform(0, 180):.1f}"]
    if rng.random() < 0.3:
        extra += ["--speed", f"{rng.choice([2.0, 8.0]):g}"]
    label = name.replace("random", "variant", 1).replace("keep-off", "variant", 1)
    return f"{label} {' '.join(extra)}", tp, fp, extra


def hard_field(rng, k, tmp, place):
    """Fields at the edges of what `scarab cover` must handle, in turn:
    a strip 1.3-3.8 swaths wide with a headland of one to two swaths (the
    inner rings do not fit, and the strip between the outer ring's sides
    must still be swept: generated strips were left up to 24 % dry), and a random
    field under a climb limit of 14-30 degrees instead of 45 (swath angles
    whose swaths or turns run up steeper ground must be skipped; the field
    may be refused only by name, when no angle can be flown)."""
    j = random_field(rng, k, tmp, place)
    if j is None:
        return None
    name, tp, fp = j
    text = open(tp).read()
    swath = tomllib.load(open(tp, "rb"))["coverage"]["swath"]
    if k % 2 == 0:
        field = shape(json.load(open(fp))["geometry"])
        ring = [place.to_m.transform(x, y) for x, y in field.exterior.coords]
        c = Polygon(ring).centroid
        # Two thirds with a headland of two swaths and 2.2-3.4 swaths wide:
        # from 2.5 swaths on, the outer rings leave a strip between them,
        # and under 3 the second ring does not fit.
        two = rng.random() < 2 / 3
        length = rng.uniform(80, 200)
        width = swath * (rng.uniform(2.2, 3.4) if two else rng.uniform(1.3, 3.8))
        ang = rng.uniform(0, math.pi)
        co, si = math.cos(ang), math.sin(ang)
        pts = [(c.x + x * co - y * si, c.y + x * si + y * co)
               for x, y in [(-length / 2, -width / 2), (length / 2, -width / 2),
                            (length / 2, width / 2), (-length / 2, width / 2)]]
        if place.dem.max_slope(Polygon(pts)) > 40:
            return None
        ll = [list(place.to_ll.transform(x, y)) for x, y in pts + pts[:1]]
        json.dump({"type": "Feature", "properties": {"kind": "field"},
                   "geometry": {"type": "Polygon", "coordinates": [ll]}}, open(fp, "w"))
        headland = swath * (2.0 if two else rng.choice([1.0, 1.5]))
        extra = ["--headland", f"{headland:g}"]
        label = f"{name.split()[0].replace('random', 'hard', 1)} strip {length:.0f}x{width:.1f} swath {swath}"
    else:
        climb = rng.uniform(14, 30)
        open(tp, "w").write(text.replace("leg_min = 20", f"leg_min = 20\nclimb_max_deg = {climb:.1f}"))
        extra = []
        label = f"{name.replace('random', 'hard', 1)} climb {climb:.1f}"
    return f"{label} {' '.join(extra)}".strip(), tp, fp, extra


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--random", type=int, default=30)
    ap.add_argument("--seed", type=int, default=12)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--scarab", default=os.path.join(ROOT, "target", "release", "scarab"))
    ap.add_argument("--geographic", type=int, default=10,
                    help="random fields over the White Mountains tile (geographic, resampled to UTM cells)")
    ap.add_argument("--keep-off", type=int, default=0,
                    help="random fields with no-fly areas across them, on the way to them or over "
                         "their sides, and no-spray patches (keep_off_field)")
    ap.add_argument("--keep-off-geographic", type=int, default=0,
                    help="the same over the White Mountains tile (wm_field)")
    ap.add_argument("--variants", type=int, default=0,
                    help="random fields planned with drawn settings: overlap, headland, turn radius, "
                         "order, objective, angle, speed (variant_field)")
    ap.add_argument("--projected", type=int, default=0,
                    help="random fields over the White Mountains heights on the British National "
                         "Grid (a projection other than UTM, resampled to UTM cells; bng_field)")
    ap.add_argument("--hard", type=int, default=0,
                    help="strips narrower than two headlands, and fields under a low climb limit "
                         "(hard_field)")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="scarab-cover-")
    christmas = Place("christmas", DEM_PATH, "EPSG:28348", "EPSG:4283", "EPSG:28348")
    wm = Place("white-mountains", WM_PATH, "EPSG:4326", "EPSG:4326", "EPSG:32619")
    bng = Place("wales-bng", bng_dem(tmp), "EPSG:27700", "EPSG:4326", "EPSG:32630") if a.projected else None
    jobs = []
    for f in ("slope", "l-shape", "hole"):
        jobs.append((f, os.path.join(ROOT, "examples", "fields", f + ".toml"),
                     os.path.join(ROOT, "examples", "fields", f + ".geojson"), christmas))
    # Each kind of field has its own generator, so adding one leaves the
    # others' fields as they were: (count, seed, first index, generator,
    # place).
    kinds = [
        (a.random, a.seed, 0, random_field, christmas),
        (a.geographic, a.seed * 7919 + 1, 1000, wm_field, wm),
        (a.keep_off, a.seed * 104729 + 3, 2000, keep_off_field, christmas),
        (a.keep_off_geographic, a.seed * 32452843 + 7, 4000,
         lambda r, k, t, p: keep_off_field(r, k, t, p, wm_field), wm),
        (a.variants, a.seed * 15485863 + 5, 3000, variant_field, christmas),
        (a.hard, a.seed * 49979687 + 11, 5000, hard_field, christmas),
        (a.projected, a.seed * 86028121 + 13, 6000, bng_field, bng),
    ]
    for count, seed, first, gen, place in kinds:
        rng = random.Random(seed)
        for k in range(count):
            j = gen(rng, first + k, tmp, place)
            if j:
                # (name, scenario, field, place[, cover's options])
                jobs.append((*j[:3], place, *j[3:]))
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        results = list(ex.map(lambda j: check_one(*j[:3], a.scarab, os.path.join(tmp, j[0].split()[0]), j[3],
                                                  *j[4:]), jobs))
    bad = 0
    refused = 0
    print(f"{'field':<42} {'covered':>8} {'reach':>8} {'outside':>8} {'h.dev':>6} {'low':>6} {'zone':>6} {'nofly':>6} {'turns':>5}  result")
    infeasible = 0
    for r in results:
        if "refused" in r:
            refused += 1
            print(f"{r['name']:<42} refused: {r['refused']}")
            continue
        if "infeasible" in r:
            infeasible += 1
            print(f"{r['name']:<42} INFEASIBLE ({r['infeasible']}), refused by the export")
            continue
        ok = not r.get("fails")
        bad += not ok
        print(f"{r['name']:<42} {r.get('covered', 0):>8.4%} {r.get('reachable', 0):>8.4%} {r.get('outside', 0):>8.4%} "
              f"{r.get('height_dev', 0):>6.3f} {r.get('lowest_other', 0):>6.2f} {r.get('zone_clearance', 0):>6.1f} {r.get('no_fly_clearance', math.inf):>6.1f} {r.get('turns', 0):>5}  "
              + ("ok" if ok else "FAIL: " + "; ".join(r["fails"])))
    checked = len(results) - refused - infeasible
    print(f"{checked} plans checked, {bad} failed, {refused} refused with an error, "
          f"{infeasible} INFEASIBLE (refused by the export)")
    lo = [r["left_out"] for r in results if r.get("left_out")]
    print(f"plans that left out patches too steep to fly: {len(lo)} ({sum(lo):.0f} m^2 in all)")
    past = [(r["past_boundary"], r["name"]) for r in results if "past_boundary" in r]
    if past:
        w = max(past)
        print(f"turns and links past the field's boundary: worst {w[0]:.3f} m ({w[1]})")
    # The examples must never be refused.
    if any("refused" in r or "infeasible" in r for r in results[:3]):
        bad += 1
    # Tens of megabytes a field: kept only when something failed, to be read.
    if bad:
        print(f"kept the work dir {tmp}")
    else:
        shutil.rmtree(tmp, ignore_errors=True)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
