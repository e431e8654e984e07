#!/usr/bin/env python3
"""Independent check of Scarab's DEM readers against GDAL, sharing no code with them.

GDAL (through rasterio) writes one crop of the White Mountains heights in
every encoding a DEM arrives in: GeoTIFF uncompressed, LZW, Deflate, ZSTD and
PackBits, with predictors, in strips of one row and in tiles, BigTIFF, big
endian, as integers of 16 and 32 bits and floats of 32 and 64, with NODATA
as a number or as NaN or as GDAL's internal mask (in five layouts and
compressions: the same unknown ground), sparse (a tile left out, with and
without NODATA: unknown ground too), with the pixel-is-point raster type, south-up (row 0
south), stored as scaled
integers or with an offset (GDAL's band scale and offset), in feet (GDAL's
band unit type), and as ESRI ASCII grids (square cells, and GDAL's dx and
dy for cells that are not); then on seven national grids, each by its EPSG
code, as a PROJ string with no code (a user-defined projection) and as an
ESRI ASCII grid with GDAL's `.prj`, where the last two must give the coded
file's grid byte for byte (or, for a PROJ string whose projection the
registry has on several datums, be refused naming the code); a State Plane
zone in US survey feet against its metric twin. `scarab dem import` of each must
give the same grid, byte for byte, as the plain float GeoTIFF (the heights
are whole metres, so every encoding holds them exactly; the ASCII grid's
cell size has 12 decimals, so there the grid as the import reports it); the
encodings with holes must agree among themselves; encodings it does
not read (LERC, several bands, rotated) must be refused with an error that names
them, never read wrong.

    tests/safety/dem_formats.py [--scarab PATH]

Exits 1 on any mismatch.
"""
import argparse
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import warnings

import numpy as np
import pyproj
import rasterio
from rasterio.transform import from_origin
from rasterio.windows import Window

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TILE = os.path.join(ROOT, "tests", "data", "dems", "N44W072.hgt")

# name: creation options, how the stored values relate to the heights
# (scale, offset: stored = (height - offset) / scale), band unit type.
SAME = {
    "float32": (dict(dtype="float32"), None, None),
    "lzw": (dict(dtype="float32", compress="lzw"), None, None),
    "lzw-predictor3": (dict(dtype="float32", compress="lzw", predictor=3), None, None),
    "deflate": (dict(dtype="float32", compress="deflate"), None, None),
    "deflate-predictor2-int16": (dict(dtype="int16", compress="deflate", predictor=2), None, None),
    "zstd": (dict(dtype="float32", compress="zstd"), None, None),
    "packbits-int16": (dict(dtype="int16", compress="packbits"), None, None),
    "strips-of-one-row": (dict(dtype="float32", blockysize=1), None, None),
    "tiles-64": (dict(dtype="float32", tiled=True, blockxsize=64, blockysize=64), None, None),
    "tiles-deflate": (dict(dtype="float32", tiled=True, blockxsize=128, blockysize=128,
                           compress="deflate"), None, None),
    "bigtiff": (dict(dtype="float32", BIGTIFF="YES"), None, None),
    "big-endian": (dict(dtype="float32", ENDIANNESS="BIG"), None, None),
    "int16": (dict(dtype="int16"), None, None),
    "uint16": (dict(dtype="uint16"), None, None),
    "int32": (dict(dtype="int32"), None, None),
    "float64": (dict(dtype="float64"), None, None),
    "int16-nodata": (dict(dtype="int16", nodata=-32768), None, None),
    "float32-nan-nodata": (dict(dtype="float32", nodata=float("nan")), None, None),
    "pixel-is-point": (dict(dtype="float32"), None, None),
    "scaled-int16": (dict(dtype="int16"), (0.5, 0.0), None),
    "offset-int16": (dict(dtype="int16", nodata=-32768), (1.0, 250.0), None),
    "feet-float64": (dict(dtype="float64"), None, "ft"),
}
# GDAL's internal mask, in each layout and compression GDAL writes it in.
MASKED = {
    "mask-strips": dict(),
    "mask-tiles-deflate": dict(tiled=True, blockxsize=64, blockysize=64, compress="deflate"),
    "mask-strips-lzw": dict(compress="lzw"),
    "mask-tiles-zstd": dict(tiled=True, blockxsize=128, blockysize=128, compress="zstd"),
    "mask-strips-packbits": dict(compress="packbits", blockysize=7),
}
# EPSG code: the north-west corner of the crop in that CRS (inside its area).
# Whether the PROJ string alone (no datum) is ambiguous: the registry has the
# projection on datums that shift to WGS84 differently (Gauss-Krueger zone 3
# on DHDN, PD/83 and DB_REF; UTM 32N on International 1924 for ED50, ELD79
# and LGD2006), so the import must refuse it and name the code among them.
PROJECTED = {
    27700: (300000.0, 300000.0, False),    # OSGB 1936 / British National Grid
    2154: (700000.0, 6600000.0, False),    # RGF93 / Lambert-93
    28992: (150000.0, 450000.0, False),    # Amersfoort / RD New
    3035: (4321000.0, 3210000.0, False),   # ETRS89 / LAEA Europe
    2056: (2600000.0, 1200000.0, False),   # CH1903+ / LV95
    31467: (3500000.0, 5500000.0, True),   # DHDN / 3-degree Gauss-Kruger zone 3
    23032: (500000.0, 5000000.0, True),    # ED50 / UTM zone 32N
}
REFUSED = {
    "lerc": (dict(dtype="float32", compress="lerc"), "LERC"),
    "two-bands": (dict(dtype="float32", count=2), "2 bands"),
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scarab", default=os.path.join(ROOT, "target", "release", "scarab"))
    a = ap.parse_args()
    work = tempfile.mkdtemp(prefix="scarab-dem-formats-")
    with rasterio.open(TILE) as d:
        res = d.transform.a
        r0, c0 = 300, 300
        h = d.read(1)[r0:r0 + 160, c0:c0 + 200].astype(np.float64)
        t = from_origin(d.transform.c + c0 * res, d.transform.f - r0 * res, res, res)
    # Holes: NODATA must stay unknown in every encoding that can hold it.
    holes = np.zeros(h.shape, bool)
    holes[40:44, 50:57] = True
    base = dict(driver="GTiff", height=h.shape[0], width=h.shape[1], count=1, crs="EPSG:4326", transform=t)
    # South-up (row 0 south, a positive y scale), the same ground; rotated is refused.
    SAME["south-up"] = (dict(dtype="float32", transform=rasterio.Affine(t.a, 0, t.c, 0, -t.e, t.f + t.e * h.shape[0])),
                        None, None)
    REFUSED["rotated"] = (dict(dtype="float32", transform=t * rasterio.Affine.rotation(10)), "rotated")

    def imported(path):
        out = path + ".dem"
        p = subprocess.run([a.scarab, "dem", "import", path, "--out", out], capture_output=True, text=True)
        if p.returncode != 0:
            return None, (p.stderr.strip().splitlines() or ["?"])[-1]
        with open(out, "rb") as f:
            return hashlib.sha256(f.read()).hexdigest(), ""

    bad = 0
    want = None
    for name, (opts, scale_offset, unit) in SAME.items():
        kw = dict(base) | opts
        stored = h.copy()
        if scale_offset:
            scale, offset = scale_offset
            stored = (h - offset) / scale
        if unit == "ft":
            stored = h / 0.3048
        nodata = kw.get("nodata")
        if nodata is not None:
            stored[holes] = nodata
        if name == "south-up":
            stored = stored[::-1]
        path = os.path.join(work, name + ".tif")
        with rasterio.open(path, "w", **kw) as out:
            out.write(stored.astype(kw["dtype"]), 1)
            if scale_offset:
                out.scales, out.offsets = (scale_offset[0],), (scale_offset[1],)
            if unit:
                out.units = (unit,)
            if name == "pixel-is-point":
                out.update_tags(AREA_OR_POINT="Point")
        digest, err = imported(path)
        if name == "float32":
            want = digest
        ok = digest is not None and (nodata is not None or digest == want)
        print(f"  {name:26} {'same grid' if digest == want else ('read' if digest else 'REFUSED: ' + err)}")
        bad += not ok
    # With holes, the grids must agree among themselves.
    with_holes = {}
    for name, (opts, _, _) in SAME.items():
        if opts.get("nodata") is not None:
            with_holes[name] = imported(os.path.join(work, name + ".tif"))[0]
    if len(set(with_holes.values())) != 1:
        print(f"  grids with holes differ: {with_holes}")
        bad += 1
    # GDAL's internal mask (a 1-bit directory after the image) over the same
    # holes, the pixels under it holding 0: they must be the same unknown
    # ground as NODATA, never a pit at 0 m.
    for name, opts in MASKED.items():
        kw = dict(base) | dict(dtype="float32") | opts
        path = os.path.join(work, name + ".tif")
        stored = h.copy()
        stored[holes] = 0.0
        with rasterio.Env(GDAL_TIFF_INTERNAL_MASK=True):
            with rasterio.open(path, "w", **kw) as out:
                out.write(stored.astype("float32"), 1)
                out.write_mask(np.where(holes, 0, 255).astype("uint8"))
        digest, err = imported(path)
        same = digest is not None and digest == with_holes.get("float32-nan-nodata")
        print(f"  {name:26} {'same grid as NODATA' if same else ('DIFFERENT' if digest else 'REFUSED: ' + err)}")
        bad += not same
    # A sparse file (SPARSE_OK): a tile left out, with NODATA declared and
    # without. GDAL reads it as NODATA or 0; Scarab as unknown ground in both
    # (a 0 would be a pit), so both must give the grid of a file that holds
    # that tile as NaN NODATA.
    tile = np.zeros(h.shape, bool)
    tile[64:128, 64:128] = True
    ref = os.path.join(work, "tile-as-nodata.tif")
    tiles = dict(dtype="float32", tiled=True, blockxsize=64, blockysize=64)
    with rasterio.open(ref, "w", **(base | tiles | dict(nodata=float("nan")))) as out:
        out.write(np.where(tile, np.nan, h).astype("float32"), 1)
    want_t, _ = imported(ref)
    # With an internal mask too, GDAL leaves out that tile's mask chunk as
    # well (the build before refused the file: "incomplete deflate stream").
    for name, nd in (("sparse-nodata", -9999.0), ("sparse-no-nodata", None), ("sparse-masked", None)):
        path = os.path.join(work, name + ".tif")
        kw = base | tiles | dict(SPARSE_OK=True) | ({} if nd is None else dict(nodata=nd))
        with rasterio.Env(GDAL_TIFF_INTERNAL_MASK=True), rasterio.open(path, "w", **kw) as out:
            for ty in range(0, h.shape[0], 64):
                for tx in range(0, h.shape[1], 64):
                    if (tx, ty) == (64, 64):
                        continue
                    w = Window(tx, ty, min(64, h.shape[1] - tx), min(64, h.shape[0] - ty))
                    out.write(h[ty:ty + w.height, tx:tx + w.width].astype("float32"), 1, window=w)
                    if name == "sparse-masked":
                        out.write_mask(np.full((w.height, w.width), 255, np.uint8), window=w)
        digest, err = imported(path)
        same = want_t is not None and digest == want_t
        print(f"  {name:26} {'same grid as the tile as NODATA' if same else ('DIFFERENT' if digest else 'REFUSED: ' + err)}")
        bad += not same
    # ESRI ASCII grid, written by GDAL with its .prj.
    asc = os.path.join(work, "grid.asc")
    with rasterio.open(os.path.join(work, "float32.tif")) as src:
        rasterio.shutil.copy(src, asc, driver="AAIGrid")
    # GDAL writes the cell size with 12 decimals (1/1200 degree is not one),
    # so the grid is compared by what the import reports of it, not by bytes.
    def summary(path):
        p = subprocess.run([a.scarab, "dem", "import", path, "--out", path + ".dem"],
                           capture_output=True, text=True)
        return [ln for ln in p.stdout.splitlines()
                if ln.startswith(("grid:", "origin", "quantization", "conservative"))], p.stderr
    got, err = summary(asc)
    ref, _ = summary(os.path.join(work, "float32.tif"))
    same = len(ref) == 4 and got == ref
    print(f"  {'esri-ascii':26} {'same grid (as reported)' if same else 'DIFFERENT: ' + str(got) + err}")
    bad += not same
    # With NaN holes GDAL writes `NODATA_value nan`: the same grid as the
    # GeoTIFF it came from (the build before refused the header).
    asc_nan = os.path.join(work, "nan-holes.asc")
    with rasterio.open(os.path.join(work, "float32-nan-nodata.tif")) as src:
        rasterio.shutil.copy(src, asc_nan, driver="AAIGrid")
    with open(asc_nan) as f:
        says_nan = "NODATA_value nan" in f.read(400)
    got, err = summary(asc_nan)
    ref, _ = summary(os.path.join(work, "float32-nan-nodata.tif"))
    same = says_nan and len(ref) == 4 and got == ref
    print(f"  {'esri-ascii-nan-nodata':26} {'same grid (as reported)' if same else 'DIFFERENT: ' + str(got) + err}")
    bad += not same
    # Cells that are not square: GDAL writes dx and dy instead of cellsize.
    t2 = t * rasterio.Affine.scale(0.5, 1.0)
    narrow = os.path.join(work, "narrow.tif")
    with rasterio.open(narrow, "w", **(base | dict(dtype="float32", transform=t2))) as out:
        out.write(h.astype("float32"), 1)
    asc2 = os.path.join(work, "narrow.asc")
    with rasterio.open(narrow) as src:
        rasterio.shutil.copy(src, asc2, driver="AAIGrid")
    with open(asc2) as f:
        dxdy = "dx" in f.read(400)
    got, err = summary(asc2)
    ref, _ = summary(narrow)
    same = dxdy and len(ref) == 4 and got == ref
    print(f"  {'esri-ascii-dx-dy':26} {'same grid (as reported)' if same else 'DIFFERENT: ' + str(got) + err}")
    bad += not same
    # National grids given three ways: by EPSG code, as a PROJ string with
    # no code (GDAL writes a user-defined projection, its parameters in
    # GeoDoubleParams), and as an ESRI ASCII grid with the .prj GDAL writes
    # (ESRI's names, no code). Scarab must find the code from the parameters
    # and give the coded file's grid, byte for byte.
    for code, (x0, y0, ambiguous) in PROJECTED.items():
        crs = pyproj.CRS.from_epsg(code)
        tp = from_origin(x0, y0, 30.0, 30.0)
        coded = os.path.join(work, f"epsg{code}.tif")
        with rasterio.open(coded, "w", **(base | dict(dtype="float32", crs=f"EPSG:{code}", transform=tp))) as out:
            out.write(h.astype("float32"), 1)
        want_p, err = imported(coded)
        if want_p is None:
            print(f"  {'epsg:%d' % code:26} REFUSED: {err}")
            bad += 1
            continue
        # The PROJ string without the code (and without the shift, which a
        # GeoTIFF cannot hold): only the parameters say which CRS it is.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "you will lose information": that is the point
            proj4 = " ".join(w for w in crs.to_proj4().split() if not w.startswith(("+towgs84", "+type")))
        plain = os.path.join(work, f"proj4-{code}.tif")
        with rasterio.open(plain, "w", **(base | dict(dtype="float32", crs=proj4, transform=tp))) as out:
            out.write(h.astype("float32"), 1)
        asc_p = os.path.join(work, f"esri-{code}.asc")
        with rasterio.open(coded) as src:
            rasterio.shutil.copy(src, asc_p, driver="AAIGrid")
        for label, path in ((f"proj4-{code}", plain), (f"esri-ascii-{code}", asc_p)):
            digest, err = imported(path)
            if ambiguous and label.startswith("proj4"):
                ok = digest is None and "different datums" in err and f"EPSG:{code} " in err
                print(f"  {label:26} {'refused, naming EPSG:%d among its datums' % code if ok else 'READ or refused otherwise: ' + err}")
                bad += not ok
                continue
            same = digest == want_p
            print(f"  {label:26} {'same grid as EPSG:%d' % code if same else ('DIFFERENT' if digest else 'REFUSED: ' + err)}")
            bad += not same
    # A State Plane zone in US survey feet (EPSG:2229, heights in feet by
    # GDAL's band unit type) against its metric twin (EPSG:26945, the same
    # projection): the same ground, so the same grid up to the rounding of
    # the conversions (the feet zone's false easting is 0.1 mm off the
    # metric one's). As an ESRI grid (GDAL's .prj in feet, heights of no
    # stated unit) it must be refused without --heights-in and match with it.
    us_ft = 1200.0 / 3937.0
    x0, y0 = 2_000_000.0, 560_000.0
    metric = os.path.join(work, "ca5-metres.tif")
    with rasterio.open(metric, "w", **(base | dict(dtype="float64", crs="EPSG:26945",
                                                   transform=from_origin(x0, y0, 30.0, 30.0)))) as out:
        out.write(h, 1)
    feet = os.path.join(work, "ca5-us-feet.tif")
    with rasterio.open(feet, "w", **(base | dict(dtype="float64", crs="EPSG:2229", transform=from_origin(
            x0 / us_ft, y0 / us_ft, 30.0 / us_ft, 30.0 / us_ft)))) as out:
        out.write(h / us_ft, 1)
        out.units = ("US survey foot",)
    asc_ft = os.path.join(work, "ca5-us-feet.asc")
    with rasterio.open(feet) as src:
        rasterio.shutil.copy(src, asc_ft, driver="AAIGrid")

    def figures(path, *extra):
        p = subprocess.run([a.scarab, "dem", "import", path, *extra], capture_output=True, text=True)
        if p.returncode != 0:
            return None, p.stderr.strip()
        nums = {}
        for ln in p.stdout.splitlines():
            if ln.startswith("grid:"):
                w = ln.split()
                nums["posts"] = (w[1], w[3])
                nums["cells"] = (float(w[5]), float(w[7]))
                lo, hi = ln.split("elevation ")[1].split(" m")[0].split("..")
                nums["heights"] = (float(lo), float(hi))
            if ln.startswith("origin"):
                e, n = ln.split(":")[1].split(",")
                nums["origin"] = (float(e), float(n))
        return nums, ""

    def close(x, y):
        return x is not None and y is not None and x["posts"] == y["posts"] and all(
            abs(u - v) <= 0.01 for k in ("cells", "heights", "origin") for u, v in zip(x[k], y[k]))

    ref, err = figures(metric)
    for label, path, extra in (("state-plane-us-feet", feet, ()),
                               ("esri-ascii-us-feet", asc_ft, ("--heights-in", "us-ft"))):
        got, err2 = figures(path, *extra)
        same = close(got, ref)
        print(f"  {label:26} {'same grid as EPSG:26945' if same else 'DIFFERENT: ' + str(got) + ' ' + str(ref) + err + err2}")
        bad += not same
    got, err2 = figures(asc_ft)
    ok = got is None and "--heights-in" in err2
    print(f"  {'esri-ascii-us-feet-bare':26} {'refused: heights unit not given' if ok else 'READ (should be refused)'}")
    bad += not ok
    for name, (opts, says) in REFUSED.items():
        kw = dict(base) | opts
        path = os.path.join(work, name + ".tif")
        with rasterio.open(path, "w", **kw) as out:
            for b in range(1, kw["count"] + 1):
                out.write(h.astype(kw["dtype"]), b)
        digest, err = imported(path)
        ok = digest is None and says in err and "panicked" not in err
        print(f"  {name:26} {'refused: ' + err if digest is None else 'READ (should be refused)'}")
        bad += not ok
    print(f"DEM encodings checked {len(SAME) + len(MASKED) + 9 + 3 * len(PROJECTED) + len(REFUSED)}, mismatches {bad}"
          + (f" (work dir kept: {work})" if bad else ""))
    if not bad:
        shutil.rmtree(work, ignore_errors=True)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    import rasterio.shutil  # noqa: F401  (AAIGrid copy)
    main()
