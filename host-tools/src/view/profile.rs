//! The vertical profile of a plan: the terrain under the path and the flight
//! altitude along the distance flown, with the allowed height band shaded.

use crate::error::Result;

use super::svg::Svg;
use crate::record::PlanRecord;
use crate::scenario::OwnedScenario;

const W: f64 = 860.0;
const H: f64 = 360.0;
const L: f64 = 80.0;
const T: f64 = 50.0;

/// Draws the profile of `r` over `sc`'s terrain.
pub fn draw(sc: &OwnedScenario, r: &PlanRecord) -> Result<String> {
    let core = sc.scenario()?;
    let t = core.terrain();
    let lim = &sc.params.limits;
    // Half a cell, but at most 20,000 samples whatever the grid.
    let total: f64 = r
        .path
        .windows(2)
        .map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y))
        .filter(|l| l.is_finite())
        .sum();
    let step = (t.spec().dx.min(t.spec().dy) as f64 / 2.0)
        .max(total / 20_000.0)
        .max(1e-6);
    // (distance, ground, flight altitude) sampled along every leg.
    let mut s = Vec::new();
    let mut dist = 0.0;
    for w in r.path.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let len = (b.x - a.x).hypot(b.y - a.y);
        let n = if len.is_finite() {
            ((len / step).ceil() as usize).clamp(1, 20_000)
        } else {
            1
        };
        for k in 0..n {
            let f = k as f64 / n as f64;
            let (x, y) = (a.x + (b.x - a.x) * f, a.y + (b.y - a.y) * f);
            let g = t.bilinear::<f64>(x, y).unwrap_or(f64::NAN);
            s.push((dist + len * f, g, a.z_abs + (b.z_abs - a.z_abs) * f));
        }
        dist += len;
    }
    if let Some(last) = r.path.last() {
        s.push((dist, last.ground, last.z_abs));
    }
    let zlo = s.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let zhi = s
        .iter()
        .map(|p| (p.1 + lim.z_max as f64).max(p.2))
        .fold(f64::NEG_INFINITY, f64::max);
    let pad = 0.05 * (zhi - zlo).max(1.0);
    let (y0, y1) = (zlo - pad, zhi + pad);
    let px = |d: f64| L + d / dist.max(1e-9) * W;
    let py = |z: f64| T + (1.0 - (z - y0) / (y1 - y0)) * H;
    let mut svg = Svg::new(W + L + 40.0, H + T + 70.0);
    svg.text(
        (L, 28.0),
        15.0,
        "start",
        &format!("Vertical profile: {} / {}", sc.name, r.algorithm),
    );
    // Band between z_min and z_max above the ground.
    let mut band: Vec<(f64, f64)> = s
        .iter()
        .map(|p| (px(p.0), py(p.1 + lim.z_max as f64)))
        .collect();
    band.extend(
        s.iter()
            .rev()
            .map(|p| (px(p.0), py(p.1 + lim.z_min as f64))),
    );
    svg.polygon(&band, "rgba(43,131,186,0.15)", "none", 0.0);
    let mut ground: Vec<(f64, f64)> = s.iter().map(|p| (px(p.0), py(p.1))).collect();
    ground.push((px(dist), py(y0)));
    ground.push((px(0.0), py(y0)));
    svg.polygon(&ground, "#b8a07a", "#6b5535", 1.0);
    let flight: Vec<(f64, f64)> = s.iter().map(|p| (px(p.0), py(p.2))).collect();
    svg.polyline(&flight, "#d7191c", 2.0, "");
    let mut d = 0.0;
    for (i, w) in r.path.iter().enumerate() {
        if i > 0 {
            let p = &r.path[i - 1];
            d += (w.x - p.x).hypot(w.y - p.y);
        }
        svg.circle((px(d), py(w.z_abs)), 3.0, "white", "black", "");
    }
    super::boxed_axes(&mut svg, (L, T, W, H), ((0.0, dist), (y0, y1)), px, py);
    svg.text(
        (L + W / 2.0, T + H + 38.0),
        12.0,
        "middle",
        &format!("distance along the path ({})", sc.unit),
    );
    svg.text((L, T + H + 58.0), 11.0, "start", &format!(
        "red: flight altitude; brown: terrain under the path; blue band: {}-{} m above ground; altitude in m AMSL",
        lim.z_min, lim.z_max
    ));
    Ok(svg.finish())
}
