//! Latitude/longitude from and to UTM (WGS84), by Krüger's series (accurate to
//! well under a millimetre within a zone), and the world-to-geographic mapping
//! of a scenario.

use crate::error::{Result, bail};
use scarab_core::geo::{Crs, Georef};

const A: f64 = 6_378_137.0;
const F: f64 = 1.0 / 298.257_223_563;
const K0: f64 = 0.9996;
const FALSE_E: f64 = 500_000.0;
const FALSE_N_SOUTH: f64 = 10_000_000.0;

fn series() -> (f64, [f64; 3], [f64; 3]) {
    let n = F / (2.0 - F);
    let a_big = A / (1.0 + n) * (1.0 + n * n / 4.0 + n.powi(4) / 64.0);
    let alpha = [
        n / 2.0 - 2.0 * n * n / 3.0 + 5.0 * n.powi(3) / 16.0,
        13.0 * n * n / 48.0 - 3.0 * n.powi(3) / 5.0,
        61.0 * n.powi(3) / 240.0,
    ];
    let beta = [
        n / 2.0 - 2.0 * n * n / 3.0 + 37.0 * n.powi(3) / 96.0,
        n * n / 48.0 + n.powi(3) / 15.0,
        17.0 * n.powi(3) / 480.0,
    ];
    (a_big, alpha, beta)
}

fn central_meridian(zone: u8) -> f64 {
    (zone as f64 * 6.0 - 183.0).to_radians()
}

/// UTM `(easting, northing)` of `(lat, lon)` in degrees, in `zone`.
pub fn to_utm(lat: f64, lon: f64, zone: u8, south: bool) -> (f64, f64) {
    let (a_big, alpha, _) = series();
    let n = F / (2.0 - F);
    let phi = lat.to_radians();
    let lam = lon.to_radians() - central_meridian(zone);
    let c = 2.0 * n.sqrt() / (1.0 + n);
    let t = (phi.sin().atanh() - c * (c * phi.sin()).atanh()).sinh();
    let xi = t.atan2(lam.cos());
    let eta = (lam.sin() / (1.0 + t * t).sqrt()).atanh();
    let (mut e, mut nn) = (eta, xi);
    for (j, a) in alpha.iter().enumerate() {
        let k = 2.0 * (j + 1) as f64;
        e += a * (k * xi).cos() * (k * eta).sinh();
        nn += a * (k * xi).sin() * (k * eta).cosh();
    }
    let easting = FALSE_E + K0 * a_big * e;
    let northing = K0 * a_big * nn + if south { FALSE_N_SOUTH } else { 0.0 };
    (easting, northing)
}

/// `(lat, lon)` in degrees of a UTM point.
pub fn from_utm(easting: f64, northing: f64, zone: u8, south: bool) -> (f64, f64) {
    let (a_big, _, beta) = series();
    let n = F / (2.0 - F);
    let xi = (northing - if south { FALSE_N_SOUTH } else { 0.0 }) / (K0 * a_big);
    let eta = (easting - FALSE_E) / (K0 * a_big);
    let (mut xp, mut ep) = (xi, eta);
    for (j, b) in beta.iter().enumerate() {
        let k = 2.0 * (j + 1) as f64;
        xp -= b * (k * xi).sin() * (k * eta).cosh();
        ep -= b * (k * xi).cos() * (k * eta).sinh();
    }
    let chi = (xp.sin() / ep.cosh()).asin();
    // Conformal to geodetic latitude by Newton iteration on the exact relation.
    let e2 = F * (2.0 - F);
    let ecc = e2.sqrt();
    let mut phi = chi;
    for _ in 0..8 {
        let s = phi.sin();
        let f = ((1.0 + s) / (1.0 - s)).ln() / 2.0
            - ecc * ((1.0 + ecc * s) / (1.0 - ecc * s)).ln() / 2.0
            - chi.tan().asinh();
        let df = (1.0 - e2) / ((1.0 - e2 * s * s) * phi.cos());
        phi -= f / df;
    }
    let _ = n;
    let lam = ep.sinh().atan2(xp.cos());
    (
        phi.to_degrees(),
        (central_meridian(zone) + lam).to_degrees(),
    )
}

/// The map's point scale at world `(x, y)`: grid metres per metre on the
/// ground (UTM's `k`, 0.9996 on the central meridian, up to about 1.0004 at a
/// zone's edge); 1 for frames that are not a projection. A zone's radius given
/// in ground metres is this many grid metres.
pub fn grid_scale(g: &Georef, x: f64, y: f64) -> f64 {
    let Crs::Utm { .. } = g.crs else {
        return 1.0;
    };
    let (Ok((la0, lo0)), Ok((la1, lo1))) =
        (world_to_latlon(g, x, y), world_to_latlon(g, x + 1.0, y))
    else {
        return 1.0;
    };
    // Ground length of that metre of grid: meridian and prime-vertical radii.
    let e2 = F * (2.0 - F);
    let phi = ((la0 + la1) / 2.0).to_radians();
    let w = (1.0 - e2 * phi.sin().powi(2)).sqrt();
    let (m, n) = (A * (1.0 - e2) / w.powi(3), A / w);
    // Across the antimeridian the two longitudes are a turn apart less a metre.
    let dlon = wrap_lon(lo1 - lo0);
    let ground = ((la1 - la0).to_radians() * m).hypot(dlon.to_radians() * n * phi.cos());
    let grid = g.ex.abs();
    if ground > 0.0 { grid / ground } else { 1.0 }
}

/// Northings a map may carry past the equator, m: a crop across it stays in
/// one hemisphere's zone, so a northern zone's northings go negative south
/// of it and a southern zone's past 10,000 km north of it (a plan across the
/// equator in Kenya could not be exported before). 2,000 km is 18 degrees of
/// latitude, far beyond any crop.
const NORTHING_MIN: f64 = -2e6;
/// See [`NORTHING_MIN`].
const NORTHING_MAX: f64 = 12e6;

/// Longitudes a map may carry past the antimeridian: a geographic DEM that
/// crosses it runs on from 180 (179.9 to 180.1), a 0-360 one up to 360, and
/// UTM zone 60 (or 1) extended beyond its edge does the same.
const LON_UNWRAPPED: f64 = 540.0;

/// `lon` in degrees brought into [-180, 180): what a mission file and an
/// autopilot accept (a DEM crossing the antimeridian has 180.02 for -179.98).
fn wrap_lon(lon: f64) -> f64 {
    // In range already: as it is, to the bit (the arithmetic below rounds).
    if (-180.0..180.0).contains(&lon) {
        return lon;
    }
    let w = (lon + 180.0).rem_euclid(360.0) - 180.0;
    // rem_euclid can round up to 360 itself for a tiny negative input.
    if w >= 180.0 { w - 360.0 } else { w }
}

/// `lon` in degrees moved by whole turns to within 180 degrees of `near`
/// (as it is when either is not finite, which the callers then refuse).
pub fn lon_near(lon: f64, near: f64) -> f64 {
    let turns = ((near - lon) / 360.0).round();
    if turns.is_finite() {
        lon + 360.0 * turns
    } else {
        lon
    }
}

/// `(lat, lon)` of world `(x, y)` under `g`, the longitude in [-180, 180).
///
/// Refuses a position no map holds (a plan's georef is read from a file): a
/// UTM easting outside 0..1,000 km or northing outside 0..10,000 km, where
/// the series is meaningless, or a latitude or longitude that is not finite
/// or out of range (a longitude past the antimeridian by up to a turn and a
/// half is wrapped, not refused). A mission must never carry a NaN waypoint.
pub fn world_to_latlon(g: &Georef, x: f64, y: f64) -> Result<(f64, f64)> {
    let (e, n) = g.to_crs(x, y);
    let (lat, lon) = match g.crs {
        Crs::Utm { zone, south } => {
            if !((0.0..=1e6).contains(&e) && (NORTHING_MIN..=NORTHING_MAX).contains(&n)) {
                bail!(
                    "world ({x:.1}, {y:.1}) is UTM ({e:.1}, {n:.1}) m, outside a zone's 0..1000 km \
                     of easting and -2000..12000 km of northing: the georef's e0, n0 or scales \
                     are wrong"
                );
            }
            from_utm(e, n, zone, south)
        }
        Crs::Geographic => (n, e),
        Crs::Local => bail!("the scenario has a local frame with no geographic anchor"),
    };
    if !((-90.0..=90.0).contains(&lat) && (-LON_UNWRAPPED..=LON_UNWRAPPED).contains(&lon)) {
        bail!(
            "world ({x:.1}, {y:.1}) maps to latitude {lat}, longitude {lon}: not a place on \
             Earth (the georef's e0, n0 or scales are wrong)"
        );
    }
    Ok((lat, wrap_lon(lon)))
}

/// World `(x, y)` of `(lat, lon)` under `g`.
///
/// On a geographic map the longitude is first moved by whole turns to the
/// one nearest the map's origin, so -179.98 lands on a DEM that runs from
/// 179.9 to 180.1 (and 200 on one in [-180, 180)).
pub fn latlon_to_world(g: &Georef, lat: f64, lon: f64) -> Result<(f64, f64)> {
    match g.crs {
        Crs::Utm { zone, south } => {
            let (e, n) = to_utm(lat, lon, zone, south);
            Ok(g.to_world(e, n))
        }
        Crs::Geographic => Ok(g.to_world(lon_near(lon, g.e0), lat)),
        Crs::Local => bail!("the scenario has a local frame with no geographic anchor"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utm_point_scale_is_k0_on_the_meridian_and_grows_off_it() {
        let g = |e0: f64| Georef {
            crs: Crs::Utm {
                zone: 32,
                south: false,
            },
            e0,
            ex: 1.0,
            n0: 5_300_000.0,
            ny: 1.0,
        };
        assert!((grid_scale(&g(500_000.0), 0.0, 0.0) - 0.9996).abs() < 1e-6);
        // 200 km off the meridian: k0 (1 + x^2 / 2R^2) with R about 6381 km.
        let k = grid_scale(&g(700_000.0), 0.0, 0.0);
        let want = 0.9996 * (1.0 + 200_000f64.powi(2) / (2.0 * 6_381_000f64.powi(2)));
        assert!((k - want).abs() < 2e-6, "{k} vs {want}");
    }

    #[test]
    fn utm_round_trips_and_matches_a_known_point() {
        // Christmas Island DEM corner, GDA94 / MGA 48 (= WGS84 at this accuracy).
        let (lat, lon) = from_utm(566_710.0, 8_842_640.0, 48, true);
        // The DEM README places the tile at about 10.5 S, 105.6 E.
        assert!(
            (lat + 10.47).abs() < 0.05 && (lon - 105.61).abs() < 0.05,
            "{lat} {lon}"
        );
        let (e, n) = to_utm(lat, lon, 48, true);
        assert!(
            (e - 566_710.0).abs() < 1e-3 && (n - 8_842_640.0).abs() < 1e-3,
            "{e} {n}"
        );
        // Mt Washington, zone 19 N: 44.2706 N, 71.3033 W.
        let (e, n) = to_utm(44.2706, -71.3033, 19, false);
        let (la, lo) = from_utm(e, n, 19, false);
        assert!(
            (la - 44.2706).abs() < 1e-9 && (lo + 71.3033).abs() < 1e-9,
            "{la} {lo}"
        );
        assert!(
            (e - 316_400.0).abs() < 1500.0 && (n - 4_904_600.0).abs() < 1500.0,
            "{e} {n}"
        );
    }

    /// A georef no map holds gives an error, never a NaN or off-Earth
    /// waypoint (a mutated plan.json exported NaN latitudes before).
    #[test]
    fn a_position_no_map_holds_is_refused() {
        let utm = |e0: f64, n0: f64| Georef {
            crs: Crs::Utm {
                zone: 48,
                south: true,
            },
            e0,
            ex: 1.0,
            n0,
            ny: 1.0,
        };
        assert!(world_to_latlon(&utm(566_710.0, 8_842_640.0), 10.0, 10.0).is_ok());
        for (e0, n0) in [
            (-1e30, 8_842_640.0),
            (f64::NAN, 8_842_640.0),
            (566_710.0, 1e12),
            (2e6, 8_842_640.0),
            (566_710.0, f64::INFINITY),
        ] {
            let e = world_to_latlon(&utm(e0, n0), 10.0, 10.0).unwrap_err();
            assert!(e.to_string().contains("georef"), "{e0} {n0}: {e}");
        }
        let geo = |e0: f64, n0: f64| Georef {
            crs: Crs::Geographic,
            e0,
            ex: 1e-4,
            n0,
            ny: 1e-4,
        };
        assert!(world_to_latlon(&geo(-71.6, 44.0), 10.0, 10.0).is_ok());
        for (e0, n0) in [(1e30, 44.0), (-71.6, 95.0), (f64::NAN, 44.0), (600.0, 0.0)] {
            let e = world_to_latlon(&geo(e0, n0), 10.0, 10.0).unwrap_err();
            assert!(
                e.to_string().contains("not a place on Earth"),
                "{e0} {n0}: {e}"
            );
        }
    }

    /// A crop across the equator stays in one hemisphere's zone: its
    /// northings run past 0 (or 10,000 km) and still map to places, on
    /// either side, matching the other hemisphere's zone to a millimetre.
    #[test]
    fn positions_across_the_equator_map_from_either_hemisphere() {
        for (lat, lon) in [(0.01, 37.0), (-0.01, 37.0), (0.3, 36.6), (-0.3, 37.4)] {
            for south in [false, true] {
                let (e, n) = to_utm(lat, lon, 37, south);
                let g = Georef {
                    crs: Crs::Utm { zone: 37, south },
                    e0: e,
                    ex: 1.0,
                    n0: n,
                    ny: 1.0,
                };
                let (la, lo) = world_to_latlon(&g, 0.0, 0.0).unwrap();
                assert!(
                    (la - lat).abs() < 1e-8 && (lo - lon).abs() < 1e-8,
                    "{lat} {south}"
                );
                // The other hemisphere's northing differs by exactly the false northing.
                let (e2, n2) = to_utm(lat, lon, 37, !south);
                assert!((e2 - e).abs() < 1e-6 && ((n2 - n).abs() - 1e7).abs() < 1e-6);
            }
        }
    }

    /// A map across the antimeridian (a geographic DEM from 179.9 to 180.1,
    /// Taveuni in Fiji) exports longitudes in [-180, 180), and a position
    /// given on either side of 180 lands on its map; UTM zone 60 beyond its
    /// eastern edge does the same. These were refused as "not a place on
    /// Earth" before, after planning had succeeded.
    #[test]
    fn positions_across_the_antimeridian_wrap() {
        let geo = Georef {
            crs: Crs::Geographic,
            e0: 179.9,
            ex: 1e-4,
            n0: -16.95,
            ny: 1e-4,
        };
        let (lat, lon) = world_to_latlon(&geo, 1500.0, 500.0).unwrap();
        assert!(
            (lon - -179.95).abs() < 1e-9 && (lat - -16.9).abs() < 1e-9,
            "{lat} {lon}"
        );
        for lon in [-179.95, 180.05, 540.05 - 360.0] {
            let (x, y) = latlon_to_world(&geo, -16.9, lon).unwrap();
            assert!(
                (x - 1500.0).abs() < 1e-6 && (y - 500.0).abs() < 1e-6,
                "{lon}: {x} {y}"
            );
        }
        let (_, lon) = world_to_latlon(&geo, -1000.0, 0.0).unwrap();
        assert!((lon - 179.8).abs() < 1e-9, "{lon}");
        // A 0-360 map's 200 degrees is -160.
        let wide = Georef { e0: 200.0, ..geo };
        assert!((world_to_latlon(&wide, 0.0, 0.0).unwrap().1 - -160.0).abs() < 1e-9);
        // UTM 60 S, 20 km east of 180 degrees at 17 S.
        let (e, n) = to_utm(-16.9, -179.8, 60, true);
        let utm = Georef {
            crs: Crs::Utm {
                zone: 60,
                south: true,
            },
            e0: e,
            ex: 1.0,
            n0: n,
            ny: 1.0,
        };
        // The point scale is the same on both sides of 180 (1.0009 there).
        let (e180, _) = latlon_to_world(&utm, -16.9, 180.0).unwrap();
        let k = grid_scale(&utm, e180 - 0.5, 0.0);
        assert!((k - grid_scale(&utm, e180 - 5.0, 0.0)).abs() < 1e-6, "{k}");
        assert!((1.0008..1.001).contains(&k), "{k}");
        let (lat, lon) = world_to_latlon(&utm, 0.0, 0.0).unwrap();
        assert!(
            (lat - -16.9).abs() < 1e-7 && (lon - -179.8).abs() < 1e-7,
            "{lat} {lon}"
        );
        assert_eq!(wrap_lon(-180.0), -180.0);
        assert_eq!(wrap_lon(180.0), -180.0);
        for lon in [
            -1e-300,
            -540.0,
            540.0,
            179.999_999_999,
            -180.000_000_001,
            359.9,
        ] {
            let w = wrap_lon(lon);
            assert!((-180.0..180.0).contains(&w), "{lon} -> {w}");
            assert!(((w - lon) / 360.0 - ((w - lon) / 360.0).round()).abs() < 1e-12);
        }
    }
}
