//! Pictures a person reads instead of numbers: SVG written by hand (no plotting
//! dependency), terrain embedded as a PNG raster.
//!
//! [`Frame`] maps world coordinates to the page with north up; [`raster`]
//! shades terrain; [`topview`] draws a plan over it.

pub mod coverage;
pub mod curves;
pub mod paths;
pub mod profile;
pub mod raster;
pub mod sorties;
pub mod svg;
pub mod topview;

/// Maps world `(x, y)` inside an extent to page pixels, north up.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    /// World extent `(x0, x1, y0, y1)`.
    pub extent: (f64, f64, f64, f64),
    /// Page rectangle `(left, top, width, height)`.
    pub rect: (f64, f64, f64, f64),
    /// `true` when world y grows northward (so larger y is higher on the page).
    pub y_north: bool,
}

impl Frame {
    /// Page position of world `(x, y)`.
    pub fn map(&self, x: f64, y: f64) -> (f64, f64) {
        let (x0, x1, y0, y1) = self.extent;
        let (l, t, w, h) = self.rect;
        let px = l + (x - x0) / (x1 - x0) * w;
        let fy = (y - y0) / (y1 - y0);
        let py = if self.y_north {
            t + (1.0 - fy) * h
        } else {
            t + fy * h
        };
        (px, py)
    }

    /// Page pixels per world unit along x.
    pub fn scale(&self) -> f64 {
        self.rect.2 / (self.extent.1 - self.extent.0)
    }
}

/// A colour ramp through `stops` (position 0..1, RGB).
pub fn ramp(stops: &[(f64, [u8; 3])], t: f64) -> [u8; 3] {
    let t = t.clamp(0.0, 1.0);
    for w in stops.windows(2) {
        let ((a, ca), (b, cb)) = (w[0], w[1]);
        if t <= b {
            let f = if b > a { (t - a) / (b - a) } else { 0.0 };
            return [0, 1, 2]
                .map(|k| (ca[k] as f64 + (cb[k] as f64 - ca[k] as f64) * f).round() as u8);
        }
    }
    stops.last().map(|s| s.1).unwrap_or([0, 0, 0])
}

/// Hypsometric tint: low green, mid ochre, high brown-grey.
pub const TERRAIN_RAMP: [(f64, [u8; 3]); 5] = [
    (0.0, [70, 130, 80]),
    (0.3, [140, 170, 90]),
    (0.6, [205, 185, 120]),
    (0.85, [160, 120, 80]),
    (1.0, [235, 230, 225]),
];

/// Colours for heights above ground along a path: low red, in-band blue, high purple.
pub const AGL_RAMP: [(f64, [u8; 3]); 4] = [
    (0.0, [215, 25, 28]),
    (0.35, [253, 174, 97]),
    (0.65, [43, 131, 186]),
    (1.0, [94, 60, 153]),
];

/// Distinct colours for algorithms in one picture.
pub const PALETTE: [&str; 10] = [
    "#e41a1c", "#377eb8", "#4daf4a", "#984ea3", "#ff7f00", "#a65628", "#f781bf", "#17becf",
    "#666666", "#bcbd22",
];

/// `#rrggbb`.
pub fn hex(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// "Nice" tick positions covering `[lo, hi]` with about `n` steps.
pub fn ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = (hi - lo).abs().max(1e-12);
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut v = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while v <= hi + step * 1e-9 {
        out.push(if v.abs() < step * 1e-9 { 0.0 } else { v });
        v += step;
    }
    out
}

/// A plot's frame with ticks and labels: `rect` is `(left, top, width,
/// height)`, `px`/`py` map data to the page, `xs`/`ys` the data ranges.
pub fn boxed_axes(
    svg: &mut svg::Svg,
    rect: (f64, f64, f64, f64),
    (xs, ys): ((f64, f64), (f64, f64)),
    px: impl Fn(f64) -> f64,
    py: impl Fn(f64) -> f64,
) {
    let (l, t, w, h) = rect;
    svg.raw(&format!(
        r#"<rect x="{l}" y="{t}" width="{w}" height="{h}" fill="none" stroke="black"/>"#
    ));
    for v in ticks(xs.0, xs.1, 8) {
        svg.line((px(v), t + h), (px(v), t + h + 5.0), "black", 1.0);
        svg.text((px(v), t + h + 18.0), 11.0, "middle", &format!("{v}"));
    }
    for v in ticks(ys.0, ys.1, 6) {
        svg.line((l - 5.0, py(v)), (l, py(v)), "black", 1.0);
        svg.text((l - 8.0, py(v) + 4.0), 11.0, "end", &format!("{v}"));
    }
}
