#!/usr/bin/env python3
"""A vehicle for `scarab companion`'s end-to-end test, made only of MAVSDK's
vehicle-side plugins (MissionRawServer, TelemetryServer): nobody in Scarab
wrote its mission protocol.

It listens for the companion on --companion (a MAVSDK URL, e.g.
tcpin://0.0.0.0:5760) and for a ground station on --gcs (udpin://...). It
holds the last mission uploaded, flies it at --speed m/s in straight 3D
lines from item to item (NAV_TAKEOFF, NAV_WAYPOINT, NAV_LAND; other items
are passed at once), publishes its position (GLOBAL_POSITION_INT) and home,
and reports MISSION_CURRENT through MissionRawServer. A fence the ground
station uploads is answered by MissionRawServer and can be downloaded.

Its differences from a real autopilot, which the scripted peers of the Rust
tests cover: it ignores MAV_CMD_DO_SET_MISSION_CURRENT and DO_PAUSE_CONTINUE
(the companion falls back to MISSION_SET_CURRENT, and logs a pause it could
not confirm), sends MISSION_CURRENT only on change, reports a generic
autopilot, hands a failed upload and a fence to the mission callback, and
resets its current item to 0 on a fence upload (this script flies on). Its state goes to --state as JSON lines (position, current item,
mission) for the test to read.
"""

import argparse
import json
import math
import sys
import threading
import time

from mavsdk import ComponentType, Configuration, Mavsdk
from mavsdk.plugins.mission_raw_server import MissionRawServer
from mavsdk.plugins.telemetry_server import Heading, Position, TelemetryServer, VelocityNed

R_EARTH = 6_371_000.0


def step_towards(pos, target, dist):
    """`pos` moved `dist` metres towards `target` (lat, lon, rel alt)."""
    lat0 = math.radians(pos[0])
    dn = math.radians(target[0] - pos[0]) * R_EARTH
    de = math.radians(target[1] - pos[1]) * R_EARTH * math.cos(lat0)
    du = target[2] - pos[2]
    d = math.sqrt(dn * dn + de * de + du * du)
    if d <= dist or d < 1e-6:
        return list(target), True, (dn, de, du)
    f = dist / d
    return [pos[0] + math.degrees(dn * f / R_EARTH),
            pos[1] + math.degrees(de * f / (R_EARTH * math.cos(lat0))),
            pos[2] + du * f], False, (dn, de, du)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--companion", required=True)
    ap.add_argument("--gcs")
    ap.add_argument("--speed", type=float, default=10.0)
    ap.add_argument("--home-amsl", type=float, default=0.0)
    ap.add_argument("--state", required=True)
    ap.add_argument("--duration", type=float, default=300.0)
    a = ap.parse_args()

    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.AUTOPILOT))
    for url in filter(None, [a.companion, a.gcs]):
        r = sdk.add_any_connection(url)
        print(f"vehicle: {url}: {r}", file=sys.stderr, flush=True)
    comp = sdk.server_component()
    mission = MissionRawServer(comp)
    telemetry = TelemetryServer(comp)

    lock = threading.Lock()
    st = {"items": [], "cur": 0, "pos": None, "home": None, "uploads": 0, "flying": False}

    def incoming(result, plan, _ud):
        # MissionRawServer hands a failed upload to this callback too, with
        # what it got before the link went (result TIMEOUT, 5): an autopilot
        # keeps the mission it had (ArduPilot and PX4 replace it only once
        # the last item is acknowledged).
        if int(result) != 1:
            print(f"vehicle: an upload that did not complete ({result}, {len(plan.mission_items)} items)"
                  " is dropped; the mission held stays", file=sys.stderr, flush=True)
            return
        # It hands a fence (or rally) upload to this callback too: it is not
        # the mission to fly.
        if not plan.mission_items or any(i.mission_type != 0 or 5000 <= i.command <= 5004
                                         for i in plan.mission_items):
            print(f"vehicle: a plan of {len(plan.mission_items)} items that is not a mission",
                  file=sys.stderr, flush=True)
            with lock:
                st["fence_at"] = time.time()
            return
        with lock:
            items = [dict(seq=i.seq, command=i.command, frame=i.frame, x=i.x, y=i.y, z=i.z,
                          param1=i.param1) for i in plan.mission_items]
            st["items"] = items
            st["cur"] = 0
            st["uploads"] += 1
            if st["pos"] is None and items:
                first = next((it for it in items if it["frame"] != 2), None)
                if first:
                    st["home"] = [first["x"] * 1e-7, first["y"] * 1e-7]
                    st["pos"] = [first["x"] * 1e-7, first["y"] * 1e-7, 0.0]
            st["flying"] = True
        print(f"vehicle: mission of {len(plan.mission_items)} items ({result})", file=sys.stderr, flush=True)

    def current_changed(item, _ud):
        with lock:
            # MissionRawServer sets its current item to 0 when a fence is
            # uploaded, as if a new mission had come: an autopilot keeps
            # flying its mission (the vehicle flew back to its takeoff).
            if st.get("resync", 0) > 0:
                return  # MissionRawServer's own index, being stepped back up
            if item.seq == 0 and st["cur"] > 0 and time.time() - st.get("fence_at", 0.0) < 3.0:
                print(f"vehicle: current item reset to 0 by a fence upload: flying on to "
                      f"{st['cur']}", file=sys.stderr, flush=True)
                st["resync"] = st["cur"]
                return
            st["cur"] = item.seq
        print(f"vehicle: current item set to {item.seq}", file=sys.stderr, flush=True)

    mission.subscribe_incoming_mission(incoming)
    mission.subscribe_current_item_changed(current_changed)

    out = open(a.state, "w")
    t0 = time.time()
    last = time.time()
    vel = (0.0, 0.0, 0.0)
    while time.time() - t0 < a.duration:
        time.sleep(0.1)
        now = time.time()
        dt, last = now - last, now
        with lock:
            # Step MissionRawServer's index back to the item flown (it
            # reports MISSION_CURRENT from it), one a tick.
            if st.get("resync", 0) > 0:
                st["resync"] -= 1
                mission.set_current_item_complete()
            pos, items = st["pos"], st["items"]
            if pos is not None and st["flying"] and st["cur"] < len(items):
                it = items[st["cur"]]
                if it["frame"] == 2 or it["command"] not in (16, 21, 22):
                    st["cur"] += 1
                    mission.set_current_item_complete()
                else:
                    alt = 0.0 if it["command"] == 21 else it["z"]
                    target = [it["x"] * 1e-7, it["y"] * 1e-7, alt]
                    st["pos"], reached, d = step_towards(pos, target, a.speed * dt)
                    n = math.sqrt(sum(v * v for v in d)) or 1.0
                    vel = tuple(v / n * a.speed for v in d)
                    if reached:
                        st["cur"] += 1
                        mission.set_current_item_complete()
            pos, home, cur = st["pos"], st["home"], st["cur"]
            snapshot = {"t": round(now - t0, 3), "pos": pos, "cur": cur, "uploads": st["uploads"],
                        "items": st["items"] if int(now * 10) % 10 == 0 else None}
        if pos is None:
            continue
        heading = math.degrees(math.atan2(vel[1], vel[0])) % 360.0 if (vel[0] or vel[1]) else 0.0
        try:
            telemetry.publish_position(
                Position(pos[0], pos[1], a.home_amsl + pos[2], pos[2]),
                VelocityNed(vel[0], vel[1], -vel[2]), Heading(heading))
            telemetry.publish_home(Position(home[0], home[1], a.home_amsl, 0.0))
        except Exception as e:  # a publish fails before anyone listens
            print(f"vehicle: {e}", file=sys.stderr, flush=True)
        out.write(json.dumps(snapshot) + "\n")
        out.flush()


if __name__ == "__main__":
    main()
