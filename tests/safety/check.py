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
  distances measured on the ellipsoid (geodesic), 0.5 m of slack;
- every leg's climb or dive (exported altitudes over geodesic distances)
  must be within climb_max (0.5 degrees of slack, as for turns);
- the least response time, recomputed at every leg's start from the
  scenario file's zones (and, for a replan, the zone added since) as
  docs/MODEL.md defines it (geodesic distances and headings; for a plan in
  flight the first leg's speed class from its turn off the heading flown),
  must be at least t_min (0.05 s of slack).

One scenario in three also has one or two zones given as areas: random
polygons in a GeoJSON file (`zones = "..."`, in the DEM's CRS or in
longitude/latitude), standing to a drawn height above the ground at the
centre of the circle that holds them (shapely's minimum bounding circle),
and half of those a bent corridor (a power line's) across the way. Scarab
holds each by circles; this check flies the plans against the polygon
itself, a wall up to that height (distances in a local azimuthal
equidistant frame), with the same 0.5 m of slack as for zones.

One scenario in two is also planned by `scarab serve` (the board's request
handling: f32, packed terrain, at most 128 posts a row) through `scarab
console`, and replanned in flight: from a random point of that plan, heading
the way it flies, after a zone appeared on a later waypoint. Both plans are
checked as above when FEASIBLE; the replan's mission must keep its home where
the vehicle armed (the source DEM's ground there is what relative altitudes
are above), begin where the UAV was, and turn no more than `turn_max` from
the heading it flew. The board plan is also exported in the terrain frame,
which reloads the grid from the scenario the console saved beside the record,
and flown above the source DEM.

Every scenario is also planned with another algorithm, encoding, cost model
and population (drawn), and exported as WPL or QGroundControl .plan (read
with json), relative or AMSL, with longer or shorter exported legs: its
FEASIBLE plan is checked the same way.

One scenario in four is also planned from a random heading (`scarab plan
--heading`, the UAV already flying at the start): its mission must begin
with a waypoint, not a takeoff, and its first leg turn no more than
`turn_max` from that heading.

After those, `--places` scenarios (120 by default) are drawn the same way
over ten places none of the DEMs is in, made at run time from the White
Mountains heights: across the antimeridian (Fiji; the DEM's longitudes run
past 180, the scenario file's and the mission's are in [-180, 180)), at 70
degrees north, below sea level (the Dead Sea), on ETRS89 / UTM 32N and
NAD83 longitude/latitude (national datums Scarab takes as WGS84), across
the equator (Kenya), and on three projections that are not UTM (the
British National Grid, Swiss LV95, Web Mercator), which Scarab resamples
onto UTM, and an ESRI ASCII grid on the Dutch RD whose only CRS is the
`.prj` GDAL writes; their positions are converted here by pyproj.

Then `--odd` scenarios (100 by default) are drawn the same way with limits
and dynamics far from the defaults but within their ranges (heights from 0
to 400 m, bands 6 m to 3 km, turn limits to 180 degrees, climb limits 1-89,
speeds 0.5-300 m/s, t_min to 60 s, influence to 20 km, 1-16 waypoints),
planned by a drawn algorithm, and checked the same way, the response times
with their own speeds and thresholds.

Every FEASIBLE host and odd-values plan is also exported for a fixed-wing
(WPL, `--end none`): ArduPlane turns onto the next leg up to 90 m (the
export's default turn distance) x min(turn, 90 deg) / 90 deg before a corner,
so each corner is flown on eight arcs tangent to both legs, from an eighth
of that distance to all of it (`fixed_wing_arcs`), against the ground, the
ceiling and the zones; no turn may start before a leg's middle. A refused
export must say why, and is flown anyway (`--force`) to count how many of
the refusals this check would have breached.

It also plans along free straight lines (zones off the line, the line in the
band) and reports how much longer than the line the plans are.

    tests/safety/check.py [--scenarios N] [--places N] [--odd N] [--seed S] [--jobs J] [--scarab PATH]
                          [--evals N] [--response-t-min SECONDS]

Exits 1 on any breach; prints the counts, the worst margins and, per DEM, the
lift that conservative resampling adds (from `scarab dem import`).
"""
import argparse
import concurrent.futures as cf
from collections import Counter
import json
import math
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import types

import numpy as np
import pyproj
import shapely
from shapely.geometry import LineString, Point, Polygon, mapping
import rasterio
import rasterio.shutil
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
        # Exported lat/lon are on the DEM's own datum when Scarab takes it as
        # WGS84 (WGS84 itself, and the GRS 1980 datums: ETRS89, NAD83, GDA94);
        # from a national grid on another ellipsoid (British National Grid on
        # Airy, LV95 on Bessel) Scarab shifts to WGS84, so they are WGS84's.
        geo = self.crs.geodetic_crs
        if not any(e in geo.ellipsoid.name for e in ("WGS 84", "GRS 1980")):
            geo = pyproj.CRS("EPSG:4326")
        self.to_dem = pyproj.Transformer.from_crs(geo, self.crs, always_xy=True)
        self.from_dem = pyproj.Transformer.from_crs(self.crs, geo, always_xy=True)

    def from_lonlat(self, lon, lat):
        """DEM-CRS coordinates of longitudes and latitudes on its datum; on
        a geographic DEM the longitude is moved by whole turns to the DEM's
        own range (a DEM across the antimeridian runs from 179.9 to 180.1,
        a mission file's longitudes from -180 to 180)."""
        if not self.geographic:
            return self.to_dem.transform(lon, lat)
        x0, x1, _, _ = self.valid_extent()
        mid = (x0 + x1) / 2.0
        x = np.asarray(lon, dtype=np.float64)
        x = x + 360.0 * np.round((mid - x) / 360.0)
        return (float(x), float(lat)) if x.ndim == 0 else (x, lat)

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

# Places none of the DEMs above is in, made at run time from the White
# Mountains tile's heights moved there (GeoTIFFs written with rasterio in the
# work directory): name, CRS, west and north edges (degrees, or metres for a
# projected CRS), post spacing (None: the tile's 3 arc-seconds), the tile's
# rows and columns kept, a height offset (m). Across the antimeridian (Taveuni, Fiji;
# the DEM's longitudes run from 179.95 to 180.05, the scenario file writes
# those past 180 as negative ones), at 70 degrees north (a degree of
# longitude is 38 km), below sea level (the Dead Sea, heights from -1385 m),
# on two national datums Scarab takes as WGS84: ETRS89 / UTM 32N at 30 m
# posts (Bavaria; Europe's national DEMs) and NAD83 longitude/latitude
# (USGS 3DEP's), where the check reads positions on the DEM's own datum;
# across the equator (Kenya, 0.05 N to 0.05 S: a crop stays in one
# hemisphere's UTM zone, its northings running past 0 or 10,000 km); and on
# three projections that are not UTM, which Scarab resamples onto UTM with
# proj4rs: the British National Grid (Wales; OSGB 1936 on Airy, shifted to
# WGS84 by Helmert parameters), the Swiss LV95 (Bessel, likewise) and Web
# Mercator (the Alps, where its metres are 0.68 of the ground's); and an
# ESRI ASCII grid on the Dutch RD whose only CRS is GDAL's `.prj`.
PLACES = [
    ("fiji-antimeridian", "EPSG:4326", 179.95, -16.5, None, (0, 1201), (0, 121), 0.0),
    ("lapland-70n", "EPSG:4326", 22.0, 70.5, None, (0, 1201), (0, 1201), 0.0),
    ("dead-sea", "EPSG:4326", 35.0, 32.0, None, (0, 1201), (0, 1201), -1500.0),
    ("bavaria-etrs89", "EPSG:25832", 640_000.0, 5_320_000.0, 30.0, (0, 1201), (0, 1201), 0.0),
    ("vermont-nad83", "EPSG:4269", -73.0, 45.0, None, (0, 1201), (0, 1201), 0.0),
    ("kenya-equator", "EPSG:4326", 36.5, 0.05, None, (0, 121), (0, 1201), 0.0),
    ("wales-bng", "EPSG:27700", 270_000.0, 300_000.0, 30.0, (0, 1201), (0, 1201), 0.0),
    ("bern-lv95", "EPSG:2056", 2_590_000.0, 1_210_000.0, 25.0, (0, 1201), (0, 1201), 0.0),
    ("alps-web-mercator", "EPSG:3857", 1_000_000.0, 5_750_000.0, 40.0, (0, 1201), (0, 1201), 0.0),
    # An ESRI ASCII grid on the Dutch RD whose CRS only GDAL's `.prj` gives
    # (ESRI's names, no EPSG code): Scarab finds EPSG:28992 by its
    # parameters.
    ("holland-rd-esri", "EPSG:28992", 150_000.0, 480_000.0, 25.0, (0, 1201), (0, 1201), 0.0),
]


def build_places(work):
    """Writes PLACES' GeoTIFFs into `work`; returns their SOURCES rows."""
    with rasterio.open(os.path.join(DEMS, "N44W072.hgt")) as d:
        h = d.read(1).astype(np.float32)
        tile_res = d.transform.a
    rows = []
    os.makedirs(work, exist_ok=True)
    for name, crs, west, north, res, (r0, r1), (c0, c1), offset in PLACES:
        path = os.path.join(work, name + ".tif")
        a = h[r0:r1, c0:c1] + np.float32(offset)
        res = res or tile_res
        # Post centres from west + res/2: the tile's own half-post layout.
        t = rasterio.transform.from_origin(west - res / 2, north + res / 2, res, res)
        with rasterio.open(path, "w", driver="GTiff", height=a.shape[0], width=a.shape[1], count=1,
                           dtype="float32", crs=crs, transform=t, nodata=-32768.0) as out:
            out.write(a, 1)
        if name.endswith("-esri"):
            asc = os.path.join(work, name + ".asc")
            with rasterio.open(path) as src:
                rasterio.shutil.copy(src, asc, driver="AAIGrid")
            with open(os.path.join(work, name + ".prj")) as f:
                assert "AUTHORITY" not in f.read(), "the .prj must name no code"
            path = asc
        rows.append((name, path, None, (1500, 5000), [10, 15, 20], ((10, 40), (120, 400))))
    return rows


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

    def lon(x):
        # A mission's and a user's longitudes are in [-180, 180).
        return x - 360.0 if x >= 180.0 else x

    def place(section, p, z):
        if dem.geographic:
            return [f"[{section}]", f"lat = {p[1]!r}", f"lon = {lon(p[0])!r}", f"agl = {z!r}"]
        return [f"[{section}]", f"e = {p[0]!r}", f"n = {p[1]!r}", f"agl = {z!r}"]

    lines += place("start", start, agl[0]) + place("goal", goal, agl[1])
    for (zx, zy, z0, r, c, f) in zones:
        lines.append("[[threats]]")
        lines += ([f"lat = {zy!r}", f"lon = {lon(zx)!r}"] if dem.geographic else [f"e = {zx!r}", f"n = {zy!r}"])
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
            "turn_max": turn_max, "climb_max": climb_max, "start": start, "goal": goal, "source": name,
            "side": side}


def board_toml(sc):
    """The scenario file of `draw`'s `sc` within the board's capacities: at
    most 128 posts a row (a coarser cell where needed), 10 waypoints."""
    text = sc["toml"]
    cell = float(re.search(r"^cell = (.*)$", text, re.M).group(1))
    cell = max(cell, math.ceil(sc["side"] * 1.1 / 120.0))
    text = re.sub(r"^cell = .*$", f"cell = {cell!r}", text, flags=re.M)
    return re.sub(r"^waypoints = (\d+)$", lambda m: f"waypoints = {min(int(m.group(1)), 10)}",
                  text, flags=re.M)


def run(cmd):
    return subprocess.run(cmd, capture_output=True, text=True)


def flown_samples(dem, items, home_amsl):
    """Samples (x, y in the DEM CRS, lat, lon, altitude AMSL, distance along)
    every <= 1 m along the mission from the takeoff point to the last
    waypoint; an item's altitude is above home (frame 3, home at
    `home_amsl`), AMSL (frame 0) or above the terrain (frame 10), which the
    autopilot interpolates between waypoints and adds to its terrain under
    the vehicle (ArduPilot's AC_WPNav): here an autopilot with the source
    DEM's heights."""
    nav = [it for it in items if it.command in (22, 16)]
    terrain = bool(nav) and nav[0].frame == 10
    pts = [(it.x, it.y, it.z if it.frame in (0, 10) else home_amsl + it.z) for it in nav]
    lats, lons, alts, along = [], [], [], []
    acc = 0.0
    for (la0, lo0, a0), (la1, lo1, a1) in zip(pts, pts[1:]):
        _, _, dist = GEOD.inv(lo0, la0, lo1, la1)
        n = max(2, int(math.ceil(dist / 0.9)) + 1)
        t = np.linspace(0.0, 1.0, n)
        la = la0 + (la1 - la0) * t
        # Across the antimeridian (179.99 to -179.99) the leg is 0.02 degrees long.
        lo = lo0 + ((lo1 - lo0 + 180.0) % 360.0 - 180.0) * t
        lats.append(la)
        lons.append(lo)
        alts.append(a0 + (a1 - a0) * t)
        along.append(acc + dist * t)
        acc += dist
    lats, lons, alts, along = map(np.concatenate, (lats, lons, alts, along))
    xs, ys = dem.from_lonlat(lons, lats)
    xs, ys = np.asarray(xs), np.asarray(ys)
    if terrain:
        alts = alts + dem.bilinear(xs, ys)
    return xs, ys, lats, lons, alts, along


# ArduCopter's AUTO mode (S-curves, 4.x) starts turning before a waypoint and
# passes within WPNAV_RADIUS of it (2 m by default): each corner is also flown
# as the circular arc tangent to both legs that passes that far from it.
WP_RADIUS = 2.0
# The radius the export is told (`--wp-radius`); None: WP_RADIUS. Set apart
# from it, it shows the check failing on corners the export did not hold.
EXPORT_WP_RADIUS = None


def corner_frame(a, b, c, up=True):
    """The corner at `b` (lat, lon, altitude) between `a` and `c` in its local
    plane (metres east, north and, with `up`, up from `b`): `(to_latlon, pa, pc,
    la, lc, u, v, th)`, `pa` and `pc` the neighbours, `la` and `lc` their
    distances, `u` and `v` the unit directions in and out, `th` the turn; None
    when a neighbour is on the corner."""
    la0, lo0 = b[0], b[1]
    kx, ky = 111320.0 * math.cos(math.radians(la0)), 110574.0

    def local(p):
        dlo = (p[1] - lo0 + 180.0) % 360.0 - 180.0
        xy = [dlo * kx, (p[0] - la0) * ky]
        return np.array(xy + [p[2] - b[2]] if up else xy)
    pa, pc = local(a), local(c)
    la_, lc_ = np.linalg.norm(pa), np.linalg.norm(pc)
    if la_ < 1e-6 or lc_ < 1e-6:
        return None
    u, v = -pa / la_, pc / lc_
    th = math.acos(max(-1.0, min(1.0, float(u @ v))))
    return (lambda e, n: (la0 + n / ky, lo0 + e / kx)), pa, pc, la_, lc_, u, v, th


def corner_arcs(items, home_amsl, r=None):
    """(lat, lon, altitude AMSL) samples of the arcs round the mission's
    corners (frames 0 and 3) but those it holds at: in each corner's local plane (metres east,
    north, up) the arc of radius R tangent to both legs at D from the corner,
    R from the turn angle so that its middle is `r` from the corner, D at most
    half of either leg (an autopilot slows down rather than cut more)."""
    r = WP_RADIUS if r is None else r
    nav = [it for it in items if it.command in (22, 16)]
    pts = [(it.x, it.y, it.z if it.frame == 0 else home_amsl + it.z) for it in nav]
    # A waypoint with a hold time (param 1) is stopped at: no cut there.
    held = [getattr(it, "param1", 0.0) > 0.0 for it in nav]
    keep = [i for i in range(len(pts)) if i == 0 or pts[i] != pts[i - 1]]
    pts, held = [pts[i] for i in keep], [held[i] for i in keep]
    out = []
    for (a, b, c, h) in zip(pts, pts[1:], pts[2:], held[1:]):
        if h:
            continue
        f = corner_frame(a, b, c)
        if f is None:
            continue
        to_ll, pa, pc, la_, lc_, u, v, th = f
        if th < 1e-4 or th > math.pi - 1e-4:
            continue
        rad = r * math.cos(th / 2.0) / (1.0 - math.cos(th / 2.0))
        d = min(rad * math.tan(th / 2.0), 0.5 * la_, 0.5 * lc_)
        rad = d / math.tan(th / 2.0)
        # Centre on the bisector, R / cos(th / 2) from the corner.
        bis = (v - u) / np.linalg.norm(v - u)
        centre = bis * rad / math.cos(th / 2.0)
        p0, p1 = -u * d, v * d
        e0, e1 = p0 - centre, p1 - centre
        ang = math.acos(max(-1.0, min(1.0, float(e0 @ e1) / (rad * rad))))
        n = max(3, int(math.ceil(rad * ang / 0.5)) + 1)
        w = np.linspace(0.0, 1.0, n)[:, None]
        # Slerp between the two radii of the arc.
        sa = math.sin(ang)
        arc = centre + (np.sin((1.0 - w) * ang) * e0 + np.sin(w * ang) * e1) / sa
        lat, lon = to_ll(arc[:, 0], arc[:, 1])
        out.append(np.stack([lat, lon, b[2] + arc[:, 2]], 1))
    return np.concatenate(out) if out else np.zeros((0, 3))


# ArduPlane's L1 navigation turns onto the next leg min(WP_RADIUS, L1
# distance) x min(turn, 90 deg) / 90 deg before a corner; this is the export's
# default for that first factor (WP_RADIUS's default, the most it can be).
FW_TURN = 90.0
# Turns flown at each corner: starting 1/8, 2/8 ... 8/8 of that distance before
# it (a real one starts somewhere up to it).
FW_STEPS = 8
# Metres a WPL's 9 decimals of a degree can move a point (both axes).
WPL_ROUND = 1.6e-4


def fixed_wing_arcs(items, home_amsl, d90=FW_TURN):
    """(lat, lon, altitude AMSL) samples of the turns a fixed-wing flies at the
    mission's corners (frames 0 and 3), and the corners whose turn starts
    before the middle of a leg (where this model of it does not hold). Each
    corner is turned horizontally in its local east-north plane on arcs
    tangent to both legs at d before it, for FW_STEPS values of d up to
    d90 x min(turn, 90) / 90, climbing linearly along the arc between the
    legs' altitudes at its two ends."""
    nav = [it for it in items if it.command in (22, 16)]
    pts = [(it.x, it.y, it.z if it.frame == 0 else home_amsl + it.z) for it in nav]
    keep = [i for i in range(len(pts)) if i == 0 or (pts[i][0], pts[i][1]) != (pts[i - 1][0], pts[i - 1][1])]
    pts = [pts[i] for i in keep]
    out, early = [], 0
    for (a, b, c) in zip(pts, pts[1:], pts[2:]):
        f = corner_frame(a, b, c, up=False)
        if f is None:
            continue
        to_ll, pa, pc, la_, lc_, u, v, th = f
        start = d90 * min(math.degrees(th), 90.0) / 90.0
        # The file's 9 decimals of a degree move each point by up to
        # WPL_ROUND, which turns a leg of a few metres by thousandths of a
        # degree: the start moves with the turn (a 3 m leg: 4 mm).
        slack = 1e-3 + d90 / 90.0 * math.degrees(4.0 * WPL_ROUND / min(la_, lc_))
        if start > 0.5 * min(la_, lc_) + slack:
            early += 1
            continue
        if th < 1e-4 or start <= 0.0:
            continue
        half = th / 2.0
        bis = (v - u) / np.linalg.norm(v - u)
        for j in range(1, FW_STEPS + 1):
            d = start * j / FW_STEPS
            rad = d / math.tan(half)
            centre = bis * rad / math.cos(half)
            e0, e1 = -u * d - centre, v * d - centre
            ang = math.acos(max(-1.0, min(1.0, float(e0 @ e1) / (rad * rad))))
            n = max(3, int(math.ceil(rad * ang / 0.5)) + 1)
            w = np.linspace(0.0, 1.0, n)[:, None]
            arc = centre + (np.sin((1.0 - w) * ang) * e0 + np.sin(w * ang) * e1) / math.sin(ang)
            z0 = b[2] + (a[2] - b[2]) * d / la_
            z1 = b[2] + (c[2] - b[2]) * d / lc_
            alt = z0 + (z1 - z0) * w[:, 0]
            lat, lon = to_ll(arc[:, 0], arc[:, 1])
            out.append(np.stack([lat, lon, alt], 1))
    return (np.concatenate(out) if out else np.zeros((0, 3))), early


def fixed_wing_check(dem, sc, plan_json, work, zones=None):
    """The plan exported for a fixed-wing (WPL, relative, `--end none`, the
    export's default turn distance) and its turns flown as `fixed_wing_arcs`
    does: `{"refused": why}` when the export refuses it (it must say why),
    else the turns' margins to the band and the zones, and how many corners
    turn before the middle of a leg (which the export must have refused)."""
    path = os.path.join(work, "fixed-wing.waypoints")
    p = run([SCARAB, "export", plan_json, "--format", "wpl", "--vehicle", "fixed-wing", "--end", "none",
             "--out", path])
    if p.returncode != 0:
        why = p.stderr.strip().splitlines()[-1:] or [""]
        if "refusing to export for a fixed-wing" in why[0]:
            # Flown anyway, the turns this check draws show whether the
            # refusal was needed.
            p = run([SCARAB, "export", plan_json, "--format", "wpl", "--vehicle", "fixed-wing", "--end",
                     "none", "--force", "--out", path])
            forced = fixed_wing_flown(dem, sc, path, zones) if p.returncode == 0 else {}
            # The refusal names its first faults; forced, the export warns of each.
            return {"refused": why[0] + "\n" + p.stderr, "forced": forced}
        return {"error": "fixed-wing export failed: " + p.stderr.strip()}
    return fixed_wing_flown(dem, sc, path, zones)


def fixed_wing_flown(dem, sc, path, zones=None):
    """The margins of a fixed-wing WPL mission's turns (`fixed_wing_arcs`)."""
    items = load_mission(path)
    home = items[0]
    hx, hy = dem.from_lonlat(home.y, home.x)
    home_real = float(dem.bilinear(np.array([hx]), np.array([hy]))[0])
    arcs, early = fixed_wing_arcs(items[1:], home_real)
    out = {"early": early, "turns": int(len(arcs))}
    if len(arcs):
        m = arc_margins(dem, sc, sc["zones"] if zones is None else zones, arcs)
        out["fw_low"], out["fw_high"], out["fw_zone"] = m
    return out


def arc_margins(dem, sc, zones, arcs):
    """The least margins of (lat, lon, altitude AMSL) samples `arcs` above
    z_min and below z_max over the source DEM, and outside `zones` and the
    scenario's areas."""
    cx, cy = dem.from_lonlat(arcs[:, 1], arcs[:, 0])
    cx, cy = np.asarray(cx), np.asarray(cy)
    agl = arcs[:, 2] - dem.bilinear(cx, cy)
    outside = min(zone_margin(dem, zones, cx, cy, arcs[:, 0], arcs[:, 1], arcs[:, 2]),
                  area_margin(dem, sc.get("areas", []), cx, cy, arcs[:, 0], arcs[:, 1], arcs[:, 2]))
    return float(np.nanmin(agl) - sc["band"][0]), float(sc["band"][1] - np.nanmax(agl)), outside


def fw_breached(m):
    """Whether a fixed_wing_check result that was exported breaks its promise."""
    return ("error" in m or m.get("early", 0) > 0
            or min(m.get("fw_low", 0.0), m.get("fw_high", 0.0), m.get("fw_zone", 0.0)) < -TOL)


# In the terrain frame the climb is measured over this distance (m): the
# aircraft follows the ground's small relief, within the exporter's 0.25 m
# of the plan plus the grid's excess over the source DEM, which it cannot know.
CLIMB_WINDOW = 30.0
TERRAIN_TOL = 0.25


def windowed_climb(alts, along, window=CLIMB_WINDOW):
    """The steepest climb or dive, degrees, between flown samples `window`
    metres apart (or the whole flight when shorter)."""
    j = np.searchsorted(along, along + window)
    ok = j < len(along)
    if not ok.any():
        return math.degrees(math.atan2(abs(alts[-1] - alts[0]), max(along[-1] - along[0], 1e-9)))
    i = np.nonzero(ok)[0]
    return float(np.max(np.degrees(np.arctan2(np.abs(alts[j[i]] - alts[i]), along[j[i]] - along[i]))))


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


def worst_climb(items):
    """The steepest climb or dive, in degrees, of the mission's legs from the
    takeoff point to the last waypoint (not the vertical landing), from the
    positions and altitudes pymavlink read; horizontal distances geodesic."""
    pts = [(it.x, it.y, it.z) for it in items if it.command in (22, 16)]
    worst = 0.0
    for (la0, lo0, z0), (la1, lo1, z1) in zip(pts, pts[1:]):
        dist = GEOD.inv(lo0, la0, lo1, la1)[2]
        if dist > 1e-3 or abs(z1 - z0) > 1e-3:
            worst = max(worst, math.degrees(math.atan2(abs(z1 - z0), dist)))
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


def load_mission(path):
    loader = mavwp.MAVWPLoader()
    n = loader.load(path)
    return [loader.wp(i) for i in range(n)]


def load_qgc_plan(path):
    """A QGroundControl .plan read with Python's json as mission items (home
    first, from `plannedHomePosition`, in frame 0 as a WPL's line 0)."""
    doc = json.load(open(path))
    m = doc["mission"]
    if doc.get("fileType") != "Plan" or m.get("version") != 2:
        raise ValueError("not a version 2 QGC plan")
    hp = m["plannedHomePosition"]
    items = [types.SimpleNamespace(command=16, frame=0, x=hp[0], y=hp[1], z=hp[2])]
    for it in m["items"]:
        if it.get("type") != "SimpleItem":
            raise ValueError(f"unexpected item type {it.get('type')}")
        p = it["params"]
        items.append(types.SimpleNamespace(command=it["command"], frame=it["frame"], x=p[4], y=p[5], z=p[6],
                                           param1=p[0] or 0.0))
    return items


def check_plan(dem, sc, plan_json, work, flight=None, export=("wpl", "relative", None)):
    """Exports the plan and checks it; returns a dict of margins.

    `flight` is None for a plan from the ground, or for a replan in flight a
    dict: `home` (lat, lon) where the vehicle armed, `at` (lat, lon) where it
    replanned, `azimuth` its heading there (degrees, geodesic) and `zones`
    (the zones added since). `export` is the format (wpl, read by pymavlink;
    qgc-plan, read by json), the altitude mode (relative: frame 3; amsl:
    frame 0; terrain: frame 10, flown above the source DEM) and the longest
    exported leg (None: the exporter's default)."""
    fmt, alt_mode, max_leg = export
    excess = json.load(open(plan_json)).get("terrain_excess") or 0.0
    path = os.path.join(work, "mission." + ("waypoints" if fmt == "wpl" else "plan"))
    cmd = [SCARAB, "export", plan_json, "--format", fmt, "--alt-mode", alt_mode, "--out", path,
           "--wp-radius", repr(WP_RADIUS if EXPORT_WP_RADIUS is None else EXPORT_WP_RADIUS)]
    p = run(cmd + (["--max-leg", repr(max_leg)] if max_leg else []))
    if p.returncode != 0:
        return {"error": "export failed: " + p.stderr.strip()}
    try:
        items = load_mission(path) if fmt == "wpl" else load_qgc_plan(path)
    except (ValueError, KeyError, IndexError) as e:
        return {"error": f"the {fmt} mission does not read: {e}"}
    home = items[0]
    out = {}
    first = 22 if flight is None else 16
    if home.frame != 0 or items[1].command != first or items[-1].command != 21:
        out["error"] = f"mission layout: home frame {home.frame}, first {items[1].command}, last {items[-1].command}"
    frame = {"relative": 3, "amsl": 0, "terrain": 10}[alt_mode]
    if any(it.frame != frame for it in items[1:] if it.command in (16, 22)):
        return {"error": f"expected {alt_mode} frames ({frame})"}
    t0 = next(it for it in items[1:] if it.command in (16, 22))
    zones = sc["zones"]
    turn_in = 0.0
    if flight is not None:
        zones = zones + flight["zones"]
        # Home stays where the vehicle armed; the mission begins where it is.
        for what, (la, lo), it in (("home", flight["home"], home), ("first item", flight["at"], t0)):
            d = GEOD.inv(lo, la, it.y, it.x)[2]
            if d > TOL:
                out["error"] = f"the {what} is {d:.2f} m from where it should be"
        # The first leg's turn from the heading the UAV flies.
        nav = [(it.x, it.y) for it in items[1:] if it.command in (16, 22)]
        for (la1, lo1) in nav[1:]:
            fwd, _, dist = GEOD.inv(t0.y, t0.x, lo1, la1)
            if dist > 1e-3:
                turn_in = abs((fwd - flight["azimuth"] + 180.0) % 360.0 - 180.0)
                break
    # The ground where the vehicle armed (home's position), from the source DEM.
    hx, hy = dem.from_lonlat(home.y, home.x)
    home_real = float(dem.bilinear(np.array([hx]), np.array([hy]))[0])
    if home.z > home_real + TOL:
        out["error"] = f"home {home.z:.2f} m is above the ground at the start ({home_real:.2f} m)"
    xs, ys, lats, lons, alts, along = flown_samples(dem, items[1:], home_real)
    ground = dem.bilinear(xs, ys)
    if frame != 10:
        arcs = corner_arcs(items[1:], home_real)
        if len(arcs):
            out["corner_low"], out["corner_high"], out["corner_zone"] = arc_margins(dem, sc, zones, arcs)
    if frame == 10:
        # Between two waypoints the aircraft follows the ground: its climb
        # over CLIMB_WINDOW, less what the grid's excess over the source and
        # the exporter's tolerance can tilt it there.
        slack = math.degrees(math.atan2(excess + 2.0 * TERRAIN_TOL, CLIMB_WINDOW))
        climb = windowed_climb(alts, along) - slack
    else:
        climb = worst_climb(items[1:])
    unknown = int(np.count_nonzero(~np.isfinite(ground)))
    agl = alts - ground
    z_min, z_max = sc["band"]
    area = area_margin(dem, sc.get("areas", []), xs, ys, lats, lons, alts)
    return out | {
        "turn": sc["turn_max"] - max(worst_turn(items[1:]), turn_in),
        "climb": sc["climb_max"] - climb,
        "unknown": unknown,
        "low": float(np.nanmin(agl) - z_min),
        "high": float(z_max - np.nanmax(agl)),
        "zone": min(zone_margin(dem, zones, xs, ys, lats, lons, alts), area),
        "area": area,
        "samples": int(len(agl)),
    }


# Table 1's dynamics, which the generated scenarios keep (no [dynamics]):
# cruise, manoeuvre and hard speeds (m/s), the turn and climb thresholds, the
# least response time and the influence range.
SPEEDS = (15.0, 10.0, 5.0)
THRESHOLD = math.radians(30.0)
T_MIN = 2.0
INFLUENCE = 1000.0
# Seconds: geodesic distances differ from the grid's by its scale factor
# (4e-4 here), a millisecond at t_min.
RESPONSE_TOL = 0.05


def least_response_time(dem, sc, rec, heading=None, added=()):
    """The least time to a zone's boundary at the start of any leg of the
    record's path, recomputed from the scenario file's zones (and the zones
    `added` since, for a replan) as MODEL.md defines it: `(d - R) / (v cos
    beta)` for a zone within the influence range that the leg closes on, `d`
    and the leg's heading geodesic (pyproj), `R` the zone's widest radius
    between the planned altitude and the terrain's excess above it, `v` by how
    many of the turn into the leg and its climb exceed 30 degrees. The first
    leg turns from `heading` (degrees in the record's x-y frame) when the UAV
    is already flying, and from nowhere otherwise. Infinite when no leg closes
    on a zone."""
    to_ll = world_to_lonlat(rec.get("georef"))
    if to_ll is None:
        return math.nan
    # A scenario drawn with its own dynamics (`odd_limits`) says them.
    dyn = sc.get("dynamics")
    speeds = (dyn["v_cruise"], dyn["v_manoeuvre"], dyn["v_hard"]) if dyn else SPEEDS
    turn_th = math.radians(dyn["turn_threshold_deg"]) if dyn else THRESHOLD
    climb_th = math.radians(dyn["climb_threshold_deg"]) if dyn else THRESHOLD
    influence = dyn["influence"] if dyn else INFLUENCE
    pts = rec["path"]
    ll = [to_ll(p["x"], p["y"]) for p in pts]
    excess = rec.get("terrain_excess") or 0.0
    zones = [((zx, zy) if dem.geographic else dem.from_dem.transform(zx, zy), z0, r, c, f)
             for (zx, zy, z0, r, c, f) in list(sc["zones"]) + list(added)]
    least = math.inf
    along = None if heading is None else (math.cos(math.radians(heading)), math.sin(math.radians(heading)))
    for i, (a, b) in enumerate(zip(pts, pts[1:])):
        hx, hy = b["x"] - a["x"], b["y"] - a["y"]
        hlen = math.hypot(hx, hy)
        if hlen <= 0.0:
            continue
        turn = 0.0 if along is None else abs(math.atan2(along[0] * hy - along[1] * hx,
                                                         along[0] * hx + along[1] * hy))
        along = (hx, hy)
        climb = math.atan2(b["z_abs"] - a["z_abs"], hlen)
        v = speeds[(turn > turn_th) + (abs(climb) > climb_th)]
        heading = GEOD.inv(*ll[i], *ll[i + 1])[0]
        zs = np.linspace(a["z_abs"], a["z_abs"] + excess, 9)
        for (zll, z0, r, c, f) in zones:
            az, _, dist = GEOD.inv(*ll[i], *zll)
            r0 = float(np.max(r * np.sqrt(np.clip(1.0 - np.abs((zs - z0) / c) ** (2 * f), 0.0, 1.0))))
            closing = v * math.cos(math.radians(az - heading))
            if r0 > 0.0 and dist - r0 < influence and closing > 0.0:
                least = min(least, (dist - r0) / closing)
    return least


def world_to_lonlat(georef):
    """World (x, y) to (lon, lat) from a record's georeferencing (an affine
    map to UTM or to longitude/latitude); None for a local frame."""
    if not georef:
        return None
    crs = georef["crs"]
    e0, ex, n0, ny = georef["e0"], georef["ex"], georef["n0"], georef["ny"]
    if crs == "Geographic":
        return lambda x, y: (e0 + ex * x, n0 + ny * y)
    if isinstance(crs, dict) and "Utm" in crs:
        u = crs["Utm"]
        code = (32700 if u["south"] else 32600) + u["zone"]
        tr = pyproj.Transformer.from_crs(f"EPSG:{code}", "EPSG:4326", always_xy=True)
        return lambda x, y: tr.transform(e0 + ex * x, n0 + ny * y)
    return None


class Console:
    """`scarab console --script -`, fed a command at a time (the next one may
    depend on what the last printed); `send` returns the output up to the
    line that starts with `until`, or None once the console has exited."""

    def __init__(self, addr):
        self.p = subprocess.Popen([SCARAB, "console", "--tcp", addr, "--script", "-"],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True)

    def send(self, lines, until="wrote "):
        self.p.stdin.write("\n".join(lines) + "\n")
        self.p.stdin.flush()
        out = []
        for line in self.p.stdout:
            out.append(line)
            if line.startswith(until):
                return out
        return None

    def close(self):
        try:
            self.p.stdin.write("quit\n")
            self.p.stdin.close()
        except OSError:
            pass
        err = self.p.stderr.read()
        self.p.wait()
        return err


def inflight(rng, dem, sc, plan, to_ll):
    """An in-flight replanning event on `plan` (a record's dict), drawn from
    `rng`: the UAV a random way along a random leg (not a stacked one), at
    its height above the ground there kept within the board's band, heading
    the way the leg goes; a new zone standing on a later waypoint, clear of
    the UAV and of the goal. A dict: `leg`, `x`, `y`, `z` (above ground),
    `heading` (degrees from east), `lon`, `lat`, `zx`, `zy`, `radius`; or
    `skipped` and why. Shared by this check's replans and
    scripts/companion-events.py."""
    path = plan["path"]
    legs = [i for i in range(len(path) - 2)
            if math.hypot(path[i + 1]["x"] - path[i]["x"], path[i + 1]["y"] - path[i]["y"]) >= 1.0]
    if not legs:
        return {"skipped": "skipped (no leg before the last)"}
    i = rng.choice(legs)
    t = rng.uniform(0.25, 0.75)
    lerp = lambda u, v: u + (v - u) * t
    p0, p1 = path[i], path[i + 1]
    x, y = lerp(p0["x"], p1["x"]), lerp(p0["y"], p1["y"])
    lo, la = to_ll(x, y)
    gx, gy = dem.from_lonlat(lo, la)
    g = float(dem.bilinear(np.array([gx]), np.array([gy]))[0])
    z_min, z_max = sc["band"]
    # Within the band the board allows a start: [z_min, z_max - 2 excess].
    ceiling = z_max - 2.0 * plan.get("terrain_excess", 0.0)
    z = min(max(lerp(p0["z_abs"], p1["z_abs"]) - g, z_min + 1.0), ceiling - 1.0)
    heading = math.degrees(math.atan2(p1["y"] - p0["y"], p1["x"] - p0["x"]))
    # The new zone stands on a later waypoint of the plan, a near-perfect
    # cylinder at flying heights (its ground then hardly matters), clear
    # of where the UAV is and of the goal.
    j = rng.randrange(i + 1, len(path) - 1)
    zx, zy = path[j]["x"], path[j]["y"]
    room = min(math.hypot(zx - x, zy - y), math.hypot(zx - path[-1]["x"], zy - path[-1]["y"]))
    side = math.hypot(path[-1]["x"] - path[0]["x"], path[-1]["y"] - path[0]["y"])
    radius = min(0.7 * room, rng.uniform(0.04, 0.1) * side)
    if radius < 1.0:
        return {"skipped": "skipped (no room for a zone)"}
    return {"leg": i, "x": x, "y": y, "z": z, "heading": heading, "lon": lo, "lat": la,
            "zx": zx, "zy": zy, "radius": radius}


def replan_event(k, rng, dem, sc, toml, work, evals):
    """A zone appears across the rest of a board plan (`scarab serve`, the
    firmware's request handling) at a random point of its flight; the UAV
    replans from there, heading the way it flies. Both plans, when FEASIBLE,
    are exported and checked as flown; returns a dict for the summary."""
    # The server binds a port the system picks and says which (a port found
    # free here could be taken by another job's server before this one binds).
    server = subprocess.Popen([SCARAB, "serve", "--tcp", "127.0.0.1:0"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        addr = None
        for line in server.stderr:
            if line.startswith("scarab serve: listening on "):
                addr = line.split("listening on ", 1)[1].strip()
                break
        if addr is None:
            return {"status": "refused", "why": ["scarab serve did not say where it listens"]}
        threading.Thread(target=lambda: server.stderr.read(), daemon=True).start()
        toml = os.path.join(work, "board.toml")
        with open(toml, "w") as fh:
            fh.write(board_toml(sc))
        a_json = os.path.join(work, "board.json")
        seed = k + 1
        con = Console(addr)
        if con.send([f"upload {toml}", f"plan emsdbo {seed} {evals} 30", f"save {a_json}"]) is None:
            return {"status": "refused", "why": con.close().strip().splitlines()[-1:]}
        a = json.load(open(a_json))
        if not a["feasible"]:
            return {"status": "infeasible"}
        res = {"status": "feasible"}
        bw = os.path.join(work, "board")
        os.makedirs(bw, exist_ok=True)
        res["plan"] = check_plan(dem, sc, a_json, bw)
        res["plan"]["response"] = least_response_time(dem, sc, a) - T_MIN
        # The console saves the board's scenario beside the record, so its
        # plan exports in the terrain frame too (the export reloads the grid).
        tw = os.path.join(work, "board-terrain")
        os.makedirs(tw, exist_ok=True)
        res["terrain"] = check_plan(dem, sc, a_json, tw, export=("wpl", "terrain", None))
        path = a["path"]
        # World to latitude/longitude from the record's georeferencing, once
        # it is seen to put the plan's start where this script put it.
        to_ll = world_to_lonlat(a.get("georef"))
        if to_ll is None:
            return res | {"replan": "skipped (no georeferencing)"}
        lo0, la0 = to_ll(path[0]["x"], path[0]["y"])
        slo, sla = dem.from_dem.transform(*sc["start"]) if not dem.geographic else sc["start"]
        if GEOD.inv(lo0, la0, slo, sla)[2] > TOL:
            return res | {"replan": "error", "error": "the record's georeferencing misplaces the start"}
        e = inflight(rng, dem, sc, a, to_ll)
        if "skipped" in e:
            return res | {"replan": e["skipped"]}
        i, x, y, z, heading, zx, zy, radius = (e[k] for k in ("leg", "x", "y", "z", "heading", "zx",
                                                               "zy", "radius"))
        lo, la, p1 = e["lon"], e["lat"], path[i + 1]
        zlo, zla = to_ll(zx, zy)
        zdx, zdy = dem.from_lonlat(zlo, zla)
        z0 = float(dem.bilinear(np.array([zdx]), np.array([zdy]))[0])
        height = 50_000.0
        azimuth = GEOD.inv(lo, la, *to_ll(p1["x"], p1["y"]))[0]
        b_json = os.path.join(work, "replan.json")
        if con.send([f"threat {zx!r} {zy!r} {radius!r} {height!r}",
                     f"replan {x!r} {y!r} {z!r} {heading!r} {i} emsdbo {seed} {evals} 30",
                     f"save {b_json}"]) is None:
            return res | {"replan": "refused", "why": con.close().strip().splitlines()[-1:]}
        con.close()
        b = json.load(open(b_json))
        if not b["feasible"]:
            return res | {"replan": "infeasible"}
        rw = os.path.join(work, "replan")
        os.makedirs(rw, exist_ok=True)
        flight = {"home": (sla, slo), "at": (la, lo), "azimuth": azimuth,
                  "zones": [(zdx, zdy, z0, radius, height, 4.0)]}
        checked = check_plan(dem, sc, b_json, rw, flight)
        checked["response"] = least_response_time(dem, sc, b, heading, flight["zones"]) - T_MIN
        return res | {"replan": "feasible", "checked": checked}
    finally:
        server.kill()
        server.wait()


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


# One scenario in REPLAN_EVERY is also planned by `scarab serve` (the board's
# request handling, f32 on packed terrain) and replanned in flight; those k
# with k % 4 == HEADING_AT also from a random heading (`scarab plan --heading`).
REPLAN_EVERY = 2
HEADING_AT = 3
PLACE_K0 = 100_000
BOARD_EVALS = 6000


def worst(rows, key, empty=math.nan):
    """The least `key` over the result dicts that have it (`empty` if none)."""
    return min((r[key] for r in rows if key in r), default=empty)


def fixed_wing_summary(what, rows):
    """Prints what `fixed_wing_check` found over `rows` (results that have a
    "fixed_wing" entry) and returns the breaches, as (row, label) pairs."""
    fws = [r["fixed_wing"] for r in rows if "fixed_wing" in r]
    fw_out = [m for m in fws if "refused" not in m]
    bad = [(r, "fixed-wing turns") for r in rows if "fixed_wing" in r and "refused" not in r["fixed_wing"]
           and fw_breached(r["fixed_wing"])]
    print(f"fixed-wing exports of the {what} (WPL, turns flown as ArduPlane's L1 starts them, up to {FW_TURN:.0f} m "
          f"before a square corner, {FW_STEPS} turns a corner): {len(fw_out)} exported, {len(fws) - len(fw_out)} "
          f"refused by name; turns' worst margins above z_min {worst(fw_out, 'fw_low'):.2f} m, below z_max "
          f"{worst(fw_out, 'fw_high'):.2f} m, outside zones {worst(fw_out, 'fw_zone', math.inf):.2f} m; "
          f"{sum(m.get('early', 0) for m in fw_out)} turns start before a leg's middle")
    refused = [m for m in fws if "refused" in m]
    needed = sum(1 for m in refused if fw_breached(m["forced"]))
    zone = sum(1 for m in refused if "into zone" in m["refused"])
    leg = sum(1 for m in refused if "half of its" in m["refused"])
    back = sum(1 for m in refused if "doubles back" in m["refused"])
    ground = sum(1 for m in refused if "over the ground" in m["refused"] or "unknown ground" in m["refused"])
    tight = sum(1 for m in refused if "tighter than" in m["refused"])
    print(f"  refused: {zone} for a turn that may cut into a zone, {leg} for one starting before a leg's "
          f"middle, {back} for one doubling back, {ground} for one leaving the band over the grid, {tight} for "
          f"one tighter than the cruise speed allows at 45 degrees of bank; flown anyway (--force), {needed} of the {len(refused)} break the band, a zone or the model "
          f"here (the export tests the whole region a turn may sweep, this check {FW_STEPS} arcs)")
    return bad


def breached(m):
    """Whether a check_plan result breaks the promise FEASIBLE makes."""
    return ("error" in m or m["unknown"] > 0 or m["low"] < -TOL or m["high"] < -TOL
            or m["zone"] < -TOL or m["turn"] < -TURN_TOL or m.get("climb", 0.0) < -TURN_TOL
            or not m.get("response", 0.0) >= -RESPONSE_TOL
            or min(m.get("corner_low", 0.0), m.get("corner_high", 0.0), m.get("corner_zone", 0.0)) < -TOL)


def scenario(seed, k, dems, tries=20, sources=None):
    """Scenario `k` of `seed`, the draw every script shares (this check,
    scripts/generated.py, scripts/replan-generated.py): `(source, scenario,
    rng)`, the scenario None when `tries` draws found none, and the generator
    left where the draws ended (the in-flight events draw on from there).
    `dems` maps a source's name to its `Dem`; `sources` are the rows drawn
    from in turn (SOURCES by default)."""
    sources = sources or SOURCES
    rng = random.Random(seed * 1_000_003 + k)
    src = sources[k % len(sources)]
    for _ in range(tries):
        sc = draw(rng, k, dems[src[0]], src)
        if sc:
            return src, sc, rng
    return src, None, rng


# Zones drawn as areas (GeoJSON polygons, `zones = "..."`), one scenario in
# three: Scarab takes each as the circle that holds it, and this check flies
# the plan against the polygon itself, a wall from below the ground to its
# height above the ground at the centre of the circle that holds it
# (shapely's, GEOS's minimum bounding circle, not Scarab's).
AREAS_EVERY = 3
AREAS_DIR = tempfile.mkdtemp(prefix="scarab-areas-")


def add_areas(sc, k, seed, dem):
    """Adds one or two polygon zones to `sc` (its TOML gets a `zones` line,
    `sc["areas"]` the polygons with their tops AMSL, `local_area`) from
    a generator of their own, so the other draws stay as they were."""
    sc["areas"] = []
    if k % AREAS_EVERY != 2:
        return sc
    rng = random.Random(f"areas-{seed}-{k}")
    x0, x1, y0, y1 = dem.valid_extent()
    side = sc["side"]
    z_min, z_max = sc["band"]
    feats = []
    for _ in range(rng.randint(1, 2)):
        for _ in range(20):
            cx = rng.uniform(*sorted((sc["start"][0], sc["goal"][0])))
            cy = rng.uniform(*sorted((sc["start"][1], sc["goal"][1])))
            n = rng.randint(5, 10)
            rmax = rng.uniform(0.03, 0.1) * side
            angles = sorted(rng.uniform(0, 2 * math.pi) for _ in range(n))
            ring = []
            for a in angles:
                r = rng.uniform(0.4, 1.0) * rmax
                dx, dy = r * math.cos(a), r * math.sin(a)
                if dem.geographic:
                    dx, dy = metres_to_deg(cy, dx, dy)
                ring.append((cx + dx, cy + dy))
            poly = Polygon(ring)
            if not poly.is_valid or poly.area <= 0:
                continue
            circle = shapely.minimum_bounding_circle(poly)
            c = circle.centroid
            g = dem.bilinear(np.array([c.x]), np.array([c.y]))[0]
            # Off the ends: the start and goal must stay well clear of it.
            reach = circle.exterior.distance(c) * 1.5
            if not np.isfinite(g) or any(
                    math.hypot(p[0] - c.x, p[1] - c.y) < reach for p in (sc["start"], sc["goal"])):
                continue
            height = rng.uniform(0.5, 2.0) * z_max
            sc["areas"].append(local_area(dem, poly, float(g) + height))
            coords = [[(x - 360.0 if x >= 180.0 else x), y] for x, y in ring] if dem.geographic \
                else [[x, y] for x, y in ring]
            coords.append(coords[0])
            feats.append({"type": "Feature", "properties": {"name": f"area {len(feats) + 1}", "height": height},
                          "geometry": {"type": "Polygon", "coordinates": [coords]}})
            break
    corridor = add_corridor(sc, seed, k, dem)
    if corridor:
        feats.append(corridor)
        sc["corridor"] = True
    if not feats:
        return sc
    path = os.path.join(AREAS_DIR, f"areas-{seed}-{k}.geojson")
    with open(path, "w") as fh:
        json.dump({"type": "FeatureCollection", "features": feats}, fh)
    sc["toml"] = re.sub(r"^(waypoints = .*)$", lambda m: f'{m.group(1)}\nzones = "{path}"',
                        sc["toml"], count=1, flags=re.M)
    return sc


def add_corridor(sc, seed, k, dem):
    """For half the scenarios with areas, a corridor (a power line's: a bent
    strip 0.3-0.7 of the side long and 0.5-2 % of it wide) across the
    straight line from start to goal, from a generator of its own: the
    feature for the file, its polygon added to `sc["areas"]`; None when
    not drawn. Its top is its height above the ground at the centre of
    the circle that holds it, found in a local metric frame (a geographic
    DEM's degrees are not square)."""
    rng = random.Random(f"corridor-{seed}-{k}")
    if rng.random() >= 0.5:
        return None
    side = sc["side"]
    (sx, sy), (gx, gy) = sc["start"], sc["goal"]
    for _ in range(20):
        f = rng.uniform(0.35, 0.65)
        cx, cy = sx + (gx - sx) * f, sy + (gy - sy) * f
        lat = cy if dem.geographic else 0.0
        # Metres east and north per DEM unit round the centre.
        if dem.geographic:
            ex, ny = metres_to_deg(lat, 1.0, 1.0)
            ex, ny = 1.0 / ex, 1.0 / ny
        else:
            ex = ny = 1.0
        ux, uy = (gx - sx) * ex, (gy - sy) * ny
        across = math.atan2(uy, ux) + math.pi / 2 + rng.uniform(-0.5, 0.5)
        length, width = rng.uniform(0.3, 0.7) * side, max(3.0, rng.uniform(0.005, 0.02) * side)
        bend = rng.uniform(-0.5, 0.5)
        a0 = -length / 2
        line = [(a0 * math.cos(across), a0 * math.sin(across)), (0.0, 0.0),
                (length / 2 * math.cos(across + bend), length / 2 * math.sin(across + bend))]
        strip = LineString(line).buffer(width / 2, cap_style="flat", join_style="mitre")
        if strip.geom_type != "Polygon":
            continue
        ring = [(cx + x / ex, cy + y / ny) for x, y in strip.exterior.coords[:-1]]
        poly = Polygon(ring)
        ends_m = [Point((px - cx) * ex, (py - cy) * ny) for px, py in (sc["start"], sc["goal"])]
        if not poly.is_valid or min(strip.distance(e) for e in ends_m) < 0.15 * side:
            continue
        mbc = shapely.minimum_bounding_circle(strip).centroid
        mx, my = cx + mbc.x / ex, cy + mbc.y / ny
        g = dem.bilinear(np.array([mx]), np.array([my]))[0]
        if not np.isfinite(g):
            continue
        height = rng.uniform(0.5, 2.0) * sc["band"][1]
        sc["areas"].append(local_area(dem, poly, float(g) + height))
        coords = [[(x - 360.0 if x >= 180.0 else x), y] for x, y in ring] if dem.geographic \
            else [[x, y] for x, y in ring]
        coords.append(coords[0])
        return {"type": "Feature", "properties": {"name": "corridor", "height": height},
                "geometry": {"type": "Polygon", "coordinates": [coords]}}
    return None


def local_area(dem, poly, top):
    """An area zone as the checks use it: its polygon in a local azimuthal
    equidistant frame round it (pyproj), that frame, and its top AMSL;
    made once per area, since a transformer costs a PROJ set-up."""
    c = poly.centroid
    clon, clat = (c.x, c.y) if dem.geographic else dem.from_dem.transform(c.x, c.y)
    local = pyproj.Transformer.from_crs(
        "EPSG:4326", f"+proj=aeqd +lat_0={clat} +lon_0={clon} +datum=WGS84", always_xy=True)
    ring = list(poly.exterior.coords)
    if dem.geographic:
        vlon = [x - 360.0 * round((x - clon) / 360.0) for x, _ in ring]
        vx, vy = local.transform(vlon, [y for _, y in ring])
    else:
        vlon, vlat = dem.from_dem.transform(*zip(*ring))
        vx, vy = local.transform(vlon, vlat)
    return {"polygon": Polygon(zip(vx, vy)), "local": local, "top": top}


def area_margin(dem, areas, xs, ys, lats, lons, alts):
    """Smallest horizontal distance outside any area (`local_area`) at the
    samples under its top (negative inside), metres; +inf without areas."""
    worst = math.inf
    for a in areas:
        low = alts <= a["top"]
        if not low.any():
            continue
        sx, sy = a["local"].transform(lons[low], lats[low])
        pts = shapely.points(np.asarray(sx), np.asarray(sy))
        d = shapely.distance(a["polygon"].exterior, pts)
        d = np.where(shapely.contains(a["polygon"], pts), -d, d)
        worst = min(worst, float(d.min()))
    return worst


# Zones given with a `height` are walls: from the ground up to that height
# above the ground at the axis, however the ground falls away under the
# disc (docs/MODEL.md). Drawn on cones (a summit with a zone on it, start
# and goal on the flanks either side: the way round the flank inside the disc
# was open under eq. 1's solid standing on the summit) and on the real DEMs'
# hilltops near the way; flown against the disc up to its top.
WALLS_K0 = 40000


def cone_dem(path, rng):
    """A cone on UTM 33 N (10 m cells, 2.4 km): summit and slope drawn."""
    summit, slope = rng.uniform(300, 800), rng.uniform(0.25, 0.7)
    n = 240
    x = (np.arange(n) * 10.0 + 5.0) - 1200.0
    xx, yy = np.meshgrid(x, x[::-1])
    h = np.maximum(100.0, summit - slope * np.hypot(xx, yy)).astype(np.float32)
    prof = {"driver": "GTiff", "height": n, "width": n, "count": 1, "dtype": "float32", "crs": "EPSG:32633",
            "transform": rasterio.transform.from_origin(500000.0, 5002400.0, 10.0, 10.0)}
    with rasterio.open(path, "w", **prof) as d:
        d.write(h, 1)
    return summit


def wall_area(dem, zx, zy, radius, top):
    """The disc of a wall zone as `area_margin` flies it: a circle of
    `radius` ground metres in a local azimuthal equidistant frame."""
    lon, lat = (zx, zy) if dem.geographic else dem.from_dem.transform(zx, zy)
    local = pyproj.Transformer.from_crs(
        "EPSG:4326", f"+proj=aeqd +lat_0={lat} +lon_0={lon} +datum=WGS84", always_xy=True)
    return {"polygon": Point(0.0, 0.0).buffer(radius, 256), "local": local, "top": top}


def walls_one(k, seed, evals, work_root):
    rng = random.Random(f"walls-{seed}-{k}")
    work = os.path.join(work_root, f"w{k:05}")
    os.makedirs(work, exist_ok=True)
    if k % 2 == 0:
        path = os.path.join(work, "cone.tif")
        cone_dem(path, rng)
        dem = Dem(path)
        radius, height = rng.uniform(150, 400), rng.uniform(40, 150)
        b = rng.uniform(0, 2 * math.pi)
        d = rng.uniform(800, 1100)
        cx, cy = 501200.0, 5001200.0
        z_min, z_max = 10.0, rng.uniform(50, 120)
        ends = [(cx - d * math.cos(b), cy - d * math.sin(b)), (cx + d * math.cos(b), cy + d * math.sin(b))]
        lines = [f'name = "cone-{k}"', f'dem = "{path}"', "waypoints = 8"]
        pos = lambda p: [f"e = {p[0]!r}", f"n = {p[1]!r}"]
        zx, zy = cx, cy
        sc = {"zones": [], "band": (z_min, z_max), "turn_max": 60.0, "climb_max": 45.0, "start": ends[0],
              "goal": ends[1], "source": "cone"}
        src = "cone"
    else:
        src, sc, _ = scenario(seed, k, DEM_CACHE, sources=SOURCES[:3])
        if not sc:
            return {"k": k, "source": "walls", "status": "no-draw"}
        dem = DEM_CACHE[src[0]]
        src = src[0]
        # The highest ground on the straight line's middle third: a zone on it.
        (sx, sy), (gx, gy) = sc["start"], sc["goal"]
        t = np.linspace(0.33, 0.67, 40)
        xs, ys = sx + (gx - sx) * t, sy + (gy - sy) * t
        g = dem.bilinear(xs, ys)
        if not np.isfinite(g).all():
            return {"k": k, "source": src, "status": "no-draw"}
        i = int(np.argmax(g))
        zx, zy = float(xs[i]), float(ys[i])
        side = sc["side"]
        radius = rng.uniform(0.05, 0.15) * side
        z_min, z_max = sc["band"]
        height = rng.uniform(0.3, 1.0) * z_max
        lines = sc["toml"].split("\n")
        pos = (lambda p: [f"lat = {p[1]!r}", f"lon = {(p[0] - 360.0 if p[0] >= 180.0 else p[0])!r}"]) \
            if dem.geographic else (lambda p: [f"e = {p[0]!r}", f"n = {p[1]!r}"])
    ground = float(dem.bilinear(np.array([zx]), np.array([zy]))[0])
    top = ground + height
    zlon, zlat = (zx, zy) if dem.geographic else dem.from_dem.transform(zx, zy)
    for p in (sc["start"], sc["goal"]):
        plon, plat = (p[0], p[1]) if dem.geographic else dem.from_dem.transform(*p)
        if GEOD.inv(zlon, zlat, plon, plat)[2] < radius * 1.3 + 50:
            return {"k": k, "source": src, "status": "no-draw"}
    if src == "cone":
        lines += ["[start]", *pos(sc["start"]), "agl = 30", "[goal]", *pos(sc["goal"]), "agl = 30"]
        tail = ["[limits]", f"z_min = {z_min}", f"z_max = {z_max!r}", "leg_min = 20", "turn_max_deg = 60"]
    else:
        # The draw's own [limits] stay last; the wall goes before them.
        cut = next(i for i, ln in enumerate(lines) if ln.strip() == "[limits]")
        lines, tail = lines[:cut], lines[cut:]
    lines += ["[[threats]]", *pos((zx, zy)), f"radius = {radius!r}", f"height = {height!r}"] + tail
    sc = dict(sc, toml="\n".join(lines) + "\n", areas=[wall_area(dem, zx, zy, radius, top)])
    toml = os.path.join(work, "scenario.toml")
    open(toml, "w").write(sc["toml"])
    p = run([SCARAB, "plan", "--scenario", toml, "--seed", str(k + 1), "--evals", str(evals),
             "--json", "--out", work])
    if p.returncode not in (0, 3):
        return {"k": k, "source": src, "status": "refused", "why": p.stderr.strip().splitlines()[-1:]}
    rec = json.loads(p.stdout.strip().splitlines()[-1])
    res = {"k": k, "source": src, "status": "feasible" if rec["feasible"] else "infeasible",
           "drop": ground - float(np.nanmin(dem.bilinear(
               zx + radius * np.cos(np.linspace(0, 2 * math.pi, 64)) / (1.0 if not dem.geographic else 111320.0 * math.cos(math.radians(zy))),
               zy + radius * np.sin(np.linspace(0, 2 * math.pi, 64)) / (1.0 if not dem.geographic else 110540.0))))}
    if rec["feasible"]:
        res.update(check_plan(dem, sc, os.path.join(work, "plan.json"), work))
        res["response"] = 0.0
    return res


def one(k, seed, evals, work_root, sources=None):
    src, sc, rng = scenario(seed, k, DEM_CACHE, sources=sources)
    dem = DEM_CACHE[src[0]]
    if not sc:
        return {"k": k, "source": src[0], "status": "no-draw"}
    sc = add_areas(sc, k, seed, dem)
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
           "free": straight_free(dem, sc), "areas": len(sc["areas"]), "corridor": sc.get("corridor", False)}
    if rec["feasible"]:
        res.update(check_plan(dem, sc, os.path.join(work, "plan.json"), work))
        res["response"] = least_response_time(dem, sc, rec) - T_MIN
        s, g = rec["path"][0], rec["path"][-1]
        straight = math.dist((s["x"], s["y"], s["z_abs"]), (g["x"], g["y"], g["z_abs"]))
        res["ratio"] = rec["length"] / straight
        res["fixed_wing"] = fixed_wing_check(dem, sc, os.path.join(work, "plan.json"), work)
    if k % REPLAN_EVERY == 0:
        res["board"] = replan_event(k, rng, dem, sc, toml, work, BOARD_EVALS)
    if k % 4 == HEADING_AT:
        res["heading"] = heading_plan(k, seed, evals, dem, sc, toml, work)
    res["variant"] = variant_plan(k, seed, dem, sc, toml, work)
    return res


VARIANT_EVALS = 6000


def variant_plan(k, seed, dem, sc, toml, work):
    """The scenario planned again with another algorithm, encoding, cost
    model and population than the defaults, and exported in another format,
    altitude mode and leg split (its own generator, so the other draws stay
    as they were): FEASIBLE must mean the same whatever found the plan and
    however it is written. When FEASIBLE its mission is checked as flown."""
    r = random.Random(seed * 104_729 + k)
    v = {"algo": r.choice(["emsdbo", "dbo", "sdbo", "pso", "gwo", "woa", "de", "emsdbo-refined"]),
         "encoding": r.choice(["spherical", "cartesian", "spherical-spso"]),
         "cost": r.choice(["paper", "weighted", "paper-normalization"]),
         "pop": r.choice([None, None, 4, 7, 13, 50]),
         "export": (r.choice(["wpl", "qgc-plan"]), r.choice(["relative", "amsl", "terrain"]),
                    r.choice([None, 40.0, 1000.0]))}
    vw = os.path.join(work, "variant")
    os.makedirs(vw, exist_ok=True)
    cmd = [SCARAB, "plan", "--scenario", toml, "--seed", str(k + 1), "--evals", str(VARIANT_EVALS),
           "--algo", v["algo"], "--encoding", v["encoding"], "--cost", v["cost"], "--json", "--out", vw]
    p = run(cmd + (["--pop", str(v["pop"])] if v["pop"] else []))
    if p.returncode not in (0, 3):
        return v | {"status": "refused", "why": p.stderr.strip().splitlines()[-1:]}
    rec = json.loads(p.stdout.strip().splitlines()[-1])
    if not rec["feasible"]:
        return v | {"status": "infeasible"}
    checked = check_plan(dem, sc, os.path.join(vw, "plan.json"), vw, export=v["export"])
    checked["response"] = least_response_time(dem, sc, rec) - T_MIN
    return v | {"status": "feasible", "checked": checked}


# Scenarios with odd but valid limits and dynamics are numbered from here.
ODD_K0 = 200_000


def odd_limits(rng, sc):
    """`sc` with limits and dynamics far from the defaults, all within
    docs/MODEL.md's ranges: heights from 0 to 400 m above ground, bands 6 m
    to 3 km wide, turn limits 3-180 degrees, climb limits 1-89, legs of any
    length or up to 5 % of the side, speeds 0.5-300 m/s, both thresholds,
    t_min 0-60 s, influence 0-20 km, 1-16 waypoints, start and goal on z_min."""
    side = sc["side"]
    z_min = rng.choice([rng.uniform(0, 3), rng.uniform(3, 50), rng.uniform(100, 400)])
    z_max = z_min + rng.choice([rng.uniform(6, 25), rng.uniform(25, 300), rng.uniform(500, 3000)])
    turn = rng.choice([rng.uniform(3, 20), rng.uniform(20, 120), rng.uniform(120, 180), 180.0])
    climb = rng.choice([rng.uniform(1, 8), rng.uniform(8, 60), rng.uniform(60, 89), 89.0])
    leg_min = rng.choice([0.0, rng.uniform(0, 3), rng.uniform(0, 0.05 * side)])
    d = {"v_cruise": rng.uniform(0.5, 300), "v_manoeuvre": rng.uniform(0.5, 300),
         "v_hard": rng.uniform(0.5, 300), "turn_threshold_deg": rng.uniform(1, 180),
         "climb_threshold_deg": rng.uniform(1, 89),
         "t_min": rng.choice([0.0, rng.uniform(0, 5), rng.uniform(5, 60)]),
         "influence": rng.choice([0.0, rng.uniform(0, 200), rng.uniform(200, 20000)])}
    t = re.sub(r"\[limits\].*", "", sc["toml"], flags=re.S)
    for _ in range(2):
        a = rng.choice([z_min, z_min + 0.01, rng.uniform(z_min, min(z_max, z_min + 50))])
        t = re.sub(r"^agl = .*$", f"agl_ = {a!r}", t, count=1, flags=re.M)
    t = t.replace("agl_ = ", "agl = ")
    t = re.sub(r"^waypoints = .*$", f"waypoints = {rng.choice([1, 2, 3, rng.randint(4, 16), 16])}", t,
               flags=re.M)
    t += (f"[limits]\nz_min = {z_min!r}\nz_max = {z_max!r}\nturn_max_deg = {turn!r}\n"
          f"climb_max_deg = {climb!r}\nleg_min = {leg_min!r}\n[dynamics]\n"
          + "".join(f"{k} = {v!r}\n" for k, v in d.items()))
    return dict(sc, toml=t, band=(z_min, z_max), turn_max=turn, climb_max=climb, dynamics=d)


def odd_one(k, seed, evals, work_root):
    """Scenario `k` of the draw with `odd_limits` (its own generator), planned
    by a drawn algorithm and exported in a drawn format; when FEASIBLE it is
    checked as flown, the response times with the scenario's own dynamics."""
    src, sc, _ = scenario(seed, k, DEM_CACHE)
    if not sc:
        return {"k": k, "source": src[0], "status": "no-draw"}
    dem = DEM_CACHE[src[0]]
    r = random.Random(seed * 31_337 + k)
    sc = odd_limits(r, sc)
    algo = r.choice([None, None, "dbo", "emsdbo", "pso", "de"])
    export = (r.choice(["wpl", "qgc-plan"]), r.choice(["relative", "amsl", "terrain"]), r.choice([None, 5.0, 40.0]))
    work = os.path.join(work_root, f"odd{k}")
    os.makedirs(work, exist_ok=True)
    toml = os.path.join(work, "scenario.toml")
    with open(toml, "w") as fh:
        fh.write(sc["toml"])
    cmd = [SCARAB, "plan", "--scenario", toml, "--seed", str(k + 1), "--evals", str(evals), "--json",
           "--out", work]
    p = run(cmd + (["--algo", algo] if algo else []))
    if p.returncode not in (0, 3):
        return {"k": k, "source": src[0], "status": "refused", "why": p.stderr.strip().splitlines()[-1:]}
    rec = json.loads(p.stdout.strip().splitlines()[-1])
    if not rec["feasible"]:
        return {"k": k, "source": src[0], "status": "infeasible"}
    m = check_plan(dem, sc, os.path.join(work, "plan.json"), work, export=export)
    m["response"] = least_response_time(dem, sc, rec) - sc["dynamics"]["t_min"]
    fw = fixed_wing_check(dem, sc, os.path.join(work, "plan.json"), work)
    return {"k": k, "source": src[0], "status": "feasible", "algo": algo, "export": export, "checked": m,
            "fixed_wing": fw}


def heading_plan(k, seed, evals, dem, sc, toml, work):
    """The scenario planned by `scarab plan --heading H`, already flying at
    the start, H drawn over the whole circle (its own generator, so the other
    draws stay as they were). When FEASIBLE its mission is checked as flown,
    the first leg's turn measured from H's geodesic azimuth."""
    h = random.Random(seed * 7919 + k).uniform(0.0, 360.0)
    hw = os.path.join(work, "heading")
    os.makedirs(hw, exist_ok=True)
    p = run([SCARAB, "plan", "--scenario", toml, "--seed", str(k + 1), "--evals", str(evals),
             "--heading", repr(h), "--json", "--out", hw])
    if p.returncode not in (0, 3):
        return {"status": "refused", "heading": h, "why": p.stderr.strip().splitlines()[-1:]}
    rec = json.loads(p.stdout.strip().splitlines()[-1])
    if not rec["feasible"]:
        return {"status": "infeasible", "heading": h}
    to_ll = world_to_lonlat(rec.get("georef"))
    s = rec["path"][0]
    slo, sla = dem.from_dem.transform(*sc["start"]) if not dem.geographic else sc["start"]
    if to_ll is None or GEOD.inv(*to_ll(s["x"], s["y"]), slo, sla)[2] > TOL:
        return {"status": "feasible", "heading": h,
                "checked": {"error": "the record's georeferencing misplaces the start"}}
    ahead = to_ll(s["x"] + 100.0 * math.cos(math.radians(h)), s["y"] + 100.0 * math.sin(math.radians(h)))
    azimuth = GEOD.inv(slo, sla, *ahead)[0]
    flight = {"home": (sla, slo), "at": (sla, slo), "azimuth": azimuth, "zones": []}
    checked = check_plan(dem, sc, os.path.join(hw, "plan.json"), hw, flight)
    checked["response"] = least_response_time(dem, sc, rec, h) - T_MIN
    return {"status": "feasible", "heading": h, "checked": checked}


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
    global SCARAB, DEM_CACHE, T_MIN
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenarios", type=int, default=500)
    ap.add_argument("--seed", type=int, default=9)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--evals", type=int, default=12000)
    ap.add_argument("--scarab", default=os.path.join(ROOT, "target", "release", "scarab"))
    ap.add_argument("--work", default=None)
    ap.add_argument("--response-t-min", type=float, default=T_MIN,
                    help="the least response time the recomputation asks for (the scenarios plan with 2 s; "
                         "a larger one shows the check can fail)")
    ap.add_argument("--odd", type=int, default=100,
                    help="scenarios with odd but valid limits and dynamics (odd_limits), drawn after the places")
    ap.add_argument("--walls", type=int, default=40,
                    help="scenarios with a zone given a height on a slope (a cone's summit, a real hilltop): "
                         "flown against the disc from the ground up to its top (walls_one)")
    ap.add_argument("--places", type=int, default=120,
                    help="scenarios over PLACES (across the antimeridian, at 70 N, below sea level, "
                         "ETRS89 UTM, NAD83, across the equator), drawn after the others")
    a = ap.parse_args()
    SCARAB = a.scarab
    T_MIN = a.response_t_min
    DEM_CACHE = {s[0]: Dem(s[1], s[2]) for s in SOURCES}
    work = a.work or tempfile.mkdtemp(prefix="scarab-safety-")
    places = build_places(os.path.join(work, "places"))
    DEM_CACHE |= {s[0]: Dem(s[1], s[2]) for s in places}
    # Place scenarios are numbered on from PLACE_K0, so the others draw as before.
    jobs = [(k, None) for k in range(a.scenarios)] + [(PLACE_K0 + j, places) for j in range(a.places)]
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        results = list(ex.map(lambda kj: one(kj[0], a.seed, a.evals, work, kj[1]), jobs))
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        odd = list(ex.map(lambda k: odd_one(k, a.seed, VARIANT_EVALS, work), range(ODD_K0, ODD_K0 + a.odd)))
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        walls = list(ex.map(lambda k: walls_one(k, a.seed, a.evals, work), range(WALLS_K0, WALLS_K0 + a.walls)))
    feas = [r for r in results if r["status"] == "feasible"]
    breaches = [r for r in feas if breached(r)]
    print(f"scenarios {len(results)} ({a.scenarios} over the DEMs, {a.places} over places made from "
          f"them; seed {a.seed}, {a.evals} evaluations each, work dir {work}, removed at the end unless something failed)")
    for name in [s[0] for s in SOURCES + places]:
        rs = [r for r in results if r["source"] == name]
        f = [r for r in rs if r["status"] == "feasible"]
        st = {s: sum(1 for r in rs if r["status"] == s) for s in ("feasible", "infeasible", "refused", "no-draw")}
        low = worst(f, "low")
        high = worst(f, "high")
        zone = worst(f, "zone", math.inf)
        print(f"  {name:16} {len(rs):4} drawn: {st['feasible']} FEASIBLE, {st['infeasible']} infeasible, "
              f"{st['refused']} refused; worst margins: above z_min {low:.2f} m, below z_max {high:.2f} m, "
              f"outside zones {zone:.2f} m")
    samples = sum(r.get("samples", 0) for r in feas)
    turn = worst(feas, "turn")
    resp = worst(feas, "response")
    print(f"response times, recomputed at every leg's start from the zones (geodesic): worst margin "
          f"over t_min {resp:.3f} s over every FEASIBLE host plan (board, replan, heading and variant "
          f"plans below)")
    climb = worst(feas, "climb")
    print(f"climbs: worst margin under climb_max {climb:.2f} deg over every FEASIBLE host plan "
          f"(geodesic horizontal distances, the exported altitudes)")
    print(f"turns: worst margin under turn_max {turn:.2f} deg over every FEASIBLE plan "
          f"({sum(1 for r in results if r['k'] % 4 == 1)} of the scenarios allow stacked waypoints)")
    cz = worst(feas, "corner_zone", math.inf)
    cl = worst(feas, "corner_low")
    ch = worst(feas, "corner_high")
    print(f"corners flown as ArduCopter's S-curves do, within WPNAV_RADIUS {WP_RADIUS} m of each "
          f"waypoint (arcs tangent to both legs): worst margins above z_min {cl:.2f} m, below z_max "
          f"{ch:.2f} m, outside zones {cz:.2f} m over every FEASIBLE host plan")
    fw_bad = fixed_wing_summary("FEASIBLE host plans", feas)
    afeas = [r for r in feas if math.isfinite(r.get("area", math.inf))]
    print(f"zones given as areas (GeoJSON polygons, one scenario in {AREAS_EVERY}; flown against the polygon "
          f"up to its height, not Scarab's circle): {sum(1 for r in results if r.get('areas'))} scenarios, "
          f"{len(afeas)} FEASIBLE host plans under an area's top; worst margin outside the polygons "
          f"{worst(afeas, 'area', math.inf):.2f} m")
    cfeas = [r for r in afeas if r.get("corridor")]
    print(f"  of which with a corridor across the way (a bent strip 0.3-0.7 of the side long, 0.5-2 % wide): "
          f"{sum(1 for r in results if r.get('corridor'))} scenarios, {len(cfeas)} FEASIBLE host plans, "
          f"worst margin outside the polygons {worst(cfeas, 'area', math.inf):.2f} m")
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
    boards = [r["board"] for r in results if "board" in r]
    bfeas = [b for b in boards if b["status"] == "feasible"]
    rp = {}
    for b in bfeas:
        rp[b.get("replan", "?")] = rp.get(b.get("replan", "?"), 0) + 1
    rfeas = [b["checked"] for b in bfeas if b.get("replan") == "feasible"]
    board_breaches = [(b, "board plan") for b in bfeas if breached(b["plan"])] + fw_bad
    board_breaches += [(b, "board plan, terrain frame") for b in bfeas if breached(b["terrain"])]
    board_breaches += [(b, "replan") for b in bfeas if b.get("replan") == "feasible" and breached(b["checked"])]
    board_breaches += [(b, "replan") for b in bfeas if b.get("replan") == "error"]
    print(f"board plans (scarab serve, EMSDBO pop 30, {BOARD_EVALS} evaluations) on {len(boards)} scenarios: "
          f"{len(bfeas)} FEASIBLE, {sum(1 for b in boards if b['status'] == 'infeasible')} infeasible, "
          f"{sum(1 for b in boards if b['status'] == 'refused')} refused; worst margin over t_min "
          f"{min((b['plan'].get('response', math.nan) for b in bfeas), default=math.nan):.3f} s")
    tfeas = [b["terrain"] for b in bfeas if "error" not in b["terrain"]]
    print(f"  the same plans saved at the console and exported in the terrain frame (the export reloads the "
          f"scenario saved beside the record): {len(tfeas)} of {len(bfeas)} flown above the source DEM; worst "
          f"margins above z_min {min((m['low'] for m in tfeas), default=math.nan):.2f} m, below z_max "
          f"{min((m['high'] for m in tfeas), default=math.nan):.2f} m, outside zones "
          f"{min((m['zone'] for m in tfeas), default=math.nan):.2f} m")
    for b in [b for b in bfeas if "error" in b["terrain"]][:3]:
        print(f"  terrain frame: {b['terrain']['error'][:200]}")
    print("  replans in flight (a zone across the rest of the plan, from a random point of it, warm): "
          + ", ".join(f"{n} {w}" for w, n in sorted(rp.items())))
    for b in [b for b in bfeas if b.get("replan") == "refused"][:5]:
        print(f"  replan refused: {(b.get('why') or ['?'])[0][:200]}")
    if rfeas:
        print(f"  FEASIBLE replans checked {len(rfeas)}: worst margins above z_min "
              f"{min(m['low'] for m in rfeas):.2f} m, below z_max {min(m['high'] for m in rfeas):.2f} m, "
              f"outside zones {min(m['zone'] for m in rfeas):.2f} m, under turn_max from the heading flown "
              f"{min(m['turn'] for m in rfeas):.2f} deg, over t_min (the added zone too) "
              f"{min(m.get('response', math.nan) for m in rfeas):.3f} s")
    heads = [r["heading"] for r in results if "heading" in r]
    hfeas = [h["checked"] for h in heads if h["status"] == "feasible"]
    board_breaches += [(h, "plan from a heading") for h in heads
                       if h["status"] == "feasible" and breached(h["checked"])]
    print(f"plans from a random heading (scarab plan --heading, already flying at the start) on "
          f"{len(heads)} scenarios: {len(hfeas)} FEASIBLE, "
          f"{sum(1 for h in heads if h['status'] == 'infeasible')} infeasible, "
          f"{sum(1 for h in heads if h['status'] == 'refused')} refused")
    if hfeas:
        print(f"  FEASIBLE ones checked {len(hfeas)}: worst margins above z_min "
              f"{min(m.get('low', float('nan')) for m in hfeas):.2f} m, below z_max "
              f"{min(m.get('high', float('nan')) for m in hfeas):.2f} m, outside zones "
              f"{min(m.get('zone', float('inf')) for m in hfeas):.2f} m, under turn_max from the heading "
              f"{min(m.get('turn', float('nan')) for m in hfeas):.2f} deg, over t_min (the first leg's "
              f"speed from its turn off the heading) {min(m.get('response', math.nan) for m in hfeas):.3f} s")
    vs = [r["variant"] for r in results if "variant" in r]
    vfeas = [v["checked"] for v in vs if v["status"] == "feasible"]
    board_breaches += [(v, "variant plan") for v in vs if v["status"] == "feasible" and breached(v["checked"])]
    vterrain = sum(1 for v in vs if v["status"] == "feasible" and v["export"][1] == "terrain")
    print(f"variant plans (another algorithm, encoding, cost model, population; exported as WPL or .plan, "
          f"relative, AMSL or terrain frame, {VARIANT_EVALS} evaluations) on {len(vs)} scenarios: "
          f"{len(vfeas)} FEASIBLE ({vterrain} flown in the terrain frame), "
          f"{sum(1 for v in vs if v['status'] == 'infeasible')} infeasible, "
          f"{sum(1 for v in vs if v['status'] == 'refused')} refused")
    for v in [v for v in vs if v["status"] == "refused"][:5]:
        print(f"  variant refused: {v}")
    if vfeas:
        print(f"  FEASIBLE ones checked {len(vfeas)}: worst margins above z_min "
              f"{min(m.get('low', float('nan')) for m in vfeas):.2f} m, below z_max "
              f"{min(m.get('high', float('nan')) for m in vfeas):.2f} m, outside zones "
              f"{min(m.get('zone', float('inf')) for m in vfeas):.2f} m, under turn_max "
              f"{min(m.get('turn', float('nan')) for m in vfeas):.2f} deg, over t_min "
              f"{min(m.get('response', float('nan')) for m in vfeas):.3f} s")
    for r in breaches[:20]:
        print("BREACH", r)
    for b, what in board_breaches[:20]:
        print("BREACH", what, b)
    ofeas = [o["checked"] for o in odd if o["status"] == "feasible"]
    odd_breaches = [o for o in odd if o["status"] == "feasible" and breached(o["checked"])]
    odd_breaches += [o for o, _ in fixed_wing_summary("odd-values plans",
                                                      [o for o in odd if o["status"] == "feasible"])]
    for o in odd_breaches[:20]:
        print("BREACH odd-values plan", o)
    board_breaches += [(o, "odd-values plan") for o in odd_breaches]
    st = {w: sum(1 for o in odd if o["status"] == w) for w in ("feasible", "infeasible", "refused", "no-draw")}
    print(f"odd but valid limits and dynamics (odd_limits, {VARIANT_EVALS} evaluations, drawn algorithm and "
          f"export) on {len(odd)} scenarios: {st['feasible']} FEASIBLE, {st['infeasible']} infeasible, "
          f"{st['refused']} refused by name; "
          f"{sum(1 for o in odd if o['status'] == 'feasible' and o['export'][1] == 'terrain')} FEASIBLE ones "
          f"flown in the terrain frame")
    if ofeas:
        print(f"  FEASIBLE ones checked {len(ofeas)}: worst margins above z_min "
              f"{min(m.get('low', math.nan) for m in ofeas):.2f} m, below z_max "
              f"{min(m.get('high', math.nan) for m in ofeas):.2f} m, outside zones "
              f"{min(m.get('zone', math.inf) for m in ofeas):.2f} m, under turn_max "
              f"{min(m.get('turn', math.nan) for m in ofeas):.2f} deg, under climb_max "
              f"{min(m.get('climb', math.nan) for m in ofeas):.2f} deg, over t_min (their own dynamics) "
              f"{min(m.get('response', math.nan) for m in ofeas):.3f} s")
    wfeas = [w for w in walls if w["status"] == "feasible"]
    wall_breaches = [w for w in wfeas if breached(w)]
    st = {x: sum(1 for w in walls if w["status"] == x) for x in ("feasible", "infeasible", "refused", "no-draw")}
    drops = [w["drop"] for w in walls if "drop" in w]
    print(f"zones with a height on a slope, walls from the ground up (walls_one: cones and real hilltops on "
          f"the way; the ground falls up to {max(drops, default=0):.0f} m under a disc): {len(walls)} drawn, "
          f"{st['feasible']} FEASIBLE, {st['infeasible']} infeasible, {st['refused']} refused, "
          f"{st['no-draw']} not drawn; worst margin outside the discs under their tops "
          f"{worst(wfeas, 'area', math.inf):.2f} m, breaches {len(wall_breaches)}")
    for w in wall_breaches[:20]:
        print("BREACH wall zone", w)
    board_breaches += [(w, "wall zone") for w in wall_breaches]
    bad = len(breaches) > 0 or len(board_breaches) > 0
    if free and sorted(r["ratio"] for r in free)[len(free) // 2] > 1.1:
        print("plans on free straight lines are not short (median > 1.1)")
        bad = True
    finish(work, keep=bad or bool(a.work))
    sys.exit(1 if bad else 0)


def finish(work, keep):
    """Removes the work dir (hundreds of megabytes) unless asked to keep it
    or something failed, so that what failed can be read."""
    if keep:
        print(f"kept the work dir {work}")
    else:
        shutil.rmtree(work, ignore_errors=True)


SCARAB = None
DEM_CACHE = {}

if __name__ == "__main__":
    main()
