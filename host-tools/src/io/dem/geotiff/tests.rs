//! Tests of [`super`]: geotiff.

use super::*;
use std::io::Cursor;
use tiff::encoder::{DirectoryEncoder, TiffEncoder, TiffKind, colortype};

/// A one-bit transparency mask, as GDAL writes its internal masks (the
/// encoder writes BitsPerSample from the colour type when it finishes).
struct Mask1;

impl colortype::ColorType for Mask1 {
    type Inner = u8;
    const TIFF_VALUE: tiff::tags::PhotometricInterpretation =
        tiff::tags::PhotometricInterpretation::TransparencyMask;
    const BITS_PER_SAMPLE: &'static [u16] = &[1];
    const SAMPLE_FORMAT: &'static [tiff::tags::SampleFormat] = &[tiff::tags::SampleFormat::Uint];

    fn horizontal_predict(row: &[u8], result: &mut Vec<u8>) {
        result.extend_from_slice(row);
    }
}

/// A 3 x 2 float GeoTIFF, UTM 33 N (EPSG:32633), tiepoint (0, 0) at
/// (500000, 5000000), 10 m pixels, with the given raster type.
fn write<K: TiffKind>(enc: TiffEncoder<&mut Cursor<Vec<u8>>, K>, raster_type: u16) {
    write_keys(enc, raster_type, &[]);
}

/// [`write`] with more GeoKeys `(id, value)`, stored inline.
fn write_keys<K: TiffKind>(
    enc: TiffEncoder<&mut Cursor<Vec<u8>>, K>,
    raster_type: u16,
    extra: &[(u16, u16)],
) {
    let mut keys = vec![(RASTER_TYPE, raster_type), (PROJECTED_CS_TYPE, 32633)];
    keys.extend_from_slice(extra);
    write_only(enc, &keys);
}

/// The test rasters' georeferencing: 10 m pixels, pixel (0, 0) at
/// (500000, 5000000), the GeoKeys `keys` stored inline.
fn georef<W: std::io::Write + std::io::Seek, K: TiffKind>(
    e: &mut DirectoryEncoder<'_, W, K>,
    keys: &[(u16, u16)],
) {
    e.write_tag(Tag::ModelPixelScaleTag, &[10.0f64, 10.0, 0.0][..])
        .unwrap();
    e.write_tag(
        Tag::ModelTiepointTag,
        &[0.0f64, 0.0, 0.0, 500_000.0, 5_000_000.0, 0.0][..],
    )
    .unwrap();
    let mut k: Vec<u16> = vec![1, 1, 0, keys.len() as u16];
    for &(id, v) in keys {
        k.extend([id, 0, 1, v]);
    }
    e.write_tag(Tag::GeoKeyDirectoryTag, &k[..]).unwrap();
}

/// The 3 x 2 GeoTIFF of [`write`] with exactly the GeoKeys `keys`.
fn write_only<K: TiffKind>(mut enc: TiffEncoder<&mut Cursor<Vec<u8>>, K>, keys: &[(u16, u16)]) {
    let mut img = enc.new_image::<colortype::Gray32Float>(3, 2).unwrap();
    georef(img.encoder(), keys);
    img.write_data(&[1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0]).unwrap();
}

#[test]
fn pixel_is_point_moves_the_raster_half_a_pixel_and_bigtiff_reads() {
    let mut a = Cursor::new(Vec::new());
    write(TiffEncoder::new(&mut a).unwrap(), 1);
    let area = read(Cursor::new(a.into_inner()), "area.tif").unwrap();
    assert_eq!((area.x_ul, area.y_ul), (500_000.0, 5_000_000.0));
    let mut p = Cursor::new(Vec::new());
    write(TiffEncoder::new(&mut p).unwrap(), PIXEL_IS_POINT);
    let point = read(Cursor::new(p.into_inner()), "point.tif").unwrap();
    // The tiepoint is the centre of pixel (0, 0): its corner is 5 m out.
    assert_eq!((point.x_ul, point.y_ul), (499_995.0, 5_000_005.0));
    let mut b = Cursor::new(Vec::new());
    write(TiffEncoder::new_big(&mut b).unwrap(), 1);
    let bytes = b.into_inner();
    assert!(bytes.starts_with(b"II+\0"));
    let big = read(Cursor::new(bytes), "big.tif").unwrap();
    assert_eq!(big.data, area.data);
    assert_eq!(
        big.crs,
        Crs::Utm {
            zone: 33,
            south: false
        }
    );
}

/// A 3 x 3 float GeoTIFF (UTM 33 N) of `data`, georeferenced by `scale`
/// and tiepoint `tie` (pixel (0, 0)'s corner) or by `transform`.
fn write_3x3(
    data: &[f32],
    scale: [f64; 3],
    tie: [f64; 2],
    transform: Option<[f64; 16]>,
) -> Vec<u8> {
    let mut c = Cursor::new(Vec::new());
    let mut enc = TiffEncoder::new(&mut c).unwrap();
    let mut img = enc.new_image::<colortype::Gray32Float>(3, 3).unwrap();
    let e = img.encoder();
    match transform {
        Some(m) => e.write_tag(Tag::ModelTransformationTag, &m[..]).unwrap(),
        None => {
            e.write_tag(Tag::ModelPixelScaleTag, &scale[..]).unwrap();
            e.write_tag(
                Tag::ModelTiepointTag,
                &[0.0, 0.0, 0.0, tie[0], tie[1], 0.0][..],
            )
            .unwrap();
        }
    }
    e.write_tag(
        Tag::GeoKeyDirectoryTag,
        &[1u16, 1, 0, 1, PROJECTED_CS_TYPE, 0, 1, 32633][..],
    )
    .unwrap();
    img.write_data(data).unwrap();
    c.into_inner()
}

/// A south-up raster (row 0 south: a ModelTransformation whose y scale is
/// positive, or a negative ModelPixelScale y, as GDAL may write) reads as
/// the north-up raster of the same ground: rows reversed, pixel (0, 0)'s
/// corner on the northern edge. A rotated one is still refused.
#[test]
fn a_south_up_raster_reads_as_the_north_up_one() {
    let north_first = [1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0];
    let south_first: Vec<f32> = north_first.chunks(3).rev().flatten().copied().collect();
    let want = read(
        Cursor::new(write_3x3(
            &north_first,
            [10.0, 10.0, 0.0],
            [500_000.0, 5_000_030.0],
            None,
        )),
        "north.tif",
    )
    .unwrap();
    // Pixel (0, 0)'s corner south-west, rows going north; `m1` rotates.
    let sw_corner = |m1: f64| {
        let mut m = [0.0; 16];
        (m[0], m[1], m[3], m[5], m[7], m[15]) = (10.0, m1, 500_000.0, 10.0, 5_000_000.0, 1.0);
        m
    };
    for (what, bytes) in [
        (
            "transform",
            write_3x3(&south_first, [0.0; 3], [0.0; 2], Some(sw_corner(0.0))),
        ),
        (
            "negative scale",
            write_3x3(
                &south_first,
                [10.0, -10.0, 0.0],
                [500_000.0, 5_000_000.0],
                None,
            ),
        ),
    ] {
        let got = read(Cursor::new(bytes), "south.tif").unwrap();
        assert_eq!(got.data, want.data, "{what}");
        assert_eq!(
            (got.x_ul, got.y_ul, got.px, got.py),
            (500_000.0, 5_000_030.0, 10.0, 10.0),
            "{what}"
        );
    }
    let rotated = write_3x3(&south_first, [0.0; 3], [0.0; 2], Some(sw_corner(0.5)));
    let e = read(Cursor::new(rotated), "rotated.tif")
        .unwrap_err()
        .to_string();
    assert!(e.contains("rotated"), "{e}");
}

/// A 3 x 2 `i16` GeoTIFF (UTM 33 N) of `raw`, NODATA -32768, with
/// `xml` as its GDAL_METADATA when given.
fn write_i16(xml: Option<&str>, raw: &[i16; 6]) -> Vec<u8> {
    let mut c = Cursor::new(Vec::new());
    let mut enc = TiffEncoder::new(&mut c).unwrap();
    let mut img = enc.new_image::<colortype::GrayI16>(3, 2).unwrap();
    let e = img.encoder();
    georef(e, &[(PROJECTED_CS_TYPE, 32633)]);
    e.write_tag(Tag::GdalNodata, "-32768").unwrap();
    if let Some(x) = xml {
        e.write_tag(Tag::Unknown(GDAL_METADATA), x).unwrap();
    }
    img.write_data(&raw[..]).unwrap();
    c.into_inner()
}

#[test]
fn gdal_scale_offset_and_unit_type_are_applied_and_nodata_is_raw() {
    let raw = [2i16, 4, 6, 8, 10, -32768];
    let read_with = |xml: Option<&str>| read(Cursor::new(write_i16(xml, &raw)), "scaled.tif");
    let plain = read_with(None).unwrap();
    assert_eq!(&plain.data[..5], &[2.0, 4.0, 6.0, 8.0, 10.0]);
    assert!(plain.data[5].is_nan());
    // As GDAL writes a band's scale and offset (rasterio `scales`,
    // `offsets`); an item of another band is not band 1's.
    let xml = r#"<GDALMetadata>
  <Item name="OFFSET" sample="0" role="offset">100</Item>
  <Item name="SCALE" sample="0" role="scale">0.5</Item>
  <Item name="SCALE" sample="1" role="scale">7</Item>
  <Item name="AREA_OR_POINT">Area</Item>
</GDALMetadata>"#;
    let scaled = read_with(Some(xml)).unwrap();
    assert_eq!(&scaled.data[..5], &[101.0, 102.0, 103.0, 104.0, 105.0]);
    // NODATA is the raw -32768, not -32768 after the scale.
    assert!(scaled.data[5].is_nan());
    let feet = read_with(Some(
        r#"<GDALMetadata><Item name="UNITTYPE" sample="0" role="unittype">ft</Item></GDALMetadata>"#,
    ))
    .unwrap();
    assert_eq!(feet.data[4], (10.0 * 0.3048) as f32);
    for (xml, says) in [
        (
            r#"<GDALMetadata><Item sample="0" role="unittype">furlong</Item></GDALMetadata>"#,
            "'furlong'",
        ),
        (
            r#"<GDALMetadata><Item sample="0" role="scale">0</Item></GDALMetadata>"#,
            "scale is 0",
        ),
        (
            r#"<GDALMetadata><Item sample="0" role="offset">NaN</Item></GDALMetadata>"#,
            "'NaN' is not a number",
        ),
        (
            r#"<GDALMetadata><Item sample="0" role="scale">2"#,
            "not valid XML",
        ),
    ] {
        let e = format!("{:#}", read_with(Some(xml)).unwrap_err());
        assert!(e.contains(says) && e.contains("scaled.tif"), "{e}");
    }
}

#[test]
fn a_raster_of_several_bands_is_refused_with_its_count() {
    let mut c = Cursor::new(Vec::new());
    let mut enc = TiffEncoder::new(&mut c).unwrap();
    let mut img = enc.new_image::<colortype::RGB8>(3, 2).unwrap();
    let e = img.encoder();
    georef(e, &[(PROJECTED_CS_TYPE, 32633)]);
    img.write_data(&[0u8; 18][..]).unwrap();
    let e = format!(
        "{:#}",
        read(Cursor::new(c.into_inner()), "rgb.tif").unwrap_err()
    );
    assert!(e.contains("rgb.tif: 3 bands"), "{e}");
}

#[test]
fn heights_in_feet_become_metres_and_unknown_units_are_refused() {
    let tif = |extra: &[(u16, u16)]| {
        let mut c = Cursor::new(Vec::new());
        write_keys(TiffEncoder::new(&mut c).unwrap(), 1, extra);
        read(Cursor::new(c.into_inner()), "units.tif")
    };
    assert_eq!(tif(&[]).unwrap().data, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    assert_eq!(tif(&[(VERTICAL_UNITS, METRE)]).unwrap().data[5], 6.0);
    let feet = tif(&[(VERTICAL_UNITS, 9002)]).unwrap();
    assert_eq!(feet.data[5], (6.0 * 0.3048) as f32);
    let survey = tif(&[(VERTICAL_UNITS, 9003)]).unwrap();
    assert!((survey.data[0] as f64 - 1200.0 / 3937.0).abs() < 1e-7);
    let e = tif(&[(VERTICAL_UNITS, 9030)]).unwrap_err();
    assert!(
        format!("{e:#}").contains("heights in EPSG unit 9030"),
        "{e:#}"
    );
    let e = tif(&[(PROJ_LINEAR_UNITS, 9002)]).unwrap_err();
    assert!(
        format!("{e:#}").contains("linear unit 9002, not metres"),
        "{e:#}"
    );
    assert!(tif(&[(PROJ_LINEAR_UNITS, METRE)]).is_ok());
}

/// National datums' codes read with their datum (ETRS89 UTM for
/// Europe's DEMs, NAD83 longitude/latitude for USGS 3DEP's, GDA2020 MGA,
/// a user-defined UTM on NAD83), which is noted as taken for WGS84; a
/// CRS it cannot project (web Mercator, Lambert-93) is refused by code.
#[test]
fn national_datums_are_read_and_noted_and_other_projections_refused() {
    let tif = |keys: &[(u16, u16)]| {
        let mut c = Cursor::new(Vec::new());
        write_only(TiffEncoder::new(&mut c).unwrap(), keys);
        read(Cursor::new(c.into_inner()), "datum.tif")
    };
    let utm = |zone, south| Crs::Utm { zone, south };
    for (keys, crs, datum) in [
        (
            vec![(PROJECTED_CS_TYPE, 25832)],
            utm(32, false),
            Some("ETRS89"),
        ),
        (
            vec![(PROJECTED_CS_TYPE, 7855)],
            utm(55, true),
            Some("GDA2020"),
        ),
        (
            vec![(PROJECTED_CS_TYPE, 32633)],
            utm(33, false),
            Some("WGS84"),
        ),
        (
            vec![(GT_MODEL_TYPE, 2), (GEOGRAPHIC_TYPE, 4269)],
            Crs::Geographic,
            Some("NAD83"),
        ),
        (
            vec![
                (PROJECTED_CS_TYPE, 32767),
                (PROJECTION, 16013),
                (GEOGRAPHIC_TYPE, 4269),
            ],
            utm(13, false),
            Some("NAD83"),
        ),
        (
            vec![(PROJECTED_CS_TYPE, 32767), (PROJECTION, 16113)],
            utm(13, true),
            None,
        ),
        // As the bundled Christmas Island DEM has it: user-defined UTM 48 S on
        // a user-defined geographic CRS whose datum key is GDA94's.
        (
            vec![
                (PROJECTED_CS_TYPE, 32767),
                (PROJECTION, 16148),
                (GEOGRAPHIC_TYPE, 32767),
                (GEODETIC_DATUM, 6283),
            ],
            utm(48, true),
            Some("GDA94"),
        ),
    ] {
        let r = tif(&keys).unwrap();
        assert_eq!((r.crs, r.datum.map(|d| d.name)), (crs, datum), "{keys:?}");
        let note = r.datum_note();
        match datum {
            Some("WGS84") => assert!(note.is_none(), "{note:?}"),
            Some(name) => {
                let n = note.unwrap();
                assert!(n.contains(name) && n.contains("taken as WGS84"), "{n}");
            }
            _ => assert!(note.unwrap().contains("does not name its datum")),
        }
    }
    // A user-defined UTM zone on International 1924 and no datum (what
    // GDAL writes for `+proj=utm +zone=32 +ellps=intl`): read as WGS84's
    // zone 32 it lay 93 m off, 214 m from where ED50 puts it. Its datum
    // cannot be told (ED50, ELD79, LGD2006): refused, naming them.
    let ud_utm = |ellipsoid: u16| {
        tif(&[
            (PROJECTED_CS_TYPE, USER_DEFINED),
            (PROJECTION, 16032),
            (GEOGRAPHIC_TYPE, USER_DEFINED),
            (GEODETIC_DATUM, USER_DEFINED),
            (2056, ellipsoid),
        ])
    };
    let e = format!("{:#}", ud_utm(7022).unwrap_err());
    assert!(
        e.contains("is not WGS84's or GRS 1980's") && e.contains("EPSG:23032 (ED50"),
        "{e}"
    );
    for wgs84_like in [7030, 7019] {
        assert_eq!(ud_utm(wgs84_like).unwrap().crs, utm(32, false));
    }
    // Projections of the EPSG registry other than UTM are read as such.
    for code in [3857u16, 2154, 27700] {
        let r = tif(&[(PROJECTED_CS_TYPE, code)]).unwrap();
        assert_eq!(r.projection.map(|p| p.epsg), Some(code));
        assert_eq!(r.epsg, Some(code));
    }
    for (keys, words) in [
        (
            vec![(PROJECTED_CS_TYPE, 65000)],
            "EPSG:65000 is not one this tool reads",
        ),
        (
            vec![(GEOGRAPHIC_TYPE, 4490)],
            "EPSG:4490 is not one this tool reads",
        ),
        (
            vec![
                (PROJECTED_CS_TYPE, 32767),
                (PROJECTION, 16130),
                (GEODETIC_DATUM, 6230),
            ],
            "datum EPSG:6230 is not one this tool reads",
        ),
    ] {
        let e = format!("{:#}", tif(&keys).unwrap_err());
        assert!(e.contains(words), "{e}");
    }
}

/// As GDAL writes a CRS it has no code for: ProjectedCSTypeGeoKey 32767,
/// the method and its parameters in GeoDoubleParams. The British
/// National Grid's (on Airy, datum unnamed) reads as EPSG:27700; the
/// build before refused it ("user-defined projection 32767 is not UTM").
#[test]
fn a_user_defined_projection_reads_as_the_registrys_crs_it_is() {
    let tif = |doubles: &[f64]| {
        let mut c = Cursor::new(Vec::new());
        let mut enc = TiffEncoder::new(&mut c).unwrap();
        let mut img = enc.new_image::<colortype::Gray32Float>(3, 2).unwrap();
        let e = img.encoder();
        e.write_tag(Tag::ModelPixelScaleTag, &[10.0f64, 10.0, 0.0][..])
            .unwrap();
        e.write_tag(
            Tag::ModelTiepointTag,
            &[0.0f64, 0.0, 0.0, 300_000.0, 300_000.0, 0.0][..],
        )
        .unwrap();
        let d = super::super::user_crs::DOUBLE_PARAMS;
        let keys: [(u16, u16, u16); 12] = [
            (GT_MODEL_TYPE, 0, 1),
            (GEOGRAPHIC_TYPE, 0, USER_DEFINED),
            (2056, 0, 7001),
            (PROJECTED_CS_TYPE, 0, USER_DEFINED),
            (PROJECTION, 0, USER_DEFINED),
            (3075, 0, 1),
            (PROJ_LINEAR_UNITS, 0, METRE),
            (3080, d, 0),
            (3081, d, 1),
            (3082, d, 2),
            (3083, d, 3),
            (3092, d, 4),
        ];
        let mut k: Vec<u16> = vec![1, 1, 0, keys.len() as u16];
        for (id, loc, v) in keys {
            k.extend([id, loc, u16::from(loc != 0), v]);
        }
        e.write_tag(Tag::GeoKeyDirectoryTag, &k[..]).unwrap();
        e.write_tag(Tag::Unknown(d), doubles).unwrap();
        img.write_data(&[1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0]).unwrap();
        read(Cursor::new(c.into_inner()), "user.tif")
    };
    let r = tif(&[-2.0, 49.0, 400_000.0, -100_000.0, 0.9996012717]).unwrap();
    assert_eq!(r.projection.map(|p| p.epsg), Some(27700));
    assert_eq!(r.epsg, Some(27700));
    // A kilometre off the registry's false easting: no CRS it knows.
    let e = format!(
        "{:#}",
        tif(&[-2.0, 49.0, 401_000.0, -100_000.0, 0.9996012717]).unwrap_err()
    );
    assert!(
        e.contains("not matched to the EPSG registry") && e.contains("x_0=401000"),
        "{e}"
    );
    assert!(e.contains("--crs epsg:CODE"), "{e}");
    // Doubles missing: the parameters are absent, not read out of bounds.
    assert!(tif(&[-2.0]).is_err());
}

/// GDAL's internal mask (a 1-bit directory after the image): its 0 bits
/// are holes, whatever the pixels hold. The build before read them as
/// ground (0 m here: a pit under a masked pixel).
#[test]
fn an_internal_mask_makes_its_pixels_unknown() {
    let tif = |mask_kind: u32, rows_bits: [u8; 2]| {
        let mut c = Cursor::new(Vec::new());
        let mut enc = TiffEncoder::new(&mut c).unwrap();
        let mut img = enc.new_image::<colortype::Gray32Float>(8, 2).unwrap();
        georef(
            img.encoder(),
            &[(RASTER_TYPE, 1), (PROJECTED_CS_TYPE, 32633)],
        );
        let mut h = [0.0f32; 16];
        h[0] = 100.0;
        img.write_data(&h).unwrap();
        // The mask as an 8-bit image whose tags then say 1 bit: its rows
        // are the strip's first bytes, one a row.
        let mut m = enc.new_image::<Mask1>(8, 2).unwrap();
        m.encoder()
            .write_tag(Tag::NewSubfileType, mask_kind)
            .unwrap();
        m.encoder()
            .write_tag(Tag::PhotometricInterpretation, 4u16)
            .unwrap();
        m.encoder().write_tag(Tag::BitsPerSample, 1u16).unwrap();
        let mut bits = [0u8; 16];
        bits[..2].copy_from_slice(&rows_bits);
        m.write_data(&bits).unwrap();
        read(Cursor::new(c.into_inner()), "masked.tif")
    };
    let r = tif(4, [0b1111_0000, 0b0000_1111]).unwrap();
    let known: Vec<bool> = r.data.iter().map(|h| h.is_finite()).collect();
    // Row 0 of the file is the northern row, as the raster keeps it.
    let want: Vec<bool> = (0..16).map(|i| (i < 8) == (i % 8 < 4)).collect();
    assert_eq!(known, want);
    assert_eq!(r.data[0], 100.0);
    // An overview's mask (kind 5) is not the image's: nothing masked.
    assert_eq!(tif(5, [0, 0]).unwrap().holes(), 0);
    // Strips as wide as a continent's mosaic (70,000 pixels) are no
    // reason to refuse the file: only a tile's sides are bounded.
    let mut c = Cursor::new(Vec::new());
    let mut enc = TiffEncoder::new(&mut c).unwrap();
    let mut img = enc.new_image::<colortype::Gray32Float>(70_000, 2).unwrap();
    georef(
        img.encoder(),
        &[(RASTER_TYPE, 1), (PROJECTED_CS_TYPE, 32633)],
    );
    img.write_data(&vec![5.0f32; 140_000]).unwrap();
    let r = read(Cursor::new(c.into_inner()), "wide.tif").unwrap();
    assert_eq!((r.cols, r.holes()), (70_000, 0));
}

#[test]
fn an_empty_sample_format_tag_is_refused_not_a_panic() {
    // Found by the host_readers fuzz target: tiff 0.10 indexed the tag's
    // first value without looking (image-rs/image-tiff#305, fixed in 0.11).
    let b = include_bytes!("empty-sample-format.tif");
    assert!(read(Cursor::new(&b[..]), "fuzzed.tif").is_err());
}
