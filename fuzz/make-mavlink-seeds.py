#!/usr/bin/env python3
"""Seeds of the companion_mavlink fuzz target, written with pymavlink (which
shares no code with the `mavlink` crate): an autopilot's side of a fence
download (a circle and a polygon), of a mission upload (requests and the
final ack), a busy answer, a NaN vertex, and a count of 10,000.

    python3 fuzz/make-mavlink-seeds.py   # writes fuzz/seeds/companion_mavlink/
"""
import math
import os

from pymavlink.dialects.v20 import ardupilotmega as m

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "seeds", "companion_mavlink")
FENCE, MISSION = m.MAV_MISSION_TYPE_FENCE, m.MAV_MISSION_TYPE_MISSION
LAT, LON = -10.45, 105.65


def frames(msgs):
    mav = m.MAVLink(None, srcSystem=1, srcComponent=1)
    return b"".join(x.pack(mav) for x in msgs)


def item(seq, cmd, lat, lon, p1=0.0, kind=FENCE):
    to_int = lambda v: int(v * 1e7) if math.isfinite(v) else 0x7FFFFFFF
    return m.MAVLink_mission_item_int_message(
        191, 191, seq, 0, cmd, 0, 0, p1, 0, 0, 0, to_int(lat), to_int(lon), 0, kind)


def write(name, mode, body):
    with open(os.path.join(OUT, name), "wb") as f:
        f.write(bytes([mode]) + body)


os.makedirs(OUT, exist_ok=True)
fence = [item(0, 5004, LAT, LON, 40.0)] + [
    item(1 + k, 5002, LAT + 0.001 * math.cos(k), LON + 0.001 * math.sin(k), 4.0) for k in range(4)]
# mode 1: download a fence
write("fence-download", 1, frames([m.MAVLink_mission_count_message(191, 191, len(fence), FENCE)] + fence))
# mode 1, a NaN-like vertex and a polygon that says 3 vertices but has 2
bad = [item(0, 5002, float("nan"), LON, 3.0), item(1, 5002, LAT, LON, 3.0)]
write("fence-nan", 1, frames([m.MAVLink_mission_count_message(191, 191, 2, FENCE)] + bad))
# mode 1: a count of 10,000
write("fence-huge", 1, frames([m.MAVLink_mission_count_message(191, 191, 10000, FENCE)]))
# mode 2 + 4*3: upload 3 mission items; requests, then accepted
ups = [m.MAVLink_mission_request_int_message(191, 191, k, MISSION) for k in range(3)]
write("mission-upload", 2 + 4 * 3, frames(ups + [m.MAVLink_mission_ack_message(191, 191, 0, MISSION)]))
# mode 2 + 4*3: upload refused as busy (MAV_MISSION_DENIED)
write("mission-denied", 2 + 4 * 3, frames([m.MAVLink_mission_ack_message(191, 191, m.MAV_MISSION_DENIED, MISSION)]))
# mode 0: download with a CRC broken in the middle frame
good = frames([m.MAVLink_mission_count_message(191, 191, 2, MISSION)])
it = bytearray(frames([item(0, 16, LAT, LON, kind=MISSION)]))
it[-1] ^= 0xFF
write("mission-badcrc", 0, good + bytes(it) + frames([item(1, 16, LAT, LON, kind=MISSION)]))
print("wrote", len(os.listdir(OUT)), "seeds to", OUT)
