//! An SVG heat map of a two-dimensional workspace map (a slice, or tilts by azimuth): one
//! value per grid cell on a colour ramp, unreachable cells grey, the reference marked. A small
//! self-contained renderer (the string is built here; nothing is written anywhere).

use std::fmt::Write;

use super::workspace::{Grid, GridPoint, WorkspaceMap};

/// Which measure a heat map shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HeatValue {
    /// Least stroke margin (m).
    #[default]
    StrokeMargin,
    /// Largest joint deflection (rad).
    JointAngle,
    /// T1 condition number.
    T1Condition,
    /// Static force ratio max |tau| / F.
    ForceRatio,
}

impl HeatValue {
    /// The wire name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::StrokeMargin => "stroke_margin",
            Self::JointAngle => "joint_angle",
            Self::T1Condition => "t1_condition",
            Self::ForceRatio => "force_ratio",
        }
    }

    fn title(self) -> &'static str {
        match self {
            Self::StrokeMargin => "least stroke margin (m)",
            Self::JointAngle => "largest joint deflection (rad)",
            Self::T1Condition => "T1 condition number",
            Self::ForceRatio => "static force ratio max|tau|/F",
        }
    }

    fn of(self, p: &GridPoint) -> Option<f64> {
        match self {
            Self::StrokeMargin => p.stroke_margin,
            Self::JointAngle => p.joint_angle,
            Self::T1Condition => p.t1_condition,
            Self::ForceRatio => p.force_ratio,
        }
    }
}

/// Colour levels of the ramp (neighbouring cells of one level are drawn as one rectangle).
const LEVELS: usize = 16;
/// A viridis-like ramp: dark blue, blue, teal, green, yellow.
const RAMP: [[f64; 3]; 5] =
    [[68.0, 1.0, 84.0], [59.0, 82.0, 139.0], [33.0, 145.0, 140.0], [94.0, 201.0, 98.0], [253.0, 231.0, 37.0]];
const UNREACHABLE: &str = "#c8c8c8";

fn colour(t: f64) -> String {
    let x = t.clamp(0.0, 1.0) * (RAMP.len() - 1) as f64;
    let k = (x.floor() as usize).min(RAMP.len() - 2);
    let f = x - k as f64;
    let c: [u8; 3] = std::array::from_fn(|i| (RAMP[k][i] + f * (RAMP[k + 1][i] - RAMP[k][i])).round() as u8);
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// The SVG of `map` coloured by `value`, or `None` when the map is not two-dimensional (a box,
/// or a single row). Reachable cells take the ramp from the smallest to the largest value among
/// them; unreachable cells are grey; `reference` ([x, y] of a slice, [tilt, azimuth] of a tilt
/// map) is marked with a cross when given.
pub fn heatmap_svg(map: &WorkspaceMap, value: HeatValue, reference: Option<[f64; 2]>) -> Option<String> {
    let [n0, n1, n2] = map.grid.dims();
    if n2 != 1 || n0 < 2 || n1 < 2 {
        return None;
    }
    let (a0, a1, labels) = match map.grid {
        Grid::Positions { x, y, .. } => (x, y, ["x (m)", "y (m)"]),
        Grid::Tilts { tilt, azimuth, .. } => (tilt, azimuth, ["tilt (rad)", "azimuth (rad)"]),
    };
    let vals: Vec<f64> = map.points.iter().filter(|p| p.reachable).filter_map(|p| value.of(p)).collect();
    let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = if hi > lo { hi - lo } else { 1.0 };
    // Plot area: cells of equal size in both directions for a slice (true aspect).
    let (w0, w1) = (n0 as f64 * a0.step, n1 as f64 * a1.step);
    let (max_w, max_h) = (560.0, 560.0);
    let scale =
        if matches!(map.grid, Grid::Positions { .. }) { (max_w / w0).min(max_h / w1) } else { f64::NAN };
    let (cw, ch) = if scale.is_finite() {
        (a0.step * scale, a1.step * scale)
    } else {
        (max_w / n0 as f64, max_h / n1 as f64)
    };
    let (pw, ph) = (cw * n0 as f64, ch * n1 as f64);
    let (left, top) = (70.0, 40.0);
    // Room on the right for the legend: its swatch, its values and "unreachable".
    let (width, height) = (left + pw + LEGEND_WIDTH, top + ph + 60.0);
    // Cell edges, rounded once: neighbouring cells share the very same edge (no seam where
    // two independently rounded edges leave a hair between them).
    let xe: Vec<f64> = (0..=n0).map(|i| round2(left + i as f64 * cw)).collect();
    let ye: Vec<f64> = (0..=n1).map(|j| round2(top + ph - j as f64 * ch)).collect();
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.1} {height:.1}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="20" text-anchor="middle" font-size="14">{}, {} of {} points reachable</text>"#,
        left + pw / 2.0,
        value.title(),
        map.summary.reachable,
        map.summary.points
    );
    // Cells, row by row (the second direction upwards), runs of one colour merged.
    let _ = writeln!(s, r#"<g shape-rendering="crispEdges">"#);
    for j in 0..n1 {
        let (y, row_h) = (ye[j + 1], ye[j] - ye[j + 1]);
        let mut i = 0;
        while i < n0 {
            let key = |i: usize| {
                let p = &map.points[i + n0 * j];
                match value.of(p) {
                    Some(v) if p.reachable => {
                        Some((((v - lo) / span) * (LEVELS - 1) as f64).round() as usize)
                    }
                    _ => None,
                }
            };
            let k = key(i);
            let mut e = i + 1;
            while e < n0 && key(e) == k {
                e += 1;
            }
            let fill = match k {
                Some(level) => colour(level as f64 / (LEVELS - 1) as f64),
                None => UNREACHABLE.to_string(),
            };
            let _ = writeln!(
                s,
                r#"<rect class="hx-cell" x="{:.2}" y="{y:.2}" width="{:.2}" height="{row_h:.2}" fill="{fill}"/>"#,
                xe[i],
                xe[e] - xe[i]
            );
            i = e;
        }
    }
    let _ = writeln!(s, "</g>");
    let _ = writeln!(
        s,
        r#"<rect x="{left}" y="{top}" width="{pw:.2}" height="{ph:.2}" fill="none" stroke="black"/>"#
    );
    // Axis ticks: each cell is centred on its grid value, so the axes run from half a step
    // before the first value to half a step after the last; ticks at 1, 2 or 5 times a power
    // of ten inside that range.
    let (x0, x1) = (a0.min - a0.step / 2.0, a0.last() + a0.step / 2.0);
    for v in nice_ticks(x0, x1) {
        let x = left + (v - x0) / (x1 - x0) * pw;
        let _ = writeln!(
            s,
            r#"<path class="hx-tick" d="M{x:.2} {:.2}v5" stroke="black"/><text class="hx-tick-x" data-value="{v}" x="{x:.2}" y="{:.1}" text-anchor="middle">{}</text>"#,
            top + ph,
            top + ph + 17.0,
            tick_label(v)
        );
    }
    let (y0, y1) = (a1.min - a1.step / 2.0, a1.last() + a1.step / 2.0);
    for v in nice_ticks(y0, y1) {
        let y = top + ph - (v - y0) / (y1 - y0) * ph;
        let _ = writeln!(
            s,
            r#"<path class="hx-tick" d="M{left:.2} {y:.2}h-5" stroke="black"/><text class="hx-tick-y" data-value="{v}" x="{:.1}" y="{:.2}" text-anchor="end">{}</text>"#,
            left - 7.0,
            y + 4.0,
            tick_label(v)
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
        left + pw / 2.0,
        top + ph + 36.0,
        labels[0]
    );
    let _ = writeln!(
        s,
        r#"<text x="16" y="{:.1}" text-anchor="middle" transform="rotate(-90 16 {:.1})">{}</text>"#,
        top + ph / 2.0,
        top + ph / 2.0,
        labels[1]
    );
    // The reference.
    if let Some([r0, r1]) = reference {
        let x = left + (r0 - a0.min + a0.step / 2.0) / a0.step * cw;
        let y = top + ph - (r1 - a1.min + a1.step / 2.0) / a1.step * ch;
        if (left..=left + pw).contains(&x) && (top..=top + ph).contains(&y) {
            let _ = writeln!(
                s,
                r#"<path d="M{:.1} {y:.1}h12M{x:.1} {:.1}v12" stroke="red" stroke-width="2"/>"#,
                x - 6.0,
                y - 6.0
            );
        }
    }
    // Legend: the ramp from lo (bottom) to hi (top), and the unreachable grey.
    let lx = left + pw + 20.0;
    let steps = 32;
    for k in 0..steps {
        let t = k as f64 / (steps - 1) as f64;
        let y = top + ph - (k + 1) as f64 * ph / steps as f64;
        let _ = writeln!(
            s,
            r#"<rect x="{lx:.1}" y="{y:.2}" width="16" height="{:.2}" fill="{}"/>"#,
            ph / steps as f64 + 0.5,
            colour(t)
        );
    }
    if vals.is_empty() {
        let _ = writeln!(s, r#"<text x="{:.1}" y="{:.1}">no reachable point</text>"#, lx, top + ph / 2.0);
    } else {
        let _ = writeln!(s, r#"<text x="{:.1}" y="{:.1}">{hi:.4}</text>"#, lx + 20.0, top + 10.0);
        let _ = writeln!(s, r#"<text x="{:.1}" y="{:.1}">{lo:.4}</text>"#, lx + 20.0, top + ph);
    }
    let _ = writeln!(
        s,
        r#"<rect x="{lx:.1}" y="{:.1}" width="16" height="12" fill="{UNREACHABLE}"/><text x="{:.1}" y="{:.1}">unreachable</text>"#,
        top + ph + 24.0,
        lx + 20.0,
        top + ph + 34.0
    );
    s.push_str("</svg>\n");
    Some(s)
}

/// Width (px) right of the plot area: the legend's swatch (16), its values and the
/// "unreachable" label (about 7 px per character at 12 px) with a margin.
const LEGEND_WIDTH: f64 = 160.0;

fn round2(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

/// Tick values in [a, b]: multiples of 1, 2 or 5 times a power of ten, 3 to 10 of them.
fn nice_ticks(a: f64, b: f64) -> Vec<f64> {
    let span = b - a;
    if !(span > 0.0 && span.is_finite()) {
        return Vec::new();
    }
    let p10 = 10f64.powf((span / 5.0).log10().floor());
    let step =
        [1.0, 2.0, 5.0, 10.0].iter().map(|k| k * p10).find(|&st| span / st <= 8.0).unwrap_or(10.0 * p10);
    let first = (a / step).ceil() as i64;
    let last = (b / step).floor() as i64;
    // Values as k * step, snapped to the step's decimals (no 0.30000000000000004).
    let decimals = (-step.log10().floor()).max(0.0) as i32;
    let snap = |v: f64| {
        let m = 10f64.powi(decimals);
        let r = (v * m).round() / m;
        if r == 0.0 { 0.0 } else { r }
    };
    (first..=last).map(|k| snap(k as f64 * step)).collect()
}

/// A tick's label: the shortest decimal that the value prints as.
fn tick_label(v: f64) -> String {
    format!("{v}")
}
