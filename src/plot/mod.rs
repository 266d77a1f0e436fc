//! Pictures of plans, evaluations and the paper's study: one renderer from an answer to an SVG
//! document, used by the command line (`--svg`), by the service (`Accept: image/svg+xml`) and
//! by the page at `/`.
//!
//! Pure: no I/O, no async, no serialisation. It reads the answer types of [`crate::api`] (their
//! fields, not their JSON) and the robot's limits, and returns a `String`. The same input gives
//! the same bytes (a golden file pins them). A calibration's picture (each measurement's error
//! before and after, [`calibration_svg`]) has its own small layout in `calibration.rs`.
//!
//! A figure is a column of panels on one time axis: slider position, speed, acceleration and
//! actuator force, six legs each, in the Okabe-Ito colours with a dash pattern per leg (so a
//! greyscale print still tells them apart), with dashed lines at the limits, a shaded band over
//! every span of samples that breaks one, and a caption listing the violations.
//!
//! ## Markup contract (tests and the page's script rely on it)
//! - the root `svg.hx-figure` has a `<title>` and a `viewBox`; `g.hx-legend-item[data-leg]`
//!   (legs 1..6) form the legend, `g.hx-caption text` the caption;
//! - every panel is a nested `svg.hx-plot[data-quantity]` (`position`, `velocity`,
//!   `acceleration`, `force`, or a study's part) holding one `g.hx-area` with `data-t0 data-t1`
//!   (the times at its left and right edges), `data-x0 data-x1` (their x in px), `data-v0 data-v1`
//!   (the values at its bottom and top) and `data-y0 data-y1` (their y in px), so that a script
//!   converts pixels to values without re-deriving the layout; `rect.hx-frame` is the area;
//! - in it, `g.hx-series[data-leg]` (one per leg), `line.hx-limit[data-limit][data-value]` (a
//!   limit far off the data's range is `text.hx-limit-off[data-limit][data-value]` at the edge), and
//!   `rect.hx-violation[data-leg][data-kind][data-t-start][data-t-end]` (the times of the first
//!   and last violating sample of a span; `data-refined` when the planner found the violation
//!   between samples only).

mod calibration;
mod decimate;
#[cfg(feature = "png")]
pub mod png;
mod svg;
pub mod ticks;

pub use calibration::calibration_svg;
pub use decimate::decimate;

use crate::api::evaluate::EvaluateResponse;
use crate::api::plan::PlanResponse;
use crate::model::{LEGS, Robot};
use crate::planner::plan::LIMIT_TOLERANCE;
use crate::study::StudyRow;

/// The limits drawn on a plan or evaluate figure: the robot's (the checks use those).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotLimits {
    /// Allowed slider range per leg [margin, stroke - margin] (m).
    pub stroke: [(f64, f64); LEGS],
    /// Largest |slider speed| (m/s).
    pub speed: f64,
    /// Largest |slider acceleration| (m/s²).
    pub acceleration: f64,
    /// Largest |actuator force| (N).
    pub force: f64,
}

impl PlotLimits {
    /// The limits the checks of `robot` use.
    pub fn of(robot: &Robot) -> Self {
        let lim = robot.limits();
        Self {
            stroke: std::array::from_fn(|i| robot.legs()[i].lambda_range(lim.stroke_margin)),
            speed: lim.slider_speed,
            acceleration: lim.slider_acceleration,
            force: lim.force,
        }
    }
}

/// A figure: panels on one time axis, a legend, a caption.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The `<title>` (and the heading above the legend).
    pub title: String,
    /// The `<desc>`.
    pub description: String,
    /// Top to bottom.
    pub panels: Vec<Panel>,
    /// Lines under the panels (the violations).
    pub caption: Vec<String>,
}

/// One panel: six series over time.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// `data-quantity`.
    pub quantity: String,
    /// A heading above the panel, e.g. "(a) 20 rpm" (none: no heading line).
    pub heading: Option<String>,
    /// The value axis's title, with its unit.
    pub axis_title: String,
    /// Sample times, ascending (s).
    pub t: Vec<f64>,
    /// Values per leg, one per time.
    pub series: [Vec<f64>; LEGS],
    /// Dashed horizontal lines.
    pub limits: Vec<LimitLine>,
    /// Shaded spans.
    pub bands: Vec<Band>,
    /// A fixed value range (small multiples on one scale); none: the data's and the limits'.
    pub range: Option<(f64, f64)>,
}

/// A dashed horizontal line at a limit.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitLine {
    /// `data-limit`, e.g. "force-max".
    pub name: String,
    /// The value.
    pub value: f64,
    /// The label at its right end.
    pub label: String,
}

/// A span of samples of one leg that break a limit.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// Leg, 0-based (shown 1-based).
    pub leg: usize,
    /// The violation's kind ("force", ...).
    pub kind: String,
    /// First violating sample's time (s).
    pub t_start: f64,
    /// Last violating sample's time (s).
    pub t_end: f64,
    /// Samples of the span (indices into the panel's times): never decimated away.
    pub samples: std::ops::Range<usize>,
    /// Found by the planner between samples, not on a sample.
    pub refined: bool,
}

/// The figure as an SVG document.
pub fn render(figure: &Figure) -> String {
    svg::render(figure)
}

/// What a panel shows: its quantity name, violation kind, axis title and unit.
struct Quantity {
    name: &'static str,
    kind: &'static str,
    title: &'static str,
    unit: &'static str,
}

const QUANTITIES: [Quantity; 4] = [
    Quantity { name: "position", kind: "stroke", title: "position λ", unit: "m" },
    Quantity { name: "velocity", kind: "slider_speed", title: "speed λ̇", unit: "m/s" },
    Quantity { name: "acceleration", kind: "slider_acceleration", title: "accel. λ̈", unit: "m/s²" },
    Quantity { name: "force", kind: "force", title: "force τ", unit: "N" },
];

/// A number with `digits` significant digits, trailing zeros dropped ("0.1235", "400", "1.5e-7").
pub fn significant(x: f64, digits: usize) -> String {
    if !x.is_finite() {
        return if x.is_nan() {
            "NaN".into()
        } else if x > 0.0 {
            "∞".into()
        } else {
            "-∞".into()
        };
    }
    if x == 0.0 {
        return "0".into();
    }
    let e = x.abs().log10().floor() as i32;
    if !(-4..=6).contains(&e) {
        let s = format!("{x:.*e}", digits.saturating_sub(1));
        return s;
    }
    let decimals = (digits as i32 - 1 - e).max(0) as usize;
    let s = format!("{x:.decimals$}");
    let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s };
    if s == "-0" { "0".into() } else { s }
}

/// Relative difference under which two rails' upper stroke ends share one limit line.
const STROKE_GROUPING: f64 = 1e-4;

/// The limit lines of one quantity.
fn limit_lines(q: &Quantity, limits: &PlotLimits) -> Vec<LimitLine> {
    let unit = q.unit;
    let pair = |name: &str, v: f64| {
        vec![
            LimitLine {
                name: format!("{name}-max"),
                value: v,
                label: format!("+{} {unit}", significant(v, 4)),
            },
            LimitLine {
                name: format!("{name}-min"),
                value: -v,
                label: format!("−{} {unit}", significant(v, 4)),
            },
        ]
    };
    match q.name {
        "position" => {
            let mut out = vec![LimitLine {
                name: "stroke-min".into(),
                value: limits.stroke[0].0,
                label: format!("{} {unit}", significant(limits.stroke[0].0, 4)),
            }];
            // One line per group of rails whose ends lie within 0.01 % of each other (built
            // robots have strokes equal up to the rounding of their coordinates), at the
            // group's tightest end.
            let mut highs: Vec<f64> = limits.stroke.iter().map(|s| s.1).collect();
            highs.sort_by(f64::total_cmp);
            let mut groups: Vec<f64> = Vec::new();
            for hi in highs {
                if !groups.last().is_some_and(|&g| (hi - g).abs() <= STROKE_GROUPING * g.abs()) {
                    groups.push(hi);
                }
            }
            for hi in groups {
                out.push(LimitLine {
                    name: "stroke-max".into(),
                    value: hi,
                    label: format!("{} {unit}", significant(hi, 4)),
                });
            }
            out
        }
        "velocity" => pair("speed", limits.speed),
        "acceleration" => pair("acceleration", limits.acceleration),
        _ => pair("force", limits.force),
    }
}

/// Whether `v` of `leg` breaks the quantity's limit by more than the planner's tolerance (the
/// planner's own rule: the load |v - centre| / half-width above 1 + 1e-9).
fn over_limit(q: &Quantity, limits: &PlotLimits, leg: usize, v: f64) -> bool {
    let (centre, half) = match q.name {
        "position" => {
            let (lo, hi) = limits.stroke[leg];
            (0.5 * (lo + hi), 0.5 * (hi - lo))
        }
        "velocity" => (0.0, limits.speed),
        "acceleration" => (0.0, limits.acceleration),
        _ => (0.0, limits.force),
    };
    (v - centre).abs() / half > 1.0 + LIMIT_TOLERANCE
}

/// Runs of consecutive `true` in `flags`, as index ranges.
fn runs(flags: &[bool]) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = None;
    for (k, &f) in flags.iter().enumerate() {
        match (f, start) {
            (true, None) => start = Some(k),
            (false, Some(s)) => {
                out.push(s..k);
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push(s..flags.len());
    }
    out
}

fn band(leg: usize, kind: &str, t: &[f64], r: std::ops::Range<usize>) -> Band {
    Band { leg, kind: kind.into(), t_start: t[r.start], t_end: t[r.end - 1], samples: r, refined: false }
}

/// The figure of a plan answer: position, speed, acceleration and force panels with the
/// robot's limits; bands over every span of samples beyond a limit (and over a violation the
/// planner found between samples only); the caption lists the answer's violations.
pub fn plan_figure(resp: &PlanResponse, limits: &PlotLimits) -> Figure {
    let t: Vec<f64> = resp.samples.iter().map(|s| s.t).collect();
    let mut panels = Vec::new();
    for q in &QUANTITIES {
        let series: [Vec<f64>; LEGS] = std::array::from_fn(|leg| {
            resp.samples
                .iter()
                .map(|s| match q.name {
                    "position" => s.slider_position[leg],
                    "velocity" => s.slider_velocity[leg],
                    "acceleration" => s.slider_acceleration[leg],
                    _ => s.force[leg],
                })
                .collect()
        });
        let mut bands = Vec::new();
        for (leg, values) in series.iter().enumerate() {
            let flags: Vec<bool> = values.iter().map(|&v| over_limit(q, limits, leg, v)).collect();
            bands.extend(runs(&flags).into_iter().map(|r| band(leg, q.kind, &t, r)));
        }
        // A violation of the answer that no sample span shows (found between samples).
        for v in resp.checks.violations.iter().filter(|v| v.kind == q.kind) {
            let Some(leg) = v.leg else { continue };
            let (a, b) = (v.first_time.min(v.worst_time), v.first_time.max(v.worst_time));
            let period = resp.sample_period;
            let covered =
                bands.iter().any(|bd| bd.leg == leg && bd.t_start - period <= b && a <= bd.t_end + period);
            if !covered {
                bands.push(Band {
                    leg,
                    kind: q.kind.into(),
                    t_start: a,
                    t_end: b,
                    samples: 0..0,
                    refined: true,
                });
            }
        }
        panels.push(Panel {
            quantity: q.name.into(),
            heading: None,
            axis_title: format!("{} ({})", q.title, q.unit),
            t: t.clone(),
            series,
            limits: limit_lines(q, limits),
            bands,
            range: None,
        });
    }
    let caption = resp
        .checks
        .violations
        .iter()
        .map(|v| {
            let unit = QUANTITIES.iter().find(|q| q.kind == v.kind).map_or("", |q| q.unit);
            let unit = match v.kind.as_str() {
                "u_joint" | "s_joint" => "rad",
                _ => unit,
            };
            let sp = if unit.is_empty() { "" } else { " " };
            let who = v.leg.map_or_else(|| "machine".to_string(), |l| format!("leg {}", l + 1));
            let worst = v.worst_value.map_or_else(|| "∞".to_string(), |w| significant(w, 4));
            format!(
                "{who} {}: first at t = {} s, worst {worst}{sp}{unit} at t = {} s (limit {}{sp}{unit})",
                v.kind,
                significant(v.first_time, 4),
                significant(v.worst_time, 4),
                significant(v.limit, 4)
            )
        })
        .collect();
    let n = resp.checks.violations.len();
    Figure {
        title: format!(
            "Plan on robot {}: {} s, {} samples, {}",
            resp.robot,
            significant(resp.duration, 4),
            resp.sample_count,
            match n {
                0 => "no violation".to_string(),
                1 => "1 violation".to_string(),
                n => format!("{n} violations"),
            }
        ),
        description: "Slider position, speed, acceleration and actuator force of the six legs over time; dashed lines are the robot's limits, shaded bands the spans that break one.".into(),
        panels,
        caption,
    }
}

/// The figure of an evaluate answer: as a plan's, over the samples in time order; the bands
/// and the caption come from each sample's own violations.
pub fn evaluate_figure(resp: &EvaluateResponse, limits: &PlotLimits) -> Figure {
    let mut order: Vec<usize> = (0..resp.samples.len()).collect();
    order.sort_by(|&a, &b| resp.samples[a].t.total_cmp(&resp.samples[b].t));
    let samples: Vec<_> = order.iter().map(|&k| &resp.samples[k]).collect();
    let t: Vec<f64> = samples.iter().map(|s| s.t).collect();
    let mut panels = Vec::new();
    let mut caption = Vec::new();
    for q in &QUANTITIES {
        let series: [Vec<f64>; LEGS] = std::array::from_fn(|leg| {
            samples
                .iter()
                .map(|s| match q.name {
                    "position" => s.slider_position[leg],
                    "velocity" => s.slider_velocity[leg],
                    "acceleration" => s.slider_acceleration[leg],
                    _ => s.force[leg],
                })
                .collect()
        });
        let mut bands = Vec::new();
        for (leg, values) in series.iter().enumerate() {
            // The answer's own violations where it has them; without the `violations` group
            // (`"include"`), the limits, as for a plan.
            let flags: Vec<bool> = samples
                .iter()
                .zip(values)
                .map(|(s, &value)| match &s.violations {
                    Some(list) => list.iter().any(|v| v.kind == q.kind && v.leg == Some(leg)),
                    None => over_limit(q, limits, leg, value),
                })
                .collect();
            bands.extend(runs(&flags).into_iter().map(|r| band(leg, q.kind, &t, r)));
        }
        panels.push(Panel {
            quantity: q.name.into(),
            heading: None,
            axis_title: format!("{} ({})", q.title, q.unit),
            t: t.clone(),
            series,
            limits: limit_lines(q, limits),
            bands,
            range: None,
        });
    }
    // The caption: every run of samples breaking one limit, of any kind.
    let mut kinds: Vec<(String, Option<usize>)> = Vec::new();
    for s in &samples {
        for v in s.violations.iter().flatten() {
            if !kinds.contains(&(v.kind.clone(), v.leg)) {
                kinds.push((v.kind.clone(), v.leg));
            }
        }
    }
    for (kind, leg) in &kinds {
        let flags: Vec<bool> = samples
            .iter()
            .map(|s| s.violations.iter().flatten().any(|v| &v.kind == kind && v.leg == *leg))
            .collect();
        let who = leg.map_or_else(|| "machine".to_string(), |l| format!("leg {}", l + 1));
        for r in runs(&flags) {
            let limit = samples[r.start]
                .violations
                .iter()
                .flatten()
                .find(|v| &v.kind == kind && v.leg == *leg)
                .map_or(f64::NAN, |v| v.limit);
            caption.push(format!(
                "{who} {kind}: t = {} s to {} s ({} samples, limit {})",
                significant(t[r.start], 4),
                significant(t[r.end - 1], 4),
                r.len(),
                significant(limit, 4)
            ));
        }
    }
    Figure {
        title: format!(
            "Evaluation on robot {}: {} samples, {}",
            resp.robot,
            resp.samples.len(),
            match resp.violation_count {
                None => "violations not included".to_string(),
                Some(0) => "no violation".to_string(),
                Some(1) => "1 violation".to_string(),
                Some(n) => format!("{n} violations"),
            }
        ),
        description: "Slider position, speed, acceleration and actuator force of the six legs at the evaluated samples; dashed lines are the robot's limits, shaded bands the spans that break one.".into(),
        panels,
        caption,
    }
}

/// The SVG of a plan answer.
pub fn plan_svg(resp: &PlanResponse, limits: &PlotLimits) -> String {
    render(&plan_figure(resp, limits))
}

/// The SVG of an evaluate answer.
pub fn evaluate_svg(resp: &EvaluateResponse, limits: &PlotLimits) -> String {
    render(&evaluate_figure(resp, limits))
}

/// One force panel of study rows.
fn study_panel(
    quantity: &str,
    heading: String,
    rows: &[StudyRow],
    part: impl Fn(&StudyRow) -> [f64; LEGS],
) -> Panel {
    Panel {
        quantity: quantity.into(),
        heading: Some(heading),
        axis_title: "force τ (N)".into(),
        t: rows.iter().map(|r| r.t).collect(),
        series: std::array::from_fn(|leg| rows.iter().map(|r| part(r)[leg]).collect()),
        limits: Vec::new(),
        bands: Vec::new(),
        range: None,
    }
}

/// One value range over all panels (small multiples on one scale).
fn shared_range(panels: &mut [Panel]) {
    let values = panels.iter().flat_map(|p| p.series.iter().flatten()).copied().filter(|v| v.is_finite());
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo <= hi {
        for p in panels {
            p.range = Some((lo, hi));
        }
    }
}

fn letter(k: usize) -> char {
    (b'a' + (k % 26) as u8) as char
}

/// The paper's Section 4 figures from the study at each speed (`runs`: rpm and rows), as
/// (file name, figure):
/// - `forces.svg`: total actuator forces at every speed, one panel each on one scale (Figs. 7-8
///   style);
/// - `link_inertia_<rpm>rpm.svg`: (a) total force, (b) its link-inertia part (Figs. 9-10);
/// - `friction_<rpm>rpm.svg`: the parts due to friction at (a) sliders, (b) universal and (c)
///   spherical joints (Fig. 11).
pub fn study_figures(runs: &[(f64, Vec<StudyRow>)]) -> Vec<(String, Figure)> {
    let desc = "The paper's Section 4 study: the 100 mm circle for 3 s, friction and link inertia on.";
    let mut out = Vec::new();
    let mut forces: Vec<Panel> = runs
        .iter()
        .enumerate()
        .map(|(k, (rpm, rows))| {
            study_panel("force", format!("({}) {} rpm", letter(k), significant(*rpm, 4)), rows, |r| r.total)
        })
        .collect();
    shared_range(&mut forces);
    out.push((
        "forces.svg".to_string(),
        Figure {
            title: "Actuator forces on the 100 mm circle".into(),
            description: desc.into(),
            panels: forces,
            caption: Vec::new(),
        },
    ));
    for (rpm, rows) in runs {
        let speed = significant(*rpm, 4);
        out.push((
            format!("link_inertia_{speed}rpm.svg"),
            Figure {
                title: format!("Total and link-inertia actuator forces at {speed} rpm"),
                description: desc.into(),
                panels: vec![
                    study_panel("force", "(a) total".into(), rows, |r| r.total),
                    study_panel("link_inertia", "(b) link inertia".into(), rows, |r| r.parts.link_inertia),
                ],
                caption: Vec::new(),
            },
        ));
        out.push((
            format!("friction_{speed}rpm.svg"),
            Figure {
                title: format!("Actuator forces due to friction at {speed} rpm"),
                description: desc.into(),
                panels: vec![
                    study_panel("slider_friction", "(a) sliders".into(), rows, |r| r.parts.slider_friction),
                    study_panel("u_friction", "(b) universal joints".into(), rows, |r| r.parts.u_friction),
                    study_panel("s_friction", "(c) spherical joints".into(), rows, |r| r.parts.s_friction),
                ],
                caption: Vec::new(),
            },
        ));
    }
    out
}
