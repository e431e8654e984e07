#!/usr/bin/env python3
"""Independent check of `scarab cover --aircraft` (sorties), sharing no code
with Scarab (its field drawing and DEM reading are the coverage check's).

For the three example fields and fields drawn at random (seeded), each with
a drawn aircraft (tank, application rate, pump flow, masses, battery, hover
times, reserve), 1 to 3 refill points and a fleet of 1 to 3, it runs
`scarab cover --aircraft A.toml --aircraft-count N --refill R.geojson`,
exports the job (`scarab export job.json --format wpl`: one QGC WPL 110
file per aircraft and sortie, and `schedule.csv`, the take-off times), and
from those files alone, read with pymavlink, shapely and rasterio:

- litres: the sprayed legs' length x swath x rate (must not exceed the tank);
- energy by the model docs/SPRAYING.md gives, written again here: hover
  power c m^k fitted to the two hover times, the hover efficiency from
  momentum theory's ideal power over the rotor disc, drag 0.5 rho S v^3 /
  eta, climbs m g dz / eta, every power x power_margin; legs at the mass at
  their start (the aircraft takes off with what the sortie sprays), field
  legs (within 2 m of the spray band over the DEM) at the spraying speed
  (the set speed, or what the pump allows), others at the transit speed,
  stops of turn_time where a field leg turns by more than 30 degrees, the
  holds the mission gives (param 1), take-off from and landing on the DEM's
  ground: it must fit the battery less the reserve;
- every sortie takes off and lands at a refill point (one aircraft: on it,
  within 0.5 m; a fleet: on a pad within 6 x (separation + 5) m of one, the
  pads of two aircraft at least the separation apart);
- the union of all sorties' spray footprints covers at least 99.5 % of what
  a swath can reach of the sprayable area (as the coverage check reckons
  it), with at most 1 % of the spray outside the field;
- the sorties spray exactly the continuous plan's lines (its own export):
  no gap and no double spray longer than 1 m at the resumes;
- the fleet's least separation in space and time, by the same time model
  from the take-off times: at least 15 m wherever two aircraft are less than
  10 m apart vertically.

    tests/sorties/check.py [--random N] [--seed S] [--scarab PATH] [--jobs J]

Exits 1 on any failure; prints a table. `--broken` demands that a check
fails (for a deliberately broken build).
"""
import argparse
import concurrent.futures as cf
import csv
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
from pymavlink import mavwp
from shapely.geometry import LineString, Point, Polygon, shape
from shapely.ops import unary_union
import shapely

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "coverage"))
import check as cov  # noqa: E402  (the coverage check: places, DEM, field drawing)

ROOT = cov.ROOT
G, RHO = 9.80665, 1.225
DO_SPRAYER, WAYPOINT, TAKEOFF, LAND = 216, 16, 22, 21
T10 = dict(tank_l=8.0, rate_l_ha=15.0, flow_max_l_min=2.4, mass_empty_kg=16.8, mass_max_kg=26.8,
           density_kg_l=1.0, battery_wh=492.1, reserve=0.2, hover_battery_wh=492.1,
           hover=[(16.8, 19.0), (26.8, 8.7)], rotors=4, rotor_diameter_m=0.838, drag_area_m2=0.5,
           power_margin=1.15, refill_s=90.0)


class Model:
    """The documented power model of an aircraft profile `a` (a dict)."""

    def __init__(self, a):
        (m0, t0), (m1, t1) = a["hover"]
        p = lambda t: a["hover_battery_wh"] * 3600.0 / (t * 60.0)
        self.k = math.log(p(t1) / p(t0)) / math.log(m1 / m0)
        self.c = p(t0) / m0 ** self.k
        self.disc = a["rotors"] * math.pi * (a["rotor_diameter_m"] / 2) ** 2
        self.a = a

    def hover(self, m):
        return self.c * m ** self.k

    def eta(self, m):
        return min(1.0, (m * G) ** 1.5 / math.sqrt(2 * RHO * self.disc) / self.hover(m))

    def level(self, m, v):
        return self.a["power_margin"] * (self.hover(m) + 0.5 * RHO * self.a["drag_area_m2"] * v ** 3 / self.eta(m))

    def leg(self, m, h, dz, v, climb):
        t = max(h / v, abs(dz) / climb)
        if t <= 0:
            return 0.0, 0.0
        e = self.level(m, h / t) * t
        if dz > 0:
            e += self.a["power_margin"] * m * G * dz / self.eta(m)
        return e, t


def read_wpl(path, place):
    """[(cmd, x, y, rel alt, param1)] (metric x, y) and the home (x, y, amsl)."""
    w = mavwp.MAVWPLoader()
    w.load(path)
    h = w.wp(0)
    hx, hy = place.to_m.transform(h.y, h.x)
    items = []
    for i in range(1, w.count()):
        p = w.wp(i)
        if p.command in (WAYPOINT, TAKEOFF, LAND):
            x, y = place.to_m.transform(p.y, p.x)
            items.append((p.command, x, y, p.z, p.param1))
        elif p.command == DO_SPRAYER:
            items.append((p.command, None, None, None, p.param1))
    return (hx, hy, h.z), items


def flight(home, items, place, a, spray_speed, s):
    """What a sortie's mission flies: its legs (x0, y0, z0, x1, y1, z1,
    spraying, field, hold s at the start), take-off and landing included,
    altitudes AMSL over the real ground at the home."""
    dem = place.dem
    ground = lambda x, y: float(dem.bilinear(np.array([x]), np.array([y]))[0])
    g_home = ground(home[0], home[1])
    pts, on, sprays, holds = [], False, [], []
    for cmd, x, y, alt, p1 in items:
        if cmd == DO_SPRAYER:
            on = p1 > 0.5
            if sprays:
                sprays[-1] = on
            continue
        z = g_home + alt if cmd != LAND else ground(x, y)
        pts.append((x, y, z))
        sprays.append(on)
        holds.append(p1 if cmd == WAYPOINT else 0.0)
    # The take-off starts on the ground under the first point.
    pts.insert(0, (pts[0][0], pts[0][1], ground(pts[0][0], pts[0][1])))
    sprays.insert(0, False)
    holds.insert(0, 0.0)
    band = s["height"] + s["tolerance"] + 2.0
    legs = []
    for i in range(len(pts) - 1):
        (x0, y0, z0), (x1, y1, z1) = pts[i], pts[i + 1]
        field = (z0 - ground(x0, y0)) <= band and (z1 - ground(x1, y1)) <= band and math.hypot(x1 - x0, y1 - y0) > 1e-6
        legs.append((x0, y0, z0, x1, y1, z1, sprays[i], field, holds[i]))
    return legs


def turns(l0, l1):
    u, w = (l0[3] - l0[0], l0[4] - l0[1]), (l1[3] - l1[0], l1[4] - l1[1])
    lu, lw = math.hypot(*u), math.hypot(*w)
    if lu < 1e-6 or lw < 1e-6:
        return False
    c = max(-1.0, min(1.0, (u[0] * w[0] + u[1] * w[1]) / (lu * lw)))
    return math.degrees(math.acos(c)) > 30.0


def energy_and_times(legs, a, model, spray_speed, s):
    """(litres, J, [(t, x, y, z)]) of flying `legs`."""
    hl = lambda l: math.hypot(l[3] - l[0], l[4] - l[1])
    lit = lambda l: hl(l) * s["swath"] * a["rate_l_ha"] / 10000.0
    litres = sum(lit(l) for l in legs if l[6])
    left, e, t = litres, 0.0, 0.0
    track = [(0.0, legs[0][0], legs[0][1], legs[0][2])]
    for i, l in enumerate(legs):
        m = a["mass_empty_kg"] + a["density_kg_l"] * max(left, 0.0)
        stop = 0.0
        if s.get("turn_radius") is None and i > 0 and l[7] and legs[i - 1][7] and turns(legs[i - 1], l):
            stop += s["turn_time"]
        stop += l[8]
        if stop > 0:
            e += model.level(m, 0.0) * stop
            t += stop
            track.append((t, l[0], l[1], l[2]))
        v = spray_speed if l[7] else s["transit_speed"]
        je, js = model.leg(m, hl(l), l[5] - l[2], v, s["climb_rate"])
        e, t = e + je, t + js
        track.append((t, l[3], l[4], l[5]))
        if l[6]:
            left -= lit(l)
    return litres, e, track


def positions(track, start, dt):
    """Samples every dt of a (t, x, y, z) track starting at `start` (s)."""
    ts = np.array([p[0] for p in track])
    n = int(math.ceil(ts[-1] / dt)) + 1
    q = np.minimum(np.arange(n) * dt, ts[-1])
    xyz = np.column_stack([np.interp(q, ts, [p[k] for p in track]) for k in (1, 2, 3)])
    return int(round(start / dt)), xyz


def least_separation(flights, vsep, dt):
    """Least horizontal distance between two aircraft's positions at the
    same time where they are under `vsep` apart vertically."""
    least = math.inf
    for i, (ai, (s0, p)) in enumerate(flights):
        for aj, (s1, q) in flights[i + 1:]:
            if ai == aj:
                continue
            lo, hi = max(s0, s1), min(s0 + len(p), s1 + len(q))
            if hi <= lo:
                continue
            a, b = p[lo - s0:hi - s0], q[lo - s1:hi - s1]
            close = np.abs(a[:, 2] - b[:, 2]) < vsep
            if close.any():
                least = min(least, float(np.hypot(a[close, 0] - b[close, 0], a[close, 1] - b[close, 1]).min()))
    return least


def spray_lines(legs):
    return [LineString([(l[0], l[1]), (l[3], l[4])]) for l in legs if l[6] and math.hypot(l[3] - l[0], l[4] - l[1]) > 1e-6]


def check_job(name, toml_path, field_path, place, a, count, refills, scarab, out):
    os.makedirs(out, exist_ok=True)
    cfg = tomllib.load(open(toml_path, "rb"))
    c = cfg.get("coverage", {})
    s = dict(swath=c.get("swath", 6.0), height=c.get("height", 3.0), tolerance=c.get("tolerance", 0.5),
             speed=c.get("speed", 5.0), transit_speed=c.get("transit_speed", 10.0),
             climb_rate=c.get("climb_rate", 2.0), turn_time=c.get("turn_time", 4.0),
             turn_radius=c.get("turn_radius"), margin=c.get("zone_margin", 5.0))
    ap = os.path.join(out, "aircraft.toml")
    with open(ap, "w") as f:
        for k, v in a.items():
            if k == "hover":
                f.write("hover = [" + ", ".join(f"{{ mass_kg = {m!r}, minutes = {t!r} }}" for m, t in v) + "]\n")
            else:
                f.write(f"{k} = {v!r}\n")
    rp = os.path.join(out, "refill.geojson")
    json.dump({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {}, "geometry": {"type": "Point", "coordinates": list(p)}}
        for p in refills]}, open(rp, "w"))
    r = subprocess.run([scarab, "cover", "--scenario", toml_path, "--field", field_path, "--aircraft", ap,
                        "--aircraft-count", str(count), "--refill", rp, "--out", out, "--json"],
                       capture_output=True, text=True)
    if r.returncode not in (0, 3):
        last = (r.stderr.strip().splitlines() or ["(nothing)"])[-1]
        if r.returncode != 1 or not last.startswith("error: ") or "panicked" in r.stderr:
            return {"name": name, "fails": [f"scarab cover crashed (exit {r.returncode}): {last[:160]}"]}
        return {"name": name, "refused": last[:150]}
    job = json.loads(r.stdout)
    if r.returncode == 3:
        return {"name": name, "infeasible": "a sortie INFEASIBLE"}
    fails = []
    md = os.path.join(out, "m")
    e = subprocess.run([scarab, "export", os.path.join(out, "job.json"), "--format", "wpl", "--out", md],
                       capture_output=True, text=True)
    if e.returncode != 0:
        return {"name": name, "fails": [f"export: {e.stderr.strip()[-200:]}"]}
    e = subprocess.run([scarab, "export", os.path.join(out, "plan.json"), "--format", "wpl", "--out",
                        os.path.join(out, "whole.waypoints")], capture_output=True, text=True)
    if e.returncode != 0:
        return {"name": name, "fails": [f"export of the continuous plan: {e.stderr.strip()[-200:]}"]}
    model = Model(a)
    pump = a["flow_max_l_min"] / 60.0 / (s["swath"] * a["rate_l_ha"] / 10000.0)
    spray_speed = min(s["speed"], pump)
    usable = a["battery_wh"] * (1 - a["reserve"]) * 3600.0
    sched = list(csv.DictReader(open(os.path.join(md, "schedule.csv"))))
    sep = 15.0
    pad_reach = 6 * (sep + 5.0)
    refills_m = [place.to_m.transform(*p) if abs(p[0]) <= 180 else p for p in refills]
    all_lines, flights, pads, worst_e, worst_l = [], [], {}, 0.0, 0.0
    for row in sched:
        home, items = read_wpl(os.path.join(md, row["file"]), place)
        legs = flight(home, items, place, a, spray_speed, s)
        litres, joules, track = energy_and_times(legs, a, model, spray_speed, s)
        worst_l, worst_e = max(worst_l, litres / a["tank_l"]), max(worst_e, joules / usable)
        if litres > a["tank_l"] + 1e-6:
            fails.append(f"{row['file']}: {litres:.3f} L in a {a['tank_l']} L tank")
        if joules > usable * (1 + 1e-9):
            fails.append(f"{row['file']}: {joules / 3600:.1f} Wh of {usable / 3600:.1f} Wh usable")
        for (x, y) in ((legs[0][0], legs[0][1]), (legs[-1][3], legs[-1][4])):
            d = min(math.hypot(x - rx, y - ry) for rx, ry in refills_m)
            if d > (0.5 if count == 1 else pad_reach):
                fails.append(f"{row['file']}: takes off or lands {d:.1f} m from the nearest refill point")
        pads.setdefault(int(row["aircraft"]), set()).update(
            {(round(legs[0][0], 1), round(legs[0][1], 1)), (round(legs[-1][3], 1), round(legs[-1][4], 1))})
        all_lines += spray_lines(legs)
        flights.append((int(row["aircraft"]), positions(track, float(row["take_off_s"]), 0.25)))
    for a1, p1 in pads.items():
        for a2, p2 in pads.items():
            if a1 < a2:
                d = min(math.hypot(x1 - x2, y1 - y2) for x1, y1 in p1 for x2, y2 in p2)
                if d < sep:
                    fails.append(f"pads of aircraft {a1} and {a2} {d:.1f} m apart")
    least = least_separation(flights, 10.0, 0.25) if count > 1 else math.inf
    if least < sep - 0.5:
        fails.append(f"aircraft {least:.1f} m apart in the time model")
    # The sorties spray the continuous plan's lines: no gap, no double.
    home, items = read_wpl(os.path.join(out, "whole.waypoints"), place)
    whole = spray_lines(flight(home, items, place, a, spray_speed, s))
    u_whole, u_sort = unary_union(whole), unary_union(all_lines)
    gap = u_whole.difference(u_sort.buffer(0.05)).length
    extra = u_sort.difference(u_whole.buffer(0.05)).length
    double = (sum(x.length for x in all_lines) - u_sort.length) - (sum(x.length for x in whole) - u_whole.length)
    if gap > 1.0 or extra > 1.0 or abs(double) > 1.0:
        fails.append(f"resumes: {gap:.2f} m not sprayed, {extra:.2f} m sprayed off the plan's lines, "
                     f"{double:.2f} m sprayed twice")
    # Coverage of the union of footprints, as the coverage check reckons it.
    gj = json.load(open(field_path))
    feats = gj["features"] if gj.get("type") == "FeatureCollection" else [gj]
    to_m = lambda g: shapely.transform(shape(g), lambda cc: np.column_stack(place.to_m.transform(cc[:, 0], cc[:, 1])))
    kind = lambda f: (f.get("properties") or {}).get("kind", "field")
    field = unary_union([to_m(f["geometry"]) for f in feats if kind(f) == "field"])
    axis = lambda t: place.to_m.transform(t["lon"], t["lat"]) if "lat" in t else (t["e"], t["n"])
    zones = unary_union([Point(*axis(t)).buffer(t["radius"] * (cov.WALL_WIDE if "height" in t else 1.0)
                                                + s["margin"], 64) for t in cfg.get("threats", [])]) \
        if cfg.get("threats") else Polygon()
    sprayable = field.difference(zones)
    fp = unary_union([ln.buffer(s["swath"] / 2, cap_style="flat") for ln in all_lines])
    reach = sprayable.buffer(-s["swath"] / 2 + 1e-3).buffer(s["swath"] / 2 - 1e-3).intersection(sprayable)
    narrow = sprayable.difference(reach).buffer(-0.01).buffer(0.01)
    narrow = unary_union([p for p in getattr(narrow, "geoms", [narrow]) if p.area >= 0.1 * s["swath"] ** 2])
    if narrow.area > 1e-3 * sprayable.area:
        reach = reach.difference(narrow.buffer(s["swath"]))
    covered = fp.intersection(reach).area / max(reach.area, 1e-9)
    outside = fp.difference(field).area / max(fp.area, 1e-9)
    if covered < 0.995:
        fails.append(f"the sorties cover {covered:.4%} of what a swath can reach")
    if outside > 0.01:
        fails.append(f"{outside:.4%} of the spray outside the field")
    return {"name": name, "fails": fails, "sorties": len(sched), "count": count, "covered": covered,
            "outside": outside, "tank": worst_l, "battery": worst_e, "least": least,
            "makespan": job["figures"]["makespan_s"]}


def draw_aircraft(rng):
    """A random but self-consistent spraying multirotor."""
    empty = rng.uniform(10.0, 40.0)
    tank = rng.choice([6.0, 10.0, 16.0, 20.0, 30.0, 40.0])
    full = empty + tank
    light = rng.uniform(12.0, 25.0)
    battery = rng.uniform(250.0, 1500.0) * empty / 20.0
    return dict(T10, name="drawn", tank_l=tank, rate_l_ha=rng.choice([8.0, 10.0, 15.0, 20.0, 30.0]),
                flow_max_l_min=rng.uniform(1.5, 8.0), mass_empty_kg=round(empty, 2),
                mass_max_kg=round(full + rng.uniform(0.0, 3.0), 2), battery_wh=round(battery, 1),
                hover_battery_wh=round(battery, 1), reserve=rng.choice([0.1, 0.2, 0.3]),
                hover=[(round(empty, 2), round(light, 2)), (round(full, 2), round(light * rng.uniform(0.35, 0.6), 2))],
                rotor_diameter_m=rng.uniform(0.6, 1.2), rotors=rng.choice([4, 6, 8]),
                refill_s=rng.uniform(30.0, 180.0))


def draw_refills(rng, toml_path, place, n):
    """The launch point and n - 1 more points near the field, off the zones."""
    cfg = tomllib.load(open(toml_path, "rb"))
    st = cfg["start"]
    launch = place.to_m.transform(st["lon"], st["lat"]) if "lat" in st else (st["e"], st["n"])
    zones = [((t["e"], t["n"]) if "e" in t else place.to_m.transform(t["lon"], t["lat"]), t["radius"])
             for t in cfg.get("threats", [])]
    out = [launch]
    for _ in range(200):
        if len(out) >= n:
            break
        p = (launch[0] + rng.uniform(-250, 250), launch[1] + rng.uniform(-250, 250))
        x0, x1, y0, y1 = cov.CHRISTMAS_BOX[2]
        if x0 < p[0] < x1 and y0 < p[1] < y1 and all(math.hypot(p[0] - z[0][0], p[1] - z[0][1]) > z[1] + 30 for z in zones):
            out.append(p)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--random", type=int, default=30)
    ap.add_argument("--seed", type=int, default=38)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--scarab", default=os.path.join(ROOT, "target", "release", "scarab"))
    ap.add_argument("--broken", action="store_true", help="expect a failure (a deliberately broken build)")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="scarab-sorties-")
    place = cov.Place("christmas", cov.DEM_PATH, "EPSG:28348", "EPSG:4283", "EPSG:28348")
    rng = random.Random(a.seed)
    jobs = []
    for k, f in enumerate(("slope", "l-shape", "hole")):
        t = os.path.join(ROOT, "examples", "fields", f + ".toml")
        jobs.append((f"{f} T10 x{k % 3 + 1}", t, os.path.join(ROOT, "examples", "fields", f + ".geojson"),
                     dict(T10, name="T10"), k % 3 + 1, draw_refills(rng, t, place, 1 + k % 2)))
    frng = random.Random(a.seed * 7 + 1)
    for k in range(a.random):
        j = cov.random_field(frng, 9000 + k, tmp, place)
        if not j:
            continue
        name, t, f = j[:3]
        jobs.append((f"{name.split()[0]} {name.split()[1]}", t, f, draw_aircraft(rng), rng.randint(1, 3),
                     draw_refills(rng, t, place, rng.randint(1, 3))))
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        results = list(ex.map(lambda j: check_job(j[0], j[1], j[2], place, j[3], j[4], j[5], a.scarab,
                                                  os.path.join(tmp, f"j{jobs.index(j)}")), jobs))
    bad = refused = infeasible = 0
    print(f"{'job':<30} {'fleet':>5} {'sorties':>7} {'tank':>6} {'battery':>7} {'covered':>8} {'outside':>7} {'separation':>10} {'makespan':>9}  result")
    for r in results:
        if "refused" in r:
            refused += 1
            print(f"{r['name']:<30} refused: {r['refused']}")
            continue
        if "infeasible" in r:
            infeasible += 1
            print(f"{r['name']:<30} INFEASIBLE")
            continue
        ok = not r["fails"]
        bad += not ok
        if "sorties" in r:
            print(f"{r['name']:<30} {r['count']:>5} {r['sorties']:>7} {r['tank']:>6.1%} {r['battery']:>7.1%} "
                  f"{r['covered']:>8.3%} {r['outside']:>7.3%} {r['least']:>10.1f} {r['makespan']:>9.0f}  "
                  + ("ok" if ok else "FAIL: " + "; ".join(r["fails"])))
        else:
            print(f"{r['name']:<30} FAIL: " + "; ".join(r["fails"]))
    checked = len(results) - refused - infeasible
    print(f"{checked} jobs checked, {bad} failed, {refused} refused with an error, {infeasible} INFEASIBLE")
    if any("refused" in r or "infeasible" in r for r in results[:3]):
        bad += 1
    if bad and not a.broken:
        print(f"kept the work dir {tmp}")
    else:
        shutil.rmtree(tmp, ignore_errors=True)
    if a.broken:
        print("a broken build was expected to fail: " + ("it did" if bad else "it did NOT"))
        sys.exit(0 if bad else 1)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
