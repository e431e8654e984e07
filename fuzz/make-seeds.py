#!/usr/bin/env python3
"""Writes the committed seed corpus (fuzz/seeds/TARGET/): valid frames and
request payloads hand-encoded here (postcard varints, COBS, CRC-32C), so
that the fuzzer starts past the CRC gates. The blob seed comes from
`scarab scenario build` (see scripts/fuzz.sh)."""
import os

HERE = os.path.dirname(os.path.abspath(__file__))


def crc32c(data):
    crc = 0xFFFFFFFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = (crc >> 1) ^ (0x82F63B78 if crc & 1 else 0)
    return crc ^ 0xFFFFFFFF


def cobs(data):
    out, block = bytearray(), bytearray()
    for b in data:
        if b == 0:
            out += bytes([len(block) + 1]) + block
            block = bytearray()
        else:
            block.append(b)
            if len(block) == 254:
                out += bytes([255]) + block
                block = bytearray()
    out += bytes([len(block) + 1]) + block
    return bytes(out)


def varint(n):
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        out.append(b | (0x80 if n else 0))
        if not n:
            return bytes(out)


def frame(payload):
    return cobs(payload + crc32c(payload).to_bytes(4, "little")) + b"\0"


def env(seq, body):
    return bytes([1]) + varint(seq) + body


payloads = {
    "ping": env(1, varint(0)),
    "upload-begin": env(2, varint(1) + varint(1000) + varint(0xDEADBEEF)),
    "upload-chunk": env(3, varint(2) + varint(0xFFFFFF00) + varint(4) + b"\x01\x02\x03\x04"),
    "upload-end": env(4, varint(3)),
    # Plan: algorithm Emsdbo (2), seed, evaluations, pop, iterations None, deadline Some(500), progress_every
    "plan": env(5, varint(8) + varint(2) + varint(7) + varint(30000) + varint(30) + b"\x00" + b"\x01" + varint(500) + varint(10)),
    "cancel": env(6, varint(9)),
    "status": env(7, varint(10)),
}
for name, p in payloads.items():
    with open(os.path.join(HERE, "seeds", "request_decode", name), "wb") as f:
        f.write(p)
    with open(os.path.join(HERE, "seeds", "deframer", name), "wb") as f:
        # First byte: the chunk size; then noise, the frame, a broken copy.
        broken = bytearray(frame(p))
        broken[1] ^= 0x10
        f.write(bytes([7]) + b"\x01\x02noise\x00" + frame(p) + bytes(broken) + frame(p))
for name, size in [("a", 64), ("b", 256), ("c", 1024)]:
    for t in ("scenario_plan", "blob_roundtrip"):
        with open(os.path.join(HERE, "seeds", t, name), "wb") as f:
            f.write(bytes((i * 37 + size) % 251 for i in range(size)))
