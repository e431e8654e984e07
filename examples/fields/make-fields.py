#!/usr/bin/env python3
"""Writes the three example fields as GeoJSON in longitude/latitude.

The shapes are drawn in the bundled DEM's grid (GDA94 / MGA zone 48,
EPSG:28348) and converted with pyproj to GDA94 geographic (EPSG:4283), the
DEM's own datum, so that the fields sit where they were drawn.
Run: python3 examples/fields/make-fields.py (needs pyproj).
"""
import json
import math
import os

from pyproj import Transformer

T = Transformer.from_crs("EPSG:28348", "EPSG:4283", always_xy=True)
HERE = os.path.dirname(os.path.abspath(__file__))


def ring(pts):
    out = [list(T.transform(e, n)) for e, n in pts]
    out.append(out[0])
    return [[round(c[0], 8), round(c[1], 8)] for c in out]


def rect(cx, cy, w, h, deg):
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    return [(cx + x * c - y * s, cy + x * s + y * c)
            for x, y in [(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)]]


def write(name, features):
    doc = {"type": "FeatureCollection", "features": features}
    with open(os.path.join(HERE, name), "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")


def feature(rings, kind="field", **props):
    return {"type": "Feature", "properties": {"kind": kind, **props},
            "geometry": {"type": "Polygon", "coordinates": [ring(r) for r in rings]}}


# 1. A convex field on the slope south of the ridge (about 36 m of rise).
slope = [(567060, 8840010), (567240, 8840030), (567230, 8840190), (567070, 8840180)]
write("slope.geojson", [feature([slope], name="slope")])

# 2. An L-shaped field on the plateau.
ell = [(567410, 8840110), (567620, 8840110), (567620, 8840190), (567500, 8840190),
       (567500, 8840310), (567410, 8840310)]
write("l-shape.geojson", [feature([ell], name="l-shape")])

# 3. A field with a pond in it; a zone stands beside it (in hole.toml).
outer = [(567310, 8839510), (567500, 8839520), (567510, 8839700), (567320, 8839710)]
pond = [(567380 + 25 * math.cos(a), 8839610 + 18 * math.sin(a))
        for a in [k * 2 * math.pi / 16 for k in range(16)]]
write("hole.geojson", [feature([outer, pond[::-1]], name="pond-field")])
