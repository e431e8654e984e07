//! Pictures of a coverage plan: the top view (field, holes, sprayable area,
//! footprint, swaths, turns, transits, zones) and the profile of one swath
//! over the terrain with the tolerance band.

use crate::error::Result;

use super::svg::Svg;
use super::{Frame, boxed_axes, raster, topview};
use crate::cover::Covered;
use crate::cover::figures::footprint;
use crate::cover::route::Kind;
use crate::record::PlanRecord;
use crate::scenario::OwnedScenario;

const PLOT: f64 = 760.0;
const LEFT: f64 = 70.0;
const TOP: f64 = 50.0;

fn ring_pts(frame: &Frame, ring: &[[f64; 2]]) -> Vec<(f64, f64)> {
    ring.iter().map(|p| frame.map(p[0], p[1])).collect()
}

/// The top view's frame round the points `pts` (world `(x, y)`), with a
/// margin of 6 % of their span, and its plot's width and height. Shared by
/// the coverage and sortie pictures.
pub(super) fn frame_round(
    sc: &OwnedScenario,
    pts: impl Iterator<Item = (f64, f64)>,
) -> (Frame, (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let pad = 0.06 * (x1 - x0).max(y1 - y0).max(10.0);
    let (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    let (ew, eh) = (x1 - x0, y1 - y0);
    let (w, h) = if ew >= eh {
        (PLOT, PLOT * eh / ew)
    } else {
        (PLOT * ew / eh, PLOT)
    };
    let frame = Frame {
        extent: (x0, x1, y0, y1),
        rect: (LEFT, TOP, w, h),
        y_north: sc.y_north(),
    };
    (frame, (w, h))
}

/// The map under a top view: the hillshade of `sc`'s terrain in `frame`,
/// the clip that keeps what follows inside it (closed by `</g>`), and the
/// zones with their numbers. Shared by the coverage and sortie pictures.
pub(super) fn map_layers(
    svg: &mut Svg,
    sc: &OwnedScenario,
    frame: &Frame,
    (w, h): (f64, f64),
) -> Result<()> {
    let core = sc.scenario()?;
    let png = raster::hillshade_png_in(
        core.terrain(),
        frame.extent,
        (w as usize).max(2),
        (h as usize).max(2),
        frame.y_north,
    )?;
    svg.png(frame.rect, &png);
    let (left, top) = (frame.rect.0, frame.rect.1);
    svg.raw(&format!(
        r#"<clipPath id="plot"><rect x="{left}" y="{top}" width="{w:.1}" height="{h:.1}"/></clipPath><g clip-path="url(#plot)">"#
    ));
    for (k, th) in sc.threats.iter().enumerate() {
        let ctr = frame.map(th.x as f64, th.y as f64);
        svg.circle(
            ctr,
            th.radius as f64 * frame.scale(),
            "rgba(220,30,30,0.25)",
            "#b00000",
            r#"stroke-width="1.5""#,
        );
        svg.text((ctr.0, ctr.1 + 4.0), 11.0, "middle", &format!("T{}", k + 1));
    }
    Ok(())
}

/// The top view of `c` on `sc`'s terrain.
pub fn top(sc: &OwnedScenario, c: &Covered) -> Result<String> {
    let r = &c.record;
    let (frame, (w, h)) = frame_round(sc, r.path.iter().map(|p| (p.x, p.y)));
    let mut svg = Svg::new(LEFT + w + 240.0, TOP + h + 70.0);
    let cov = r.coverage.as_ref();
    let title = match cov {
        Some(cv) => format!(
            "Scarab coverage: {} / swath {} m at {:.0} deg / covered {:.2} %",
            sc.name,
            cv.spec.swath,
            cv.figures.angle_deg,
            cv.figures.covered_share * 100.0
        ),
        None => format!("Scarab coverage: {}", sc.name),
    };
    svg.text((LEFT, 28.0), 16.0, "start", &title);
    map_layers(&mut svg, sc, &frame, (w, h))?;
    // Field (holes drawn over in grey) and the sprayable area.
    if let Some(cv) = cov {
        for poly in &cv.field {
            for (i, ring) in poly.iter().enumerate() {
                let fill = if i == 0 {
                    "rgba(255,255,255,0.25)"
                } else {
                    "rgba(90,90,90,0.6)"
                };
                svg.polygon(&ring_pts(&frame, ring), fill, "#1a5e1a", 2.0);
            }
        }
    }
    // No-spray areas.
    for p in &c.regions.no_spray {
        let pts: Vec<[f64; 2]> = p.exterior().coords().map(|q| [q.x, q.y]).collect();
        svg.polygon(
            &ring_pts(&frame, &pts),
            "rgba(255,160,0,0.35)",
            "#c06000",
            1.5,
        );
    }
    // Footprint.
    let width = cov.map(|c| c.spec.swath).unwrap_or(1.0);
    let (fp, _) = footprint(r, width);
    for p in &fp {
        let mut d = String::new();
        for ring in std::iter::once(p.exterior()).chain(p.interiors()) {
            for (k, c) in ring.coords().enumerate() {
                let (px, py) = frame.map(c.x, c.y);
                d.push_str(&format!(
                    "{}{px:.1},{py:.1} ",
                    if k == 0 { "M" } else { "L" }
                ));
            }
            d.push('Z');
        }
        svg.raw(&format!(
            r##"<path d="{d}" fill="rgba(30,120,220,0.35)" fill-rule="evenodd" stroke="none"/>"##
        ));
    }
    // The path by kind.
    let kinds = cov.map(|c| c.kinds.clone()).unwrap_or_default();
    for i in 0..r.path.len().saturating_sub(1) {
        let (a, b) = (&r.path[i], &r.path[i + 1]);
        let (pa, pb) = (frame.map(a.x, a.y), frame.map(b.x, b.y));
        let (col, wd, extra) = match kinds.get(i) {
            Some(Kind::Swath) => ("#08306b", 1.6, ""),
            Some(Kind::Headland) => ("#6a3d9a", 1.6, ""),
            Some(Kind::Turn) => ("#444444", 1.0, r#" stroke-dasharray="3,2""#),
            Some(Kind::Link) => ("#ff7f00", 1.4, r#" stroke-dasharray="5,3""#),
            _ => ("#d7191c", 2.4, ""),
        };
        svg.raw(&format!(
            r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{col}" stroke-width="{wd}"{extra}/>"#,
            pa.0, pa.1, pb.0, pb.1
        ));
    }
    if let Some(p) = r.path.first() {
        let s = frame.map(p.x, p.y);
        svg.circle(s, 7.0, "#1a9641", "black", r#"stroke-width="1.5""#);
        svg.text((s.0 + 10.0, s.1 - 8.0), 13.0, "start", "launch");
    }
    svg.raw("</g>");
    topview::axes(&mut svg, &frame, sc.unit);
    // Legend.
    let lx = LEFT + w + 20.0;
    let mut ly = TOP + 10.0;
    for (col, label) in [
        ("#1a5e1a", "field boundary"),
        ("#5a5a5a", "hole (obstacle)"),
        ("#1e78dc", "sprayed footprint"),
        ("#08306b", "swath (spray on)"),
        ("#6a3d9a", "headland ring (spray on)"),
        ("#444444", "turn (spray off)"),
        ("#ff7f00", "link in the field"),
        ("#d7191c", "transit (EMSDBO)"),
        ("#b00000", "zone"),
    ] {
        svg.line((lx, ly), (lx + 24.0, ly), col, 3.0);
        svg.text((lx + 30.0, ly + 4.0), 12.0, "start", label);
        ly += 20.0;
    }
    if let Some(cv) = cov {
        let f = &cv.figures;
        ly += 10.0;
        for line in [
            format!("sprayable {:.0} m^2", f.sprayable_m2),
            format!("covered {:.2} %", f.covered_share * 100.0),
            format!("overlap {:.2} %", f.overlap_share * 100.0),
            format!("outside {:.2} %", f.outside_share * 100.0),
            format!("turns {}", f.turns),
            format!("sprayed {:.0} m", f.sprayed_length_m),
            format!("total {:.0} m", f.total_length_m),
            format!("time {:.1} min", f.time_s / 60.0),
            format!("height dev. {:.2} m", f.height_deviation_m),
        ] {
            svg.text((lx, ly), 12.0, "start", &line);
            ly += 17.0;
        }
    }
    Ok(svg.finish())
}

/// The profile of the longest swath of `r`: ground, the spray height's
/// tolerance band and the flown altitude.
pub fn profile(sc: &OwnedScenario, r: &PlanRecord) -> Result<String> {
    let core = sc.scenario()?;
    let t = core.terrain();
    let cov = r.coverage.as_ref();
    let (h, tol) = cov
        .map(|c| (c.spec.height, c.spec.tolerance))
        .unwrap_or((3.0, 0.5));
    let kinds = cov.map(|c| c.kinds.clone()).unwrap_or_default();
    // Runs of consecutive swath legs; the longest.
    let mut best = (0usize, 0usize, 0.0f64);
    let mut i = 0;
    while i + 1 < r.path.len() {
        if kinds.get(i) == Some(&Kind::Swath) {
            let s = i;
            let mut len = 0.0;
            while i + 1 < r.path.len() && kinds.get(i) == Some(&Kind::Swath) {
                len += (r.path[i + 1].x - r.path[i].x).hypot(r.path[i + 1].y - r.path[i].y);
                i += 1;
            }
            if len > best.2 {
                best = (s, i, len);
            }
        } else {
            i += 1;
        }
    }
    let (s0, s1, total) = best;
    let mut smp = Vec::new();
    let mut d0 = 0.0;
    for k in s0..s1 {
        let (a, b) = (&r.path[k], &r.path[k + 1]);
        let len = (b.x - a.x).hypot(b.y - a.y);
        let n = ((len / 0.25).ceil() as usize).clamp(1, 20_000);
        for j in 0..=n {
            let f = j as f64 / n as f64;
            let g = t
                .bilinear::<f64>(a.x + (b.x - a.x) * f, a.y + (b.y - a.y) * f)
                .unwrap_or(f64::NAN);
            smp.push((d0 + len * f, g, a.z_abs + (b.z_abs - a.z_abs) * f));
        }
        d0 += len;
    }
    let (pw, ph, pl, pt) = (860.0, 340.0, 80.0, 50.0);
    let zlo = smp.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let zhi = smp
        .iter()
        .map(|p| p.2.max(p.1 + h + tol))
        .fold(f64::NEG_INFINITY, f64::max);
    let pad = 0.08 * (zhi - zlo).max(1.0);
    let (y0, y1) = (zlo - pad, zhi + pad);
    let px = |d: f64| pl + d / total.max(1e-9) * pw;
    let py = |z: f64| pt + (1.0 - (z - y0) / (y1 - y0).max(1e-9)) * ph;
    let mut svg = Svg::new(pw + pl + 40.0, ph + pt + 80.0);
    svg.text(
        (pl, 28.0),
        15.0,
        "start",
        &format!("Swath profile: {} / longest swath, {:.0} m", sc.name, total),
    );
    let mut band: Vec<(f64, f64)> = smp.iter().map(|p| (px(p.0), py(p.1 + h + tol))).collect();
    band.extend(smp.iter().rev().map(|p| (px(p.0), py(p.1 + h - tol))));
    svg.polygon(&band, "rgba(43,131,186,0.25)", "none", 0.0);
    let mut ground: Vec<(f64, f64)> = smp.iter().map(|p| (px(p.0), py(p.1))).collect();
    ground.push((px(total), py(y0)));
    ground.push((px(0.0), py(y0)));
    svg.polygon(&ground, "#b8a07a", "#6b5535", 1.0);
    let fl: Vec<(f64, f64)> = smp.iter().map(|p| (px(p.0), py(p.2))).collect();
    svg.polyline(&fl, "#d7191c", 2.0, "");
    let mut d = 0.0;
    for k in s0..=s1.min(r.path.len().saturating_sub(1)) {
        if k > s0 {
            d += (r.path[k].x - r.path[k - 1].x).hypot(r.path[k].y - r.path[k - 1].y);
        }
        svg.circle((px(d), py(r.path[k].z_abs)), 3.0, "white", "black", "");
    }
    boxed_axes(&mut svg, (pl, pt, pw, ph), ((0.0, total), (y0, y1)), px, py);
    svg.text(
        (pl + pw / 2.0, pt + ph + 38.0),
        12.0,
        "middle",
        "distance along the swath (m)",
    );
    svg.text(
        (pl, pt + ph + 60.0),
        11.0,
        "start",
        &format!("red: flown altitude (vertices as dots); brown: terrain; blue band: {h} m +- {tol} m above ground; m AMSL"),
    );
    Ok(svg.finish())
}
