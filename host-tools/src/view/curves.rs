//! Convergence curves: best cost against evaluations, the median of the runs
//! as a line and the interquartile range as a band, one colour per algorithm.

use super::svg::Svg;
use super::{PALETTE, ticks};

const W: f64 = 820.0;
const H: f64 = 480.0;
const L: f64 = 90.0;
const T: f64 = 50.0;
const R: f64 = 170.0;
const B: f64 = 60.0;

/// Median and quartiles of the finite values, or `None` when fewer than half
/// the runs have one (no feasible point yet).
fn quartiles(v: &[f64]) -> Option<(f64, f64, f64)> {
    let mut f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if f.len() * 2 < v.len().max(1) {
        return None;
    }
    f.sort_by(|a, b| a.total_cmp(b));
    let q = |p: f64| {
        let idx = p * (f.len() - 1) as f64;
        let (lo, hi) = (idx.floor() as usize, idx.ceil() as usize);
        f[lo] + (f[hi] - f[lo]) * (idx - lo as f64)
    };
    Some((q(0.25), q(0.5), q(0.75)))
}

/// Draws the curves; `series` is `(label, runs x checkpoints)`.
pub fn draw(title: &str, marks: &[u64], series: &[(String, Vec<Vec<f64>>)]) -> String {
    let stats: Vec<Vec<Option<(f64, f64, f64)>>> = series
        .iter()
        .map(|(_, runs)| {
            (0..marks.len())
                .map(|k| {
                    quartiles(
                        &runs
                            .iter()
                            .map(|r| r.get(k).copied().unwrap_or(f64::NAN))
                            .collect::<Vec<_>>(),
                    )
                })
                .collect()
        })
        .collect();
    let vals: Vec<f64> = stats
        .iter()
        .flatten()
        .flatten()
        .flat_map(|(a, b, c)| [*a, *b, *c])
        .collect();
    let mut svg = Svg::new(W + L + R, H + T + B);
    svg.text((L, 28.0), 15.0, "start", title);
    if vals.is_empty() {
        svg.text(
            (L + W / 2.0, T + H / 2.0),
            14.0,
            "middle",
            "no feasible point in at least half of the runs",
        );
        return svg.finish();
    }
    let (lo, hi) = vals
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let log = lo > 0.0 && hi / lo > 100.0;
    let tr = |v: f64| if log { v.log10() } else { v };
    let (ylo, yhi) = if log {
        (lo.log10().floor(), hi.log10().ceil())
    } else {
        (
            lo - 0.05 * (hi - lo).max(1e-12),
            hi + 0.05 * (hi - lo).max(1e-12),
        )
    };
    let xmax = *marks.last().unwrap_or(&1) as f64;
    let px = |e: f64| L + e / xmax * W;
    let py = |v: f64| T + (1.0 - (tr(v) - ylo) / (yhi - ylo).max(1e-300)) * H;
    svg.raw(&format!(
        r#"<rect x="{L}" y="{T}" width="{W}" height="{H}" fill="none" stroke="black"/>"#
    ));
    for v in ticks(0.0, xmax, 8) {
        svg.line((px(v), T + H), (px(v), T + H + 5.0), "black", 1.0);
        svg.text((px(v), T + H + 18.0), 11.0, "middle", &format!("{v}"));
    }
    svg.text(
        (L + W / 2.0, T + H + 40.0),
        12.0,
        "middle",
        "cost evaluations",
    );
    let yt: Vec<f64> = if log {
        let step = ((yhi - ylo) / 8.0).ceil().max(1.0);
        let mut v = Vec::new();
        let mut e = ylo;
        while e <= yhi + 1e-9 {
            v.push(10f64.powf(e));
            e += step;
        }
        v
    } else {
        ticks(ylo, yhi, 8)
    };
    for v in yt {
        let y = py(v);
        svg.line((L, y), (L + W, y), "#e0e0e0", 1.0);
        svg.text(
            (L - 8.0, y + 4.0),
            11.0,
            "end",
            &if log {
                format!("1e{:.0}", v.log10())
            } else {
                format!("{v}")
            },
        );
    }
    svg.raw(&format!(
        r#"<text x="22" y="{:.1}" font-size="12" text-anchor="middle" font-family="sans-serif" transform="rotate(-90 22 {:.1})">best feasible cost{}</text>"#,
        T + H / 2.0,
        T + H / 2.0,
        if log { " (log scale)" } else { "" }
    ));
    for (si, st) in stats.iter().enumerate() {
        let colour = PALETTE[si % PALETTE.len()];
        let pts: Vec<(usize, (f64, f64, f64))> = st
            .iter()
            .enumerate()
            .filter_map(|(k, q)| q.map(|q| (k, q)))
            .collect();
        if pts.is_empty() {
            continue;
        }
        let mut band = String::new();
        for (k, (q1, _, _)) in &pts {
            band.push_str(&format!("{:.1},{:.1} ", px(marks[*k] as f64), py(*q1)));
        }
        for (k, (_, _, q3)) in pts.iter().rev() {
            band.push_str(&format!("{:.1},{:.1} ", px(marks[*k] as f64), py(*q3)));
        }
        svg.raw(&format!(
            r#"<polygon points="{}" fill="{colour}" fill-opacity="0.15" stroke="none"/>"#,
            band.trim_end()
        ));
        let line: Vec<(f64, f64)> = pts
            .iter()
            .map(|(k, (_, m, _))| (px(marks[*k] as f64), py(*m)))
            .collect();
        svg.polyline(&line, colour, 2.0, "");
        let ly = T + 14.0 + 20.0 * si as f64;
        svg.line((L + W + 15.0, ly), (L + W + 45.0, ly), colour, 3.0);
        svg.text((L + W + 52.0, ly + 4.0), 12.0, "start", &series[si].0);
    }
    svg.finish()
}
