//! The picture of a job's sorties: the field, the zones and every sortie's
//! path over the hillshade, a colour per sortie (each aircraft its own run
//! of hues, its transits dashed), the pads and the resume points.

use crate::error::Result;

use super::hex;
use super::svg::Svg;
use crate::record::job::JobRecord;
use crate::scenario::OwnedScenario;

const LEFT: f64 = 70.0;
const TOP: f64 = 50.0;

/// Hue of sortie `s` (from 0) of `n` of aircraft `a` (from 0).
fn colour(a: usize, s: usize, n: usize) -> String {
    let bases: [[u8; 3]; 4] = [[8, 48, 107], [165, 15, 21], [0, 109, 44], [84, 39, 143]];
    let b = bases[a % bases.len()];
    // Light to dark through the aircraft's runs.
    let t = if n > 1 {
        s as f64 / (n - 1) as f64
    } else {
        0.0
    };
    let mix = |c: u8| (f64::from(c) + (1.0 - t) * 0.55 * (255.0 - f64::from(c))) as u8;
    hex([mix(b[0]), mix(b[1]), mix(b[2])])
}

/// The top view of `job` on `sc`'s terrain.
pub fn top(sc: &OwnedScenario, job: &JobRecord) -> Result<String> {
    let (frame, (w, h)) = super::coverage::frame_round(
        sc,
        job.sorties
            .iter()
            .flat_map(|s| s.record.path.iter().map(|p| (p.x, p.y))),
    );
    let mut svg = Svg::new(LEFT + w + 260.0, TOP + h + 70.0);
    let f = &job.figures;
    svg.text(
        (LEFT, 28.0),
        16.0,
        "start",
        &format!(
            "Scarab job: {} / {} sorties, {} aircraft / {:.1} L / makespan {:.1} min",
            sc.name,
            f.sorties,
            job.fleet.count,
            f.litres,
            f.makespan_s / 60.0
        ),
    );
    super::coverage::map_layers(&mut svg, sc, &frame, (w, h))?;
    if let Some(cv) = job.sorties.first().and_then(|s| s.record.coverage.as_ref()) {
        for poly in &cv.field {
            for (i, ring) in poly.iter().enumerate() {
                let pts: Vec<(f64, f64)> = ring.iter().map(|p| frame.map(p[0], p[1])).collect();
                let fill = if i == 0 {
                    "rgba(255,255,255,0.25)"
                } else {
                    "rgba(90,90,90,0.6)"
                };
                svg.polygon(&pts, fill, "#1a5e1a", 2.0);
            }
        }
    }
    for s in &job.sorties {
        let n = job.per_aircraft.get(s.aircraft - 1).map_or(1, |p| p.0);
        let col = colour(s.aircraft - 1, s.index - 1, n);
        let r = &s.record;
        for i in 0..r.path.len().saturating_sub(1) {
            let (a, b) = (&r.path[i], &r.path[i + 1]);
            let spray = r.spray.get(i).copied().unwrap_or(false);
            let extra = if spray {
                ""
            } else {
                r#"stroke-dasharray="5,4""#
            };
            svg.polyline(
                &[frame.map(a.x, a.y), frame.map(b.x, b.y)],
                &col,
                if spray { 1.8 } else { 1.0 },
                extra,
            );
        }
        if s.resumes {
            svg.circle(
                frame.map(s.work_from[0], s.work_from[1]),
                3.5,
                "#ffffff",
                &col,
                r#"stroke-width="2""#,
            );
        }
        let pad = frame.map(s.pad[0], s.pad[1]);
        svg.circle(pad, 5.0, "#ffd700", "#000000", r#"stroke-width="1""#);
    }
    svg.raw("</g>");
    // Legend: per aircraft, its sorties' litres and times.
    let lx = LEFT + w + 16.0;
    let mut ly = TOP + 10.0;
    for (a, (n, l, e, busy)) in job.per_aircraft.iter().enumerate() {
        svg.text(
            (lx, ly),
            13.0,
            "start",
            &format!("aircraft {}: {n} sorties", a + 1),
        );
        ly += 16.0;
        svg.text(
            (lx, ly),
            11.0,
            "start",
            &format!("{l:.1} L, {e:.0} Wh, {:.1} min", busy / 60.0),
        );
        ly += 18.0;
        for s in job.sorties.iter().filter(|s| s.aircraft == a + 1).take(12) {
            let col = colour(a, s.index - 1, *n);
            svg.line((lx, ly - 4.0), (lx + 22.0, ly - 4.0), &col, 3.0);
            svg.text(
                (lx + 28.0, ly),
                11.0,
                "start",
                &format!(
                    "s{} {:.1} L {:.0} Wh +{:.1} min",
                    s.index,
                    s.litres,
                    s.energy_wh,
                    s.start_s / 60.0
                ),
            );
            ly += 15.0;
        }
        ly += 10.0;
    }
    svg.text(
        (lx, ly),
        11.0,
        "start",
        "dashed: spray off; white ring: resumes mid-swath",
    );
    Ok(svg.finish())
}
