//! Tests of [`super`]: zones.

use super::*;

#[test]
fn the_enclosing_circle_is_the_smallest_that_holds_every_point() {
    let mut rng = scarab_core::rng::Rng::new(11);
    for n in [1usize, 2, 3, 4, 7, 12, 40] {
        for _ in 0..60 {
            let pts: Vec<[f64; 2]> = (0..n)
                .map(|_| [rng.range(-500.0, 500.0), rng.range(-500.0, 500.0)])
                .collect();
            let (c, r) = enclosing_circle(&pts).unwrap();
            let d = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
            assert!(pts.iter().all(|p| d(*p, c) <= r), "{pts:?}");
            // Brute force: the smallest circle on 2 or 3 of the points
            // that holds them all.
            let mut best = if n == 1 { 0.0 } else { f64::INFINITY };
            let holds = |c: [f64; 2], r: f64| pts.iter().all(|p| d(*p, c) <= r * (1.0 + 1e-9));
            for i in 0..n {
                for j in i + 1..n {
                    let m = [(pts[i][0] + pts[j][0]) / 2.0, (pts[i][1] + pts[j][1]) / 2.0];
                    let rr = d(pts[i], pts[j]) / 2.0;
                    if holds(m, rr) {
                        best = f64::min(best, rr);
                    }
                    for k in j + 1..n {
                        if let Some((cc, rr)) = enclosing_circle(&[pts[i], pts[j], pts[k]])
                            && holds(cc, rr)
                        {
                            best = f64::min(best, rr);
                        }
                    }
                }
            }
            assert!(
                (r - best).abs() <= 1e-6 * best.max(1.0),
                "n {n}: {r} against {best}"
            );
        }
    }
    assert_eq!(enclosing_circle(&[]), None);
    // Collinear and repeated points.
    let (c, r) = enclosing_circle(&[[0.0, 0.0], [5.0, 0.0], [10.0, 0.0], [10.0, 0.0]]).unwrap();
    assert!((c[0] - 5.0).abs() < 1e-9 && c[1].abs() < 1e-9 && (r - 5.0).abs() < 1e-9);
}

#[test]
fn an_areas_zone_holds_its_prism_to_the_top() {
    let t = prism([10.0, 20.0], 50.0, 100.0, 180.0);
    // Just inside the circle, from the lowest ground to the top: inside.
    for k in 0..=100 {
        let z = 100.0 + 80.0 * k as f64 / 100.0;
        for a in 0..36 {
            let th = (a as f64).to_radians() * 10.0;
            let (x, y) = (10.0 + 49.999 * th.cos(), 20.0 + 49.999 * th.sin());
            assert!(t.shape::<f64>(x, y, z) < 1.0, "{z} {th}");
        }
    }
    // It adds little: 1.4 % of radius, an eighth of the wall above its
    // top and below its foot.
    assert!(t.shape::<f64>(10.0 + 51.0, 20.0, 140.0) >= 1.0);
    assert!(t.shape::<f64>(10.0, 20.0, 180.0 + 0.126 * 80.0) >= 1.0);
    assert!(t.shape::<f64>(10.0, 20.0, 100.0 - 0.126 * 80.0) >= 1.0);
}

/// Whether `p` is inside the ring `ring` (even-odd).
fn inside(ring: &[[f64; 2]], p: [f64; 2]) -> bool {
    let n = ring.len();
    let mut c = false;
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + 1) % n]);
        if (a[1] > p[1]) != (b[1] > p[1])
            && p[0] < a[0] + (b[0] - a[0]) * (p[1] - a[1]) / (b[1] - a[1])
        {
            c = !c;
        }
    }
    c
}

/// A closed 100 m square ring with its south-west corner at `(x, 0)`.
fn square_at(x: f64) -> Vec<[f64; 2]> {
    vec![
        [x, 0.0],
        [x + 100.0, 0.0],
        [x + 100.0, 100.0],
        [x, 100.0],
        [x, 0.0],
    ]
}

#[test]
fn an_areas_circles_hold_all_of_it_and_a_strip_takes_far_less_room() {
    let mut rng = scarab_core::rng::Rng::new(5);
    let ident = |p: [f64; 2]| Ok((p[0], p[1]));
    for case in 0..300 {
        // Strips (straight or bent), stars and L shapes, at any angle.
        let n = 3 + case % 9;
        let ring: Vec<[f64; 2]> = match case % 3 {
            0 => {
                let (len, wid): (f64, f64) = (rng.range(50.0, 2000.0), rng.range(2.0, 40.0));
                let bend: f64 = rng.range(-0.6, 0.6);
                let mid = [len / 2.0, 0.0];
                let far = [mid[0] + len / 2.0 * bend.cos(), len / 2.0 * bend.sin()];
                vec![
                    [0.0, -wid],
                    mid,
                    far,
                    [far[0], far[1] + wid],
                    [mid[0], wid],
                    [0.0, wid],
                ]
            }
            1 => (0..n)
                .map(|k| {
                    let a = k as f64 / n as f64 * std::f64::consts::TAU;
                    let r = rng.range(20.0, 300.0);
                    [r * a.cos(), r * a.sin()]
                })
                .collect(),
            _ => {
                let (a, b) = (rng.range(20.0, 500.0), rng.range(5.0, 60.0));
                vec![[0.0, 0.0], [a, 0.0], [a, b], [b, b], [b, a], [0.0, a]]
            }
        };
        let th: f64 = rng.range(0.0, 6.3);
        let (c, s) = (th.cos(), th.sin());
        let mut ring: Vec<[f64; 2]> = ring
            .iter()
            .map(|p| [p[0] * c - p[1] * s + 500.0, p[0] * s + p[1] * c - 300.0])
            .collect();
        ring.push(ring[0]);
        let most = 1 + case % AREA_CIRCLES_MAX;
        let a = area_circles(std::slice::from_ref(&ring), ident, most).unwrap();
        assert!(!a.pieces.is_empty() && a.pieces.len() <= most, "{case}");
        let held = |p: [f64; 2]| {
            a.pieces
                .iter()
                .any(|(c, r)| (p[0] - c[0]).hypot(p[1] - c[1]) <= *r)
        };
        let (lo, hi) = ring.iter().fold(
            ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
            |(lo, hi), p| {
                (
                    [lo[0].min(p[0]), lo[1].min(p[1])],
                    [hi[0].max(p[0]), hi[1].max(p[1])],
                )
            },
        );
        let mut tried = 0;
        while tried < 400 {
            let p = [rng.range(lo[0], hi[0]), rng.range(lo[1], hi[1])];
            if inside(&ring, p) {
                tried += 1;
                assert!(held(p), "case {case}: {p:?} in none of {:?}", a.pieces);
            }
        }
        for w in ring.windows(2) {
            for k in 0..=20 {
                let f = k as f64 / 20.0;
                let p = [
                    w[0][0] + (w[1][0] - w[0][0]) * f,
                    w[0][1] + (w[1][1] - w[0][1]) * f,
                ];
                assert!(held(p), "case {case}: edge point {p:?}");
            }
        }
        // One piece is the smallest circle of all.
        if most == 1 {
            assert_eq!(a.pieces, vec![a.whole]);
        }
    }
    // A 1 km x 10 m strip: one circle of 500 m, or eight that close
    // under a tenth of its disc.
    let strip = vec![
        [0.0, 0.0],
        [1000.0, 0.0],
        [1000.0, 10.0],
        [0.0, 10.0],
        [0.0, 0.0],
    ];
    let area = |a: &AreaCircles| a.pieces.iter().map(|p| p.1 * p.1).sum::<f64>();
    let one = area_circles(std::slice::from_ref(&strip), ident, 1).unwrap();
    let eight = area_circles(std::slice::from_ref(&strip), ident, 8).unwrap();
    assert!(
        (one.pieces[0].1 - (500.0f64.hypot(5.0) + 0.01)).abs() < 1e-9,
        "{:?}",
        one.pieces
    );
    assert_eq!(eight.pieces.len(), 8);
    assert!(area(&eight) < area(&one) / 7.0, "{:?}", eight.pieces);
    // Parts far apart are held each by its own circle, unless there
    // are more parts than circles.
    let apart = [square_at(0.0), square_at(5000.0)];
    let two = area_circles(&apart, ident, 8).unwrap();
    assert_eq!(two.pieces.len(), 2);
    assert!(two.pieces.iter().all(|p| p.1 < 71.0), "{:?}", two.pieces);
    assert_eq!(
        area_circles(&apart, ident, 1).unwrap().pieces,
        vec![two.whole]
    );
    // A square is not cut: its circle is 1.57 times its area.
    let square = vec![
        [0.0, 0.0],
        [100.0, 0.0],
        [100.0, 100.0],
        [0.0, 100.0],
        [0.0, 0.0],
    ];
    assert_eq!(area_circles(&[square], ident, 8).unwrap().pieces.len(), 1);
}

#[test]
fn densified_rings_keep_their_vertices_and_cut_each_edge() {
    let ring = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 0.0]];
    let d = densified(&ring, |a, b| {
        ((a[0] - b[0]).hypot(a[1] - b[1]) / 2.5).ceil() as usize
    });
    assert_eq!(d.len(), 4 + 4 + 6 + 1);
    for v in ring {
        assert!(d.contains(&v));
    }
}

const ZONE: &str = r#"{"type": "Feature", "properties": PROPS, "geometry": GEOM}"#;

fn one(props: &str, geom: &str) -> Result<Vec<Zone>> {
    parse(
        &ZONE.replace("PROPS", props).replace("GEOM", geom),
        "z.geojson",
    )
}

#[test]
fn features_become_zones_or_clear_errors() {
    let point = r#"{"type": "Point", "coordinates": [105.6, -10.4]}"#;
    let square = r#"{"type": "Polygon", "coordinates": [[[0,0],[1,0],[1,1],[0,1],[0,0]]]}"#;
    let z = one(
        r#"{"radius": 50, "height": 120, "name": "mast", "owner": "x"}"#,
        point,
    )
    .unwrap();
    assert_eq!(z[0].label, "z.geojson: zone 'mast' (feature 0)");
    assert_eq!(
        z[0].shape,
        Shape::Circle {
            at: [105.6, -10.4],
            radius: 50.0
        }
    );
    assert_eq!(z[0].solid, Solid::Standing { height: 120.0 });
    let z = one(r#"{"z0": 300, "half_height": 100}"#, square).unwrap();
    assert_eq!(
        z[0].solid,
        Solid::Shaped {
            z0: 300.0,
            half_height: 100.0,
            exponent: 4.0
        }
    );
    assert!(fits_lonlat(&z));
    for (props, geom, want) in [
        (
            r#"{"height": 100}"#,
            point,
            "a point needs the property radius",
        ),
        (
            r#"{"radius": 0, "height": 100}"#,
            point,
            "radius must be above 0 m",
        ),
        (
            r#"{"radius": "big", "height": 100}"#,
            point,
            "property radius must be a finite number",
        ),
        (r#"{"radius": 10}"#, point, "give the property height"),
        (
            r#"{"radius": 10, "height": 100}"#,
            square,
            "remove the property radius",
        ),
        (
            r#"{"height": 100}"#,
            r#"{"type": "LineString", "coordinates": [[0,0],[1,1]]}"#,
            "a LineString is not a zone",
        ),
        (
            r#"{"height": 100}"#,
            r#"{"type": "Polygon", "coordinates": [[[0,0],[1,0],[0,0]]]}"#,
            "needs at least 4",
        ),
        (
            r#"{"height": 100}"#,
            r#"{"type": "MultiPolygon", "coordinates": []}"#,
            "has no polygon",
        ),
        (r#"{"height": 100}"#, "null", "has no geometry"),
    ] {
        let e = format!("{:#}", one(props, geom).unwrap_err());
        assert!(e.contains(want), "{props} {geom}: {e}");
    }
    assert!(format!("{:#}", parse("{", "z.geojson").unwrap_err()).contains("not valid GeoJSON"));
    let empty = r#"{"type": "FeatureCollection", "features": []}"#;
    assert!(format!("{:#}", parse(empty, "z.geojson").unwrap_err()).contains("no zone"));
}
