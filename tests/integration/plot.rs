//! The figures (`src/plot/`): the SVG read back as XML and its markup contract checked against
//! the answer it draws. Expected pixels come from the `data-*` mapping of each plot area and the
//! robot's limits as this file reads them from the model; expected violation spans are found
//! here from the samples, and checked against the planner's own violation list; decimation
//! keeps a synthetic spike; a golden file pins the bytes of a small plan's figure.

use std::path::Path;

use hexaslide::api::plan::{MAX_SAMPLES, PlanRequest, PlanResponse, run_plan};
use hexaslide::api::{self, EvaluateRequest, Robots};
use hexaslide::model::Robot;
use hexaslide::plot::ticks::nice_ticks;
use hexaslide::plot::{self, Band, Figure, Panel, PlotLimits, decimate};
use roxmltree::{Document, Node};

/// Coordinate timing only checks the machine's limits: this fast turn about z breaks the
/// slider speed and acceleration limits over spans of many samples.
pub(crate) const BREAKING_PLAN: &str = r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0,0,0.93,0,0,0.5]}],"timing":"coordinate","limits":{"velocity":[0.1,0.1,0.1,100,100,100],"acceleration":[1,1,1,1000,1000,1000]},"sample_period":0.0005}"#;

/// A 50 mm line and an arc back, sampled every 10 ms (the README's plan example): no violation.
const SMALL_PLAN: &str = r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.05,0,0.93,0,0,0]},{"pose":[0,0,0.93,0,0,0],"move":"arc","center":[0.025,0,0.93]}],"limits":{"velocity":[0.1,0.1,0.1,1,1,1],"acceleration":[1,1,1,10,10,10]},"sample_period":0.01}"#;

const QUANTITIES: [&str; 4] = ["position", "velocity", "acceleration", "force"];

fn plan_of(text: &str) -> PlanResponse {
    let req: PlanRequest = api::from_json(text).expect("a valid plan request");
    run_plan(&Robots::builtin(), &req, MAX_SAMPLES).expect("the plan succeeds")
}

fn paper_limits() -> PlotLimits {
    PlotLimits::of(&Robot::paper())
}

fn class_is(n: &Node, class: &str) -> bool {
    n.attribute("class").is_some_and(|c| c.split_whitespace().any(|x| x == class))
}

fn all<'a, 'i>(root: Node<'a, 'i>, tag: &str, class: &str) -> Vec<Node<'a, 'i>> {
    root.descendants().filter(|n| n.has_tag_name(tag) && class_is(n, class)).collect()
}

fn num(n: &Node, name: &str) -> f64 {
    let v = n.attribute(name).unwrap_or_else(|| panic!("<{}> has no {name}", n.tag_name().name()));
    v.parse().unwrap_or_else(|e| panic!("{name}={v:?}: {e}"))
}

/// The panel of `quantity` (exactly one).
fn panel<'a, 'i>(doc: &'a Document<'i>, quantity: &str) -> Node<'a, 'i> {
    let panels: Vec<_> = all(doc.root(), "svg", "hx-plot")
        .into_iter()
        .filter(|n| n.attribute("data-quantity") == Some(quantity))
        .collect();
    assert_eq!(panels.len(), 1, "panels of {quantity}");
    panels[0]
}

/// A plot area's mapping, read from its data attributes.
struct Mapping {
    t0: f64,
    t1: f64,
    x0: f64,
    x1: f64,
    v0: f64,
    v1: f64,
    y0: f64,
    y1: f64,
}

impl Mapping {
    fn of(panel: Node) -> Self {
        let areas = all(panel, "g", "hx-area");
        assert_eq!(areas.len(), 1, "one plot area per panel");
        let a = areas[0];
        Self {
            t0: num(&a, "data-t0"),
            t1: num(&a, "data-t1"),
            x0: num(&a, "data-x0"),
            x1: num(&a, "data-x1"),
            v0: num(&a, "data-v0"),
            v1: num(&a, "data-v1"),
            y0: num(&a, "data-y0"),
            y1: num(&a, "data-y1"),
        }
    }

    fn x(&self, t: f64) -> f64 {
        self.x0 + (t - self.t0) * (self.x1 - self.x0) / (self.t1 - self.t0)
    }

    fn y(&self, v: f64) -> f64 {
        self.y0 + (v - self.v0) * (self.y1 - self.y0) / (self.v1 - self.v0)
    }
}

fn points(series: Node) -> Vec<(f64, f64)> {
    series
        .descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .flat_map(|p| {
            p.attribute("points")
                .unwrap_or("")
                .split_whitespace()
                .map(|xy| {
                    let (x, y) = xy.split_once(',').expect("x,y");
                    (x.parse::<f64>().unwrap(), y.parse::<f64>().unwrap())
                })
                .collect::<Vec<_>>()
        })
        .collect()
}

/// Per-leg values of a quantity at every sample of a plan answer.
fn plan_values(resp: &PlanResponse, quantity: &str, leg: usize) -> Vec<f64> {
    resp.samples
        .iter()
        .map(|s| match quantity {
            "position" => s.slider_position[leg],
            "velocity" => s.slider_velocity[leg],
            "acceleration" => s.slider_acceleration[leg],
            _ => s.force[leg],
        })
        .collect()
}

#[test]
fn a_plan_figure_has_four_panels_of_six_legs_a_legend_title_and_viewbox() {
    let resp = plan_of(BREAKING_PLAN);
    let svg = plot::plan_svg(&resp, &paper_limits());
    let doc = Document::parse(&svg).expect("the figure is well-formed XML");
    let root = doc.root_element();
    assert!(class_is(&root, "hx-figure"));
    let vb: Vec<f64> =
        root.attribute("viewBox").expect("a viewBox").split(' ').map(|x| x.parse().unwrap()).collect();
    assert_eq!(vb.len(), 4);
    assert_eq!((vb[2], vb[3]), (num(&root, "width"), num(&root, "height")));
    let title = root.children().find(|n| n.has_tag_name("title")).expect("a <title>");
    assert!(title.text().unwrap_or("").contains("robot paper"), "title: {:?}", title.text());
    let legend: Vec<_> = all(root, "g", "hx-legend-item")
        .iter()
        .map(|n| n.attribute("data-leg").unwrap().to_string())
        .collect();
    assert_eq!(legend, ["1", "2", "3", "4", "5", "6"], "legend items");
    assert_eq!(all(root, "svg", "hx-plot").len(), 4, "four panels");
    for q in QUANTITIES {
        let p = panel(&doc, q);
        let legs: Vec<_> =
            all(p, "g", "hx-series").iter().map(|n| n.attribute("data-leg").unwrap().to_string()).collect();
        assert_eq!(legs, ["1", "2", "3", "4", "5", "6"], "series of {q}");
        for s in all(p, "g", "hx-series") {
            assert!(
                points(s).len() >= 2,
                "{q} leg {:?}: a line of at least two points",
                s.attribute("data-leg")
            );
        }
        let title: Vec<_> =
            all(p, "text", "hx-axis-title").iter().map(|n| n.text().unwrap_or("").to_string()).collect();
        let unit = match q {
            "position" => "(m)",
            "velocity" => "(m/s)",
            "acceleration" => "(m/s²)",
            _ => "(N)",
        };
        assert!(title.len() == 1 && title[0].ends_with(unit), "{q}: axis title {title:?} without {unit}");
    }
    // Deterministic: the same answer gives the same bytes.
    assert_eq!(svg, plot::plan_svg(&resp, &paper_limits()));
}

#[test]
fn every_drawn_point_is_a_sample_of_its_leg() {
    let resp = plan_of(BREAKING_PLAN);
    let svg = plot::plan_svg(&resp, &paper_limits());
    let doc = Document::parse(&svg).unwrap();
    let t: Vec<f64> = resp.samples.iter().map(|s| s.t).collect();
    for q in QUANTITIES {
        let p = panel(&doc, q);
        let m = Mapping::of(p);
        assert_eq!((m.t0, m.t1), (t[0], *t.last().unwrap()), "{q}: the time axis spans the samples");
        for (leg, s) in all(p, "g", "hx-series").into_iter().enumerate() {
            let v = plan_values(&resp, q, leg);
            let pts = points(s);
            let mut k = 0;
            for &(x, y) in &pts {
                // The next sample (in time order) at this x, to 0.05 px (coordinates are rounded to 0.1).
                while k < t.len() && (m.x(t[k]) - x).abs() > 0.051 {
                    k += 1;
                }
                assert!(k < t.len(), "{q} leg {}: point ({x}, {y}) is no sample's time", leg + 1);
                assert!(
                    (m.y(v[k]) - y).abs() <= 0.051,
                    "{q} leg {}: point ({x}, {y}) vs sample {k} at y {}",
                    leg + 1,
                    m.y(v[k])
                );
            }
            // The extremes of the series are drawn.
            let (kmin, kmax) = (0..v.len())
                .fold((0, 0), |(a, b), k| (if v[k] < v[a] { k } else { a }, if v[k] > v[b] { k } else { b }));
            for k in [kmin, kmax] {
                assert!(
                    pts.iter()
                        .any(|&(x, y)| (x - m.x(t[k])).abs() <= 0.051 && (y - m.y(v[k])).abs() <= 0.051),
                    "{q} leg {}: the extreme at sample {k} is not drawn",
                    leg + 1
                );
            }
        }
    }
}

#[test]
fn limit_lines_sit_at_the_robots_limits() {
    let resp = plan_of(BREAKING_PLAN);
    let svg = plot::plan_svg(&resp, &paper_limits());
    let doc = Document::parse(&svg).unwrap();
    let robot = Robot::paper();
    let lim = robot.limits();
    // The tightest upper end (the rails are alike to 0.01 %: one line).
    let stroke_max = robot.legs().iter().map(|l| l.stroke - lim.stroke_margin).fold(f64::INFINITY, f64::min);
    assert!(
        robot.legs().iter().all(|l| (l.stroke - lim.stroke_margin - stroke_max).abs() < 1e-4 * stroke_max),
        "the paper's rails are alike (one stroke-max line)"
    );
    // (quantity, violation kind, [(limit line, value)])
    type Expected<'a> = [(&'a str, &'a str, Vec<(&'a str, f64)>); 4];
    let expected: Expected = [
        ("position", "stroke", vec![("stroke-min", lim.stroke_margin), ("stroke-max", stroke_max)]),
        ("velocity", "slider_speed", vec![("speed-max", lim.slider_speed), ("speed-min", -lim.slider_speed)]),
        (
            "acceleration",
            "slider_acceleration",
            vec![
                ("acceleration-max", lim.slider_acceleration),
                ("acceleration-min", -lim.slider_acceleration),
            ],
        ),
        ("force", "force", vec![("force-max", lim.force), ("force-min", -lim.force)]),
    ];
    for (q, kind, lines) in expected {
        let p = panel(&doc, q);
        let m = Mapping::of(p);
        let drawn = all(p, "line", "hx-limit");
        let off = all(p, "text", "hx-limit-off");
        assert_eq!(drawn.len() + off.len(), lines.len(), "{q}: limits");
        for (name, value) in lines {
            let line = drawn.iter().find(|n| n.attribute("data-limit") == Some(name)).copied();
            let note = off.iter().find(|n| n.attribute("data-limit") == Some(name)).copied();
            match (line, note) {
                (Some(l), None) => {
                    assert_eq!(num(&l, "data-value"), value, "{q} {name}: value");
                    assert!(
                        m.v0 <= value && value <= m.v1,
                        "{q} {name}: {value} outside the axis [{}, {}]",
                        m.v0,
                        m.v1
                    );
                    let y = m.y(value);
                    for a in ["y1", "y2"] {
                        assert!(
                            (num(&l, a) - y).abs() <= 0.051,
                            "{q} {name}: {a} = {} px, expected {y}",
                            num(&l, a)
                        );
                    }
                    assert_eq!((num(&l, "x1"), num(&l, "x2")), (m.x0, m.x1), "{q} {name}: across the area");
                    assert!(l.attribute("stroke-dasharray").is_some(), "{q} {name}: dashed");
                }
                (None, Some(t)) => {
                    assert_eq!(num(&t, "data-value"), value, "{q} {name}: value");
                    assert!(
                        !(m.v0 <= value && value <= m.v1),
                        "{q} {name}: {value} is on the axis but not drawn"
                    );
                    // Off the scale only when far from the data: more than one data span away.
                    let v: Vec<f64> = (0..6).flat_map(|leg| plan_values(&resp, q, leg)).collect();
                    let (lo, hi) =
                        v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
                    assert!(
                        value < lo - (hi - lo) || value > hi + (hi - lo),
                        "{q} {name}: {value} near the data [{lo}, {hi}]"
                    );
                }
                other => panic!("{q} {name}: drawn {:?}", other),
            }
        }
        // A broken limit is always on the scale.
        for v in resp.checks.violations.iter().filter(|v| v.kind == kind) {
            let name = match (q, v.worst_value.unwrap() > 0.0) {
                ("position", true) => "stroke-max".to_string(),
                ("position", false) => "stroke-min".to_string(),
                (_, true) => format!("{}-max", lines_prefix(q)),
                (_, false) => format!("{}-min", lines_prefix(q)),
            };
            assert!(
                drawn.iter().any(|n| n.attribute("data-limit") == Some(&name)),
                "{q}: the broken {name} is drawn"
            );
        }
    }
}

fn lines_prefix(q: &str) -> &'static str {
    match q {
        "velocity" => "speed",
        "acceleration" => "acceleration",
        _ => "force",
    }
}

/// Spans of consecutive samples with |value - centre| > half-width (1 + 1e-9), found here.
fn spans(t: &[f64], v: &[f64], centre: f64, half: f64) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut open = false;
    for k in 0..v.len() {
        let over = (v[k] - centre).abs() > half * (1.0 + 1e-9);
        if over && open {
            out.last_mut().unwrap().1 = t[k];
        } else if over {
            out.push((t[k], t[k]));
        }
        open = over;
    }
    out
}

#[test]
fn one_band_per_violating_span_at_the_right_times() {
    let resp = plan_of(BREAKING_PLAN);
    assert!(!resp.checks.ok, "the request breaks a limit");
    let svg = plot::plan_svg(&resp, &paper_limits());
    let doc = Document::parse(&svg).unwrap();
    let robot = Robot::paper();
    let lim = robot.limits();
    let t: Vec<f64> = resp.samples.iter().map(|s| s.t).collect();
    let mut total = 0;
    for (q, kind) in QUANTITIES.iter().zip(["stroke", "slider_speed", "slider_acceleration", "force"]) {
        let p = panel(&doc, q);
        let m = Mapping::of(p);
        let bands = all(p, "rect", "hx-violation");
        for leg in 0..6 {
            let (centre, half) = match *q {
                "position" => {
                    let (lo, hi) = (lim.stroke_margin, robot.legs()[leg].stroke - lim.stroke_margin);
                    (0.5 * (lo + hi), 0.5 * (hi - lo))
                }
                "velocity" => (0.0, lim.slider_speed),
                "acceleration" => (0.0, lim.slider_acceleration),
                _ => (0.0, lim.force),
            };
            let expected = spans(&t, &plan_values(&resp, q, leg), centre, half);
            let drawn: Vec<(f64, f64)> = bands
                .iter()
                .filter(|b| {
                    b.attribute("data-leg") == Some(&(leg + 1).to_string())
                        && b.attribute("data-refined").is_none()
                })
                .map(|b| (num(b, "data-t-start"), num(b, "data-t-end")))
                .collect();
            assert_eq!(drawn, expected, "{q} leg {}: bands vs spans", leg + 1);
            total += expected.len();
            for b in bands.iter().filter(|b| b.attribute("data-leg") == Some(&(leg + 1).to_string())) {
                assert_eq!(b.attribute("data-kind"), Some(kind));
                let (ts, te) = (num(b, "data-t-start"), num(b, "data-t-end"));
                let (x, w) = (num(b, "x"), num(b, "width"));
                assert!(
                    x <= m.x(ts) + 0.101 && m.x(te) - 0.101 <= x + w,
                    "{q} leg {}: the rect [{x}, {}] does not cover its times [{}, {}]",
                    leg + 1,
                    x + w,
                    m.x(ts),
                    m.x(te)
                );
            }
            // Every violation the planner reports for this leg and kind lies in (or next to) a band.
            for v in resp.checks.violations.iter().filter(|v| v.kind == kind && v.leg == Some(leg)) {
                let period = resp.sample_period;
                assert!(
                    bands.iter().filter(|b| b.attribute("data-leg") == Some(&(leg + 1).to_string())).any(
                        |b| {
                            num(b, "data-t-start") - period <= v.first_time
                                && v.first_time <= num(b, "data-t-end") + period
                        }
                    ),
                    "{q} leg {}: the planner's violation first at {} s has no band",
                    leg + 1,
                    v.first_time
                );
            }
        }
    }
    assert!(total >= 2, "the request breaks limits over several spans (got {total})");
    // The caption lists every violation of the answer.
    let caption: Vec<String> = all(doc.root(), "g", "hx-caption")[0]
        .children()
        .filter(|n| n.is_element())
        .map(|n| n.text().unwrap_or("").to_string())
        .collect();
    assert_eq!(caption.len(), resp.checks.violations.len(), "caption lines: {caption:?}");
    for (line, v) in caption.iter().zip(&resp.checks.violations) {
        assert!(
            line.contains(&v.kind) && line.contains(&format!("leg {}", v.leg.unwrap() + 1)),
            "{line:?} vs {v:?}"
        );
    }
}

#[test]
fn an_evaluate_figure_bands_the_samples_that_break_the_force_limit() {
    // Home pose at rest, except samples 4..=7 with a large vertical acceleration: the forces
    // there exceed the robot's limit (checked below on the answer itself).
    let samples: Vec<String> = (0..12)
        .map(|k| {
            let az = if (4..=7).contains(&k) { 400.0 } else { 0.0 };
            format!(
                r#"{{"t":{},"pose":[0,0,0.930172230640337,0,0,0],"acceleration":[0,0,{az},0,0,0]}}"#,
                k as f64 * 0.1
            )
        })
        .collect();
    let text = format!(r#"{{"samples":[{}]}}"#, samples.join(","));
    let req: EvaluateRequest = api::from_json(&text).unwrap();
    let resp = api::evaluate(&Robots::builtin(), &req, 100).unwrap();
    let force_limit = Robot::paper().limits().force;
    let over: Vec<Vec<usize>> = (0..6)
        .map(|leg| (0..12).filter(|&k| resp.samples[k].force[leg].abs() > force_limit).collect())
        .collect();
    assert!(over.iter().any(|o| !o.is_empty()), "the accelerated samples break the force limit");
    // The same bands with and without the answer's violations group (`"include": []`: the
    // figure then reads the limits).
    let lean_text = format!(r#"{{"include":[],"samples":[{}]}}"#, samples.join(","));
    let lean = api::evaluate(&Robots::builtin(), &api::from_json(&lean_text).unwrap(), 100).unwrap();
    assert!(lean.samples[0].violations.is_none());
    for resp in [&resp, &lean] {
        let svg = plot::evaluate_svg(resp, &paper_limits());
        let doc = Document::parse(&svg).unwrap();
        let p = panel(&doc, "force");
        assert_eq!(all(p, "g", "hx-series").len(), 6);
        let bands = all(p, "rect", "hx-violation");
        for (leg, ks) in over.iter().enumerate() {
            let drawn: Vec<(f64, f64)> = bands
                .iter()
                .filter(|b| b.attribute("data-leg") == Some(&(leg + 1).to_string()))
                .map(|b| (num(b, "data-t-start"), num(b, "data-t-end")))
                .collect();
            let expected: Vec<(f64, f64)> = if ks.is_empty() {
                vec![]
            } else {
                assert_eq!(ks.len(), ks[ks.len() - 1] - ks[0] + 1, "leg {}: one run", leg + 1);
                vec![(resp.samples[ks[0]].t, resp.samples[*ks.last().unwrap()].t)]
            };
            assert_eq!(drawn, expected, "leg {}: force bands", leg + 1);
        }
    }
}

#[test]
fn decimation_keeps_a_spike_every_column_extreme_and_forced_samples() {
    let n = 100_000;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 1e-4).collect();
    let mut v: Vec<f64> = t.iter().map(|&x| (x * 3.0).sin()).collect();
    let spike = 54_321;
    v[spike] = 10.0;
    let dip = 7_777;
    v[dip] = -10.0;
    let mut keep = vec![false; n];
    let forced = 33_333; // an ordinary sample, flagged
    keep[forced] = true;
    let columns = 700;
    let (t0, t1) = (t[0], t[n - 1]);
    let idx = decimate(&t, &v, &keep, t0, t1, columns);
    assert!(idx.windows(2).all(|w| w[0] < w[1]), "indices ascending, no repeats");
    assert!(idx.len() <= 2 * columns + 1, "{} points for {columns} columns", idx.len());
    for k in [spike, dip, forced, 0, n - 1] {
        assert!(idx.contains(&k), "sample {k} was dropped");
    }
    // Each column's min and max survive (columns computed here from the times).
    let mut cols: std::collections::BTreeMap<usize, (usize, usize)> = Default::default();
    for k in 0..n {
        let c = (((t[k] - t0) / (t1 - t0)) * columns as f64).floor().min((columns - 1) as f64) as usize;
        let e = cols.entry(c).or_insert((k, k));
        if v[k] < v[e.0] {
            e.0 = k;
        }
        if v[k] > v[e.1] {
            e.1 = k;
        }
    }
    for (c, (lo, hi)) in cols {
        assert!(idx.contains(&lo) && idx.contains(&hi), "column {c}: extremes {lo}, {hi} dropped");
    }
    // Few samples: all kept.
    assert_eq!(decimate(&t[..100], &v[..100], &[], t0, t1, columns), (0..100).collect::<Vec<_>>());

    // Through the renderer: the spike is the topmost point of its series.
    let panel = Panel {
        quantity: "force".into(),
        heading: None,
        axis_title: "force τ (N)".into(),
        t: t.clone(),
        series: std::array::from_fn(|_| v.clone()),
        limits: vec![],
        bands: vec![Band {
            leg: 2,
            kind: "force".into(),
            t_start: t[forced],
            t_end: t[forced],
            samples: forced..forced + 1,
            refined: false,
        }],
        range: None,
    };
    let fig =
        Figure { title: "spike".into(), description: String::new(), panels: vec![panel], caption: vec![] };
    let svg = plot::render(&fig);
    assert!(svg.len() < 200_000, "decimated figure of 600k samples is {} bytes", svg.len());
    let doc = Document::parse(&svg).unwrap();
    let p = panel_of(&doc);
    let m = Mapping::of(p);
    for s in all(p, "g", "hx-series") {
        let pts = points(s);
        let top = pts.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        assert!(
            (top - m.y(10.0)).abs() <= 0.051,
            "leg {:?}: top {top}, spike at {}",
            s.attribute("data-leg"),
            m.y(10.0)
        );
        if s.attribute("data-leg") == Some("3") {
            assert!(
                pts.iter().any(|&(x, _)| (x - m.x(t[forced])).abs() <= 0.051),
                "the flagged sample is drawn"
            );
        }
    }
}

fn panel_of<'a, 'i>(doc: &'a Document<'i>) -> Node<'a, 'i> {
    all(doc.root(), "svg", "hx-plot")[0]
}

#[test]
fn ticks_step_by_one_two_or_five_times_a_power_of_ten() {
    let cases = [
        (0.0, 1.0),
        (0.3, 0.37),
        (-412.0, 398.0),
        (1e-7, 3.3e-7),
        (-0.0021, 0.0048),
        (12.0, 12.5),
        (0.0, 3.0),
    ];
    for (lo, hi) in cases {
        for extend in [true, false] {
            let ticks = nice_ticks(lo, hi, 5, extend);
            let e = ticks.step.log10().floor();
            let mantissa = ticks.step / 10f64.powf(e);
            assert!(
                [1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-9),
                "[{lo}, {hi}]: step {} is not 1, 2 or 5 x 10^k",
                ticks.step
            );
            assert!((2..=11).contains(&ticks.values.len()), "[{lo}, {hi}]: {} ticks", ticks.values.len());
            for w in ticks.values.windows(2) {
                assert!(
                    ((w[1] - w[0]) / ticks.step - 1.0).abs() < 1e-9,
                    "[{lo}, {hi}]: uneven ticks {:?}",
                    ticks.values
                );
            }
            for &v in &ticks.values {
                let q = v / ticks.step;
                assert!((q - q.round()).abs() < 1e-9, "[{lo}, {hi}]: tick {v} off the step grid");
            }
            let slack = 1e-9 * ticks.step;
            if extend {
                assert!(
                    ticks.first() <= lo + slack && ticks.last() >= hi - slack,
                    "[{lo}, {hi}]: {:?} do not enclose",
                    ticks.values
                );
                assert!(
                    ticks.first() > lo - ticks.step && ticks.last() < hi + ticks.step,
                    "[{lo}, {hi}]: {:?} overshoot",
                    ticks.values
                );
            } else {
                assert!(
                    ticks.first() >= lo - slack && ticks.last() <= hi + slack,
                    "[{lo}, {hi}]: {:?} leave the range",
                    ticks.values
                );
            }
        }
    }
    // Labels show the step's decimals and no "-0".
    let t = nice_ticks(-0.01, 0.01, 5, true);
    let labels: Vec<String> = t.values.iter().map(|&v| t.label(v)).collect();
    assert_eq!(labels, ["-0.010", "-0.005", "0.000", "0.005", "0.010"]);
}

#[test]
fn a_small_plan_matches_its_golden_figure() {
    let resp = plan_of(SMALL_PLAN);
    assert!(resp.checks.ok, "the small plan breaks nothing");
    let svg = plot::plan_svg(&resp, &paper_limits());
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/plot/small_plan.svg");
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        std::fs::write(&path, &svg).unwrap();
    }
    let golden =
        std::fs::read_to_string(&path).expect("tests/data/plot/small_plan.svg (UPDATE_GOLDEN=1 writes it)");
    if svg != golden {
        let line = svg
            .lines()
            .zip(golden.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(svg.lines().count().min(golden.lines().count()));
        panic!(
            "the figure differs from {} at line {}:\n  now:    {}\n  golden: {}\n(UPDATE_GOLDEN=1 rewrites it after a deliberate change)",
            path.display(),
            line + 1,
            svg.lines().nth(line).unwrap_or("<end>"),
            golden.lines().nth(line).unwrap_or("<end>")
        );
    }
    assert!(svg.len() < 100_000, "a 1.9 s plan's figure is {} bytes", svg.len());
}

#[test]
fn the_renderer_does_no_io_and_knows_no_wire_format() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/plot");
    let forbidden = [
        "std::fs",
        "std::io",
        "std::net",
        "tokio",
        "axum",
        "tonic",
        "serde",
        "async ",
        ".await",
        "println!",
        "eprintln!",
    ];
    let mut n = 0;
    for e in std::fs::read_dir(&root).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_none_or(|x| x != "rs") {
            continue; // fonts/
        }
        let text = std::fs::read_to_string(&path).unwrap();
        n += 1;
        for (k, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for w in forbidden {
                assert!(!code.contains(w), "{}:{}: `{w}` in the renderer", path.display(), k + 1);
            }
        }
    }
    assert!(n >= 3, "src/plot has {n} files");
}

// ---------------------------------------------------------------------------------------------
// The command line: `plan --svg`, `evaluate --svg`, `study --svg`, through the real binary.
// ---------------------------------------------------------------------------------------------

fn temp_dir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("hexaslide-plot-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ok_stdout(what: &str, o: &std::process::Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{what}: exit {:?}: {err}", o.status.code());
    String::from_utf8(o.stdout.clone()).unwrap()
}

#[test]
fn plan_and_evaluate_write_the_figure_beside_the_json() {
    let dir = temp_dir("cli");
    let req = dir.join("plan.json");
    std::fs::write(&req, BREAKING_PLAN).unwrap();
    let svg = dir.join("plan.svg");
    let plain = ok_stdout("plan", &super::cli::run(&["plan", "--input", req.to_str().unwrap()], ""));
    let with = ok_stdout(
        "plan --svg",
        &super::cli::run(&["plan", "--input", req.to_str().unwrap(), "--svg", svg.to_str().unwrap()], ""),
    );
    assert_eq!(with, plain, "--svg leaves the JSON as it is");
    let resp: PlanResponse = serde_json::from_str(&plain).unwrap();
    let figure = std::fs::read_to_string(&svg).expect("the figure is written");
    assert_eq!(
        figure,
        plot::plan_svg(&resp, &paper_limits()),
        "the file is the figure of the printed answer"
    );
    let doc = Document::parse(&figure).unwrap();
    assert_eq!(all(doc.root(), "svg", "hx-plot").len(), 4);
    assert!(!all(doc.root(), "rect", "hx-violation").is_empty(), "the violations are shaded");

    // With --csv too: the CSV on stdout, the same figure in the file.
    std::fs::remove_file(&svg).unwrap();
    let csv = ok_stdout(
        "plan --csv --svg",
        &super::cli::run(
            &["plan", "--input", req.to_str().unwrap(), "--csv", "--svg", svg.to_str().unwrap()],
            "",
        ),
    );
    assert!(csv.starts_with("t_s,x_m,y_m,z_m"), "CSV on stdout");
    assert_eq!(std::fs::read_to_string(&svg).unwrap(), figure);

    // evaluate --svg, from standard input.
    let ev = r#"{"samples":[{"t":0,"pose":[0,0,0.930172230640337,0,0,0]},{"t":0.1,"pose":[0.01,0,0.930172230640337,0,0,0]}]}"#;
    let esvg = dir.join("evaluate.svg");
    let out = ok_stdout(
        "evaluate --svg",
        &super::cli::run(&["evaluate", "--input", "-", "--svg", esvg.to_str().unwrap()], ev),
    );
    let resp: hexaslide::api::EvaluateResponse = serde_json::from_str(&out).unwrap();
    assert_eq!(resp.samples.len(), 2);
    assert_eq!(std::fs::read_to_string(&esvg).unwrap(), plot::evaluate_svg(&resp, &paper_limits()));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unwritable_figure_is_a_clean_error() {
    let dir = temp_dir("cli-bad");
    let req = dir.join("plan.json");
    std::fs::write(&req, SMALL_PLAN).unwrap();
    let bad = dir.join("no/such/dir/plan.svg");
    for args in [
        vec!["plan", "--input", req.to_str().unwrap(), "--svg", bad.to_str().unwrap()],
        vec!["evaluate", "--input", "-", "--svg", bad.to_str().unwrap()],
    ] {
        let o = super::cli::run(&args, r#"{"samples":[{"pose":[0,0,0.930172230640337,0,0,0]}]}"#);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.starts_with("error: writing ") && err.contains("plan.svg"), "{args:?}: {err:?}");
        assert!(o.stdout.is_empty(), "{args:?}: no partial answer");
    }
    // A bad request still names its field, and writes no figure.
    let good = dir.join("x.svg");
    let o = super::cli::run(
        &["evaluate", "--input", "-", "--svg", good.to_str().unwrap()],
        r#"{"samples":[{"pose":[0,0]}]}"#,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("samples[0].pose"));
    assert!(!good.exists(), "no figure for a refused request");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The CSV columns `prefix_1..6` of a study file.
fn csv_columns(text: &str, prefix: &str) -> (Vec<f64>, [Vec<f64>; 6]) {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let cols: Vec<usize> =
        (1..=6).map(|leg| header.iter().position(|h| *h == format!("{prefix}_{leg}")).unwrap()).collect();
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    (
        rows.iter().map(|r| r[0]).collect(),
        std::array::from_fn(|leg| rows.iter().map(|r| r[cols[leg]]).collect()),
    )
}

/// Every point of every series of `panel` is a sample (t, values[leg]) of the CSV, to 0.05 px.
fn assert_panel_draws(panel: Node, t: &[f64], values: &[Vec<f64>; 6], what: &str) {
    let m = Mapping::of(panel);
    for (leg, s) in all(panel, "g", "hx-series").into_iter().enumerate() {
        let pts = points(s);
        assert!(pts.len() >= 2, "{what} leg {}: drawn", leg + 1);
        let mut k = 0;
        for &(x, y) in &pts {
            while k < t.len() && !((m.x(t[k]) - x).abs() <= 0.051 && (m.y(values[leg][k]) - y).abs() <= 0.051)
            {
                k += 1;
            }
            assert!(k < t.len(), "{what} leg {}: point ({x}, {y}) is no CSV sample", leg + 1);
        }
    }
}

#[test]
fn study_writes_the_papers_figures_from_the_same_numbers_as_its_csv() {
    let dir = temp_dir("study");
    let (csv_dir, svg_dir) = (dir.join("csv"), dir.join("svg"));
    let out = ok_stdout(
        "study --svg",
        &super::cli::run(
            &["study", "--out", csv_dir.to_str().unwrap(), "--svg", svg_dir.to_str().unwrap()],
            "",
        ),
    );
    let mut names: Vec<String> =
        std::fs::read_dir(&svg_dir).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    names.sort();
    let mut expected = vec!["forces.svg".to_string()];
    for rpm in [20, 40, 60] {
        expected.push(format!("friction_{rpm}rpm.svg"));
        expected.push(format!("link_inertia_{rpm}rpm.svg"));
    }
    expected.sort();
    assert_eq!(names, expected);
    for n in &names {
        assert!(out.contains(&svg_dir.join(n).display().to_string()), "stdout names {n}");
    }
    let read = |n: &str| std::fs::read_to_string(svg_dir.join(n)).unwrap();
    let csv = |rpm: u32| std::fs::read_to_string(csv_dir.join(format!("circle_{rpm}rpm.csv"))).unwrap();

    // Figs. 7-8 style: (a) 20, (b) 40, (c) 60 rpm, one scale, the totals of the CSV.
    let text = read("forces.svg");
    let doc = Document::parse(&text).unwrap();
    let panels = all(doc.root(), "svg", "hx-plot");
    assert_eq!(panels.len(), 3);
    let scales: Vec<(f64, f64)> = panels.iter().map(|p| (Mapping::of(*p).v0, Mapping::of(*p).v1)).collect();
    assert!(scales.iter().all(|s| *s == scales[0]), "one scale: {scales:?}");
    for (p, (rpm, letter)) in panels.iter().zip([(20, 'a'), (40, 'b'), (60, 'c')]) {
        let heading = all(*p, "text", "hx-heading")[0].text().unwrap().to_string();
        assert_eq!(heading, format!("({letter}) {rpm} rpm"));
        let (t, v) = csv_columns(&csv(rpm), "total");
        assert_panel_draws(*p, &t, &v, &format!("forces {rpm} rpm"));
    }
    // Figs. 9-10: total and link inertia; Fig. 11: slider, universal and spherical friction.
    for rpm in [20, 60] {
        let c = csv(rpm);
        let text = read(&format!("link_inertia_{rpm}rpm.svg"));
        let doc = Document::parse(&text).unwrap();
        let panels = all(doc.root(), "svg", "hx-plot");
        let q: Vec<_> = panels.iter().map(|p| p.attribute("data-quantity").unwrap()).collect();
        assert_eq!(q, ["force", "link_inertia"]);
        let (t, v) = csv_columns(&c, "link_inertia");
        assert_panel_draws(panels[1], &t, &v, &format!("link inertia {rpm} rpm"));
        let text = read(&format!("friction_{rpm}rpm.svg"));
        let doc = Document::parse(&text).unwrap();
        let panels = all(doc.root(), "svg", "hx-plot");
        let q: Vec<_> = panels.iter().map(|p| p.attribute("data-quantity").unwrap()).collect();
        assert_eq!(q, ["slider_friction", "u_friction", "s_friction"]);
        for (p, prefix) in panels.iter().zip(["slider_friction", "u_friction", "s_friction"]) {
            let (t, v) = csv_columns(&c, prefix);
            assert_panel_draws(*p, &t, &v, &format!("{prefix} {rpm} rpm"));
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// The service: `Accept: image/svg+xml` on POST /v1/plan and /v1/evaluate, over real HTTP on
// loopback (the service tests' harness).
// ---------------------------------------------------------------------------------------------

/// An HTTP answer: status, headers, body.
pub(crate) struct Answer {
    pub(crate) status: u16,
    pub(crate) headers: hyper::HeaderMap,
    pub(crate) body: Vec<u8>,
}

impl Answer {
    pub(crate) fn header(&self, name: &str) -> &str {
        self.headers.get(name).and_then(|v| v.to_str().ok()).unwrap_or("")
    }

    fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }
}

/// `method url` with `headers` and `body`, over plain HTTP/1.1.
pub(crate) async fn call(method: &str, url: &str, headers: &[(&str, &str)], body: &str) -> Answer {
    use http_body_util::BodyExt;
    let client = hyper_util::client::legacy::Client::builder(hyper_util::rt::TokioExecutor::new())
        .build_http::<http_body_util::Full<bytes::Bytes>>();
    let mut req = hyper::Request::builder().method(method).uri(url);
    for (k, v) in headers {
        req = req.header(*k, *v);
    }
    // A JSON body says so (without tokens the server refuses other media types).
    if method == "POST" && !headers.iter().any(|(k, _)| k.eq_ignore_ascii_case("content-type")) {
        req = req.header("content-type", "application/json");
    }
    let req = req.body(http_body_util::Full::new(bytes::Bytes::from(body.to_string()))).unwrap();
    let res = client.request(req).await.unwrap_or_else(|e| panic!("{method} {url}: {e}"));
    let status = res.status().as_u16();
    let headers = res.headers().clone();
    let body = res.into_body().collect().await.unwrap().to_bytes().to_vec();
    Answer { status, headers, body }
}

const EVALUATE: &str = r#"{"samples":[{"t":0,"pose":[0,0,0.930172230640337,0,0,0]},{"t":0.1,"pose":[0.01,0,0.930172230640337,0,0,0]}]}"#;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_service_answers_the_figure_when_the_client_accepts_svg() {
    let s = super::service::start_default().await;
    let svg = [("accept", "image/svg+xml"), ("content-type", "application/json")];
    // Plan: the figure of the library's answer, as `plan --svg` writes it.
    let r = call("POST", &s.url("/v1/plan"), &svg, BREAKING_PLAN).await;
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.header("content-type"), "image/svg+xml");
    assert_eq!(r.header("vary"), "accept");
    assert_eq!(r.text(), plot::plan_svg(&plan_of(BREAKING_PLAN), &paper_limits()));
    // Without the header: the JSON, as before.
    let j = call("POST", &s.url("/v1/plan"), &[], BREAKING_PLAN).await;
    assert_eq!((j.status, j.header("content-type")), (200, "application/json"));
    let resp: PlanResponse = serde_json::from_slice(&j.body).unwrap();
    assert_eq!(resp, plan_of(BREAKING_PLAN));
    // Evaluate.
    let r = call("POST", &s.url("/v1/evaluate"), &svg, EVALUATE).await;
    assert_eq!((r.status, r.header("content-type")), (200, "image/svg+xml"), "{}", r.text());
    let req: EvaluateRequest = api::from_json(EVALUATE).unwrap();
    let lib = api::evaluate(&Robots::builtin(), &req, 100).unwrap();
    assert_eq!(r.text(), plot::evaluate_svg(&lib, &paper_limits()));
    Document::parse(&r.text()).expect("well-formed");

    // Negotiation: the figure only when asked for above JSON.
    for (accept, want_svg) in [
        ("image/svg+xml", true),
        ("text/html, image/svg+xml;q=0.9", true),
        ("application/json;q=0.5, image/svg+xml", true),
        ("image/svg+xml, application/json", true),
        ("application/json, image/svg+xml", false),
        ("*/*", false),
        ("image/*", true),
        ("application/json", false),
    ] {
        let r = call("POST", &s.url("/v1/plan"), &[("accept", accept)], SMALL_PLAN).await;
        let ct = if want_svg { "image/svg+xml" } else { "application/json" };
        assert_eq!((r.status, r.header("content-type")), (200, ct), "Accept: {accept}");
    }

    // Errors stay problem+json and name the field.
    for (path, body, status, field) in [
        ("/v1/plan", r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]}]}"#, 400, "waypoints"),
        (
            "/v1/plan",
            r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0,0,3,0,0,0]}]}"#,
            422,
            "waypoints[1].pose",
        ),
        ("/v1/evaluate", r#"{"samples":[{"pose":[0,0,0.93,0,0]}]}"#, 400, "samples[0].pose"),
        ("/v1/evaluate", r#"{"robot":"nope","samples":[{"pose":[0,0,0.93,0,0,0]}]}"#, 404, "robot"),
        ("/v1/plan", "not json", 400, ""),
    ] {
        let r = call("POST", &s.url(path), &svg, body).await;
        assert_eq!(r.status, status, "{path} {body}: {}", r.text());
        assert_eq!(r.header("content-type"), "application/problem+json", "{path} {body}");
        let p: serde_json::Value = serde_json::from_slice(&r.body).unwrap();
        assert_eq!(p["field"].as_str(), Some(field), "{path} {body}: {p}");
    }

    // The API description lists the figure as a second answer of both calls.
    let doc: serde_json::Value =
        serde_json::from_slice(&call("GET", &s.url("/openapi.json"), &[], "").await.body).unwrap();
    for path in ["/v1/plan", "/v1/evaluate"] {
        let content = &doc["paths"][path]["post"]["responses"]["200"]["content"];
        assert!(
            content["application/json"].is_object() && content["image/svg+xml"].is_object(),
            "{path}: {content}"
        );
        assert!(
            doc["paths"][path]["post"]["responses"]["400"]["content"]["application/problem+json"].is_object()
        );
    }
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_readme_figure_curls_answer_svg() {
    let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let curls: Vec<&str> = readme
        .lines()
        .map(str::trim)
        .filter(|l| l.starts_with("curl ") && l.contains("Accept: image/svg+xml"))
        .collect();
    assert!(!curls.is_empty(), "the README shows the Accept header");
    let s = super::service::start_default().await;
    for line in curls {
        let url = line.split_whitespace().find(|w| w.starts_with("http://127.0.0.1:8080")).unwrap();
        let path = &url["http://127.0.0.1:8080".len()..];
        let body = line.split("-d '").nth(1).and_then(|r| r.split('\'').next()).unwrap_or("");
        let r = call("POST", &s.url(path), &[("accept", "image/svg+xml")], body).await;
        assert_eq!(
            (r.status, r.header("content-type")),
            (200, "image/svg+xml"),
            "README: {line}: {}",
            r.text()
        );
        let text = r.text();
        let doc = Document::parse(&text).unwrap();
        assert_eq!(all(doc.root(), "svg", "hx-plot").len(), 4, "README: {line}");
    }
    // Every flag and header the figures add is documented.
    for needle in [
        "--svg FILE",
        "--svg DIR",
        "--png FILE",
        "--png DIR",
        "--features png",
        "Accept: image/svg+xml",
        "## Figures",
    ] {
        assert!(readme.contains(needle), "the README does not mention {needle:?}");
    }
    s.stop().await;
}

// ---------------------------------------------------------------------------------------------
// The page at `/`: its files over HTTP (headers, size, nothing from another origin, open under
// tokens while its API calls are not).
// ---------------------------------------------------------------------------------------------

const PAGE: [(&str, &str, &str); 3] = [
    ("/", "text/html; charset=utf-8", "web/index.html"),
    ("/app.js", "text/javascript; charset=utf-8", "web/app.js"),
    ("/app.css", "text/css; charset=utf-8", "web/app.css"),
];

#[test]
fn the_page_is_small_and_names_no_other_origin() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut total = 0;
    for (_, _, file) in PAGE {
        let text = std::fs::read_to_string(root.join(file)).unwrap();
        total += text.len();
        // The SVG namespace is a name, not a place the page loads from.
        let rest = text.replace("http://www.w3.org/2000/svg", "");
        for bad in ["http://", "https://", "//cdn", "<style", "style=", "onclick=", "onload=", "eval("] {
            assert!(!rest.contains(bad), "{file} contains {bad:?}");
        }
        if file.ends_with(".html") {
            // Only the page's own files, by path.
            for attr in ["src=\"", "href=\""] {
                for part in rest.split(attr).skip(1) {
                    let url = &part[..part.find('"').unwrap()];
                    assert!(url == "/app.js" || url == "/app.css", "{file} loads {url}");
                }
            }
            assert!(!rest.contains("<script>"), "no inline script");
        }
    }
    assert!(total < 60_000, "the page is {total} bytes (budget 60 KB)");
    // The test hooks exist.
    let html = std::fs::read_to_string(root.join("web/index.html")).unwrap();
    for id in ["request", "plan", "figure", "violations", "error", "token", "cursor-time", "readout"] {
        assert!(html.contains(&format!("id=\"{id}\"")), "index.html has no #{id}");
    }
    assert!(html.contains("<textarea id=\"request\""), "#request is a textarea");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_is_served_with_a_strict_policy_and_stays_open_under_tokens() {
    use hexaslide::service::Config;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = temp_dir("page-tokens");
    let (entry_secret, entry) =
        hexaslide::service::auth::mint("page", &[hexaslide::service::auth::Scope::Compute]).unwrap();
    std::fs::write(dir.join("tokens.toml"), entry).unwrap();
    let mut config = Config::default();
    config.auth.tokens_file = Some(dir.join("tokens.toml"));
    let s = super::service::start(config).await;
    for (path, media, file) in PAGE {
        let r = call("GET", &s.url(path), &[], "").await;
        assert_eq!(r.status, 200, "GET {path} without a token: {}", r.text());
        assert_eq!(r.header("content-type"), media, "{path}");
        assert_eq!(
            r.header("content-security-policy"),
            "default-src 'self'; frame-ancestors 'none'",
            "{path}"
        );
        assert_eq!(r.header("x-frame-options"), "DENY", "{path}");
        assert_eq!(r.header("cache-control"), "no-cache", "{path}");
        assert_eq!(r.header("x-content-type-options"), "nosniff", "{path}");
        assert_eq!(r.body, std::fs::read(root.join(file)).unwrap(), "{path} is {file}");
        let tag = r.header("etag").to_string();
        assert!(tag.starts_with('"') && tag.len() > 2, "{path}: ETag {tag:?}");
        let again = call("GET", &s.url(path), &[("if-none-match", &tag)], "").await;
        assert_eq!(again.status, 304, "{path} revalidated");
        assert!(again.body.is_empty());
        let other = call("GET", &s.url(path), &[("if-none-match", "\"other\"")], "").await;
        assert_eq!(other.status, 200, "{path}: another tag");
    }
    // The page's API call needs the token; with it, the figure.
    let r = call("POST", &s.url("/v1/plan"), &[("accept", "image/svg+xml")], SMALL_PLAN).await;
    assert_eq!(r.status, 401);
    assert_eq!(r.header("content-type"), "application/problem+json");
    let auth = format!("Bearer {entry_secret}");
    let r = call(
        "POST",
        &s.url("/v1/plan"),
        &[("accept", "image/svg+xml"), ("authorization", &auth)],
        SMALL_PLAN,
    )
    .await;
    assert_eq!((r.status, r.header("content-type")), (200, "image/svg+xml"), "{}", r.text());
    s.stop().await;
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// The page in a real browser: Debian's chromium through chromedriver (WebDriver), driven with
// fantoccini. Skipped with a message when no browser is installed, a failure under CI=true.
// On failure a screenshot and the page source are kept in the target tmp dir.
// ---------------------------------------------------------------------------------------------

/// The first of `names` found on PATH (or as an absolute path).
fn find_program(names: &[&str]) -> Option<std::path::PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    for n in names {
        let p = Path::new(n);
        if p.is_absolute() && p.is_file() {
            return Some(p.to_path_buf());
        }
        for dir in std::env::split_paths(&path) {
            let c = dir.join(n);
            if c.is_file() {
                return Some(c);
            }
        }
    }
    None
}

/// chromedriver, killed (it and its browser) on drop.
struct Driver(std::process::Child);

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

macro_rules! check {
    ($cond:expr, $($msg:tt)+) => {
        let ok: bool = $cond;
        if !ok {
            return Err(format!($($msg)+));
        }
    };
}

fn wd<T, E: std::fmt::Display>(what: &str, r: Result<T, E>) -> Result<T, String> {
    r.map_err(|e| format!("{what}: {e}"))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_plans_in_a_real_browser() {
    let ci = std::env::var("CI").is_ok_and(|v| v == "true");
    let (Some(driver), Some(browser)) = (
        find_program(&["chromedriver"]),
        find_program(&["chromium", "/usr/bin/chromium", "chromium-browser"]),
    ) else {
        assert!(!ci, "CI=true but no chromium and chromedriver (apt-get install chromium chromium-driver)");
        eprintln!("skipped: no chromium/chromedriver installed (apt-get install chromium chromium-driver)");
        return;
    };
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let _driver = Driver(
        std::process::Command::new(&driver)
            .arg(format!("--port={port}"))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("start chromedriver"),
    );
    let webdriver = format!("http://127.0.0.1:{port}");
    let start = std::time::Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err()
        || call("GET", &format!("{webdriver}/status"), &[], "").await.status != 200
    {
        assert!(start.elapsed().as_secs() < 20, "chromedriver did not start");
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    }
    let profile = temp_dir("chromium-profile");
    let mut caps = serde_json::Map::new();
    caps.insert(
        "goog:chromeOptions".into(),
        serde_json::json!({
            "binary": browser,
            "args": [
                "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--no-first-run", "--window-size=1400,1300", format!("--user-data-dir={}", profile.display())
            ]
        }),
    );
    let client = fantoccini::ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new())
        .capabilities(caps)
        .connect(&webdriver)
        .await
        .expect("a WebDriver session");
    let s = super::service::start_default().await;
    let result = browse(&client, &s.url("/")).await;
    if let Err(e) = &result {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("browser-artifacts");
        let _ = std::fs::create_dir_all(&dir);
        if let Ok(png) = client.screenshot().await {
            let _ = std::fs::write(dir.join("page.png"), png);
        }
        if let Ok(html) = client.source().await {
            let _ = std::fs::write(dir.join("page.html"), html);
        }
        eprintln!("browser test failed: {e}; screenshot and source in {}", dir.display());
    }
    let _ = client.close().await;
    s.stop().await;
    let _ = std::fs::remove_dir_all(&profile);
    if let Err(e) = result {
        panic!("{e}");
    }
}

async fn click(c: &fantoccini::Client, css: &str) -> Result<(), String> {
    let e = wd(css, c.find(fantoccini::Locator::Css(css)).await)?;
    wd(&format!("click {css}"), e.click().await)
}

async fn text_of(c: &fantoccini::Client, css: &str) -> Result<String, String> {
    let e = wd(css, c.find(fantoccini::Locator::Css(css)).await)?;
    wd(&format!("text of {css}"), e.text().await)
}

/// The page's journey; an error names the step.
async fn browse(c: &fantoccini::Client, url: &str) -> Result<(), String> {
    use fantoccini::Locator;
    use fantoccini::actions::{InputSource, MouseActions, PointerAction};
    use std::time::Duration;
    let wait = Duration::from_secs(20);
    wd("open /", c.goto(url).await)?;
    let request = wd("#request", c.wait().at_most(wait).for_element(Locator::Css("#request")).await)?;
    let text = wd("read #request", request.prop("value").await)?.unwrap_or_default();
    check!(text.contains("waypoints"), "#request holds an example request: {text:?}");

    // Paste a request that breaks limits, plan it.
    wd("clear #request", request.clear().await)?;
    wd("type the request", request.send_keys(BREAKING_PLAN).await)?;
    click(c, "#plan").await?;
    wd(
        "the force panel",
        c.wait().at_most(wait).for_element(Locator::Css("#figure svg.hx-plot[data-quantity=force]")).await,
    )?;
    let expected = plan_of(BREAKING_PLAN);
    for q in QUANTITIES {
        let n = wd(
            "series",
            c.find_all(Locator::Css(&format!("#figure svg.hx-plot[data-quantity={q}] g.hx-series"))).await,
        )?
        .len();
        check!(n == 6, "{q}: {n} series, expected 6");
    }
    let items = wd("#violations li", c.find_all(Locator::Css("#violations li")).await)?;
    check!(
        !items.is_empty() && items.len() == expected.checks.violations.len(),
        "{} violations listed, the answer has {}",
        items.len(),
        expected.checks.violations.len()
    );
    let first = wd("li text", items[0].text().await)?;
    let v0 = &expected.checks.violations[0];
    check!(
        first.contains(&format!("leg {}", v0.leg.unwrap() + 1))
            && first.contains(&v0.kind)
            && first.contains("t ="),
        "first violation {first:?} vs {v0:?}"
    );
    // Nothing left the origin.
    let resources = wd(
        "resources",
        c.execute(
            "return performance.getEntriesByType('resource').map(e => e.name).concat([location.href]);",
            vec![],
        )
        .await,
    )?;
    let origin = url.trim_end_matches('/');
    for r in resources.as_array().cloned().unwrap_or_default() {
        let r = r.as_str().unwrap_or("").to_string();
        check!(r.starts_with(origin), "a request left the origin {origin}: {r}");
    }

    // Hover: the cursor moves and its values follow.
    let frame =
        wd("frame", c.find(Locator::Css("#figure svg.hx-plot[data-quantity=force] rect.hx-frame")).await)?;
    let width: f64 = wd("frame width", c.execute("return document.querySelector('#figure svg.hx-plot[data-quantity=force] rect.hx-frame').getBoundingClientRect().width;", vec![]).await)?
        .as_f64()
        .unwrap_or(0.0);
    let mut seen = Vec::new();
    for dx in [-0.3, 0.3] {
        let m = MouseActions::new("mouse".into()).then(PointerAction::MoveToElement {
            element: frame.clone(),
            duration: None,
            x: (dx * width).round(),
            y: 0.0,
        });
        wd("hover", c.perform_actions(m).await)?;
        let t = text_of(c, "#cursor-time").await?;
        let force = wd(
            "readout",
            c.execute("return Array.from(document.querySelectorAll('#readout tbody tr')).map(r => r.cells[4].textContent);", vec![]).await,
        )?;
        let line = wd("cursor line", c.execute("return Array.from(document.querySelectorAll('#figure line.hx-cursor:not(.hx-hidden)')).map(l => l.getAttribute('x1'));", vec![]).await)?;
        check!(line.as_array().map_or(0, Vec::len) == 4, "a cursor line in each of the 4 panels: {line}");
        check!(force.as_array().map_or(0, Vec::len) == 6, "six legs' values: {force}");
        // The machine at the cursor: six rails, sliders and links, one platform; each drawn
        // link is as long as the robot's links (0.9 m), which holds only if the page's rail
        // positions and Eq. 1 agree with the service's inverse kinematics.
        let machine = wd(
            "machine",
            c.execute(
                "const m = document.getElementById('machine'); return [m.hidden, \
                 m.querySelectorAll('line.hx-rail').length, m.querySelectorAll('circle.hx-slider').length, \
                 m.querySelectorAll('polygon.hx-platform').length, \
                 Array.from(m.querySelectorAll('line.hx-link')).map(l => Number(l.dataset.length))];",
                vec![],
            )
            .await,
        )?;
        check!(machine[0] == false, "the machine view is shown at the cursor: {machine}");
        check!(machine[1] == 6 && machine[2] == 6 && machine[3] == 1, "rails, sliders, platform: {machine}");
        let lengths: Vec<f64> = machine[4]
            .as_array()
            .map(|v| v.iter().filter_map(serde_json::Value::as_f64).collect())
            .unwrap_or_default();
        check!(
            lengths.len() == 6 && lengths.iter().all(|l| (l - 0.9).abs() < 1e-9),
            "each drawn link is 0.9 m long: {lengths:?}"
        );
        seen.push((t, force, line));
    }
    // The README's screenshot of the page (HEXASLIDE_SCREENSHOTS=web/screenshots), cursor shown.
    if let Some(dir) = std::env::var_os("HEXASLIDE_SCREENSHOTS") {
        let png = wd("screenshot", c.screenshot().await)?;
        wd("write page.png", std::fs::write(Path::new(&dir).join("page.png"), png))?;
    }
    check!(
        seen[0].0 != seen[1].0 && seen[0].0.starts_with("t = "),
        "the cursor time follows the pointer: {seen:?}"
    );
    check!(seen[0].1 != seen[1].1, "the values follow the pointer: {seen:?}");
    // The cursor's time is the time under the pointer: left of the middle, before the middle.
    let tmid = 0.5 * (expected.samples[0].t + expected.samples.last().unwrap().t);
    let t_of = |s: &str| s.trim_start_matches("t = ").split(' ').next().and_then(|x| x.parse::<f64>().ok());
    check!(
        t_of(&seen[0].0).is_some_and(|t| t < tmid) && t_of(&seen[1].0).is_some_and(|t| t > tmid),
        "cursor times {seen:?} around {tmid}"
    );

    // A legend click hides the leg in every panel; a second shows it again.
    let legend = wd("legend", c.find(Locator::Css("#figure g.hx-legend-item[data-leg=\"2\"]")).await)?;
    let hidden = "return document.querySelectorAll('#figure g.hx-series[data-leg=\"2\"].hx-hidden').length;";
    wd("legend click", legend.click().await)?;
    check!(wd("hidden", c.execute(hidden, vec![]).await)?.as_u64() == Some(4), "leg 2 hidden in 4 panels");
    wd("legend click", legend.click().await)?;
    check!(wd("shown", c.execute(hidden, vec![]).await)?.as_u64() == Some(0), "leg 2 shown again");

    // Drag across a panel: every panel shows that time window; a double-click resets.
    let windows = "return Array.from(document.querySelectorAll('#figure g.hx-area')).map(a => [Number(a.dataset.t0), Number(a.dataset.t1)]);";
    let read_windows = |v: serde_json::Value| -> Vec<(f64, f64)> {
        v.as_array()
            .map(|a| {
                a.iter()
                    .map(|w| (w[0].as_f64().unwrap_or(f64::NAN), w[1].as_f64().unwrap_or(f64::NAN)))
                    .collect()
            })
            .unwrap_or_default()
    };
    let full = read_windows(wd("windows", c.execute(windows, vec![]).await)?);
    let (t0, t1) = (expected.samples[0].t, expected.samples.last().unwrap().t);
    check!(full.len() == 4 && full.iter().all(|&w| w == (t0, t1)), "full windows {full:?}");
    let at = |dx: f64| PointerAction::MoveToElement {
        element: frame.clone(),
        duration: None,
        x: (dx * width).round(),
        y: 0.0,
    };
    let dragging = MouseActions::new("mouse".into())
        .then(at(-0.3))
        .then(PointerAction::Down { button: fantoccini::actions::MOUSE_BUTTON_LEFT })
        .then(at(0.0))
        .then(PointerAction::Up { button: fantoccini::actions::MOUSE_BUTTON_LEFT });
    wd("drag", c.perform_actions(dragging).await)?;
    let zoomed = read_windows(wd("windows", c.execute(windows, vec![]).await)?);
    let span = t1 - t0;
    check!(
        zoomed.len() == 4
            && zoomed.iter().all(|&w| w == zoomed[0])
            && (zoomed[0].0 - (t0 + 0.2 * span)).abs() < 0.02 * span
            && (zoomed[0].1 - (t0 + 0.5 * span)).abs() < 0.02 * span,
        "after a drag over [0.2, 0.5] of the span: windows {zoomed:?} (full {t0}..{t1})"
    );
    let labels = wd(
        "zoom ticks",
        c.execute("return document.querySelectorAll('#figure g.hx-zoom-ticks text').length;", vec![]).await,
    )?;
    check!(labels.as_u64().unwrap_or(0) >= 8, "new time ticks on the zoomed panels: {labels}");
    // Clipped to the plot area, by a group outside the transform (a clip moves with its element).
    let clipped = wd(
        "clip",
        c.execute(
            "return Array.from(document.querySelectorAll('#figure g.hx-zoomed')).every(g => !g.hasAttribute('clip-path') && g.parentNode.hasAttribute('clip-path') && g.hasAttribute('transform'));",
            vec![],
        )
        .await,
    )?;
    check!(clipped.as_bool() == Some(true), "the zoomed groups are clipped outside their transform");
    let hover = MouseActions::new("mouse".into()).then(at(0.4));
    wd("hover zoomed", c.perform_actions(hover).await)?;
    let tz = t_of(&text_of(c, "#cursor-time").await?).unwrap_or(f64::NAN);
    let want = zoomed[0].0 + 0.9 * (zoomed[0].1 - zoomed[0].0);
    check!(
        (tz - want).abs() <= 0.03 * span,
        "the cursor maps the zoomed axis: {tz} s, expected about {want} s"
    );
    wd("double-click", c.execute("document.querySelector('#figure svg.hx-plot').dispatchEvent(new MouseEvent('dblclick', {bubbles: true}));", vec![]).await)?;
    let back = read_windows(wd("windows", c.execute(windows, vec![]).await)?);
    check!(back == full, "a double-click resets the windows: {back:?}");
    let _ = c.release_actions().await;

    // A violation click puts the cursor at its first time.
    wd("violation click", items[items.len() - 1].click().await)?;
    let t = text_of(c, "#cursor-time").await?;
    let last = &expected.checks.violations[items.len() - 1];
    let tc = t_of(&t).ok_or_else(|| format!("cursor time {t:?}"))?;
    check!(
        (tc - last.first_time).abs() <= expected.sample_period,
        "cursor at {tc} s, violation first at {} s",
        last.first_time
    );

    // The CSV download's content: a header and one row per sample.
    let csv = wd("csv", c.execute("return csv(state.answer);", vec![]).await)?;
    let csv = csv.as_str().unwrap_or("");
    check!(
        csv.starts_with("t,")
            && csv.lines().next().unwrap_or("").ends_with(",force_6")
            && csv.lines().count() == expected.samples.len() + 1,
        "CSV: {} lines",
        csv.lines().count()
    );

    // The address reproduces the plan.
    let here = wd("url", c.current_url().await)?.to_string();
    check!(here.contains("#request="), "the request is in the address: {here}");
    wd("leave", c.goto("about:blank").await)?;
    wd("come back", c.goto(&here).await)?;
    wd(
        "replanned",
        c.wait().at_most(wait).for_element(Locator::Css("#figure svg.hx-plot[data-quantity=force]")).await,
    )?;
    let again = wd("#violations li", c.find_all(Locator::Css("#violations li")).await)?.len();
    check!(again == expected.checks.violations.len(), "the link reproduces the plan: {again} violations");

    // A bad request shows the problem's title and field.
    let request = wd("#request", c.find(Locator::Css("#request")).await)?;
    wd("clear", request.clear().await)?;
    wd("type", request.send_keys(r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]}]}"#).await)?;
    click(c, "#plan").await?;
    let error = wd("#error", c.wait().at_most(wait).for_element(Locator::Css("#error:not([hidden])")).await)?;
    let e = wd("error text", error.text().await)?;
    check!(e.contains("Invalid input") && e.contains("waypoints"), "the error box: {e:?}");

    // A G-code program in place of the waypoints: the JSON follows, the plan has its blocks.
    // (G64 without P is planned as exact stops, with a warning.)
    let gcode = wd("#gcode", c.find(Locator::Css("#gcode")).await)?;
    wd("type G-code", gcode.send_keys("G21 G64 G1 X10 F600\nG2 X20 Y0 R5\nM30").await)?;
    let editor = wd("#request", c.find(Locator::Css("#request")).await)?;
    let text = wd("#request value", editor.prop("value").await)?.unwrap_or_default();
    let req: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("#request after G-code: {e}: {text}"))?;
    check!(
        req["gcode"].as_str().is_some_and(|g| g.starts_with("G21")) && req.get("waypoints").is_none(),
        "the G-code replaces the waypoints in the JSON: {req}"
    );
    click(c, "#plan").await?;
    let mut blocks = serde_json::Value::Null;
    for _ in 0..200 {
        blocks = wd(
            "blocks",
            c.execute(
                "return state.answer && state.answer.blocks ? state.answer.blocks.length : null;",
                vec![],
            )
            .await,
        )?;
        if blocks.is_u64() {
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    check!(blocks.as_u64().is_some_and(|n| n >= 2), "a G-code plan with its blocks: {blocks}");
    // Its warnings are listed, each with its field and line as the answer has them.
    let listed = wd(
        "warnings",
        c.execute(
            "return [state.answer.warnings.map(w => w.message), Array.from(document.querySelectorAll('#warnings li')).map(li => li.textContent)];",
            vec![],
        )
        .await,
    )?;
    let (want, got) = (
        listed[0].as_array().cloned().unwrap_or_default(),
        listed[1].as_array().cloned().unwrap_or_default(),
    );
    check!(
        !want.is_empty()
            && want.len() == got.len()
            && want
                .iter()
                .zip(&got)
                .all(|(w, g)| g.as_str().unwrap_or("").contains(w.as_str().unwrap_or("?"))),
        "the page lists the answer's warnings: {listed}"
    );
    check!(
        got[0].as_str().unwrap_or("").contains("gcode (line 1"),
        "a G-code warning names its line: {listed}"
    );
    // The program line at the cursor: over the arc's block, its text.
    let arc = wd(
        "the arc's block",
        c.execute("return state.answer.blocks.find(b => b.line === 2);", vec![]).await,
    )?;
    let tm = 0.5 * (arc["t_start"].as_f64().unwrap_or(f64::NAN) + arc["t_end"].as_f64().unwrap_or(f64::NAN));
    wd("cursor on the arc", c.execute(&format!("setCursor({tm});"), vec![]).await)?;
    let line = text_of(c, "#cursor-line").await?;
    check!(
        line.contains("G-code line 2") && line.contains("G2 X20 Y0 R5"),
        "the program line at the cursor: {line:?}"
    );

    // A long program whose samples at the request's period exceed the server's whole-body
    // limit: the page plans it at a period it chooses, and says so.
    let long: String = (0..6).map(|k| format!("G1 X{} F600\n", if k % 2 == 0 { 20 } else { 0 })).collect();
    let long =
        serde_json::json!({ "gcode": format!("G21 G61\n{long}M30"), "sample_period": 0.00001 }).to_string();
    let request = wd("#request", c.find(Locator::Css("#request")).await)?;
    wd("clear", request.clear().await)?;
    wd("clear G-code", gcode.clear().await)?;
    wd("type", request.send_keys(&long).await)?;
    click(c, "#plan").await?;
    let mut status = String::new();
    for _ in 0..300 {
        status = text_of(c, "#status").await?;
        if status.contains("samples over") {
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let period =
        wd("period", c.execute("return state.answer ? state.answer.sample_period : null;", vec![]).await)?;
    check!(
        status.contains("chosen by the page") && period.as_f64().is_some_and(|p| p > 0.00001),
        "the page chose a coarser period for the long program: {status:?}, period {period}"
    );
    check!(
        wd("error hidden", c.execute("return document.getElementById('error').hidden;", vec![]).await)?
            .as_bool()
            == Some(true),
        "the error box is gone after a good plan"
    );

    // The README's screenshot of a study figure: the browser renders forces.svg.
    if let Some(dir) = std::env::var_os("HEXASLIDE_SCREENSHOTS") {
        let robot = Robot::paper();
        let runs: Vec<_> = [20.0, 40.0, 60.0]
            .iter()
            .map(|&rpm| {
                (
                    rpm,
                    hexaslide::study::circle_study(&robot, rpm, hexaslide::kinematics::LinkModel::Slender)
                        .unwrap(),
                )
            })
            .collect();
        let (_, fig) = plot::study_figures(&runs).into_iter().next().unwrap();
        let file = temp_dir("screenshot").join("forces.svg");
        wd("write forces.svg", std::fs::write(&file, plot::render(&fig)))?;
        wd("open forces.svg", c.goto(&format!("file://{}", file.display())).await)?;
        let svg = wd("svg", c.find(Locator::Css("svg")).await)?;
        let png = wd("screenshot", svg.screenshot().await)?;
        wd("write study-forces.png", std::fs::write(Path::new(&dir).join("study-forces.png"), png))?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// PNG (feature `png`): resvg with the embedded font; without the feature, --png is refused.
// ---------------------------------------------------------------------------------------------

#[cfg(feature = "png")]
#[test]
fn a_figure_rasterises_with_its_own_font() {
    use resvg::tiny_skia::Pixmap;
    let resp = plan_of(BREAKING_PLAN);
    let svg = plot::plan_svg(&resp, &paper_limits());
    let png = plot::png::svg_to_png(&svg, 1.0).expect("the figure rasterises");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "a PNG");
    let doc = Document::parse(&svg).unwrap();
    let root = doc.root_element();
    let pix = Pixmap::decode_png(&png).unwrap();
    assert_eq!(
        (f64::from(pix.width()), f64::from(pix.height())),
        (num(&root, "width"), num(&root, "height"))
    );
    let at = |x: u32, y: u32| {
        let p = pix.pixel(x, y).unwrap().demultiply();
        (p.red(), p.green(), p.blue())
    };
    // The title is drawn (only the embedded font can draw it: no system font is loaded).
    let dark = (0..400).flat_map(|x| (4..22).map(move |y| (x, y))).filter(|&(x, y)| at(x, y).0 < 100).count();
    assert!(dark > 100, "the title's text is drawn: {dark} dark pixels");
    // The Okabe-Ito orange of leg 2 and the background white are there.
    let orange = (0..pix.width())
        .flat_map(|x| (0..pix.height()).map(move |y| (x, y)))
        .filter(|&(x, y)| {
            let (r, g, b) = at(x, y);
            r > 200 && (130..190).contains(&g) && b < 60
        })
        .count();
    assert!(orange > 50, "leg 2's orange: {orange} pixels");
    assert_eq!(at(2, pix.height() - 2), (255, 255, 255), "white background");
    // Twice the size at scale 2.
    let big = Pixmap::decode_png(&plot::png::svg_to_png(&svg, 2.0).unwrap()).unwrap();
    assert_eq!((big.width(), big.height()), (2 * pix.width(), 2 * pix.height()));
}

#[test]
fn png_on_the_command_line() {
    let dir = temp_dir("png");
    let req = dir.join("plan.json");
    std::fs::write(&req, SMALL_PLAN).unwrap();
    let png = dir.join("plan.png");
    let o = super::cli::run(&["plan", "--input", req.to_str().unwrap(), "--png", png.to_str().unwrap()], "");
    if cfg!(feature = "png") {
        let out = ok_stdout("plan --png", &o);
        assert!(out.starts_with('{'), "the JSON on stdout");
        let bytes = std::fs::read(&png).expect("the PNG is written");
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        // IHDR: width and height (big-endian) at bytes 16..24; twice the SVG's 800 px.
        assert_eq!(u32::from_be_bytes(bytes[16..20].try_into().unwrap()), 1600);
    } else {
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.starts_with("error: --png: ") && err.contains("--features png"), "{err:?}");
        assert!(o.stdout.is_empty() && !png.exists(), "refused before any work");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
