//! The EPSG codes a DEM may name, and the datum each stands on.
//!
//! Scarab projects with one transverse Mercator (UTM) on WGS84 and reads
//! geographic DEMs as longitude/latitude. National DEMs come on national
//! datums: NAD83 (USGS 3DEP, Canada's CDEM), ETRS89 (Europe's national
//! DEMs), GDA94 and GDA2020 (Australia; the bundled Christmas Island DEM is
//! GDA94 / MGA 48), SIRGAS 2000 (Latin America), JGD2011 (Japan). All are
//! on the GRS 1980 ellipsoid, which differs from WGS84's by 0.1 mm in the
//! semi-minor axis, so the projection is the same; what differs is where the
//! datum's frame sits on the moving plates, by one to a few metres. Scarab
//! takes each as WGS84, as PROJ does by default for all but NAD83(CSRS)
//! (EPSG's null transformations, which PROJ's `TransformerGroup` to
//! EPSG:4326 lists first, with EPSG's accuracy), and says so:
//! [`Datum::note`].

use scarab_core::geo::Crs;

/// A datum a DEM's CRS stands on, taken as WGS84.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Datum {
    /// Its usual name.
    pub name: &'static str,
    /// How it is taken as WGS84, naming EPSG's transformation (`None` for
    /// WGS84 itself).
    pub to_wgs84: Option<&'static str>,
    /// How far a position may then be from WGS84's, in metres (EPSG's
    /// accuracy of that transformation, plus any shift not applied).
    pub accuracy_m: f32,
}

impl Datum {
    /// What the operator must know when the datum is not WGS84: a GPS
    /// autopilot flies WGS84 positions, and the plan's may be off by the
    /// transformation's accuracy. `None` for WGS84.
    pub fn note(&self) -> Option<String> {
        let via = self.to_wgs84?;
        Some(format!(
            "the DEM's datum is {}, taken as WGS84 ({via}): an autopilot's GPS positions may \
             differ from the plan's by up to {} m, so keep that much room to the zones and the \
             terrain",
            self.name, self.accuracy_m
        ))
    }
}

const fn datum(name: &'static str, to_wgs84: &'static str, accuracy_m: f32) -> Datum {
    Datum {
        name,
        to_wgs84: Some(to_wgs84),
        accuracy_m,
    }
}

/// WGS84 itself.
pub const WGS84: Datum = Datum {
    name: "WGS84",
    to_wgs84: None,
    accuracy_m: 0.0,
};
const NAD83: Datum = datum(
    "NAD83",
    "as PROJ does by default: EPSG:1188, NAD83 to WGS 84 (1), accurate to 4 m",
    4.0,
);
const NAD83_2011: Datum = datum(
    "NAD83(2011)",
    "as PROJ does by default: EPSG:9774, NAD83(2011) to WGS 84 (1), accurate to 2 m",
    2.0,
);
// PROJ's default here is not a null transformation but a shift of about a
// metre (measured with pyproj), which Scarab does not apply.
const NAD83_CSRS: Datum = datum(
    "NAD83(CSRS)",
    "without PROJ's default EPSG:1946, NAD83(CSRS) to WGS 84 (2), a shift of about 1 m \
     accurate to 1 m",
    2.0,
);
const ETRS89: Datum = datum(
    "ETRS89",
    "as PROJ does by default: EPSG:1149, ETRS89 to WGS 84 (1), accurate to 1 m",
    1.0,
);
const GDA94: Datum = datum(
    "GDA94",
    "as PROJ does by default: EPSG:1150, GDA94 to WGS 84 (1), accurate to 3 m",
    3.0,
);
const GDA2020: Datum = datum(
    "GDA2020",
    "as PROJ does by default: EPSG:8450, GDA2020 to WGS 84 (2), accurate to 3 m",
    3.0,
);
const SIRGAS2000: Datum = datum(
    "SIRGAS 2000",
    "as PROJ does by default: EPSG:15894, SIRGAS 2000 to WGS 84 (1), accurate to 1 m",
    1.0,
);
const JGD2011: Datum = datum(
    "JGD2011",
    "as PROJ does by default: EPSG:9936, JGD2011 to WGS 84 (1), accurate to 1 m",
    1.0,
);

/// Geographic CRSs by EPSG code, with their datum's own EPSG code (a
/// GeoTIFF with a user-defined CRS may name only the datum).
const GEOGRAPHIC: &[(u16, u16, Datum)] = &[
    (4326, 6326, WGS84),
    (4269, 6269, NAD83),
    (6318, 1116, NAD83_2011),
    (4617, 6140, NAD83_CSRS),
    (4258, 6258, ETRS89),
    (4283, 6283, GDA94),
    (7844, 1168, GDA2020),
    (4674, 6674, SIRGAS2000),
    (6668, 1128, JGD2011),
];

/// UTM CRSs as runs of EPSG codes: first and last code, the first code's
/// zone (the zone rises by one a code), south, datum. From PROJ's database
/// (`pyproj.CRS(code).name`).
const UTM: &[(u16, u16, u8, bool, Datum)] = &[
    (32601, 32660, 1, false, WGS84),
    (32701, 32760, 1, true, WGS84),
    (26901, 26923, 1, false, NAD83),
    (6328, 6329, 59, false, NAD83_2011),
    (6330, 6348, 1, false, NAD83_2011),
    (2955, 2957, 11, false, NAD83_CSRS),
    (2958, 2962, 17, false, NAD83_CSRS),
    (3154, 3157, 7, false, NAD83_CSRS),
    (3158, 3160, 14, false, NAD83_CSRS),
    (25828, 25838, 28, false, ETRS89),
    // MGA is UTM in the south with the same zones.
    (28348, 28358, 48, true, GDA94),
    (7846, 7859, 46, true, GDA2020),
    (31965, 31976, 11, false, SIRGAS2000),
    (31977, 31985, 17, true, SIRGAS2000),
    (6688, 6692, 51, false, JGD2011),
];

/// The CRS and datum of an EPSG code, when Scarab reads it.
pub fn crs_of(code: u32) -> Option<(Crs, Datum)> {
    let code = u16::try_from(code).ok()?;
    if let Some(&(_, _, d)) = GEOGRAPHIC.iter().find(|g| g.0 == code) {
        return Some((Crs::Geographic, d));
    }
    UTM.iter()
        .find(|u| (u.0..=u.1).contains(&code))
        .map(|&(first, _, zone, south, d)| {
            (
                Crs::Utm {
                    zone: zone + (code - first) as u8,
                    south,
                },
                d,
            )
        })
}

/// The datum of an EPSG datum code (6326 WGS84, 6283 GDA94, ...).
pub fn datum_of(code: u16) -> Option<Datum> {
    GEOGRAPHIC.iter().find(|g| g.1 == code).map(|g| g.2)
}

/// The datum a WKT names (an ESRI `.prj`), by the usual spellings of its
/// name; `None` when it names none of these.
pub fn datum_in_wkt(wkt: &str) -> Option<Datum> {
    let w = wkt.to_ascii_lowercase().replace([' ', '-'], "_");
    // The most specific names first: NAD83(2011) before NAD83, GDA2020 before GDA94.
    let names: &[(&[&str], Datum)] = &[
        (&["nad83(2011)", "nad83_2011", "nad_1983_2011"], NAD83_2011),
        (&["nad83(csrs)", "nad83_csrs", "nad_1983_csrs"], NAD83_CSRS),
        (&["nad83", "nad_1983", "north_american_1983"], NAD83),
        (&["etrs89", "etrs_1989", "european_terrestrial"], ETRS89),
        (&["gda2020", "gda_2020"], GDA2020),
        (&["gda94", "gda_1994"], GDA94),
        (&["sirgas"], SIRGAS2000),
        (&["jgd2011", "jgd_2011"], JGD2011),
        (&["wgs84", "wgs_84", "wgs_1984"], WGS84),
    ];
    names
        .iter()
        .find(|(keys, _)| keys.iter().any(|k| w.contains(k)))
        .map(|&(_, d)| d)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Codes checked against PROJ's names (`pyproj.CRS(code).name`), the
    /// first and last of each run and the odd ones.
    #[test]
    fn codes_give_the_zones_proj_names() {
        let utm = |zone, south| Crs::Utm { zone, south };
        for (code, crs, name) in [
            (32633, utm(33, false), "WGS84"),
            (32760, utm(60, true), "WGS84"),
            (26910, utm(10, false), "NAD83"),
            (6328, utm(59, false), "NAD83(2011)"),
            (6330, utm(1, false), "NAD83(2011)"),
            (6348, utm(19, false), "NAD83(2011)"),
            (2957, utm(13, false), "NAD83(CSRS)"),
            (2958, utm(17, false), "NAD83(CSRS)"),
            (3160, utm(16, false), "NAD83(CSRS)"),
            (25832, utm(32, false), "ETRS89"),
            (28348, utm(48, true), "GDA94"),
            (7855, utm(55, true), "GDA2020"),
            (31976, utm(22, false), "SIRGAS 2000"),
            (31983, utm(23, true), "SIRGAS 2000"),
            (6692, utm(55, false), "JGD2011"),
            (4269, Crs::Geographic, "NAD83"),
            (4258, Crs::Geographic, "ETRS89"),
            (4326, Crs::Geographic, "WGS84"),
        ] {
            let (c, d) = crs_of(code).unwrap_or_else(|| panic!("{code}"));
            assert_eq!((c, d.name), (crs, name), "EPSG:{code}");
        }
        assert_eq!(datum_of(6283).map(|d| d.name), Some("GDA94"));
        assert_eq!(datum_of(1168).map(|d| d.name), Some("GDA2020"));
        assert_eq!(datum_of(6230), None);
        for code in [3857, 2154, 27700, 4490, 32661, 0, 70_000] {
            assert!(crs_of(code).is_none(), "{code}");
        }
        // No code is in two runs.
        for (i, a) in UTM.iter().enumerate() {
            assert!(a.0 <= a.1 && a.2 as u16 + (a.1 - a.0) <= 60, "{a:?}");
            for b in &UTM[i + 1..] {
                assert!(a.1 < b.0 || b.1 < a.0, "{a:?} {b:?}");
            }
        }
    }

    #[test]
    fn wkt_datums_are_read_by_name_and_only_wgs84_has_no_note() {
        for (wkt, name) in [
            (r#"PROJCS["NAD83 / UTM zone 13N",GEOGCS["NAD83"]]"#, "NAD83"),
            (
                r#"GEOGCS["GCS_North_American_1983",DATUM["D_North_American_1983"]]"#,
                "NAD83",
            ),
            (r#"PROJCS["NAD83(2011) / UTM zone 13N"]"#, "NAD83(2011)"),
            (r#"PROJCS["ETRS89 / UTM zone 32N"]"#, "ETRS89"),
            (r#"PROJCS["ETRS_1989_UTM_Zone_32N"]"#, "ETRS89"),
            (r#"PROJCS["GDA2020 / MGA zone 55"]"#, "GDA2020"),
            (r#"PROJCS["GDA_1994_MGA_Zone_55"]"#, "GDA94"),
            (r#"PROJCS["WGS_1984_UTM_Zone_13N"]"#, "WGS84"),
        ] {
            assert_eq!(datum_in_wkt(wkt).map(|d| d.name), Some(name), "{wkt}");
        }
        assert_eq!(datum_in_wkt(r#"PROJCS["Pulkovo_1942"]"#), None);
        assert!(WGS84.note().is_none());
        let n = crs_of(4283).unwrap().1.note().unwrap();
        assert!(
            n.contains("GDA94") && n.contains("EPSG:1150") && n.contains("up to 3 m"),
            "{n}"
        );
    }
}
