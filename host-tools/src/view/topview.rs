//! The top view of a plan: hillshaded terrain with contours, threat circles,
//! the path coloured by height above ground, start and goal, axes, a scale bar
//! and a legend.

use crate::error::Result;
use scarab_core::terrain::Terrain;

use super::svg::Svg;
use super::{AGL_RAMP, Frame, hex, ramp, raster, ticks};
use crate::record::PlanRecord;
use crate::scenario::OwnedScenario;

/// Page layout: the plot's longer side in pixels and the margins.
const PLOT: f64 = 760.0;
const LEFT: f64 = 70.0;
const TOP: f64 = 50.0;
const RIGHT: f64 = 190.0;
const BOTTOM: f64 = 60.0;

/// The page with terrain, contours, threats, start, goal and axes drawn, and
/// the frame that maps world coordinates onto it.
pub fn canvas(sc: &OwnedScenario, title: &str) -> Result<(Svg, Frame)> {
    let core = sc.scenario()?;
    let t = core.terrain();
    let s = t.spec();
    let extent = (s.x0 as f64, t.x_max() as f64, s.y0 as f64, t.y_max() as f64);
    let (ew, eh) = (extent.1 - extent.0, extent.3 - extent.2);
    let (w, h) = if ew >= eh {
        (PLOT, PLOT * eh / ew)
    } else {
        (PLOT * ew / eh, PLOT)
    };
    let frame = Frame {
        extent,
        rect: (LEFT, TOP, w, h),
        y_north: sc.y_north(),
    };
    let mut svg = Svg::new(LEFT + w + RIGHT, TOP + h + BOTTOM);
    svg.text((LEFT, 28.0), 16.0, "start", title);
    let (iw, ih) = (
        (w as usize).min(s.nx as usize * 2).max(2),
        (h as usize).min(s.ny as usize * 2).max(2),
    );
    let png = raster::hillshade_png(t, iw, ih, frame.y_north)?;
    svg.png(frame.rect, &png);
    contours(&mut svg, t, &frame);
    for (k, th) in core.threats().iter().enumerate() {
        let c = frame.map(th.x as f64, th.y as f64);
        svg.circle(
            c,
            th.radius as f64 * frame.scale(),
            "rgba(220,30,30,0.22)",
            "#b00000",
            r#"stroke-width="1.5""#,
        );
        svg.text((c.0, c.1 + 4.0), 11.0, "middle", &format!("T{}", k + 1));
    }
    let st = frame.map(sc.params.start.x as f64, sc.params.start.y as f64);
    let go = frame.map(sc.params.goal.x as f64, sc.params.goal.y as f64);
    svg.circle(st, 7.0, "#1a9641", "black", r#"stroke-width="1.5""#);
    svg.text((st.0 + 10.0, st.1 - 8.0), 13.0, "start", "start");
    svg.raw(&format!(
        r##"<rect x="{:.1}" y="{:.1}" width="13" height="13" fill="#d7191c" stroke="black" stroke-width="1.5"/>"##,
        go.0 - 6.5,
        go.1 - 6.5
    ));
    svg.text((go.0 + 10.0, go.1 - 8.0), 13.0, "start", "goal");
    axes(&mut svg, &frame, sc.unit);
    Ok((svg, frame))
}

/// Draws `plan` (or just the scenario when `None`) as an SVG document.
pub fn draw(sc: &OwnedScenario, plan: Option<&PlanRecord>, title: &str) -> Result<String> {
    let (mut svg, frame) = canvas(sc, title)?;
    // Path, each leg coloured by the mean height above ground of its ends.
    let lim = &sc.params.limits;
    let agl_span = (lim.z_min as f64, lim.z_max as f64);
    if let Some(p) = plan {
        let pts: Vec<(f64, f64)> = p.path.iter().map(|q| frame.map(q.x, q.y)).collect();
        svg.polyline(&pts, "white", 5.0, r#"stroke-opacity="0.8""#);
        for (i, w2) in p.path.windows(2).enumerate() {
            let agl = 0.5 * (w2[0].z_agl + w2[1].z_agl);
            let f = (agl - agl_span.0) / (agl_span.1 - agl_span.0).max(1e-9);
            svg.line(pts[i], pts[i + 1], &hex(ramp(&AGL_RAMP, f)), 3.0);
        }
        for q in &pts[1..pts.len() - 1] {
            svg.circle(*q, 3.5, "white", "black", "");
        }
    }
    legend(&mut svg, &frame, sc, plan, agl_span);
    Ok(svg.finish())
}

/// Contour lines by marching squares on a coarse resampling of the terrain.
fn contours(svg: &mut Svg, t: &Terrain<'_>, frame: &Frame) {
    let (x0, x1, y0, y1) = frame.extent;
    let n = 160usize;
    // A sliver of a grid (0.01 m wide) made this ratio huge: at most 4 n rows.
    let m = ((n as f64) * (y1 - y0) / (x1 - x0))
        .round()
        .clamp(2.0, 4.0 * n as f64) as usize;
    let gx = |i: usize| x0 + (x1 - x0) * i as f64 / n as f64;
    let gy = |j: usize| y0 + (y1 - y0) * j as f64 / m as f64;
    let mut z = vec![f64::NAN; (n + 1) * (m + 1)];
    for j in 0..=m {
        for i in 0..=n {
            z[j * (n + 1) + i] = t
                .bilinear::<f64>(gx(i).min(x1), gy(j).min(y1))
                .unwrap_or(f64::NAN);
        }
    }
    let (lo, hi) = z
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return;
    }
    let levels = ticks(lo, hi, 10);
    let mut d = String::new();
    for &lv in &levels {
        for j in 0..m {
            for i in 0..n {
                let c = [
                    (gx(i), gy(j), z[j * (n + 1) + i]),
                    (gx(i + 1), gy(j), z[j * (n + 1) + i + 1]),
                    (gx(i + 1), gy(j + 1), z[(j + 1) * (n + 1) + i + 1]),
                    (gx(i), gy(j + 1), z[(j + 1) * (n + 1) + i]),
                ];
                if c.iter().any(|p| !p.2.is_finite()) {
                    continue;
                }
                let mut cross = Vec::with_capacity(4);
                for e in 0..4 {
                    let (a, b) = (c[e], c[(e + 1) % 4]);
                    if (a.2 < lv) != (b.2 < lv) {
                        let f = (lv - a.2) / (b.2 - a.2);
                        cross.push(frame.map(a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f));
                    }
                }
                for pair in cross.chunks_exact(2) {
                    d.push_str(&format!(
                        "M{:.1} {:.1}L{:.1} {:.1}",
                        pair[0].0, pair[0].1, pair[1].0, pair[1].1
                    ));
                }
            }
        }
    }
    svg.raw(&format!(
        r#"<path d="{d}" fill="none" stroke="rgba(60,40,20,0.35)" stroke-width="0.7"/>"#
    ));
}

/// Axes with ticks in world units, and a scale bar.
/// The frame, tick labels, axis names and a scale bar.
pub fn axes(svg: &mut Svg, frame: &Frame, unit: &str) {
    let (l, t, w, h) = frame.rect;
    let (x0, x1, y0, y1) = frame.extent;
    svg.raw(&format!(
        r#"<rect x="{l}" y="{t}" width="{w}" height="{h}" fill="none" stroke="black"/>"#
    ));
    for v in ticks(x0, x1, 8) {
        let (px, _) = frame.map(v, y0);
        svg.line((px, t + h), (px, t + h + 5.0), "black", 1.0);
        svg.text((px, t + h + 18.0), 11.0, "middle", &format!("{v}"));
    }
    for v in ticks(y0, y1, 8) {
        let (_, py) = frame.map(x0, v);
        svg.line((l - 5.0, py), (l, py), "black", 1.0);
        svg.text((l - 8.0, py + 4.0), 11.0, "end", &format!("{v}"));
    }
    svg.text(
        (l + w / 2.0, t + h + 38.0),
        12.0,
        "middle",
        &format!("x ({unit}, east)"),
    );
    let lab = if frame.y_north {
        "y (north)"
    } else {
        "y (row index, grows south)"
    };
    svg.raw(&format!(
        r#"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle" font-family="sans-serif" transform="rotate(-90 {:.1} {:.1})">{lab} ({unit})</text>"#,
        l - 48.0,
        t + h / 2.0,
        l - 48.0,
        t + h / 2.0
    ));
    // Scale bar: a nice length near a fifth of the width.
    let target = (x1 - x0) / 5.0;
    // The largest 1, 2 or 5 times a power of ten not above it.
    let mag = 10f64.powf(target.max(1e-12).log10().floor());
    let len = [5.0, 2.0, 1.0]
        .iter()
        .map(|m| m * mag)
        .find(|v| *v <= target)
        .unwrap_or(mag);
    let px = len * frame.scale();
    let (bx, by) = (l + 12.0, t + h - 14.0);
    svg.raw(&format!(
        r#"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="6" fill="black"/><rect x="{:.1}" y="{:.1}" width="{:.1}" height="6" fill="white" stroke="black"/>"#,
        bx,
        by,
        px / 2.0,
        bx + px / 2.0,
        by,
        px / 2.0
    ));
    svg.text(
        (bx + px / 2.0, by - 4.0),
        11.0,
        "middle",
        &format!("{len} {unit}"),
    );
}

/// The legend to the right of the plot.
fn legend(
    svg: &mut Svg,
    frame: &Frame,
    sc: &OwnedScenario,
    plan: Option<&PlanRecord>,
    agl: (f64, f64),
) {
    let x = frame.rect.0 + frame.rect.2 + 20.0;
    let mut y = frame.rect.1 + 10.0;
    svg.text((x, y), 13.0, "start", "height above ground");
    y += 8.0;
    for k in 0..=5 {
        let f = k as f64 / 5.0;
        let v = agl.0 + f * (agl.1 - agl.0);
        svg.line(
            (x, y + 12.0),
            (x + 30.0, y + 12.0),
            &hex(ramp(&AGL_RAMP, f)),
            4.0,
        );
        svg.text((x + 38.0, y + 16.0), 11.0, "start", &format!("{v:.0} m"));
        y += 18.0;
    }
    y += 14.0;
    svg.circle((x + 8.0, y), 7.0, "rgba(220,30,30,0.22)", "#b00000", "");
    svg.text((x + 22.0, y + 4.0), 11.0, "start", "threat zone");
    y += 22.0;
    svg.line((x, y), (x + 30.0, y), "rgba(60,40,20,0.6)", 1.0);
    svg.text((x + 38.0, y + 4.0), 11.0, "start", "contour");
    y += 30.0;
    if let Some(p) = plan {
        let lines = [
            format!("{} / {}", p.algorithm, p.cost_model),
            format!("cost {:.2}", p.cost),
            if p.feasible {
                "feasible".to_string()
            } else {
                format!("INFEASIBLE (V = {:.3})", p.violation)
            },
            format!("length {:.0} {}", p.length, sc.unit),
            match p.min_response_time_s {
                Some(t) => format!("min response {t:.2} s"),
                None => "no zone in range".to_string(),
            },
            format!("{} evaluations", p.evaluations),
        ];
        for l in lines {
            svg.text((x, y), 11.0, "start", &l);
            y += 16.0;
        }
    }
}
