//! The picture of a calibration (issue 22): each measurement's error with the nominal robot
//! (before) and with the calibrated one (after), fit set then held-out set, on a logarithmic
//! axis (a millimetre and a few micrometres share one picture).
//!
//! Markup: the root `svg.hx-figure.hx-calibration` has a `<title>`; one `g.hx-area` with
//! `data-x0 data-x1` (px of the first and last measurement's column), `data-d0 data-d1` (the
//! decades, log10 of metres, at the bottom and top) and `data-y0 data-y1` (their px); in it one
//! `circle.hx-before` and one `rect.hx-after` per measurement with `data-set` (`fit` or
//! `validation`), `data-index` and `data-error` (m, as in the answer's `per_measurement`).

use std::fmt::Write;

use super::svg::{FONT, esc, px};
use crate::api::calibration::{CalibrateResponse, KindErrorsOut};

const WIDTH: f64 = 800.0;
const HEIGHT: f64 = 380.0;
const LEFT: f64 = 70.0;
const RIGHT: f64 = 20.0;
const TOP: f64 = 56.0;
const BOTTOM: f64 = 300.0;
const BEFORE: &str = "#D55E00";
const AFTER: &str = "#0072B2";

/// A decade's label: 1 nm .. 100 mm.
fn decade_label(d: i32) -> String {
    let (unit, base) = match d {
        i32::MIN..=-7 => ("nm", -9),
        -6..=-4 => ("µm", -6),
        _ => ("mm", -3),
    };
    format!("{} {unit}", 10f64.powi(d - base))
}

/// Errors of one set, before and after (the measurement order of the request).
fn pairs(b: &KindErrorsOut, a: &KindErrorsOut) -> Vec<(f64, f64)> {
    b.per_measurement.iter().copied().zip(a.per_measurement.iter().copied()).collect()
}

/// RMS of a list (0 for none).
fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    if n == 0 { 0.0 } else { (s / n as f64).sqrt() }
}

/// A length in µm to 0.1 µm, or in mm to 0.01 mm from 1 mm up.
fn length(m: f64) -> String {
    if m >= 1e-3 { format!("{:.2} mm", m * 1e3) } else { format!("{:.1} µm", m * 1e6) }
}

/// The figure of `resp`: per-measurement error before and after, fit set and held-out set.
pub fn calibration_svg(resp: &CalibrateResponse) -> String {
    let fit = pairs(&resp.residual.fit.before, &resp.residual.fit.after);
    let val = resp.residual.validation.as_ref().map(|v| pairs(&v.before, &v.after)).unwrap_or_default();
    let n = fit.len() + val.len();
    let positive = fit.iter().chain(&val).flat_map(|(b, a)| [*b, *a]).filter(|x| x.is_finite() && *x > 0.0);
    let (lo, hi) = positive.fold((f64::INFINITY, 0.0f64), |(lo, hi), x| (lo.min(x), hi.max(x)));
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (1e-6, 1e-3) };
    // Whole decades, at least one below the smallest error: the axis floor (a zero error sits on it).
    let d0 = (lo.log10().floor() as i32).clamp(-9, -1);
    let d1 = (hi.log10().ceil() as i32).clamp(d0 + 1, 0);
    let y = |e: f64| {
        let d = if e > 0.0 && e.is_finite() { e.log10().clamp(d0 as f64, d1 as f64) } else { d0 as f64 };
        BOTTOM - (d - d0 as f64) / (d1 - d0) as f64 * (BOTTOM - TOP)
    };
    let (x0, x1) = (LEFT + 12.0, WIDTH - RIGHT - 12.0);
    // One column per measurement, a gap of two columns between the sets.
    let gap = if val.is_empty() || fit.is_empty() { 0.0 } else { 2.0 };
    let span = (n as f64 - 1.0 + gap).max(1.0);
    let x = |k: usize, validation: bool| {
        let c = k as f64 + if validation { fit.len() as f64 + gap } else { 0.0 };
        x0 + c / span * (x1 - x0)
    };

    let mut s = String::new();
    let title = "Calibration: each measurement's error, nominal robot and calibrated robot";
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"hx-figure hx-calibration\" viewBox=\"0 0 {w} {h}\" width=\"{w}\" height=\"{h}\" font-family=\"{FONT}\" font-size=\"12\">",
        w = px(WIDTH),
        h = px(HEIGHT)
    );
    let _ = writeln!(s, "<title>{}</title>", esc(title));
    let _ = writeln!(
        s,
        "<desc>Per measurement: a pose's position error, a point set's RMS point error, a ball bar's length error (m), logarithmic axis; fit set, then held-out set.</desc>"
    );
    let _ = writeln!(
        s,
        "<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"#ffffff\"/>",
        px(WIDTH),
        px(HEIGHT)
    );
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"18\" font-size=\"13\" font-weight=\"bold\">{}</text>",
        px(LEFT),
        esc(title)
    );
    // Legend.
    let _ = writeln!(
        s,
        "<g class=\"hx-legend\"><circle cx=\"{}\" cy=\"36\" r=\"3.5\" fill=\"none\" stroke=\"{BEFORE}\" stroke-width=\"1.5\"/><text x=\"{}\" y=\"40\">before (nominal robot)</text><rect x=\"{}\" y=\"32.5\" width=\"7\" height=\"7\" fill=\"{AFTER}\"/><text x=\"{}\" y=\"40\">after (calibrated robot)</text></g>",
        px(LEFT + 4.0),
        px(LEFT + 14.0),
        px(LEFT + 190.0),
        px(LEFT + 204.0)
    );
    let _ = writeln!(
        s,
        "<g class=\"hx-area\" data-x0=\"{}\" data-x1=\"{}\" data-d0=\"{d0}\" data-d1=\"{d1}\" data-y0=\"{}\" data-y1=\"{}\">",
        px(x0),
        px(x1),
        px(BOTTOM),
        px(TOP)
    );
    let _ = writeln!(
        s,
        "<rect class=\"hx-frame\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#444444\"/>",
        px(LEFT),
        px(TOP),
        px(WIDTH - RIGHT - LEFT),
        px(BOTTOM - TOP)
    );
    for d in d0..=d1 {
        let yy = y(10f64.powi(d));
        let _ = writeln!(
            s,
            "<line x1=\"{}\" y1=\"{yy}\" x2=\"{}\" y2=\"{yy}\" stroke=\"#dddddd\"/><text x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>",
            px(LEFT),
            px(WIDTH - RIGHT),
            px(LEFT - 6.0),
            px(yy + 4.0),
            esc(&decade_label(d)),
            yy = px(yy)
        );
    }
    if gap > 0.0 {
        let xs = 0.5 * (x(fit.len() - 1, false) + x(0, true));
        let _ = writeln!(
            s,
            "<line x1=\"{xs}\" y1=\"{}\" x2=\"{xs}\" y2=\"{}\" stroke=\"#888888\" stroke-dasharray=\"4 3\"/>",
            px(TOP),
            px(BOTTOM),
            xs = px(xs)
        );
    }
    for (set, list, validation) in [("fit", &fit, false), ("validation", &val, true)] {
        for (k, (b, a)) in list.iter().enumerate() {
            let xx = px(x(k, validation));
            let _ = writeln!(
                s,
                "<line x1=\"{xx}\" y1=\"{}\" x2=\"{xx}\" y2=\"{}\" stroke=\"#bbbbbb\"/><circle class=\"hx-before\" data-set=\"{set}\" data-index=\"{k}\" data-error=\"{b:e}\" cx=\"{xx}\" cy=\"{}\" r=\"3.5\" fill=\"none\" stroke=\"{BEFORE}\" stroke-width=\"1.5\"/><rect class=\"hx-after\" data-set=\"{set}\" data-index=\"{k}\" data-error=\"{a:e}\" x=\"{}\" y=\"{}\" width=\"7\" height=\"7\" fill=\"{AFTER}\"/>",
                px(y(*b)),
                px(y(*a)),
                px(y(*b)),
                px(x(k, validation) - 3.5),
                px(y(*a) - 3.5)
            );
        }
    }
    s.push_str("</g>\n");
    // Set labels under the axis, and the axis title.
    let mut labels = Vec::new();
    if !fit.is_empty() {
        labels.push((
            0.5 * (x(0, false) + x(fit.len() - 1, false)),
            format!("fit: {} measurements", fit.len()),
        ));
    }
    if !val.is_empty() {
        labels.push((
            0.5 * (x(0, true) + x(val.len() - 1, true)),
            format!("held out: {} measurements", val.len()),
        ));
    }
    for (xx, t) in labels {
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
            px(xx),
            px(BOTTOM + 18.0),
            esc(&t)
        );
    }
    let _ = writeln!(
        s,
        "<text class=\"hx-axis-title\" transform=\"translate(16 {}) rotate(-90)\" text-anchor=\"middle\">error (log scale)</text>",
        px(0.5 * (TOP + BOTTOM))
    );
    let mut caption = format!(
        "fit RMS {} before, {} after",
        length(rms(fit.iter().map(|p| p.0))),
        length(rms(fit.iter().map(|p| p.1)))
    );
    if !val.is_empty() {
        let _ = write!(
            caption,
            "; held out RMS {} before, {} after",
            length(rms(val.iter().map(|p| p.0))),
            length(rms(val.iter().map(|p| p.1)))
        );
    }
    let _ = write!(
        caption,
        "; rank {}, condition {:.1}, {} iterations",
        resp.rank, resp.condition, resp.iterations
    );
    let _ = writeln!(
        s,
        "<g class=\"hx-caption\"><text x=\"{}\" y=\"{}\">{}</text></g>",
        px(LEFT),
        px(BOTTOM + 48.0),
        esc(&caption)
    );
    s.push_str("</svg>\n");
    s
}
