#!/usr/bin/env python3
"""Prints the ziggurat tables of crates/core/src/rng/ziggurat.rs (Marsaglia &
Tsang 2000, 128 layers), computed in double precision and rounded to f32 bit
patterns. Run it to check the committed tables:

    python3 scripts/ziggurat-tables.py | diff - <(sed -n '/^pub const KN/,$p' crates/core/src/rng/ziggurat.rs)
"""
import math
import struct

dn = 3.442619855899
tn = dn
vn = 9.91256303526217e-3
m1 = 2147483648.0
q = vn / math.exp(-0.5 * dn * dn)
kn, wn, fn = [0] * 128, [0.0] * 128, [0.0] * 128
kn[0], kn[1] = int((dn / q) * m1), 0
wn[0], wn[127] = q / m1, dn / m1
fn[0], fn[127] = 1.0, math.exp(-0.5 * dn * dn)
for i in range(126, 0, -1):
    dn = math.sqrt(-2.0 * math.log(vn / dn + math.exp(-0.5 * dn * dn)))
    kn[i + 1] = int((dn / tn) * m1)
    tn = dn
    fn[i] = math.exp(-0.5 * dn * dn)
    wn[i] = dn / m1


def bits(x):
    return struct.unpack("<I", struct.pack("<f", x))[0]


def table(name, doc, vals):
    print(f"pub const {name}: [u32; 128] = [")
    for i in range(0, 128, 6):
        print("    " + ", ".join(f"{v:#010x}" for v in vals[i:i + 6]) + ",")
    print("];")


table("KN", "", kn)
print()
print("/// Layer widths divided by 2^31, as `f32` bits.")
table("WN_BITS", "", [bits(v) for v in wn])
print()
print("/// Density at the layers' edges, as `f32` bits.")
table("FN_BITS", "", [bits(v) for v in fn])
