#!/usr/bin/env python3
"""End-to-end test of `scarab companion` against a vehicle made of MAVSDK's
vehicle-side plugins (tests/companion/vehicle.py) and a ground station made
of pymavlink, over seeded random scenarios on real DEMs (the safety check's
draw, within the board's capacities).

Each scenario runs one companion and one vehicle through these events:
1. the ground station draws an exclusion circle across the remaining route,
   mid-flight: the companion must replan, upload, verify and set the current
   item, and the mission the vehicle then holds, flown from where it was, is
   checked with the independent safety check's code (tests/safety/check.py:
   the source DEM through GDAL, geodesics through PROJ): above the ground by
   the band, under the ceiling, outside the scenario's zones and the circle
   (a wall from the ground up), within the turn and climb limits;
2. (odd seeds) a polygon drawn across the route instead: the same checks
   against the polygon itself (shapely);
3. the fence cleared: the companion logs the zone removed, and uploads
   nothing for it;
4. a circle drawn over the vehicle itself: no FEASIBLE route exists (it is
   inside a wall), the companion must pause and upload nothing.
In every third scenario from 1 the replan's upload meets a link cut after
two items, from 2 a busy autopilot (MISSION_ACK DENIED), injected by a proxy
on the link: the companion must log the failed upload and pause, the vehicle
keep its verified mission, and the next upload be verified.

Prints a line per event and the figures (time from the fence upload to the
verified mission, share FEASIBLE, items per upload); exits 1 on a failure.
"""

import argparse
import json
import math
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
import types

import numpy as np
from pymavlink import mavutil
from shapely.geometry import LineString, Polygon

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tests", "safety"))
import check  # noqa: E402  (the independent safety check's code)

SCARAB = os.path.join(ROOT, "target", "release", "scarab")
VEHICLE = os.path.join(ROOT, "tests", "companion", "vehicle.py")
SPEED = 10.0
FAULTS = True


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


class Proxy:
    """The link between the companion and the vehicle, with faults on call:
    `arm("deny")` answers the companion's next mission upload (MISSION_COUNT)
    with MISSION_ACK MAV_MISSION_DENIED in the vehicle's name, as a busy
    autopilot does, and forwards nothing of it; `arm("cut")` lets the upload
    start, then closes both sides after two items have passed (the link lost
    mid-upload), and takes the companion's next connection. What the
    companion sends is parsed by pymavlink."""

    def __init__(self, vehicle_port):
        self.vehicle_port = vehicle_port
        self.port = free_port()
        self.fault, self.done = None, []
        self.lock = threading.Lock()
        self.srv = socket.socket()
        self.srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.srv.bind(("127.0.0.1", self.port))
        self.srv.listen(4)
        threading.Thread(target=self.serve, daemon=True).start()

    def arm(self, fault):
        with self.lock:
            self.fault = fault

    def serve(self):
        while True:
            try:
                comp, _ = self.srv.accept()
            except OSError:
                return
            try:
                veh = socket.create_connection(("127.0.0.1", self.vehicle_port), timeout=5)
            except OSError:
                comp.close()
                continue
            veh.settimeout(None)
            threading.Thread(target=self.pipe, args=(veh, comp, None), daemon=True).start()
            self.pipe(comp, veh, comp)

    def pipe(self, src, dst, comp):
        """Bytes from `src` to `dst`; from the companion (`comp` set), with
        the faults."""
        mav = mavutil.mavlink.MAVLink(None)
        mav.robust_parsing = True
        reply = mavutil.mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        items = 0
        try:
            while True:
                b = src.recv(4096)
                if not b:
                    break
                if comp is None:
                    dst.sendall(b)
                    continue
                msgs = mav.parse_buffer(b) or []
                counts = [m for m in msgs if m.get_type() == "MISSION_COUNT"
                          and getattr(m, "mission_type", 0) == 0]
                with self.lock:
                    fault = self.fault
                    if counts and fault == "deny":
                        self.fault = None
                        self.done.append(("deny", time.time()))
                        ack = mavutil.mavlink.MAVLink_mission_ack_message(
                            1, 191, mavutil.mavlink.MAV_MISSION_DENIED, 0)
                        comp.sendall(ack.pack(reply))
                        continue
                    if counts and fault == "cut":
                        self.fault = "cutting"
                    if self.fault == "cutting":
                        items += sum(1 for m in msgs if m.get_type() == "MISSION_ITEM_INT")
                        if items >= 2:
                            self.fault = None
                            self.done.append(("cut", time.time()))
                            dst.sendall(b)
                            break
                dst.sendall(b)
        except OSError:
            pass
        for s in (src, dst):
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            s.close()


class Run:
    """One companion, one vehicle (behind a [`Proxy`]), one ground station."""

    def __init__(self, toml, work, seed):
        self.work = work
        self.tcp, self.udp = free_port(), free_port()
        self.status = free_port()
        self.state = os.path.join(work, "vehicle.jsonl")
        self.logf = os.path.join(work, "companion.jsonl")
        self.veh = subprocess.Popen(
            [sys.executable, VEHICLE, "--companion", f"tcpin://127.0.0.1:{self.tcp}",
             "--gcs", f"udpin://127.0.0.1:{self.udp}", "--speed", str(SPEED),
             "--state", self.state, "--duration", "240"],
            stdout=subprocess.DEVNULL, stderr=open(os.path.join(work, "vehicle.err"), "w"))
        time.sleep(0.8)
        self.proxy = Proxy(self.tcp)
        self.comp = subprocess.Popen(
            [SCARAB, "companion", "--mavlink", f"tcpout:127.0.0.1:{self.proxy.port}", "--scenario", toml,
             "--log", self.logf, "--duration", "200", "--seed", str(seed),
             "--status", f"127.0.0.1:{self.status}"],
            stdout=subprocess.DEVNULL, stderr=open(os.path.join(work, "companion.err"), "w"))
        self.gcs = mavutil.mavlink_connection(f"udpout:127.0.0.1:{self.udp}", source_system=255,
                                              source_component=190)
        # A ground station's heartbeat at 1 Hz, as QGC sends it (MAVSDK's
        # vehicle side drops and finds again a silent one, and has been
        # seen to abort doing so).
        self.alive = True
        self.lock = threading.Lock()

        def beat():
            while self.alive:
                with self.lock:
                    self.gcs.mav.heartbeat_send(6, 8, 0, 0, 0)
                time.sleep(1.0)
        threading.Thread(target=beat, daemon=True).start()

    def close(self):
        self.alive = False
        for p in (self.comp, self.veh):
            p.kill()
            p.wait()

    def events(self):
        try:
            return [json.loads(l) for l in open(self.logf) if l.strip()]
        except FileNotFoundError:
            return []

    def vehicle(self):
        last, items = None, None
        try:
            for l in open(self.state):
                s = json.loads(l)
                last = s
                if s.get("items") is not None:
                    items = s["items"]
        except FileNotFoundError:
            pass
        return last, items

    def wait_event(self, name, after, timeout=30.0, pred=lambda e: True):
        t = time.time()
        while time.time() - t < timeout:
            ev = self.events()
            for e in ev[after:]:
                if e["event"] == name and pred(e):
                    return e, ev
            time.sleep(0.1)
        return None, self.events()

    def upload_fence(self, items):
        """The fence `items` through the mission protocol (pymavlink), read
        back and sent again (3 times at most) when the vehicle does not hold
        it: MAVSDK's vehicle side has been seen to acknowledge a fence upload
        that crossed the companion's download, and keep nothing."""
        for _ in range(3):
            if self._upload_fence(items) and self.fence_count() == len(items):
                return True
            time.sleep(0.5)
        return False

    def fence_count(self):
        with self.lock:
            self.gcs.mav.mission_request_list_send(1, 1, mavutil.mavlink.MAV_MISSION_TYPE_FENCE)
        r = self.gcs.recv_match(type="MISSION_COUNT", blocking=True, timeout=2)
        if r is not None:
            with self.lock:
                self.gcs.mav.mission_ack_send(1, 1, 0, mavutil.mavlink.MAV_MISSION_TYPE_FENCE)
        return None if r is None else r.count

    def _upload_fence(self, items):
        m = self.gcs.mav
        FENCE = mavutil.mavlink.MAV_MISSION_TYPE_FENCE
        for _ in range(20):
            self.gcs.mav.heartbeat_send(6, 8, 0, 0, 0)
            if self.gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=0.3):
                break
        with self.lock:
            m.mission_count_send(1, 1, len(items), FENCE)
        t = time.time()
        while time.time() - t < 10:
            r = self.gcs.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"],
                                    blocking=True, timeout=1)
            if r is None:
                if not items:
                    m.mission_count_send(1, 1, 0, FENCE)
                continue
            if r.get_type() == "MISSION_ACK":
                return r.type == 0
            it = items[r.seq]
            with self.lock:
                    m.mission_item_int_send(1, 1, r.seq, 5, it["command"], 0, 1, it["param1"], 0, 0, 0,
                                        int(round(it["lat"] * 1e7)), int(round(it["lon"] * 1e7)), 0.0,
                                        FENCE)
        return False


def independent(dem, sc, items, home_lat_lon, fence):
    """The safety check's margins of the mission `items` flown from its first item."""
    home_x, home_y = dem.from_lonlat(home_lat_lon[1], home_lat_lon[0])
    home_real = float(dem.bilinear(np.array([home_x]), np.array([home_y]))[0])
    ns = [types.SimpleNamespace(command=it["command"], frame=it["frame"], x=it["x"] * 1e-7,
                                y=it["y"] * 1e-7, z=it["z"], param1=it.get("param1", 0.0))
          for it in items if it["frame"] != 2]
    # The LAND item descends at the goal: the check ends at the last waypoint.
    ns = [n for n in ns if n.command in (16, 22)]
    xs, ys, lats, lons, alts, along = check.flown_samples(dem, ns, home_real)
    agl = alts - dem.bilinear(xs, ys)
    z_min, z_max = sc["band"]
    zones = list(sc["zones"])
    out = {"low": float(np.nanmin(agl) - z_min), "high": float(z_max - np.nanmax(agl)),
           "zone": check.zone_margin(dem, zones, xs, ys, lats, lons, alts) if zones else math.inf,
           "turn": sc["turn_max"] - check.worst_turn(ns), "climb": sc["climb_max"] - check.worst_climb(ns),
           "samples": int(len(agl))}
    if fence[0] == "circle":
        (_, lat, lon, r) = fence
        _, _, d = check.GEOD.inv(np.full_like(lons, lon), np.full_like(lats, lat), lons, lats)
        out["fence"] = float(np.min(d) - r)
    elif fence[0] == "polygon":
        # Distances on a local plane (metres east, north of the first vertex).
        lat0, lon0 = fence[1][0]
        k = math.cos(math.radians(lat0)) * 111_320.0
        poly = Polygon([((lo - lon0) * k, (la - lat0) * 110_574.0) for la, lo in fence[1]])
        line = LineString([((lo - lon0) * k, (la - lat0) * 110_574.0) for la, lo in zip(lats, lons)])
        out["fence"] = -poly.intersection(line).length if line.intersects(poly) else float(poly.distance(line))
    return out


def ok_margins(m):
    tol = check.TOL
    return (m["low"] >= -tol and m["high"] >= -tol and m["zone"] >= -tol and m["fence"] >= -tol
            and m["turn"] >= -check.TURN_TOL and m["climb"] >= -check.TURN_TOL)


def one(seed, k, dems, work, sources, figures):
    src, sc, rng = check.scenario(seed, k, dems, sources=sources)
    if sc is None:
        print(f"scenario {k}: no draw")
        return []
    dem = dems[src[0]]
    toml = os.path.join(work, f"s{k}.toml")
    open(toml, "w").write(check.board_toml(sc))
    run = Run(toml, work, seed * 100 + k)
    fails = []
    try:
        e, ev = run.wait_event("verified", 0, timeout=40)
        if e is None:
            err = open(os.path.join(work, "companion.err")).read()[-600:]
            return [f"scenario {k} ({src[0]}): no first mission verified: {err}"]
        # Fly a while: to the second waypoint.
        t = time.time()
        while time.time() - t < 40:
            st, items = run.vehicle()
            if st and st["cur"] >= 2 and items:
                break
            time.sleep(0.2)
        st, items = run.vehicle()
        nav = [(it["x"] * 1e-7, it["y"] * 1e-7) for it in items if it["command"] in (16, 22)]
        home = nav[0]
        # Event 1 (or 2): a zone across the rest of the route: from where the
        # vehicle is through the navigation items from the current one on
        # (by item number: DO items between them are not points).
        pos = st["pos"]
        rest = [(pos[0], pos[1])] + [(it["x"] * 1e-7, it["y"] * 1e-7) for it in items
                                     if it["command"] in (16, 22) and it["seq"] >= st["cur"]]
        lens = [check.GEOD.inv(a[1], a[0], b[1], b[0])[2] for a, b in zip(rest, rest[1:])]
        total = sum(lens)
        want, acc = 0.5 * total, 0.0
        centre = rest[-1]
        for (a, b), l in zip(zip(rest, rest[1:]), lens):
            if acc + l >= want:
                f = (want - acc) / l
                centre = (a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f)
                break
            acc += l
        r = min(60.0, max(15.0, 0.12 * total))
        n0 = len(run.events())
        up0 = run.vehicle()[0]["uploads"]
        # The replan's upload meets a fault on the link: every third
        # scenario from 1 a link cut mid-upload, from 2 a busy autopilot.
        fault = {1: "cut", 2: "deny"}.get(k % 3) if FAULTS else None
        if fault:
            run.proxy.arm(fault)
        t_fence = time.time()
        if k % 2 == 0:
            fence = ("circle", centre[0], centre[1], r)
            ok = run.upload_fence([{"command": 5004, "lat": centre[0], "lon": centre[1], "param1": r}])
        else:
            dlat, dlon = r / 110_574.0, r / (111_320.0 * math.cos(math.radians(centre[0])))
            verts = [(centre[0] - dlat, centre[1] - dlon), (centre[0] - dlat, centre[1] + dlon),
                     (centre[0] + dlat, centre[1] + 0.3 * dlon), (centre[0] + dlat, centre[1] - dlon)]
            fence = ("polygon", verts)
            ok = run.upload_fence([{"command": 5002, "lat": la, "lon": lo, "param1": 4} for la, lo in verts])
        if not ok:
            fails.append(f"scenario {k}: the ground station's fence upload was not accepted")
            return fails
        e, ev = run.wait_event("verified", n0, timeout=45 if fault else 30)
        if e is not None:
            run.wait_event("current", n0, timeout=8)
            ev = run.events()
        if fault:
            hit = [d for d in run.proxy.done if d[0] == fault]
            after = ev[n0:]
            first_verified = next((i for i, x in enumerate(after) if x["event"] == "verified"), len(after))
            before = after[:first_verified]
            paused = any(x["event"] == "paused" for x in before)
            failed = any(x["event"] == "error" and "upload" in x.get("what", "") for x in before)
            uploaded = sum(1 for x in after if x["event"] == "uploaded")
            ups = run.vehicle()[0]["uploads"] - up0
            if not hit:
                fails.append(f"scenario {k}: the {fault} fault was never met")
            elif not (paused and failed):
                fails.append(f"scenario {k}: after the {fault} the companion did not log the failed "
                             f"upload and pause before its next mission: {[x['event'] for x in before]}")
            elif ups != uploaded:
                fails.append(f"scenario {k}: the vehicle took {ups} missions, the companion completed "
                             f"{uploaded} uploads: an unverified one was kept")
            else:
                print(f"scenario {k}: a {fault} during the upload: failed upload logged, paused, "
                      f"the vehicle kept its verified mission; next upload verified")
        replans = [x for x in ev[n0:] if x["event"] == "replan"]
        feasible = bool(replans) and replans[-1]["feasible"]
        if e is None:
            figures.append({"k": k, "dem": src[0], "feasible": False, "ms": None, "items": None})
            paused = any(x["event"] == "paused" for x in ev[n0:])
            fails.append(f"scenario {k} ({src[0]}, {fence[0]}): no verified mission after the fence "
                         f"(replans {[x.get('feasible') for x in replans]}, paused {paused})")
        else:
            ms = (time.time() - t_fence) * 1000.0
            cur = [x for x in ev[n0:] if x["event"] == "current"]
            time.sleep(1.5)
            st2, items2 = run.vehicle()
            m = independent(dem, sc, items2, home, fence)
            figures.append({"k": k, "dem": src[0], "feasible": True, "items": e["items"],
                            "ms_change_to_verified": (e["t"] - replans[0]["t"]) * 1000.0 + replans[0]["ms"]
                            if replans else ms, "kind": fence[0], "fault": fault})
            line = (f"scenario {k} ({src[0]}, {fence[0]} r {r:.0f} m): replanned, {e['items']} items verified, "
                    f"current {cur[-1]['seq'] if cur else None}; margins low {m['low']:.2f} high {m['high']:.2f} "
                    f"zone {m['zone']:.2f} fence {m['fence']:.2f} turn {m['turn']:.2f} climb {m['climb']:.2f}")
            print(line)
            if st2["uploads"] < 2:
                fails.append(f"scenario {k}: the vehicle holds no new mission")
            if not cur or cur[-1]["seq"] != 1:
                fails.append(f"scenario {k}: the current item was not set to the new route's first (item 1): {cur}")
            if not ok_margins(m):
                fails.append(f"scenario {k}: the uploaded mission breaches: {line}")
            # The operator's console on the companion's status line sees the
            # route flown and cannot change it.
            con = subprocess.run([SCARAB, "console", "--tcp", f"127.0.0.1:{run.status}", "--script", "-"],
                                 input="status\nget\nclear-threats\n", capture_output=True, text=True,
                                 timeout=60)
            shown = con.stdout + con.stderr
            if "FEASIBLE" not in shown or "only shows the companion's state" not in shown:
                fails.append(f"scenario {k}: the console on --status did not show the route "
                             f"or took a change: {shown[-400:]}")
        # Event 3: the fence item removed (replaced by a circle 20 km away:
        # MAVSDK's vehicle side aborts on an upload of 0 items).
        n1 = len(run.events())
        up1 = run.vehicle()[0]["uploads"]
        run.upload_fence([{"command": 5004, "lat": home[0] + 0.2, "lon": home[1], "param1": 10.0}])
        e, ev = run.wait_event("zone_removed", n1, timeout=10)
        if e is None:
            fails.append(f"scenario {k}: clearing the fence logged no zone_removed")
        time.sleep(0.5)
        if run.vehicle()[0]["uploads"] != up1:
            fails.append(f"scenario {k}: a removed zone caused an upload")
        else:
            print(f"scenario {k}: fence item removed, zone removed, nothing uploaded")
        # Event 4: a circle over the vehicle: nothing can be FEASIBLE.
        n2 = len(run.events())
        st, _ = run.vehicle()
        up2 = st["uploads"]
        # 300 m: MAVSDK's vehicle does not pause, and at 10 m/s it stays
        # inside for the 10 s judged here.
        t_in = time.time()
        run.upload_fence([{"command": 5004, "lat": st["pos"][0], "lon": st["pos"][1], "param1": 300.0}])
        e, ev = run.wait_event("paused", n2, timeout=20)
        time.sleep(max(0.0, 10.0 - (time.time() - t_in)))
        t_base = e["t"] - (time.time() - t_in) if e else 0.0
        inside = [x for x in run.events()[n2:] if x["event"] in ("replan", "uploaded")]
        replans = [x for x in inside if x["event"] == "replan"]
        if e is None:
            fails.append(f"scenario {k}: a zone over the vehicle did not pause it (replans {replans})")
        elif any(x.get("feasible") for x in replans):
            fails.append(f"scenario {k}: a replan inside a wall was called FEASIBLE")
        elif run.vehicle()[0]["uploads"] != up2:
            fails.append(f"scenario {k}: a mission was uploaded while no route was FEASIBLE")
        else:
            print(f"scenario {k}: a zone over the vehicle: {len(replans)} replans INFEASIBLE, paused "
                  f"(by {e.get('by')}), nothing uploaded")
    finally:
        run.close()
    return fails


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seed", type=int, default=36)
    ap.add_argument("--scenarios", type=int, default=4)
    ap.add_argument("--keep", help="work in this folder and keep it (logs of each run)")
    ap.add_argument("--only", type=int, help="run scenario K alone")
    ap.add_argument("--no-faults", action="store_true",
                    help="no faults on the link (for the figures of clean fence events)")
    a = ap.parse_args()
    global FAULTS
    FAULTS = not a.no_faults
    sources = [s for s in check.SOURCES if s[0] in ("christmas", "white-mountains")]
    dems = {s[0]: check.Dem(s[1], s[2]) for s in sources}
    fails, figures = [], []
    with tempfile.TemporaryDirectory(prefix="scarab-companion-") as tmp:
        root = a.keep or tmp
        for k in ([a.only] if a.only is not None else range(a.scenarios)):
            work = os.path.join(root, str(k))
            os.makedirs(work)
            fails += one(a.seed, k, dems, work, sources, figures)
    done = [f for f in figures if f["feasible"]]
    for label, sel in (("clean link", lambda f: not f.get("fault")), ("a fault on the link", lambda f: f.get("fault"))):
        ms = sorted(f["ms_change_to_verified"] for f in done
                    if sel(f) and f.get("ms_change_to_verified") is not None)
        if ms:
            print(f"{label}: {len(ms)} events, replan start to verified: median {np.median(ms):.0f} ms, "
                  f"max {max(ms):.0f} ms")
    print(f"fence events: {len(figures)}, replanned and verified {len(done)}; items per upload "
          f"{[f['items'] for f in done]}")
    for f in fails:
        print("FAIL:", f)
    sys.exit(1 if fails else 0)


if __name__ == "__main__":
    main()
