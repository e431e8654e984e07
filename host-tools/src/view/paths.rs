//! Several plans on one scenario: the top view (paths in distinct colours over
//! the shaded terrain) and a 3D perspective (terrain wireframe, threat
//! cylinders, the paths at their true altitudes), as the paper's Fig. 3.

use crate::error::Result;
use scarab_core::threat::Threat;

use super::svg::Svg;
use super::{PALETTE, TERRAIN_RAMP, hex, ramp};
use crate::record::PlanRecord;
use crate::scenario::OwnedScenario;
use crate::view::topview;

/// Top view of `plans` (label, plan) over the scenario.
pub fn top(sc: &OwnedScenario, plans: &[(String, PlanRecord)]) -> Result<String> {
    let (mut svg, frame) =
        topview::canvas(sc, &format!("Best path of each algorithm on {}", sc.name))?;
    for (i, (label, p)) in plans.iter().enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        let pts: Vec<(f64, f64)> = p.path.iter().map(|q| frame.map(q.x, q.y)).collect();
        svg.polyline(&pts, colour, 2.5, r#"stroke-opacity="0.9""#);
        let lx = frame.rect.0 + frame.rect.2 + 20.0;
        let ly = frame.rect.1 + 14.0 + 20.0 * i as f64;
        svg.line((lx, ly), (lx + 30.0, ly), colour, 3.0);
        let tag = if p.feasible {
            format!("{label} {:.2}", p.cost)
        } else {
            format!("{label} infeasible")
        };
        svg.text((lx + 36.0, ly + 4.0), 11.0, "start", &tag);
    }
    Ok(svg.finish())
}

/// A perspective view from the south-west, heights exaggerated so relief shows.
pub struct View {
    centre: (f64, f64, f64),
    scale: f64,
    exaggeration: f64,
    az: f64,
    el: f64,
    origin: (f64, f64),
}

impl View {
    fn project(&self, x: f64, y: f64, z: f64) -> (f64, f64) {
        let (dx, dy, dz) = (
            x - self.centre.0,
            y - self.centre.1,
            (z - self.centre.2) * self.exaggeration,
        );
        let (s, c) = self.az.sin_cos();
        let u = dx * c - dy * s;
        let depth = dx * s + dy * c;
        let v = dz * self.el.cos() + depth * self.el.sin();
        (
            self.origin.0 + u * self.scale,
            self.origin.1 - v * self.scale,
        )
    }
}

/// 3D perspective of `plans` over the scenario's terrain.
pub fn perspective(sc: &OwnedScenario, plans: &[(String, PlanRecord)]) -> Result<String> {
    let core = sc.scenario()?;
    let t = core.terrain();
    let s = t.spec();
    let (x0, x1, y0, y1) = (s.x0 as f64, t.x_max() as f64, s.y0 as f64, t.y_max() as f64);
    let span = (x1 - x0).max(y1 - y0);
    let (zlo, zhi) = (sc.quant.min as f64, sc.quant.max as f64);
    // The drawn volume: terrain up to the top of the flight band or the highest
    // path, whichever is higher; zones are cut there.
    let path_top = plans
        .iter()
        .flat_map(|(_, p)| p.path.iter().map(|q| q.z_abs))
        .fold(f64::NEG_INFINITY, f64::max);
    let ztop = (zhi + sc.params.limits.z_max as f64)
        .min(path_top.max(zhi) * 1.1 + 1.0)
        .max(path_top)
        .max(zhi + 1.0);
    // Relief and flight band drawn as at most 40 % of the horizontal span.
    let exaggeration = (0.4 * span / (ztop - zlo).max(1.0)).clamp(0.5, 10.0);
    let ysign = if sc.y_north() { 1.0 } else { -1.0 };
    let mut view = View {
        centre: ((x0 + x1) / 2.0, (y0 + y1) / 2.0, zlo),
        scale: 1.0,
        exaggeration,
        az: -std::f64::consts::FRAC_PI_4 * ysign,
        el: 0.55,
        origin: (0.0, 0.0),
    };
    // Fit the box's projection into the page.
    let corners: Vec<(f64, f64)> = [x0, x1]
        .iter()
        .flat_map(|&x| {
            [y0, y1]
                .into_iter()
                .flat_map(move |y| [zlo, ztop].into_iter().map(move |z| (x, y, z)))
        })
        .map(|(x, y, z)| view.project(x, y, z))
        .collect();
    let (ulo, uhi) = corners
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let (vlo, vhi) = corners
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    view.scale = (700.0 / (uhi - ulo)).min(640.0 / (vhi - vlo));
    view.origin = (40.0 - ulo * view.scale, 80.0 - vlo * view.scale);
    let mut svg = Svg::new(960.0, 760.0);
    svg.text(
        (30.0, 30.0),
        16.0,
        "start",
        &format!("3D view of {} (heights x{exaggeration:.1})", sc.name),
    );
    let n = 48usize;
    let at = |i: usize, j: usize| {
        let x = x0 + (x1 - x0) * i as f64 / n as f64;
        let y = y0 + (y1 - y0) * j as f64 / n as f64;
        (x, y, t.bilinear::<f64>(x.min(x1), y.min(y1)).unwrap_or(zlo))
    };
    let yy = |v: f64| if sc.y_north() { v } else { y0 + y1 - v };
    // Wireframe, far lines first: rows along x, then columns along y, each
    // segment tinted by its mean height.
    let mut edge = |a: (f64, f64, f64), b: (f64, f64, f64)| {
        let c = hex(ramp(
            &TERRAIN_RAMP,
            ((a.2 + b.2) / 2.0 - zlo) / (zhi - zlo).max(1e-9),
        ));
        svg.line(
            view.project(a.0, yy(a.1), a.2),
            view.project(b.0, yy(b.1), b.2),
            &c,
            0.8,
        );
    };
    for j in (0..=n).rev() {
        for i in 0..n {
            edge(at(i, j), at(i + 1, j));
        }
    }
    for i in 0..=n {
        for j in 0..n {
            edge(at(i, j), at(i, j + 1));
        }
    }
    let top_of = |th: &Threat| ((th.z + th.half_height) as f64).min(ztop);
    for th in core.threats() {
        let ground = t.bilinear::<f64>(th.x as f64, th.y as f64).unwrap_or(zlo);
        let (bot, top) = (ground, top_of(th).max(ground + 1.0));
        let ring = |z: f64| -> Vec<(f64, f64)> {
            (0..=36)
                .map(|k| {
                    let a = k as f64 / 36.0 * std::f64::consts::TAU;
                    let (x, y) = (
                        th.x as f64 + th.radius as f64 * a.cos(),
                        th.y as f64 + th.radius as f64 * a.sin(),
                    );
                    view.project(x, yy(y), z)
                })
                .collect()
        };
        let (rb, rt) = (ring(bot), ring(top));
        for k in (0..36).step_by(6) {
            svg.line(rb[k], rt[k], "rgba(200,0,0,0.45)", 1.0);
        }
        svg.polyline(&rb, "rgba(200,0,0,0.6)", 1.0, "");
        svg.polygon(&rt, "rgba(220,30,30,0.12)", "rgba(200,0,0,0.8)", 1.2);
    }
    for (i, (label, p)) in plans.iter().enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        let pts: Vec<(f64, f64)> = p
            .path
            .iter()
            .map(|q| view.project(q.x, yy(q.y), q.z_abs))
            .collect();
        // Drop lines from each waypoint to the ground show the height.
        for q in &p.path {
            svg.line(
                view.project(q.x, yy(q.y), q.z_abs),
                view.project(q.x, yy(q.y), q.ground),
                colour,
                0.6,
            );
        }
        svg.polyline(&pts, colour, 2.5, "");
        svg.line(
            (760.0, 60.0 + 20.0 * i as f64),
            (790.0, 60.0 + 20.0 * i as f64),
            colour,
            3.0,
        );
        svg.text((796.0, 64.0 + 20.0 * i as f64), 12.0, "start", label);
    }
    let st = &sc.params.start;
    let g0 = t.bilinear::<f64>(st.x as f64, st.y as f64).unwrap_or(zlo);
    svg.circle(
        view.project(st.x as f64, yy(st.y as f64), g0 + st.z_agl as f64),
        6.0,
        "#1a9641",
        "black",
        "",
    );
    let go = &sc.params.goal;
    let g1 = t.bilinear::<f64>(go.x as f64, go.y as f64).unwrap_or(zlo);
    svg.circle(
        view.project(go.x as f64, yy(go.y as f64), g1 + go.z_agl as f64),
        6.0,
        "#d7191c",
        "black",
        "",
    );
    Ok(svg.finish())
}
