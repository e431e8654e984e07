#!/usr/bin/env python3
"""In-flight replans as `scarab companion` makes them, over seeded events on
real DEMs, and whether a FEASIBLE route existed where one was not found.

Each event: a scenario drawn by the independent safety check's generator
(tests/safety/check.py, over its four real DEMs, cut to the board's
capacities), planned by the board's request handling (`scarab serve`, DBO at
the companion's default 9,000 evaluations); a zone (a wall) appears on a
later waypoint while the UAV is a random way along an earlier leg; the
companion's replan follows: warm from the rest of the route, DBO, pop 30,
the deadline-aware schedule within `--deadline-ms` (1000), through the same
console request a companion makes. A FEASIBLE replan is exported and flown
by the safety check's own code (GDAL, PROJ, shapely), which must find no
breach. Where the replan is not FEASIBLE, long cold runs on the host
(`scarab plan --packed` on the board's scenario from the UAV's position and
heading, EMSDBO-refined, pop 100, `--cold-evals` each, `--cold-seeds`
seeds) tell whether any FEASIBLE route exists from there, and the best
one's violations say why not.

    scripts/companion-events.py [--events N] [--seed S] [--deadline-ms MS]
                                [--cold-evals N] [--cold-seeds K] [--out DIR]

Prints a markdown row per event and the figures: share FEASIBLE, and among
the events where a FEASIBLE route exists, the share the companion's replan
found within its deadline.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "safety"))
import check  # noqa: E402  (the generator and the independent checks)

MAX_EVALS = 1_000_000_000  # scarab_core::optim::MAX_EVALUATIONS, what the companion asks


def server():
    p = subprocess.Popen([check.SCARAB, "serve", "--tcp", "127.0.0.1:0"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    for line in p.stderr:
        if line.startswith("scarab serve: listening on "):
            threading.Thread(target=lambda: p.stderr.read(), daemon=True).start()
            return p, line.split("listening on ", 1)[1].strip()
    raise SystemExit("scarab serve did not say where it listens")


def event(k, seed, dems, work, a):
    src, sc, rng = check.scenario(seed, k, dems)
    if sc is None:
        return None
    dem = dems[src[0]]
    toml = os.path.join(work, "board.toml")
    open(toml, "w").write(check.board_toml(sc))
    srv, addr = server()
    con = check.Console(addr)
    row = {"k": k, "dem": src[0]}
    try:
        a_json = os.path.join(work, "first.json")
        if con.send([f"upload {toml}", f"plan dbo {k + 1} 9000 30", f"save {a_json}"]) is None:
            return row | {"status": "refused", "why": con.close().strip().splitlines()[-1:]}
        first = json.load(open(a_json))
        if not first["feasible"]:
            return row | {"status": "first plan INFEASIBLE"}
        path = first["path"]
        to_ll = check.world_to_lonlat(first.get("georef"))
        if to_ll is None:
            return row | {"status": "no georeferencing"}
        e = check.inflight(rng, dem, sc, first, to_ll)
        if "skipped" in e:
            return row | {"status": e["skipped"]}
        i, x, y, z, heading, zx, zy, radius = (e[k] for k in ("leg", "x", "y", "z", "heading", "zx",
                                                               "zy", "radius"))
        lo, la, p1 = e["lon"], e["lat"], path[i + 1]
        row.update(radius=radius, to_zone=math.hypot(zx - x, zy - y) - radius)
        b_json = os.path.join(work, "replan.json")
        t0 = time.time()
        out = con.send([f"threat {zx!r} {zy!r} {radius!r} 50000",
                        f"replan {x!r} {y!r} {z!r} {heading!r} {i} dbo {k + 1} {MAX_EVALS} 30 "
                        f"{a.deadline_ms}", f"save {b_json}"])
        if out is None:
            return row | {"status": "refused", "why": con.close().strip().splitlines()[-1:]}
        row["wall_ms"] = (time.time() - t0) * 1000.0
        b = json.load(open(b_json))
        row.update(feasible=b["feasible"], evals=b["evaluations"], ms=row["wall_ms"])
        if b["feasible"]:
            zlo, zla = to_ll(zx, zy)
            zdx, zdy = dem.from_lonlat(zlo, zla)
            z0 = float(dem.bilinear(np.array([zdx]), np.array([zdy]))[0])
            slo, sla = dem.from_dem.transform(*sc["start"]) if not dem.geographic else sc["start"]
            flight = {"home": (sla, slo), "at": (la, lo),
                      "azimuth": check.GEOD.inv(lo, la, *to_ll(p1["x"], p1["y"]))[0],
                      "zones": [(zdx, zdy, z0, radius, 50_000.0, 4.0)]}
            rw = os.path.join(work, "check")
            os.makedirs(rw, exist_ok=True)
            m = check.check_plan(dem, sc, b_json, rw, flight)
            row["breach"] = check.breached(m)
            return row | {"status": "FEASIBLE", "exists": True}
        # Does any FEASIBLE route exist from there? Long cold runs on the
        # host (no board capacity on the population), on the scenario the
        # board replanned on (saved beside the record: its start where the
        # UAV was, the zone added, the terrain packed as the board packs it),
        # from the UAV's heading.
        blob = os.path.splitext(b_json)[0] + ".scarab"
        best = None
        for s in range(1, a.cold_seeds + 1):
            p = subprocess.run([check.SCARAB, "plan", "--scenario", blob, "--packed", "--heading",
                                repr(heading), "--algo", "emsdbo-refined", "--pop", "100", "--evals",
                                str(a.cold_evals), "--seed", str(s), "--json",
                                "--out", os.path.join(work, f"cold{s}")],
                               capture_output=True, text=True)
            if p.returncode not in (0, 3):
                return row | {"status": "INFEASIBLE", "exists": None,
                              "why": "cold run refused: " + p.stderr.strip()[-200:]}
            c = json.loads(p.stdout)
            if best is None or (c["feasible"], -c["violation"]) > (best["feasible"], -best["violation"]):
                best = c
            if c["feasible"]:
                break
        exists = bool(best["feasible"])
        why = "" if exists else ", ".join(f"{n} {v:.3g}" for n, v in sorted(best.get("violations", {}).items()))
        return row | {"status": "INFEASIBLE", "exists": exists, "why": why,
                      "violations": b.get("violations", {})}
    finally:
        try:
            con.close()
        except ValueError:  # closed already, to read why it was refused
            pass
        srv.kill()
        srv.wait()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--events", type=int, default=24)
    ap.add_argument("--seed", type=int, default=36)
    ap.add_argument("--deadline-ms", type=int, default=1000)
    ap.add_argument("--cold-evals", type=int, default=200_000)
    ap.add_argument("--cold-seeds", type=int, default=3)
    ap.add_argument("--out", default=None)
    ap.add_argument("--scarab", default=os.path.join(ROOT, "target", "release", "scarab"))
    a = ap.parse_args()
    check.SCARAB = a.scarab
    out = a.out or tempfile.mkdtemp(prefix="scarab-companion-events-")
    dems = {s[0]: check.Dem(s[1], s[2]) for s in check.SOURCES}
    print(f"companion replans: DBO pop 30 within {a.deadline_ms} ms (deadline-aware), warm; "
          f"where INFEASIBLE, {a.cold_seeds} cold EMSDBO runs of {a.cold_evals} evaluations "
          f"(seed {a.seed}, files in {out})\n")
    print("| event | DEM | zone r (m), UAV to its edge (m) | replan | evaluations | ms (zone added to plan saved, at the console) | "
          "a FEASIBLE route exists | why none |")
    print("|---|---|---|---|---|---|---|---|")
    rows = []
    for k in range(a.events):
        w = os.path.join(out, str(k))
        os.makedirs(w, exist_ok=True)
        r = event(k, a.seed, dems, w, a)
        if r is None or "feasible" not in r:
            print(f"| {k} | {r['dem'] if r else '-'} | | {r['status'] if r else 'no draw'} | | | | |")
            continue
        rows.append(r)
        breach = " (BREACH)" if r.get("breach") else ""
        print(f"| {k} | {r['dem']} | {r['radius']:.0f}, {r['to_zone']:.0f} | {r['status']}{breach} | "
              f"{r['evals']} | {r['ms']:.0f} | { {True: 'yes', False: 'no', None: '?'}[r['exists']] } | {r.get('why', '')} |",
              flush=True)
    feas = [r for r in rows if r["feasible"]]
    exist = [r for r in rows if r["exists"]]
    unknown = [r for r in rows if r["exists"] is None]
    ms = sorted(r["ms"] for r in rows if r.get("ms") is not None)
    breaches = [r for r in feas if r.get("breach")]
    print(f"\nevents {len(rows)} on {len({r['dem'] for r in rows})} DEMs: FEASIBLE {len(feas)} "
          f"({100.0 * len(feas) / max(1, len(rows)):.0f} %); a FEASIBLE route exists in {len(exist)}, "
          f"found by the companion's replan in {len(feas)} of them "
          f"({100.0 * len(feas) / max(1, len(exist)):.1f} %); replan time median "
          f"{np.median(ms) if ms else float('nan'):.0f} ms, max {max(ms) if ms else float('nan'):.0f} ms; "
          f"breaches found by the independent check {len(breaches)}"
          + (f"; existence unknown in {len(unknown)}" if unknown else ""))
    sys.exit(1 if breaches else 0)


if __name__ == "__main__":
    main()
