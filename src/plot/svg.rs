//! The SVG writer: lays out a [`Figure`] (legend, stacked panels, caption) and writes it as
//! text. Presentation attributes only (no `<style>`, no `style=`), so that the figure renders
//! the same inline in a page under `Content-Security-Policy: default-src 'self'`.

use std::fmt::Write;

use super::decimate::decimate;
use super::ticks::{Ticks, nice_ticks};
use super::{Figure, Panel};
use crate::model::LEGS;

/// Okabe-Ito colours (black, orange, sky blue, bluish green, blue, vermillion; the yellow is
/// too light on white), one per leg.
pub const COLOURS: [&str; LEGS] = ["#000000", "#E69F00", "#56B4E9", "#009E73", "#0072B2", "#D55E00"];
/// One dash pattern per leg (empty: solid), so that a greyscale print still tells them apart.
pub const DASHES: [&str; LEGS] = ["", "7 3", "2 2", "8 3 2 3", "12 4", "3 3 1 3"];

const WIDTH: f64 = 800.0;
pub(super) const FONT: &str = "DejaVu Sans, Liberation Sans, Arial, sans-serif";
const FONT_SIZE: f64 = 12.0;
const HEADER: f64 = 48.0;
const AREA_HEIGHT: f64 = 140.0;
const RIGHT_MARGIN: f64 = 84.0;
const CAPTION_LINE: f64 = 16.0;
const CAPTION_MAX_LINES: usize = 40;
const BAND_COLOUR: &str = "#D55E00";
const MIN_BAND_WIDTH: f64 = 2.0;

/// A pixel coordinate rounded to 0.1 px ("12.3", "12", never "-0").
pub(super) fn px(x: f64) -> String {
    let s = format!("{x:.1}");
    let s = s.strip_suffix(".0").unwrap_or(&s).to_string();
    if s == "-0" { "0".into() } else { s }
}

/// Text and attribute escaping.
pub(super) fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
    out
}

/// The width of `s` at `size` px from DejaVu Sans advances (digits 0.636 em).
fn text_width(s: &str, size: f64) -> f64 {
    s.chars()
        .map(|c| match c {
            '0'..='9' => 0.636,
            '.' | ',' | ' ' => 0.3179,
            '-' => 0.361,
            '−' => 0.838,
            _ => 0.6,
        })
        .sum::<f64>()
        * size
}

/// The value range of a panel: its fixed range, else the data's, widened to each limit that
/// lies within one data span of it (a limit far from the data would squash the data into a
/// line: it is named at the edge instead); never empty.
fn value_range(p: &Panel) -> (f64, f64) {
    let fold = |it: &mut dyn Iterator<Item = f64>| {
        it.filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
    };
    let (mut lo, mut hi) = p.range.unwrap_or_else(|| {
        let (lo, hi) = fold(&mut p.series.iter().flatten().copied());
        if !(lo <= hi) {
            return fold(&mut p.limits.iter().map(|l| l.value));
        }
        let span = hi - lo;
        fold(
            &mut p
                .limits
                .iter()
                .map(|l| l.value)
                .filter(|&l| lo - span <= l && l <= hi + span)
                .chain([lo, hi]),
        )
    });
    if !(lo <= hi) {
        (lo, hi) = (-1.0, 1.0);
    }
    if hi - lo <= 1e-12 * lo.abs().max(hi.abs()) {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo, hi) = (lo - pad, hi + pad);
    }
    (lo, hi)
}

/// The time range of a figure: its samples' first and last time; never empty.
fn time_range(f: &Figure) -> (f64, f64) {
    let (lo, hi) = f
        .panels
        .iter()
        .flat_map(|p| p.t.iter().copied())
        .filter(|t| t.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), t| (lo.min(t), hi.max(t)));
    if !(lo <= hi) {
        (0.0, 1.0)
    } else if hi - lo <= 1e-12 * lo.abs().max(1.0) {
        (lo - 0.5, hi + 0.5)
    } else {
        (lo, hi)
    }
}

/// One panel's geometry: the plot area in the panel's own coordinates.
struct Area {
    x0: f64,
    x1: f64,
    /// Top (value v1).
    y1: f64,
    /// Bottom (value v0).
    y0: f64,
    t0: f64,
    t1: f64,
    v0: f64,
    v1: f64,
}

impl Area {
    fn x(&self, t: f64) -> f64 {
        self.x0 + (t - self.t0) / (self.t1 - self.t0) * (self.x1 - self.x0)
    }

    fn y(&self, v: f64) -> f64 {
        self.y0 + (v - self.v0) / (self.v1 - self.v0) * (self.y1 - self.y0)
    }
}

/// The SVG document of `f`.
pub(super) fn render(f: &Figure) -> String {
    let (t0, t1) = time_range(f);
    let time_ticks = nice_ticks(t0, t1, 9, false);
    let value_ticks: Vec<Ticks> = f
        .panels
        .iter()
        .map(|p| {
            let (lo, hi) = value_range(p);
            nice_ticks(lo, hi, 5, true)
        })
        .collect();
    // The left margin fits the widest value label and the rotated axis title.
    let label_width = value_ticks
        .iter()
        .flat_map(|t| t.values.iter().map(move |&v| text_width(&t.label(v), FONT_SIZE)))
        .fold(0.0, f64::max);
    let left = (label_width + 34.0).round();
    let heights: Vec<f64> = f.panels.iter().map(panel_height).collect();
    let panels_height: f64 = heights.iter().sum();
    let caption_lines =
        f.caption.len().min(CAPTION_MAX_LINES) + usize::from(f.caption.len() > CAPTION_MAX_LINES);
    let height = (HEADER + panels_height + 24.0 + caption_lines as f64 * CAPTION_LINE + 8.0).round();

    let mut s = String::new();
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"hx-figure\" viewBox=\"0 0 {w} {h}\" width=\"{w}\" height=\"{h}\" font-family=\"{FONT}\" font-size=\"{fs}\">",
        w = px(WIDTH),
        h = px(height),
        fs = px(FONT_SIZE)
    );
    let _ = writeln!(s, "<title>{}</title>", esc(&f.title));
    let _ = writeln!(s, "<desc>{}</desc>", esc(&f.description));
    let _ = writeln!(
        s,
        "<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"#ffffff\"/>",
        px(WIDTH),
        px(height)
    );
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"18\" font-size=\"13\" font-weight=\"bold\">{}</text>",
        px(left),
        esc(&f.title)
    );
    // The legend, once for all panels.
    s.push_str("<g class=\"hx-legend\">\n");
    for (leg, colour) in COLOURS.iter().enumerate() {
        let x = left + leg as f64 * 96.0;
        let _ = writeln!(
            s,
            "<g class=\"hx-legend-item\" data-leg=\"{n}\"><rect x=\"{}\" y=\"26\" width=\"88\" height=\"18\" fill=\"#ffffff\" fill-opacity=\"0\"/><line x1=\"{}\" y1=\"36\" x2=\"{}\" y2=\"36\" stroke=\"{}\" stroke-width=\"2\"{}/><text x=\"{}\" y=\"40\">leg {n}</text></g>",
            px(x - 2.0),
            px(x),
            px(x + 28.0),
            colour,
            dash(leg),
            px(x + 34.0),
            n = leg + 1
        );
    }
    s.push_str("</g>\n");
    let mut y = HEADER;
    for ((p, ticks), h) in f.panels.iter().zip(&value_ticks).zip(&heights) {
        panel(&mut s, p, ticks, &time_ticks, (t0, t1), left, y, *h);
        y += h;
    }
    let _ = writeln!(
        s,
        "<text class=\"hx-axis-title\" x=\"{}\" y=\"{}\" text-anchor=\"middle\">time t (s)</text>",
        px(0.5 * (left + WIDTH - RIGHT_MARGIN)),
        px(y + 14.0)
    );
    y += 24.0;
    s.push_str("<g class=\"hx-caption\">\n");
    for (k, line) in f.caption.iter().take(CAPTION_MAX_LINES).enumerate() {
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" fill=\"#a33a00\">{}</text>",
            px(left),
            px(y + 12.0 + k as f64 * CAPTION_LINE),
            esc(line)
        );
    }
    if f.caption.len() > CAPTION_MAX_LINES {
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\">… and {} more</text>",
            px(left),
            px(y + 12.0 + CAPTION_MAX_LINES as f64 * CAPTION_LINE),
            f.caption.len() - CAPTION_MAX_LINES
        );
    }
    s.push_str("</g>\n</svg>\n");
    s
}

fn dash(leg: usize) -> String {
    if DASHES[leg].is_empty() { String::new() } else { format!(" stroke-dasharray=\"{}\"", DASHES[leg]) }
}

fn panel_top(p: &Panel) -> f64 {
    if p.heading.is_some() { 22.0 } else { 8.0 }
}

fn panel_height(p: &Panel) -> f64 {
    panel_top(p) + AREA_HEIGHT + 24.0
}

#[allow(clippy::too_many_arguments)]
fn panel(
    s: &mut String,
    p: &Panel,
    ticks: &Ticks,
    time_ticks: &Ticks,
    (t0, t1): (f64, f64),
    left: f64,
    top: f64,
    height: f64,
) {
    let a = Area {
        x0: left,
        x1: WIDTH - RIGHT_MARGIN,
        y1: panel_top(p),
        y0: panel_top(p) + AREA_HEIGHT,
        t0,
        t1,
        v0: ticks.first(),
        v1: ticks.last(),
    };
    let _ = writeln!(
        s,
        "<svg class=\"hx-plot\" data-quantity=\"{}\" x=\"0\" y=\"{}\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\">",
        esc(&p.quantity),
        px(top),
        px(WIDTH),
        px(height),
        px(WIDTH),
        px(height)
    );
    if let Some(h) = &p.heading {
        let _ = writeln!(
            s,
            "<text class=\"hx-heading\" x=\"{}\" y=\"15\" font-weight=\"bold\">{}</text>",
            px(a.x0),
            esc(h)
        );
    }
    let mid = 0.5 * (a.y0 + a.y1);
    let _ = writeln!(
        s,
        "<text class=\"hx-axis-title\" x=\"14\" y=\"{m}\" text-anchor=\"middle\" transform=\"rotate(-90 14 {m})\">{}</text>",
        esc(&p.axis_title),
        m = px(mid)
    );
    let _ = writeln!(
        s,
        "<g class=\"hx-area\" data-t0=\"{}\" data-t1=\"{}\" data-x0=\"{}\" data-x1=\"{}\" data-v0=\"{}\" data-v1=\"{}\" data-y0=\"{}\" data-y1=\"{}\">",
        a.t0, a.t1, a.x0, a.x1, a.v0, a.v1, a.y0, a.y1
    );
    let _ = writeln!(
        s,
        "<rect class=\"hx-frame\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#ffffff\" stroke=\"#999999\"/>",
        px(a.x0),
        px(a.y1),
        px(a.x1 - a.x0),
        px(a.y0 - a.y1)
    );
    // Grid and tick labels.
    s.push_str("<g class=\"hx-grid\" stroke=\"#e6e6e6\">\n");
    for &v in &ticks.values {
        let _ = writeln!(
            s,
            "<line x1=\"{}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\"/>",
            px(a.x0),
            px(a.x1),
            y = px(a.y(v))
        );
    }
    for &t in &time_ticks.values {
        let _ = writeln!(
            s,
            "<line class=\"hx-grid-t\" x1=\"{x}\" y1=\"{}\" x2=\"{x}\" y2=\"{}\"/>",
            px(a.y1),
            px(a.y0),
            x = px(a.x(t))
        );
    }
    s.push_str("</g>\n<g class=\"hx-ticks\" font-size=\"10\" fill=\"#333333\">\n");
    for &v in &ticks.values {
        let _ = writeln!(
            s,
            "<text class=\"hx-tick-v\" data-value=\"{v}\" x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>",
            px(a.x0 - 4.0),
            px(a.y(v) + 3.5),
            ticks.label(v)
        );
    }
    for &t in &time_ticks.values {
        let _ = writeln!(
            s,
            "<text class=\"hx-tick-t\" data-value=\"{t}\" x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
            px(a.x(t)),
            px(a.y0 + 13.0),
            time_ticks.label(t)
        );
    }
    s.push_str("</g>\n");
    // Violation bands under the data.
    for b in &p.bands {
        let (xa, xb) = (a.x(b.t_start), a.x(b.t_end));
        let (x, w) = if xb - xa < MIN_BAND_WIDTH {
            let c = 0.5 * (xa + xb);
            (c - 0.5 * MIN_BAND_WIDTH, MIN_BAND_WIDTH)
        } else {
            (xa, xb - xa)
        };
        let _ = writeln!(
            s,
            "<rect class=\"hx-violation\" data-leg=\"{}\" data-kind=\"{}\" data-t-start=\"{}\" data-t-end=\"{}\"{} x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{BAND_COLOUR}\" fill-opacity=\"0.1\"/>",
            b.leg + 1,
            esc(&b.kind),
            b.t_start,
            b.t_end,
            if b.refined { " data-refined=\"true\"" } else { "" },
            px(x),
            px(a.y1),
            px(w),
            px(a.y0 - a.y1)
        );
    }
    // Limits: a dashed line across the area, or off the scale a note at its edge.
    let mut off_top = 0.0;
    let mut off_bottom = 0.0;
    for l in &p.limits {
        if !(a.v0 <= l.value && l.value <= a.v1) {
            let above = l.value > a.v1;
            let y = if above { a.y1 + 9.0 + off_top } else { a.y0 - 3.0 - off_bottom };
            if above {
                off_top += 11.0;
            } else {
                off_bottom += 11.0;
            }
            let _ = writeln!(
                s,
                "<text class=\"hx-limit-off\" data-limit=\"{}\" data-value=\"{}\" x=\"{}\" y=\"{}\" font-size=\"10\" fill=\"#555555\">{} {}</text>",
                esc(&l.name),
                l.value,
                px(a.x1 + 4.0),
                px(y),
                esc(&l.label),
                if above { "↑" } else { "↓" }
            );
            continue;
        }
        let y = px(a.y(l.value));
        let _ = writeln!(
            s,
            "<line class=\"hx-limit\" data-limit=\"{}\" data-value=\"{}\" x1=\"{}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"#555555\" stroke-width=\"1\" stroke-dasharray=\"6 4\"/>",
            esc(&l.name),
            l.value,
            px(a.x0),
            px(a.x1)
        );
        let _ = writeln!(
            s,
            "<text class=\"hx-limit-label\" x=\"{}\" y=\"{}\" font-size=\"10\" fill=\"#555555\">{}</text>",
            px(a.x1 + 4.0),
            px(a.y(l.value) + 3.5),
            esc(&l.label)
        );
    }
    // The series, decimated per pixel column, violating samples kept.
    let columns = (a.x1 - a.x0).round() as usize;
    for (leg, v) in p.series.iter().enumerate() {
        let mut keep = vec![false; p.t.len()];
        for b in p.bands.iter().filter(|b| b.leg == leg) {
            for k in b.samples.clone() {
                if let Some(f) = keep.get_mut(k) {
                    *f = true;
                }
            }
        }
        let idx = decimate(&p.t, v, &keep, a.t0, a.t1, columns);
        let _ = write!(
            s,
            "<g class=\"hx-series\" data-leg=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.3\"{}>",
            leg + 1,
            COLOURS[leg],
            dash(leg)
        );
        if !idx.is_empty() {
            s.push_str("<polyline points=\"");
            for (j, &k) in idx.iter().enumerate() {
                if j > 0 {
                    s.push(' ');
                }
                let _ = write!(s, "{},{}", px(a.x(p.t[k])), px(a.y(v[k])));
            }
            s.push_str("\"/>");
        }
        s.push_str("</g>\n");
    }
    // A marker at the first sample of every span.
    for b in p.bands.iter().filter(|b| !b.refined && !b.samples.is_empty()) {
        let k = b.samples.start;
        if let Some(&v) = p.series[b.leg].get(k) {
            let _ = writeln!(
                s,
                "<circle class=\"hx-marker\" data-leg=\"{}\" cx=\"{}\" cy=\"{}\" r=\"3\" fill=\"none\" stroke=\"{BAND_COLOUR}\" stroke-width=\"1.5\"/>",
                b.leg + 1,
                px(a.x(p.t[k])),
                px(a.y(v))
            );
        }
    }
    if p.t.is_empty() {
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" fill=\"#777777\">no samples</text>",
            px(0.5 * (a.x0 + a.x1)),
            px(mid)
        );
    }
    s.push_str("</g>\n</svg>\n");
}
