#!/usr/bin/env python3
"""Scarab's SPSO-cost evaluation rate against a numba port of the same cost,
on the same vectors, measured in the same run.

`scarab bench --dump` writes the `spso` problem (terrain, zones, bounds), the
256 vectors its SPSO-cost rate is measured on, Scarab's costs for them and
the rate it measured just then. This script ports the decode (SPSO's
spherical vectors, SPSO's azimuth convention, nearest-post terrain) and the
cost (J1-J4, SPSO's `MyCost.m`, infinities as violations) to numba in f64,
checks that its costs agree with Scarab's (f32) within 1e-4 relative, and
times it plain and with fastmath, single-threaded, the loop over the
vectors compiled too (as Scarab's bench loops in Rust).

    pip install numba
    python3 scripts/numba-bench.py [--seconds 1]
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from numba import njit

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def make(fastmath):
    @njit(fastmath=fastmath, cache=False)
    def cost(v, n, start, goal, ext, zl, zh, zmin, zmax, h, x0, y0, dx, dy, thr, out_pts):
        # Decode: start, n free waypoints, goal -> out_pts[:, (x, y, z_agl, ground)].
        out_pts[0, 0], out_pts[0, 1], out_pts[0, 2], out_pts[0, 3] = start[0], start[1], start[2], start[3]
        x, y, z = start[0], start[1], start[2]
        missing = 0
        ny, nx = h.shape
        for i in range(n):
            r, psi, phi = v[i], v[n + i], v[2 * n + i]
            horiz = r * math.cos(psi)
            x = min(max(x + horiz * math.sin(phi), ext[0]), ext[1])
            y = min(max(y + horiz * math.cos(phi), ext[2]), ext[3])
            z = min(max(z + r * math.sin(psi), zl), zh)
            # Nearest post, halves away from zero.
            gx = (x - x0) / dx
            gy = (y - y0) / dy
            ix = int(math.floor(gx + 0.5)) if gx >= 0 else -int(math.floor(-gx + 0.5))
            iy = int(math.floor(gy + 0.5)) if gy >= 0 else -int(math.floor(-gy + 0.5))
            g = 0.0
            if 0 <= ix < nx and 0 <= iy < ny and not math.isnan(h[iy, ix]):
                g = h[iy, ix]
            else:
                missing += 1
            out_pts[i + 1, 0], out_pts[i + 1, 1], out_pts[i + 1, 2], out_pts[i + 1, 3] = x, y, z, g
        m = n + 2
        out_pts[m - 1, 0], out_pts[m - 1, 1], out_pts[m - 1, 2], out_pts[m - 1, 3] = goal[0], goal[1], goal[2], goal[3]
        j1 = 0.0
        for k in range(m - 1):
            ddx = out_pts[k + 1, 0] - out_pts[k, 0]
            ddy = out_pts[k + 1, 1] - out_pts[k, 1]
            ddz = (out_pts[k + 1, 2] + out_pts[k + 1, 3]) - (out_pts[k, 2] + out_pts[k, 3])
            j1 += math.sqrt(ddx * ddx + ddy * ddy + ddz * ddz)
        j2 = 0.0
        coll = 0.0
        for t in range(thr.shape[0]):
            tx, ty, rr = thr[t, 0], thr[t, 1], thr[t, 2]
            for k in range(m - 1):
                ax, ay = out_pts[k, 0], out_pts[k, 1]
                bx, by = out_pts[k + 1, 0], out_pts[k + 1, 1]
                d_ab = math.hypot(ax - bx, ay - by)
                d_ax = math.hypot(ax - tx, ay - ty)
                if d_ab == 0.0:
                    dist = d_ax
                else:
                    d_bx = math.hypot(bx - tx, by - ty)
                    dot1 = (ax - bx) * (tx - bx) + (ay - by) * (ty - by)
                    dot2 = (bx - ax) * (tx - ax) + (by - ay) * (ty - ay)
                    if dot1 * dot2 >= 0.0:
                        dist = abs((bx - ax) * (ty - ay) - (by - ay) * (tx - ax)) / d_ab
                    else:
                        dist = min(d_ax, d_bx)
                if dist > rr + 1.0 + 10.0:
                    continue
                elif dist < rr + 1.0:
                    coll += (rr + 1.0 - dist) / (rr + 1.0)
                    j2 += 10.0
                else:
                    j2 += (rr + 1.0 + 10.0) - dist
        mid = (zmax + zmin) * 0.5
        j3 = 0.0
        for k in range(1, m - 1):
            za = out_pts[k, 2]
            if za < 0.0:
                coll += -za / zmax
            else:
                j3 += abs(za - mid)
        j4 = 0.0
        for i in range(m - 2):
            j = i
            s1x = out_pts[j + 1, 0] - out_pts[j, 0]
            s1y = out_pts[j + 1, 1] - out_pts[j, 1]
            while s1x == 0.0 and s1y == 0.0 and j > 0:
                j -= 1
                s1x = out_pts[j + 1, 0] - out_pts[j, 0]
                s1y = out_pts[j + 1, 1] - out_pts[j, 1]
            j = i + 1
            s2x = out_pts[j + 1, 0] - out_pts[j, 0]
            s2y = out_pts[j + 1, 1] - out_pts[j, 1]
            while s2x == 0.0 and s2y == 0.0 and j + 2 < m:
                j += 1
                s2x = out_pts[j + 1, 0] - out_pts[j, 0]
                s2y = out_pts[j + 1, 1] - out_pts[j, 1]
            za0 = out_pts[i, 2] + out_pts[i, 3]
            za1 = out_pts[i + 1, 2] + out_pts[i + 1, 3]
            za2 = out_pts[i + 2, 2] + out_pts[i + 2, 3]
            c1 = math.degrees(math.atan2(za1 - za0, math.hypot(s1x, s1y)))
            c2 = math.degrees(math.atan2(za2 - za1, math.hypot(s2x, s2y)))
            cr = abs(s1x * s2y - s1y * s2x)
            dt = s1x * s2x + s1y * s2y
            turning = abs(math.degrees(math.atan2(cr, dt)))
            if turning > 45.0:
                j4 += turning
            dc = abs(c2 - c1)
            if dc > 45.0:
                j4 += dc
        return 5.0 * j1 + 1.0 * j2 + 10.0 * j3 + 1.0 * j4, coll + missing

    @njit(fastmath=fastmath, cache=False)
    def all_of(vs, reps, n, start, goal, ext, zl, zh, zmin, zmax, h, x0, y0, dx, dy, thr, pts):
        # The loop over the vectors inside compiled code, as Scarab's bench
        # loops in Rust: no Python call per evaluation.
        acc = 0.0
        for _ in range(reps):
            for k in range(vs.shape[0]):
                c, _v = cost(vs[k], n, start, goal, ext, zl, zh, zmin, zmax, h, x0, y0, dx, dy, thr, pts)
                acc += c
        return acc

    return cost, all_of


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=1.0)
    ap.add_argument("--scarab", default=os.path.join(ROOT, "target", "release", "scarab"))
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="scarab-numba-")
    dump = os.path.join(tmp, "spso.json")
    subprocess.run([a.scarab, "bench", "--dump", dump, "--seconds", str(a.seconds)], check=True,
                   capture_output=True)
    d = json.load(open(dump))
    h = np.fromfile(os.path.join(tmp, d["heights"]), dtype="<f4").astype(np.float64).reshape(d["ny"], d["nx"])
    vs = np.array(d["vectors"], dtype=np.float64)
    args = (d["waypoints"], np.array(d["start"], dtype=np.float64), np.array(d["goal"], dtype=np.float64),
            np.array(d["extent"], dtype=np.float64), float(d["z_min"]), float(d["ceiling"]),
            float(d["z_min"]), float(d["z_max"]), h, float(d["x0"]), float(d["y0"]), float(d["dx"]),
            float(d["dy"]), np.array(d["threats"], dtype=np.float64))
    pts = np.zeros((d["waypoints"] + 2, 4))
    print(f"scarab (f32, single thread, this run): {d['scarab_evals_per_s']:,.0f} evaluations/s")
    for fm in (False, True):
        f, batch = make(fm)
        worst = 0.0
        for v, c, viol in zip(vs, d["costs"], d["violations"]):
            nc, nv = f(v, *args, pts)
            if viol == 0.0 and nv == 0.0:
                worst = max(worst, abs(nc - c) / abs(c))
            elif (viol == 0.0) != (nv == 0.0):
                sys.exit(f"feasibility differs: scarab {viol}, numba {nv}")
        if worst > 1e-4:
            sys.exit(f"costs differ from Scarab's by {worst:.2e} relative")
        batch(vs, 1, *args, pts)  # compile
        t0 = time.perf_counter()
        n = 0
        while time.perf_counter() - t0 < a.seconds:
            batch(vs, 16, *args, pts)
            n += 16 * len(vs)
        r = n / (time.perf_counter() - t0)
        print(f"numba {'fastmath' if fm else 'plain   '} (f64): {r:,.0f} evaluations/s "
              f"(agrees with Scarab within {worst:.1e}); Scarab / numba = {d['scarab_evals_per_s'] / r:.2f}")


if __name__ == "__main__":
    main()
