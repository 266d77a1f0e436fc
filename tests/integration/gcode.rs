//! G-code input (`src/gcode/`, issue 10): the lexical rules, every accepted and refused word
//! with its exact line:column, arcs in all planes and directions, the LinuxCNC radius rules,
//! equivalences as property tests (G91 = its G90 rewrite, inch = its mm twin, R form = IJK
//! form, the A/B/C conventions round-trip), golden files of CAM-style programs, and end to end:
//! a translated program plans, and the command line, HTTP and gRPC carry programs and their
//! errors. Expected values are computed here independently (sweeps from cross products, the
//! centre of an R arc from the chord, rotation matrices written out, the note's figures).

use std::path::Path;

use hexaslide::api::{self, Robots};
use hexaslide::gcode::{
    self, AngleConvention, Options, RapidMode, SourceKind, Translation, Units, WorkRotation,
};
use hexaslide::model::Pose;
use hexaslide::planner::path::{ArcPath, ArcSpec};
use hexaslide::planner::types::DEFAULT_RADIUS_TOLERANCE;
use hexaslide::planner::{Move, Waypoint};
use proptest::prelude::*;
use serde_json::Value;

const HOME: Pose = [0.0, 0.0, 0.930172230640337, 0.0, 0.0, 0.0];
const HZ: f64 = 0.930172230640337;
/// The paper machine's gravity (base z down).
const G: [f64; 3] = [0.0, 0.0, 9.81];

/// The interpreter's rules in a program frame whose axes are the base's (the identity work
/// rotation), so that a program coordinate reads as the base coordinate; the default work
/// frame (program +Z against gravity) is tested in `gcode_frame`.
fn opts() -> Options {
    Options { work_rotation: WorkRotation::IDENTITY, ..Options::new(HOME, G) }
}

fn tr_with(text: &str, o: &Options) -> Translation {
    gcode::translate(text, o).unwrap_or_else(|e| panic!("{e}\nprogram:\n{text}"))
}

fn tr(text: &str) -> Translation {
    tr_with(text, &opts())
}

fn error(text: &str) -> String {
    match gcode::translate(text, &opts()) {
        Ok(t) => panic!("accepted: {text:?} -> {:?}", t.waypoints),
        Err(e) => e.to_string(),
    }
}

fn assert_error(text: &str, want_prefix: &str) {
    let e = error(text);
    assert!(e.starts_with(want_prefix), "{text:?}: got {e:?}, want a message starting {want_prefix:?}");
}

fn near(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn assert_pose(got: &Pose, want: &Pose, tol: f64) {
    for k in 0..6 {
        assert!(near(got[k], want[k], tol), "pose[{k}]: got {got:?}, want {want:?}");
    }
}

/// The sweep (rad, in (0, 2π], + 2π per extra turn) of an arc waypoint from `from`, computed
/// from the cross product about its normal (independently of the planner).
fn sweep(from: &Pose, w: &Waypoint) -> f64 {
    let Move::Arc { center, normal, turns } = w.motion else { panic!("not an arc: {w:?}") };
    let n = normal;
    let nn = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let n = [n[0] / nn, n[1] / nn, n[2] / nn];
    let proj = |p: &Pose| {
        let v = [p[0] - center[0], p[1] - center[1], p[2] - center[2]];
        let h = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
        [v[0] - h * n[0], v[1] - h * n[1], v[2] - h * n[2]]
    };
    let (s, e) = (proj(from), proj(&w.pose));
    let c = [s[1] * e[2] - s[2] * e[1], s[2] * e[0] - s[0] * e[2], s[0] * e[1] - s[1] * e[0]];
    let mut a = (c[0] * n[0] + c[1] * n[1] + c[2] * n[2]).atan2(s[0] * e[0] + s[1] * e[1] + s[2] * e[2]);
    if a.abs() <= 1e-12 {
        // Start and end coincide in the plane: `turns` full turns.
        return std::f64::consts::TAU * f64::from(turns);
    }
    if a < 0.0 {
        a += std::f64::consts::TAU;
    }
    a + std::f64::consts::TAU * f64::from(turns)
}

fn arc_parts(w: &Waypoint) -> ([f64; 3], [f64; 3], u32) {
    match w.motion {
        Move::Arc { center, normal, turns } => (center, normal, turns),
        m => panic!("not an arc: {m:?}"),
    }
}

// ---------------------------------------------------------------------------------------------
// 1. Lexical rules
// ---------------------------------------------------------------------------------------------

#[test]
fn line_ends_lf_crlf_cr_count_physical_lines() {
    assert_error("G21\r\nG0 X1\rG0 X2\n\nG1 X[1]", "gcode:5:5: expressions ([...]) are not supported");
    let t = tr("G21\r\nG0 X1\rG0 X2\nM2\n");
    assert_eq!(t.waypoints.len(), 3);
    assert_eq!(t.source_map.iter().map(|e| e.line).collect::<Vec<_>>(), [2, 3]);
}

#[test]
fn spaces_tabs_case_and_split_numbers() {
    let t = tr("g21 g0 x 3\tY1 .5 z-\t2\nm2");
    assert_pose(&t.waypoints[1].pose, &[0.003, 0.0015, HZ - 0.002, 0.0, 0.0, 0.0], 1e-15);
    // Numbers are f64 from the text: X274.697210 keeps every digit.
    let t = tr("G21 G0 X274.697210\nM2");
    assert_eq!(t.waypoints[1].pose[0], 274.697210 * 1e-3);
    assert_error("G21 G0 X1.2.3", "gcode:1:12: the number of the X word has two decimal points");
    assert_error("G21 G0 X", "gcode:1:8: the X word has no number");
    assert_error("G21 G0 X Y1", "gcode:1:8: the X word has no number");
}

#[test]
fn n_numbers_first_on_the_line() {
    let t = tr("N10 G21\nN50.5 G0 X1\nM2");
    assert_eq!(t.source_map[0].n, Some(50.5));
    assert_error("G21 N5 G0 X1", "gcode:1:5: the N word must be the first word of the line");
}

#[test]
fn percent_opens_and_closes_the_program() {
    let t = tr("\n%\nG21 G0 X1\n%\nG0 X99 this is not even G-code\n");
    assert_eq!(t.waypoints.len(), 2);
    let w: Vec<_> = t.warnings.iter().map(|w| (w.code, w.line, w.count)).collect();
    assert_eq!(w, [("after_program_end", 5, 1)]);
    assert_error("G21\n%\n", "gcode:2:1: '%' only opens a program on its first line");
    assert_error("% G21", "gcode:1:1: '%' must be alone on its line");
    assert_error("G21 %", "gcode:1:5: '%' must be alone on its line");
    // No end at all: planned, with a warning at the last line.
    let t = tr("G21\nG0 X1\n");
    assert_eq!(t.warnings.iter().map(|w| (w.code, w.line)).collect::<Vec<_>>(), [("no_program_end", 2)]);
    // M30 ends it; what follows is ignored (a closing % silently).
    let t = tr("%\nG21 G0 X1\nM30\n%\n");
    assert!(t.warnings.is_empty(), "{:?}", t.warnings);
}

#[test]
fn comments() {
    let t = tr("(MSG, hello) G21 (é is fine in a comment) G0 X1 ; and (this) too\nM2");
    assert_eq!(t.waypoints.len(), 2);
    assert_error("G21 (a (b) c)", "gcode:1:8: nested comment");
    assert_error("G21\n G0 (abc", "gcode:2:5: unclosed comment");
}

#[test]
fn exponent_non_ascii_and_long_lines() {
    assert_error("G21 G0 X1e2", "gcode:1:10: E words are not supported");
    assert_error("G21 G0 X1 é", "gcode:1:11: non-ASCII character 'é' outside a comment");
    let long = format!("G21 ({})", "x".repeat(5000));
    assert_error(&long, "gcode:1:1: the line is 5006 bytes long, over the limit of 4096");
    assert_error("G21 G0 X1 = 2", "gcode:1:11: unexpected character '='");
    assert_error("G21 (c) 5", "gcode:1:9: a number without a letter ('5')");
    // Spaces inside a number are ignored, as LinuxCNC strips them: `G0 5` is G05.
    assert_error("G21 G0 5", "gcode:1:5: splines (G5) are not supported");
}

#[test]
fn repeated_letters_and_modal_group_conflicts() {
    assert_error("G21 G0 X1 X2", "gcode:1:11: two X words on one line");
    assert_error("G21 G0 G1 X1", "gcode:1:8: G0 and G1 are both in modal group 1 (motion)");
    assert_error("G20 G21", "gcode:1:5: G20 and G21 are both in modal group 6 (units)");
    assert_error("G17 G18", "gcode:1:5: G17 and G18 are both in modal group 2 (plane)");
    assert_error("G21 M3 M5", "gcode:1:8: M3 and M5 are in the same modal group");
    assert_error("G1.23", "gcode:1:1: G1.23 is not a valid G code");
    // Two G codes of different groups and several M codes of different groups are fine.
    tr("G21 G90 G94 G17 M3 M8 S100\nM2");
}

#[test]
fn g4_dwells_before_the_move_of_its_line() {
    let t = tr("G21 G1 F60\nG4 P1 X2\nM2");
    assert_eq!(t.waypoints.len(), 2);
    assert_eq!(t.waypoints[0].dwell, 1.0);
    assert_pose(&t.waypoints[1].pose, &[0.002, 0.0, HZ, 0.0, 0.0, 0.0], 1e-15);
    let kinds: Vec<_> = t.source_map.iter().map(|e| (e.waypoint, e.line, e.kind)).collect();
    assert_eq!(kinds, [(0, 2, SourceKind::Dwell(1.0)), (1, 2, SourceKind::Move)]);
    assert_error("G21 G4", "gcode:1:5: G4 needs a P word");
    assert_error("G21 G4 P-1", "gcode:1:8: the dwell must be >= 0 s");
    // Dwells add up at one waypoint; the waypoint is an exact stop.
    let t = tr("G21 G1 X1 F60\nG4 P0.5\nG4 P0.25\nM2");
    assert_eq!((t.waypoints[1].dwell, t.waypoints[1].blend_tolerance), (0.75, Some(0.0)));
}

// ---------------------------------------------------------------------------------------------
// 2. Every accepted and refused word
// ---------------------------------------------------------------------------------------------

#[test]
fn refused_characters_and_letters_at_their_column() {
    for (text, want) in [
        ("G21\nG0 X1\n#1=5", "gcode:3:1: parameters (#) are not supported"),
        ("G21 G0 X#1", "gcode:1:9: parameters (#) are not supported"),
        ("G21 G0 X[1+2]", "gcode:1:9: expressions ([...]) are not supported"),
        (
            "G21 G0 X sin[30]",
            "gcode:1:8: the X word has no number (functions and named words are not supported)",
        ),
        ("O100 sub", "gcode:1:1: O-word flow control (O100 sub) is not supported"),
        ("G21\n  o200 if [1]", "gcode:2:3: O-word flow control (O200 if) is not supported"),
        ("O<name> call", "gcode:1:1: O-word flow control (named O-words) is not supported"),
        ("/G21 G0 X1", "gcode:1:1: block delete (/) is not supported"),
        ("G21 G0 @1 ^90", "gcode:1:8: polar coordinates (@) are not supported"),
        ("G21 G0 U1", "gcode:1:8: U words are not supported (the axes are X Y Z A B C)"),
        ("G21 G0 V1", "gcode:1:8: V words are not supported"),
        ("G21 G0 W1", "gcode:1:8: W words are not supported"),
        ("G21 G1 X1 D2 F1", "gcode:1:11: D words (cutter compensation) are not supported"),
        ("G21 G1 X1 L2 F1", "gcode:1:11: L words (G10, canned cycles) are not supported"),
        ("G21 H1", "gcode:1:5: an H word without G43 is not supported"),
        ("G21 G0 X1\nO1001", "gcode:2:1: O words are not supported except a program number"),
        ("O1001 G21", "gcode:1:1: O words are not supported except a program number"),
        ("G21 G0 X1 Q2", "gcode:1:11: a Q word is only accepted with G64"),
        ("G21 G0 X1 P2", "gcode:1:11: a P word needs G4, G64 or an arc"),
        ("G21 G1 X1 I2 F1", "gcode:1:11: I word with no arc (G2 or G3) in force"),
        ("G21 G0 X1 R2", "gcode:1:11: R word with no arc"),
        ("G21 G1 X1 F0", "gcode:1:5: feed move with zero feed rate (F0 in force)"),
        ("G21 G1 X1 F-5", "gcode:1:11: the feed rate must be >= 0, got F-5"),
        ("G21 G64 P-1", "gcode:1:9: the G64 tolerance must be >= 0"),
    ] {
        assert_error(text, want);
    }
}

#[test]
fn refused_g_and_m_codes_at_their_column() {
    for (code, want) in [
        ("G5", "splines (G5) are not supported"),
        ("G5.1", "splines (G5.1) are not supported"),
        ("G7", "lathe diameter mode (G7) is not supported"),
        ("G8", "lathe diameter mode (G8) is not supported"),
        ("G10", "G10 (setting offsets and tool data) is not supported"),
        ("G28", "G28 is not supported (needs a machine home; post with safe retracts to clearance height)"),
        ("G28.1", "G28.1 is not supported"),
        ("G30", "G30 is not supported"),
        ("G33", "spindle-synchronised motion (G33) is not supported"),
        ("G33.1", "spindle-synchronised motion (G33.1) is not supported"),
        ("G38.2", "probing (G38.2) is not supported"),
        ("G41", "cutter radius compensation (G41) is not supported: post with compensation in computer"),
        ("G41.1", "cutter radius compensation (G41.1) is not supported"),
        ("G42", "cutter radius compensation (G42) is not supported"),
        ("G42.1", "cutter radius compensation (G42.1) is not supported"),
        ("G43.1", "dynamic tool length offset (G43.1) is not supported"),
        ("G43.2", "dynamic tool length offset (G43.2) is not supported"),
        ("G52", "coordinate offsets (G52) are not supported"),
        ("G53", "G53 is not supported (machine coordinates"),
        ("G55", "work offset G55 is not supported: only G54"),
        ("G59.3", "work offset G59.3 is not supported"),
        ("G68", "coordinate rotation (G68) is not supported"),
        ("G69", "coordinate rotation (G69) is not supported"),
        ("G73", "canned cycle G73 is not supported: expand the cycles in the CAM"),
        ("G76", "canned cycle G76 is not supported"),
        ("G81", "canned cycle G81 is not supported"),
        ("G89", "canned cycle G89 is not supported"),
        ("G92", "coordinate offsets (G92) are not supported"),
        ("G92.1", "coordinate offsets (G92.1) are not supported"),
        ("G93", "inverse-time feed (G93) is not supported: post with G94 feeds"),
        ("G95", "feed per revolution (G95) is not supported"),
        ("G96", "constant surface speed (G96) is not supported"),
        ("G17.1", "the UVW plane (G17.1) is not supported"),
        ("G18.1", "the UVW plane (G18.1) is not supported"),
        ("G19.1", "the UVW plane (G19.1) is not supported"),
        ("G12", "G12 is not supported"),
        ("G64.1", "G64.1 is not supported"),
        ("M48", "M48 is not supported"),
        ("M60", "M60 is not supported"),
        ("M62", "M62 is not supported"),
        ("M100", "M100 is not supported"),
    ] {
        assert_error(&format!("G21\nG17 {code} X0"), &format!("gcode:2:5: {want}"));
    }
}

#[test]
fn accepted_and_ignored_words_are_reported_once_with_first_line_and_count() {
    let text = "G21 G40 G49 G80 G54 G97 G98\nG99\nT1 M6\nS1000 M3\nM4\nM5\nM7\nM8\nM9\nG43 H1\nG0 X1\nM0\nM1\nS2000 M3\nG0 X2\nM0\nM2";
    let t = tr(text);
    let got: Vec<(String, usize, usize, usize)> = t
        .warnings
        .iter()
        .map(|w| (w.message.split(' ').next().unwrap().to_string(), w.line, w.column, w.count))
        .collect();
    let want: Vec<(String, usize, usize, usize)> = [
        ("G40", 1, 5, 1),
        ("G49", 1, 9, 1),
        ("G80", 1, 13, 1),
        ("G54", 1, 17, 1),
        ("G97", 1, 21, 1),
        ("G98", 1, 25, 1),
        ("G99", 2, 1, 1),
        ("T", 3, 1, 1),
        ("M6", 3, 4, 1),
        ("S", 4, 1, 2),
        ("M3", 4, 7, 2),
        ("M4", 5, 1, 1),
        ("M5", 6, 1, 1),
        ("M7", 7, 1, 1),
        ("M8", 8, 1, 1),
        ("M9", 9, 1, 1),
        ("G43", 10, 1, 1),
        ("M0", 12, 1, 2),
        ("M1", 13, 1, 1),
    ]
    .into_iter()
    .map(|(w, l, c, n)| (w.to_string(), l, c, n))
    .collect();
    assert_eq!(got, want);
    assert!(t.warnings.iter().all(|w| w.code == "ignored_word"));
    // M0 and M1 are exact stops.
    assert_eq!(t.waypoints[1].blend_tolerance, Some(0.0));
}

#[test]
fn axis_words_need_a_motion_mode_and_units() {
    assert_error("G21\nX1", "gcode:2:1: axis words with no motion mode in force");
    assert_error("G21 G0 X1\nG80\nX2", "gcode:3:1: axis words with no motion mode in force");
    assert_error("G0 X1", "gcode:1:4: a length before any units");
    // The option gives the units of a program that sets none.
    let o = Options { units: Some(Units::Inch), ..opts() };
    let t = tr_with("G0 X1\nM2", &o);
    assert_pose(&t.waypoints[1].pose, &[0.0254, 0.0, HZ, 0.0, 0.0, 0.0], 1e-15);
    // ... but the program's own units win.
    let t = tr_with("G21 G0 X1\nM2", &o);
    assert_eq!(t.waypoints[1].pose[0], 0.001);
    assert_error("G21 G1 X1", "gcode:1:5: feed move with zero feed rate (no F yet)");
    assert_error(
        "G21 G1 F100\nX1\nG0 X0\nG1\nX2 F0",
        "gcode:5:1: feed move with zero feed rate (F0 in force)",
    );
}

#[test]
fn moves_units_feeds_and_distance_modes() {
    let t = tr("G21 G90 G94\nG0 X10 Y-5 Z2\nG1 X20 F600\nG91 G1 X1 Y1\nG20 G90 G1 X1 F60\nG91 Z-0.5\nM2");
    let w = &t.waypoints;
    assert_pose(&w[1].pose, &[0.010, -0.005, HZ + 0.002, 0.0, 0.0, 0.0], 1e-15);
    assert_eq!((w[1].motion, w[1].feed, w[1].blend_tolerance), (Move::Linear, None, Some(0.0)));
    assert_pose(&w[2].pose, &[0.020, -0.005, HZ + 0.002, 0.0, 0.0, 0.0], 1e-15);
    assert!(near(w[2].feed.unwrap(), 0.6 / 60.0, 1e-15), "600 mm/min = 0.01 m/s");
    assert_pose(&w[3].pose, &[0.021, -0.004, HZ + 0.002, 0.0, 0.0, 0.0], 1e-15);
    assert_pose(&w[4].pose, &[0.0254, -0.004, HZ + 0.002, 0.0, 0.0, 0.0], 1e-15);
    // LinuxCNC's order of execution: F before G20 on its line, so F60 is mm/min (then kept).
    assert!(near(w[4].feed.unwrap(), 0.06 / 60.0, 1e-15), "60 mm/min");
    assert_pose(&w[5].pose, &[0.0254, -0.004, HZ + 0.002 - 0.0127, 0.0, 0.0, 0.0], 1e-15);
    // An F keeps its physical value across a unit change (LinuxCNC converts it).
    let t = tr("G21 F600\nG20 G1 X1\nM2");
    assert!(near(t.waypoints[1].feed.unwrap(), 0.01, 1e-15));
    // An F before any units takes the first units set (on its line, after it).
    let t = tr("F600 G21 G1 X1\nM2");
    assert!(near(t.waypoints[1].feed.unwrap(), 0.01, 1e-15));
    // G0 with rapid "slider" is the planner's rapid move.
    let o = Options { rapid: RapidMode::Slider, ..opts() };
    let t = tr_with("G21 G0 X1\nM2", &o);
    assert_eq!((t.waypoints[1].motion, t.waypoints[1].blend_tolerance), (Move::Rapid, None));
}

#[test]
fn zero_length_moves_are_dropped_with_a_warning() {
    let t = tr("G21 G0 Z9\nG0 Z9\nG1 Z9 F100\nG4 P1 Z9\nM2");
    assert_eq!(t.waypoints.len(), 2);
    assert_eq!(t.waypoints[1].dwell, 1.0);
    let w: Vec<_> = t.warnings.iter().map(|w| (w.code, w.line, w.column, w.count)).collect();
    assert_eq!(w, [("zero_length_move", 2, 1, 3)]);
}

#[test]
fn rotary_words_and_rotary_only_feed() {
    let t = tr("G21 G1 A10 B-20 C30 F100\nM2");
    let d = std::f64::consts::PI / 180.0;
    assert_pose(&t.waypoints[1].pose, &[0.0, 0.0, HZ, 10.0 * d, -20.0 * d, 30.0 * d], 1e-15);
    assert_eq!(t.waypoints[1].feed, None);
    assert_eq!(t.warnings[0].code, "rotary_feed");
    // With a translation the feed applies (to C's path).
    let t = tr("G21 G1 X1 A10 F100\nG91 A5\nM2");
    assert!(t.waypoints[1].feed.is_some());
    assert!(near(t.waypoints[2].pose[3], 15.0 * d, 1e-15));
}

#[test]
fn path_modes_set_the_corner_of_each_move() {
    let t = tr("G21 G1 F100\nX1\nG64 P0.05 X2\nY1\nG61 X3\nG64 P0.02\nG61.1 Y2\nG64 X4\nM2");
    let nm = |w: &Waypoint| w.blend_tolerance.map(|b| (b * 1e9).round() as i64);
    let b: Vec<_> = t.waypoints[1..].iter().map(nm).collect();
    assert_eq!(b, [None, Some(50_000), Some(50_000), Some(0), Some(0), Some(0)], "nm");
    assert_eq!(t.warnings.iter().map(|w| (w.code, w.line)).collect::<Vec<_>>(), [("plain_g64", 8)]);
    let o = Options { plain_g64_tolerance: Some(1e-4), ..opts() };
    let t = tr_with("G21 G64 G1 X1 F100\nM2", &o);
    assert_eq!(t.waypoints[1].blend_tolerance, Some(1e-4));
    assert!(t.warnings.is_empty());
    let t = tr("G21 G64 P0.01 Q0.005\nG1 X1 F100\nM2");
    assert_eq!(
        t.warnings.iter().map(|w| (w.code, w.line, w.column)).collect::<Vec<_>>(),
        [("g64_q_ignored", 1, 15)]
    );
    // A G0 is an exact stop at both ends, whatever the path mode.
    let t = tr("G21 G64 P1 G1 X1 F100\nX2\nG0 X3\nG1 X4\nM2");
    let b: Vec<_> = t.waypoints[1..].iter().map(nm).collect();
    assert_eq!(b, [Some(1_000_000), Some(0), Some(0), Some(1_000_000)]);
}

// ---------------------------------------------------------------------------------------------
// 3. Arcs
// ---------------------------------------------------------------------------------------------

/// `G21 G0` to (x, y, z), then `arc` (mm, program frame = base frame offsets of home).
fn arc_from(start: [f64; 3], arc: &str) -> (Pose, Waypoint) {
    let t = tr(&format!("G21 G0 X{} Y{} Z{}\nF100 {arc}\nM2", start[0], start[1], start[2]));
    // (A G0 to the start, home, is dropped.)
    let n = t.waypoints.len();
    (t.waypoints[n - 2].pose, t.waypoints[n - 1])
}

#[test]
fn arcs_in_all_planes_both_directions() {
    let deg = |a: f64| a.to_degrees();
    // (start, block, normal, sweep in degrees, end offset)
    for (start, block, normal, want) in [
        ([10.0, 0.0, 0.0], "G17 G3 X0 Y10 I-10 J0", [0.0, 0.0, 1.0], 90.0),
        ([10.0, 0.0, 0.0], "G17 G2 X0 Y10 I-10 J0", [0.0, 0.0, -1.0], 270.0),
        // G18: the plane's axis is +Y and G3 turns from Z towards X: X10 Z0 -> X0 Z10 about
        // the origin is the long way.
        ([10.0, 0.0, 0.0], "G18 G3 X0 Z10 I-10 K0", [0.0, 1.0, 0.0], 270.0),
        ([10.0, 0.0, 0.0], "G18 G2 X0 Z10 I-10 K0", [0.0, -1.0, 0.0], 90.0),
        ([0.0, 10.0, 0.0], "G19 G3 Y0 Z10 J-10 K0", [1.0, 0.0, 0.0], 90.0),
        ([0.0, 10.0, 0.0], "G19 G2 Y0 Z10 J-10 K0", [-1.0, 0.0, 0.0], 270.0),
    ] {
        let (from, w) = arc_from(start, block);
        let (center, n, turns) = arc_parts(&w);
        assert_eq!((n, turns), (normal, 0), "{block}");
        assert_pose(&[center[0], center[1], center[2], 0.0, 0.0, 0.0], &[0.0, 0.0, HZ, 0.0, 0.0, 0.0], 1e-15);
        assert!(near(deg(sweep(&from, &w)), want, 1e-9), "{block}: sweep {}", deg(sweep(&from, &w)));
    }
    // The planner sweeps G18 G3 the long way too: half-way it is at 135 degrees about +Y from
    // +X, that is at (-7.07, 0, -7.07) mm in the program; planned through the API, in the
    // paper machine's default work frame (program Y = base -y, Z = base -z): base z = HZ + r.
    let text = "G21 G0 X10\nG18 G3 X0 Z10 I-10 K0 F600\nM2";
    let plan = plan_program(text, "coordinate");
    let arc = plan.trajectory.pieces().iter().find(|p| p.kind == hexaslide::planner::PieceKind::Arc).unwrap();
    let mid = 0.5 * (arc.t_start + arc.t_end);
    let robot = hexaslide::model::Robot::paper();
    let p = plan.trajectory.state_at(&robot, mid).unwrap().pose;
    let r = 10.0e-3 * std::f64::consts::FRAC_1_SQRT_2;
    assert_pose(&p, &[-r, 0.0, HZ + r, 0.0, 0.0, 0.0], 1e-9);
}

#[test]
fn offsets_along_the_plane_axis_are_refused() {
    assert_error("G21 G17 G2 X1 Y1 I1 K1 F1", "gcode:1:21: K word given for an arc in the XY plane (G17)");
    assert_error("G21 G18 G2 X1 Z1 I1 J1 F1", "gcode:1:21: J word given for an arc in the ZX plane (G18)");
    assert_error("G21 G19 G2 Y1 Z1 J1 I1 F1", "gcode:1:21: I word given for an arc in the YZ plane (G19)");
    assert_error("G21 G2 X1 Y1 F1", "gcode:1:5: an arc needs I/J/K offsets (its centre) or R");
    assert_error("G21 G2 X1 Y1 R1 I1 F1", "gcode:1:17: an arc takes either R or I/J/K offsets, not both");
}

#[test]
fn radius_format_both_signs() {
    let s3 = 75f64.sqrt();
    for (block, centre) in [
        ("G2 X10 Y0 R10", [5.0, -s3]),
        ("G2 X10 Y0 R-10", [5.0, s3]),
        ("G3 X10 Y0 R10", [5.0, s3]),
        ("G3 X10 Y0 R-10", [5.0, -s3]),
    ] {
        let (from, w) = arc_from([0.0, 0.0, 0.0], block);
        let (c, _, _) = arc_parts(&w);
        assert!(near(c[0], centre[0] * 1e-3, 1e-15) && near(c[1], centre[1] * 1e-3, 1e-15), "{block}: {c:?}");
        let short = sweep(&from, &w) < std::f64::consts::PI;
        assert_eq!(short, !block.contains("R-"), "{block}: R > 0 is the short arc");
    }
    // A half circle (|R| = half chord), and R barely short of it (within 0.00127 mm).
    let (_, w) = arc_from([0.0, 0.0, 0.0], "G2 X10 Y0 R4.999");
    assert!(near(arc_parts(&w).0[1], 0.0, 1e-15));
    assert_error(
        "G21 G0 X0\nG2 X10 Y0 R4.998 F1",
        "gcode:2:1: radius-format arc: radius too small to reach the end point",
    );
    assert_error(
        "G21 G2 X0 Y0 R5 F1",
        "gcode:1:5: radius-format arc: the current point is the same as the end point",
    );
}

#[test]
fn full_circles_turns_and_helices() {
    // Offsets only: a full circle.
    let (from, w) = arc_from([10.0, 0.0, 0.0], "G2 I-10");
    assert_eq!((arc_parts(&w).2, w.pose), (1, from));
    // With the end given, and P turns.
    let (_, w) = arc_from([10.0, 0.0, 0.0], "G3 X10 Y0 I-10 J0 P3");
    assert_eq!(arc_parts(&w).2, 3);
    let (from, w) = arc_from([10.0, 0.0, 0.0], "G3 X0 Y10 I-10 P2");
    assert_eq!(arc_parts(&w).2, 1);
    assert!(near(sweep(&from, &w).to_degrees(), 450.0, 1e-9));
    assert_error(
        "G21 G0 X10\nG3 X0 Y10 I-10 P1.5 F1",
        "gcode:2:16: the arc's P (turn count) must be an integer >= 1",
    );
    assert_error("G21 G0 X10\nG3 X0 Y10 I-10 P0 F1", "gcode:2:16: the arc's P");
    // Helices in each plane: the third axis word is the end along the plane's axis.
    for (start, block, axis, rise) in [
        ([10.0, 0.0, 0.0], "G17 G3 X0 Y10 Z5 I-10", 2, 5.0),
        ([10.0, 0.0, 0.0], "G18 G2 X0 Z10 Y-3 I-10", 1, -3.0),
        ([0.0, 10.0, 0.0], "G19 G3 Y0 Z10 X2 J-10", 0, 2.0),
        ([10.0, 0.0, 0.0], "G17 G2 Z-1 I-10 P2", 2, -1.0),
    ] {
        let (from, w) = arc_from(start, block);
        assert!(near(w.pose[axis] - from[axis], rise * 1e-3, 1e-15), "{block}");
        let spec = ArcSpec {
            start: from,
            end: w.pose,
            center: arc_parts(&w).0,
            normal: arc_parts(&w).1,
            turns: arc_parts(&w).2,
            radius_tolerance: DEFAULT_RADIUS_TOLERANCE,
        };
        ArcPath::new(&spec).unwrap_or_else(|e| panic!("{block}: the planner refuses it: {e}"));
    }
}

#[test]
fn absolute_and_incremental_centres() {
    let (_, a) = arc_from([10.0, 0.0, 0.0], "G90.1 G3 X0 Y10 I0 J0");
    let (_, b) = arc_from([10.0, 0.0, 0.0], "G91.1 G3 X0 Y10 I-10");
    assert_eq!(a, b);
    assert_error(
        "G21 G90.1 G3 X0 Y10 I0 F1",
        "gcode:1:11: G90.1 (absolute arc centres) needs both in-plane offsets: J is missing",
    );
}

#[test]
fn zero_radius_arcs() {
    assert_error(
        "G21 G3 X0 Y0.001 I0.001 J0 F1",
        "gcode:1:5: zero-radius arc: start (0, 0, 0), centre (0.001, 0, 0)",
    );
}

/// LinuxCNC's rule with the arc's radii r1 and r2 (program units): start (r1, 0) about the
/// origin, end (0, r2).
fn mismatch(units: &str, r1: &str, r2: &str) -> Result<Translation, String> {
    let text = format!("{units} G0 X{r1} Y0\nG3 X0 Y{r2} I-{r1} J0 F10\nM2");
    gcode::translate(&text, &opts()).map_err(|e| e.to_string())
}

#[test]
fn linuxcnc_radius_mismatch_boundaries() {
    // t = 2 * 0.01 mm * sqrt 2 = 0.0282843 mm (inch: 0.0028284 in); accepted if e <= t, or if
    // e <= 100 t and e <= 0.1% of the larger radius.
    for (units, r1, r2, ok) in [
        // Small arcs: the absolute tolerance t binds.
        ("G21", "1", "1.028284", true),
        ("G21", "1", "1.028285", false),
        ("G20", "0.1", "0.1028284", true),
        ("G20", "0.1", "0.1028285", false),
        // Medium arcs: the 0.1 % of the larger radius binds (e/(r+e) = 0.001 at e = r/999).
        ("G21", "100", "100.1001", true),
        ("G21", "100", "100.1002", false),
        ("G20", "10", "10.01001", true),
        ("G20", "10", "10.01002", false),
        // Big arcs: 100 t binds (2.828427 mm, 0.2828427 in).
        ("G21", "5000", "5002.8284", true),
        ("G21", "5000", "5002.8285", false),
        ("G20", "500", "500.28284", true),
        ("G20", "500", "500.28285", false),
    ] {
        match mismatch(units, r1, r2) {
            Ok(t) if ok => {
                // The planner accepts what the translator accepts (same rule, in m).
                let w = &t.waypoints[2];
                let (center, normal, turns) = arc_parts(w);
                let spec = ArcSpec {
                    start: t.waypoints[1].pose,
                    end: w.pose,
                    center,
                    normal,
                    turns,
                    radius_tolerance: w.radius_tolerance.unwrap_or(DEFAULT_RADIUS_TOLERANCE),
                };
                ArcPath::new(&spec).unwrap_or_else(|e| panic!("{units} {r1} {r2}: planner: {e}"));
            }
            Err(e) if !ok => {
                assert!(
                    e.starts_with("gcode:2:1: radius to end of arc differs from radius to start by"),
                    "{units} {r1} {r2}: {e}"
                );
                assert!(e.contains(&format!("r1 = {r1}")), "{e}");
            }
            other => panic!("{units} r1 = {r1}, r2 = {r2}: expected ok = {ok}, got {other:?}"),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 4. Property tests
// ---------------------------------------------------------------------------------------------

/// Exact decimal text of `k / 10^places`.
fn dec(k: i64, places: u32) -> String {
    let p = 10i64.pow(places);
    let sign = if k < 0 { "-" } else { "" };
    format!("{sign}{}.{:0width$}", k.abs() / p, k.abs() % p, width = places as usize)
}

#[derive(Debug, Clone)]
enum Step {
    Line {
        rapid: bool,
        d: [i64; 3],
    },
    /// An arc from the current point about current + (i, j), by `quarter` quarter turns.
    Arc {
        ccw: bool,
        ij: [i64; 2],
        quarters: u8,
        dz: i64,
    },
}

fn step() -> impl Strategy<Value = Step> {
    prop_oneof![
        (any::<bool>(), prop::array::uniform3(-3000i64..3000)).prop_map(|(rapid, d)| Step::Line { rapid, d }),
        (any::<bool>(), prop::array::uniform2(-2000i64..2000), 1u8..4, -500i64..500)
            .prop_filter("radius >= 1 mm", |(_, ij, _, _)| ij[0].abs() + ij[1].abs() >= 100)
            .prop_map(|(ccw, ij, quarters, dz)| Step::Arc { ccw, ij, quarters, dz }),
    ]
}

/// The end of an arc step from `p` (hundredths of mm): the start rotated about the centre by
/// its quarter turns (exact in integers).
fn arc_end(p: [i64; 3], ij: [i64; 2], quarters: u8, ccw: bool, dz: i64) -> [i64; 3] {
    let c = [p[0] + ij[0], p[1] + ij[1]];
    let mut v = [-ij[0], -ij[1]];
    for _ in 0..quarters {
        v = if ccw { [-v[1], v[0]] } else { [v[1], -v[0]] };
    }
    [c[0] + v[0], c[1] + v[1], p[2] + dz]
}

/// The same moves as an incremental and an absolute program (hundredths of mm).
fn programs(steps: &[Step]) -> (String, String) {
    let mut inc = String::from("G21 G91 G91.1 F300\n");
    let mut abs = String::from("G21 G90 G91.1 F300\n");
    let mut p = [0i64; 3];
    for s in steps {
        let (code, end, ij) = match s {
            Step::Line { rapid, d } => {
                (if *rapid { "G0" } else { "G1" }, [p[0] + d[0], p[1] + d[1], p[2] + d[2]], None)
            }
            Step::Arc { ccw, ij, quarters, dz } => {
                (if *ccw { "G3" } else { "G2" }, arc_end(p, *ij, *quarters, *ccw, *dz), Some(*ij))
            }
        };
        let d = [end[0] - p[0], end[1] - p[1], end[2] - p[2]];
        let ijs = ij.map_or(String::new(), |ij| format!(" I{} J{}", dec(ij[0], 2), dec(ij[1], 2)));
        inc.push_str(&format!("{code} X{} Y{} Z{}{ijs}\n", dec(d[0], 2), dec(d[1], 2), dec(d[2], 2)));
        abs.push_str(&format!("{code} X{} Y{} Z{}{ijs}\n", dec(end[0], 2), dec(end[1], 2), dec(end[2], 2)));
        p = end;
    }
    (inc + "M2\n", abs + "M2\n")
}

fn assert_same_waypoints(a: &[Waypoint], b: &[Waypoint], tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: waypoint count");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert_pose(&x.pose, &y.pose, tol);
        match (x.motion, y.motion) {
            (
                Move::Arc { center: c1, normal: n1, turns: t1 },
                Move::Arc { center: c2, normal: n2, turns: t2 },
            ) => {
                assert_eq!((n1, t1), (n2, t2), "{what}: waypoint {i}");
                for k in 0..3 {
                    assert!(near(c1[k], c2[k], tol), "{what}: waypoint {i} centre {c1:?} vs {c2:?}");
                }
            }
            (m1, m2) => assert_eq!(m1, m2, "{what}: waypoint {i}"),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn g91_equals_its_g90_rewrite(steps in prop::collection::vec(step(), 1..12)) {
        let (inc, abs) = programs(&steps);
        let (a, b) = (tr(&inc), tr(&abs));
        assert_same_waypoints(&a.waypoints, &b.waypoints, 1e-12, "G91 vs G90");
        for (x, y) in a.waypoints.iter().zip(&b.waypoints) {
            prop_assert_eq!(x.feed, y.feed);
        }
    }

    #[test]
    fn an_inch_program_equals_its_mm_twin(steps in prop::collection::vec(step(), 1..12)) {
        // The same integers read as 1e-4 in (the inch program) and as 0.00254 mm (its twin).
        let (_, abs) = programs(&steps);
        let inch = abs.replace("G21", "G20").replace("F300", "F30");
        let mm_twin: String = abs
            .replace("F300", "F762")
            .split_inclusive('\n')
            .map(|line| {
                let mut out = String::new();
                for word in line.split(' ') {
                    let (l, v) = word.split_at(1);
                    let v = v.trim_end();
                    match (l, v.parse::<f64>()) {
                        ("X" | "Y" | "Z" | "I" | "J", Ok(_)) => {
                            let k: i64 = v.replace('.', "").parse().unwrap();
                            out.push_str(&format!("{l}{} ", dec(k * 254, 5)));
                        }
                        _ => out.push_str(&format!("{} ", word.trim_end())),
                    }
                }
                out.trim_end().to_string() + "\n"
            })
            .collect();
        // Read the inch integers at 1e-4 in: hundredths -> ten-thousandths by moving the point.
        let inch: String = inch
            .split_inclusive('\n')
            .map(|line| {
                line.split(' ')
                    .map(|word| {
                        let (l, v) = word.split_at(1);
                        let v = v.trim_end();
                        match l {
                            "X" | "Y" | "Z" | "I" | "J" => {
                                let k: i64 = v.replace('.', "").parse().unwrap();
                                format!("{l}{}", dec(k, 4))
                            }
                            _ => word.trim_end().to_string(),
                        }
                    })
                    .collect::<Vec<_>>()
                    .join(" ")
                    + "\n"
            })
            .collect();
        let (a, b) = (tr(&inch), tr(&mm_twin));
        assert_same_waypoints(&a.waypoints, &b.waypoints, 1e-12, "inch vs mm");
        for (x, y) in a.waypoints.iter().zip(&b.waypoints) {
            match (x.feed, y.feed) {
                (Some(f), Some(g)) => prop_assert!(near(f, g, 1e-15)),
                (f, g) => prop_assert_eq!(f, g),
            }
        }
    }

    #[test]
    fn the_r_form_equals_the_ijk_form(
        d in prop::array::uniform2(-2000i64..2000),
        extra in 1i64..3000,
        negative in any::<bool>(),
        ccw in any::<bool>(),
    ) {
        prop_assume!(d[0].abs() + d[1].abs() > 10);
        let (dx, dy) = (d[0] as f64 / 100.0, d[1] as f64 / 100.0);
        let chord = dx.hypot(dy);
        let r = 0.5 * chord + extra as f64 / 100.0;
        let r_signed = if negative { -r } else { r };
        // The centre: on the chord's bisector, right of start -> end for G2 with R > 0 (and G3
        // with R < 0), left otherwise.
        let h = (r * r - 0.25 * chord * chord).sqrt();
        let right = [dy / chord, -dx / chord];
        let side = if ccw != (r_signed > 0.0) { 1.0 } else { -1.0 };
        let c = [0.5 * dx + side * h * right[0], 0.5 * dy + side * h * right[1]];
        let code = if ccw { "G3" } else { "G2" };
        let end = format!("X{} Y{}", dec(d[0], 2), dec(d[1], 2));
        let rform = tr(&format!("G21\n{code} {end} R{r_signed} F100\nM2"));
        let ijk = tr(&format!("G21\n{code} {end} I{:.12} J{:.12} F100\nM2", c[0], c[1]));
        assert_same_waypoints(&rform.waypoints, &ijk.waypoints, 1e-12, "R vs IJK");
        let (centre, _, _) = arc_parts(&rform.waypoints[1]);
        prop_assert!(near(centre[0], c[0] * 1e-3, 1e-12) && near(centre[1], c[1] * 1e-3, 1e-12));
        let long = sweep(&rform.waypoints[0].pose, &rform.waypoints[1]) > std::f64::consts::PI;
        prop_assert_eq!(long, negative);
    }

    #[test]
    fn angle_conventions_round_trip(
        psi in -1.3f64..1.3,
        theta in -3.0f64..3.0,
        phi in -3.0f64..3.0,
    ) {
        let r = pose_matrix(psi, theta, phi);
        // A, B, C of the same rotation, written out for each convention.
        let rpy = [r[2][1].atan2(r[2][2]), (-r[2][0]).asin(), r[1][0].atan2(r[0][0])];
        let uvw = [(-r[1][2]).atan2(r[2][2]), r[0][2].asin(), (-r[0][1]).atan2(r[0][0])];
        for (conv, abc) in [(AngleConvention::LinuxcncRpy, rpy), (AngleConvention::PiUvw, uvw), (AngleConvention::Direct, [psi, theta, phi])] {
            let o = Options { angles: conv, ..opts() };
            let [a, b, c] = abc.map(f64::to_degrees);
            let t = tr_with(&format!("G21 G0 A{a:.12} B{b:.12} C{c:.12}\nM2"), &o);
            let p = t.waypoints[1].pose;
            for (got, want) in [(p[3], psi), (p[4], theta), (p[5], phi)] {
                prop_assert!(near(got, want, 1e-9), "{conv:?}: {:?} vs {:?}", &p[3..], [psi, theta, phi]);
            }
        }
    }
}

fn rot(axis: usize, a: f64) -> [[f64; 3]; 3] {
    let (s, c) = a.sin_cos();
    match axis {
        0 => [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]],
        1 => [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
        _ => [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
    }
}

fn mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

/// Our convention, R = R_Y(theta) R_X(psi) R_Z(phi) (conventions.md).
fn pose_matrix(psi: f64, theta: f64, phi: f64) -> [[f64; 3]; 3] {
    mul(&rot(1, theta), &mul(&rot(0, psi), &rot(2, phi)))
}

#[test]
fn the_notes_conversion_figures() {
    for (abc, rpy, uvw) in [
        ("A3 B-4 C45", [0.0863721, -0.0122967, 0.7866956], [0.0522322, -0.0699087, 0.7817424]),
        ("A10 B20 C30", [-0.0180293, 0.3882658, 0.4892032], [0.1639089, 0.3540149, 0.5838332]),
    ] {
        for (conv, want) in [(AngleConvention::LinuxcncRpy, rpy), (AngleConvention::PiUvw, uvw)] {
            let t = tr_with(&format!("G21 G0 {abc}\nM2"), &Options { angles: conv, ..opts() });
            let p = t.waypoints[1].pose;
            for k in 0..3 {
                assert!(near(p[3 + k], want[k], 5e-8), "{abc} {conv:?}: {:?}", &p[3..]);
            }
        }
    }
    // psi at 90 degrees has no theta and phi.
    let o = Options { angles: AngleConvention::PiUvw, ..opts() };
    let e = gcode::translate("G21 G0 A90\nM2", &o).unwrap_err().to_string();
    assert!(e.starts_with("gcode:1:5: A90 B0 C0 gives psi = 90"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// 5. Golden files
// ---------------------------------------------------------------------------------------------

fn data(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/gcode").join(name)
}

/// The translation JSON (`hexaslide gcode --pretty`) of a program file.
fn translation_json(name: &str) -> String {
    let text = std::fs::read_to_string(data(name)).unwrap();
    let req = api::gcode::TranslateRequest { robot: Default::default(), gcode: text, gcode_options: None };
    let resp =
        api::gcode::translate(&Robots::builtin(), &req, None).unwrap_or_else(|e| panic!("{name}: {e}"));
    serde_json::to_string_pretty(&resp).unwrap() + "\n"
}

#[test]
fn golden_files_are_byte_stable() {
    for name in ["freecad_mm", "freecad_inch", "fusion_planes"] {
        let got = translation_json(&format!("{name}.ngc"));
        let path = data(&format!("{name}.json"));
        if std::env::var_os("HEXASLIDE_UPDATE_GOLDEN").is_some() {
            std::fs::write(&path, &got).unwrap();
        }
        let want = std::fs::read_to_string(&path).unwrap_or_else(|_| {
            panic!("{} is missing (HEXASLIDE_UPDATE_GOLDEN=1 writes it)", path.display())
        });
        assert!(got == want, "{name}: the translation differs from {}", path.display());
        // Twice the same bytes.
        assert_eq!(got, translation_json(&format!("{name}.ngc")));
    }
}

#[test]
fn the_inch_job_is_the_mm_job_within_half_the_last_digit() {
    let read = |n: &str| tr(&std::fs::read_to_string(data(n)).unwrap());
    let (mm, inch) = (read("freecad_mm.ngc"), read("freecad_inch.ngc"));
    assert_same_waypoints(&mm.waypoints, &inch.waypoints, 1.3e-6, "mm vs inch job");
    for (a, b) in mm.waypoints.iter().zip(&inch.waypoints) {
        match (a.blend_tolerance, b.blend_tolerance) {
            (Some(x), Some(y)) => assert!(near(x, y, 1.3e-6)),
            (x, y) => assert_eq!(x, y),
        }
    }
    assert_eq!(
        mm.source_map.iter().map(|e| e.line).collect::<Vec<_>>(),
        inch.source_map.iter().map(|e| e.line).collect::<Vec<_>>()
    );
}

#[test]
fn the_fusion_job_switches_planes() {
    let t = tr(&std::fs::read_to_string(data("fusion_planes.ngc")).unwrap());
    let normals: Vec<_> = t
        .waypoints
        .iter()
        .filter_map(|w| match w.motion {
            Move::Arc { normal, turns, .. } => Some((normal, turns)),
            _ => None,
        })
        .collect();
    assert_eq!(
        normals,
        [
            ([0.0, 0.0, 1.0], 2),
            ([0.0, -1.0, 0.0], 0),
            ([0.0, 0.0, 1.0], 0),
            ([0.0, 0.0, 1.0], 0),
            ([-1.0, 0.0, 0.0], 0)
        ]
    );
    // Every arc sweeps a quarter turn, except the two-turn helix.
    let mut prev = t.waypoints[0].pose;
    for w in &t.waypoints[1..] {
        if let Move::Arc { turns, .. } = w.motion {
            let want = if turns == 2 { 720.0 } else { 90.0 };
            assert!(near(sweep(&prev, w).to_degrees(), want, 1e-9), "{w:?}");
        }
        prev = w.pose;
    }
    let n: Vec<_> = t.source_map.iter().map(|e| e.n.unwrap()).collect();
    assert_eq!(n, [40.0, 45.0, 50.0, 55.0, 60.0, 65.0, 70.0, 75.0, 80.0, 85.0, 90.0, 100.0, 110.0]);
    assert!(t.warnings.iter().any(|w| w.code == "zero_length_move" && w.line == 23));
}

// ---------------------------------------------------------------------------------------------
// 6. End to end
// ---------------------------------------------------------------------------------------------

fn plan_program(text: &str, timing: &str) -> hexaslide::planner::plan::Plan {
    let req = plan_request(text, timing);
    let p = api::plan::prepare_plan(&Robots::builtin(), &req, api::plan::MAX_SAMPLES, None).unwrap();
    p.plan().unwrap_or_else(|e| panic!("{e}"))
}

fn plan_request(text: &str, timing: &str) -> api::plan::PlanRequest {
    let limits = if timing == "coordinate" {
        r#","limits":{"velocity":[0.2,0.2,0.2,1,1,1],"acceleration":[2,2,2,10,10,10]}"#
    } else {
        ""
    };
    let json =
        format!(r#"{{"gcode":{},"timing":"{timing}","sample_period":0.01{limits}}}"#, Value::from(text));
    api::from_json(&json).unwrap()
}

#[test]
fn a_translated_program_plans_and_its_blocks_tile_the_time() {
    let text = std::fs::read_to_string(data("freecad_mm.ngc")).unwrap();
    let req = plan_request(&text, "machine");
    let p = api::plan::prepare_plan(&Robots::builtin(), &req, api::plan::MAX_SAMPLES, None).unwrap();
    let plan = p.plan().unwrap_or_else(|e| panic!("{e}"));
    let resp = p.response(&plan);
    assert!(resp.checks.ok, "{:?}", resp.checks.violations);
    let blocks = resp.blocks.as_ref().unwrap();
    let lines: Vec<_> = blocks.iter().map(|b| b.line).collect();
    // Line 18 (G0 X0 Y0, at X0 Y0 already) does not move.
    assert_eq!(lines, [17, 19, 20, 21, 22, 23, 24, 25, 26]);
    assert_eq!(blocks[0].t_start, 0.0);
    assert_eq!(blocks.last().unwrap().t_end, resp.duration);
    for w in blocks.windows(2) {
        assert_eq!(w[0].t_end, w[1].t_start, "contiguous");
        assert!(w[0].t_end > w[0].t_start, "{w:?}");
    }
    // A block ends at its waypoint; in a blended chain (G64 P0.01) where the path passes the
    // corner, the middle of its blend: 0.01 mm / cos 45° from a right-angle corner.
    let robot = hexaslide::model::Robot::paper();
    let tr = p.gcode.as_ref().unwrap();
    for (b, e) in blocks.iter().zip(tr.source_map.iter()) {
        let at = plan.trajectory.state_at(&robot, b.t_end).unwrap().pose;
        let want = tr.waypoints[e.waypoint].pose;
        let d: f64 = (0..3).map(|k| (at[k] - want[k]).powi(2)).sum::<f64>().sqrt();
        assert!(d <= 0.0142e-3, "line {}: {d} m from its waypoint", b.line);
    }
    // The G-code warnings come first, with line, column and count.
    assert_eq!((resp.warnings[0].field.as_str(), resp.warnings[0].line), ("gcode", Some(5)));
}

#[test]
fn dwell_blocks_and_feed_caps() {
    let text = "G21 G1 X5 F600\nG4 P0.5\nG4 P0.25 X10\nG0 X0\nM2";
    let mut req = plan_request(text, "coordinate");
    req.limits.as_mut().unwrap().feed = Some(0.005);
    let p = api::plan::prepare_plan(&Robots::builtin(), &req, api::plan::MAX_SAMPLES, None).unwrap();
    // min(F, limits.feed) on feed moves; none on the G0 (and none on the path).
    let feeds: Vec<_> = p.input.waypoints.iter().map(|w| w.feed).collect();
    assert_eq!(feeds, [None, Some(0.005), Some(0.005), None]);
    assert_eq!(p.input.limits.feed, None);
    let plan = p.plan().unwrap();
    let r = p.response(&plan);
    let b: Vec<_> = r.blocks.unwrap().iter().map(|b| (b.line, b.t_end - b.t_start)).collect();
    assert_eq!(b.iter().map(|x| x.0).collect::<Vec<_>>(), [1, 2, 3, 4]);
    assert!(near(b[1].1, 0.5, 1e-12), "{b:?}");
    assert!(b[2].1 > 0.25, "the dwell and the move of line 3: {b:?}");
}

#[test]
fn a_planner_error_names_the_program_line() {
    for (block, field) in [("N70 G0 X2000", "waypoints[2].pose"), ("N70 G0 A80", "waypoints[2].pose")] {
        let req = plan_request(&format!("G21\nG0 X1\n{block}\nM2"), "machine");
        let e = api::plan::run_plan(&Robots::builtin(), &req, api::plan::MAX_SAMPLES).unwrap_err();
        assert_eq!(e.field, field, "{e}");
        assert_eq!((e.line, e.column), (Some(3), Some(5)));
        assert!(e.message.ends_with("(gcode:3:5, N70: the move of line 3)"), "{e}");
    }
    // Exactly one of waypoints and gcode.
    let both: api::plan::PlanRequest = api::from_json(
        r#"{"gcode":"G21 G0 X1","waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0,0,0.94,0,0,0]}]}"#,
    )
    .unwrap();
    let e = api::plan::run_plan(&Robots::builtin(), &both, 10).unwrap_err();
    assert_eq!((e.field.as_str(), e.message.as_str()), ("gcode", "give either waypoints or gcode, not both"));
    let none: api::plan::PlanRequest = api::from_json("{}").unwrap();
    let e = api::plan::run_plan(&Robots::builtin(), &none, 10).unwrap_err();
    assert_eq!(e.field, "waypoints");
    let e = api::plan::run_plan(&Robots::builtin(), &plan_request("G21 (nothing)\nM2", "machine"), 10)
        .unwrap_err();
    assert_eq!(e.to_string(), "gcode: the program has no move and no dwell: nothing to plan");
    // A program of dwells only plans (its blocks are the dwells).
    let r = api::plan::run_plan(&Robots::builtin(), &plan_request("G4 P0.5\nG4 P0.25\nM2", "machine"), 1000)
        .unwrap();
    assert_eq!(r.duration, 0.75);
    let b: Vec<_> = r.blocks.unwrap().iter().map(|b| (b.line, b.t_start, b.t_end)).collect();
    assert_eq!(b, [(1, 0.0, 0.5), (2, 0.5, 0.75)]);
    let e =
        api::plan::run_plan(&Robots::builtin(), &plan_request("G21\n  G1 X1", "machine"), 10).unwrap_err();
    assert_eq!(e.to_string(), "gcode:2:3: feed move with zero feed rate (no F yet)");
    let bad: Result<api::plan::PlanRequest, _> =
        api::from_json(r#"{"gcode":"M2","gcode_options":{"units":"cm"}}"#);
    assert_eq!(bad.unwrap_err().field, "gcode_options.units");
}

// ---------------------------------------------------------------------------------------------
// 7. Command line
// ---------------------------------------------------------------------------------------------

use super::cli::run;

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn cli_gcode_prints_the_translation() {
    let file = data("fusion_planes.ngc");
    let o = run(&["gcode", file.to_str().unwrap(), "--pretty"], "");
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(text(&o.stdout), translation_json("fusion_planes.ngc"));
    // Standard input, and options from a file.
    let dir = std::env::temp_dir().join(format!("hexaslide-gcode-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let options = dir.join("options.json");
    std::fs::write(&options, r#"{"units":"inch","rapid":"slider","work_origin":[0.01,0,0.9]}"#).unwrap();
    let o = run(&["gcode", "-", "--options", options.to_str().unwrap()], "G0 X1\nM2\n");
    assert!(o.status.success(), "{}", text(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    // X0 is 10 mm from home; Z, not programmed, stays at the start's.
    assert_eq!(v["waypoints"][1]["pose"], serde_json::json!([0.0354, 0.0, HZ, 0.0, 0.0, 0.0]));
    assert_eq!(v["waypoints"][1]["move"], "rapid");
    // A bad option names its field; a bad program its line and column; exit 2.
    std::fs::write(&options, r#"{"angles":"euler"}"#).unwrap();
    let o = run(&["gcode", "-", "--options", options.to_str().unwrap()], "M2");
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).starts_with("error: gcode_options.angles: unknown variant `euler`"),
        "{}",
        text(&o.stderr)
    );
    let o = run(&["gcode", "-"], "G21\nG0 X1\nG28\n");
    assert_eq!(
        (o.status.code(), text(&o.stderr).as_str(), o.stdout.len()),
        (
            Some(2),
            "error: gcode:3:1: G28 is not supported (needs a machine home; post with safe retracts to clearance height)\n",
            0
        )
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cli_plan_gcode_with_the_other_options_from_input() {
    let file = data("freecad_mm.ngc");
    let dir = std::env::temp_dir().join(format!("hexaslide-gplan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("options.json");
    std::fs::write(&input, r#"{"sample_period":0.01,"friction":false,"limits":{"feed":0.004}}"#).unwrap();
    let o = run(&["plan", "--gcode", file.to_str().unwrap(), "--input", input.to_str().unwrap()], "");
    assert!(o.status.success(), "{}", text(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    // The same bytes as the library with the program in the request.
    let mut req: api::plan::PlanRequest = api::from_json(&std::fs::read_to_string(&input).unwrap()).unwrap();
    req.gcode = Some(std::fs::read_to_string(&file).unwrap());
    let lib = api::plan::run_plan(&Robots::builtin(), &req, api::plan::MAX_SAMPLES).unwrap();
    assert!(
        text(&o.stdout) == serde_json::to_string(&lib).unwrap() + "\n",
        "the CLI prints the library's answer"
    );
    assert!(v["blocks"].as_array().is_some_and(|b| b.len() == 9));
    // From standard input, without --input; CSV too.
    let program = std::fs::read_to_string(&file).unwrap();
    let o = run(&["plan", "--gcode", "-", "--csv"], &program);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stdout).starts_with("t_s,x_m,y_m,z_m,"));
    // --input must not carry waypoints (or gcode).
    std::fs::write(&input, r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0,0,0.94,0,0,0]}]}"#).unwrap();
    let o = run(&["plan", "--gcode", file.to_str().unwrap(), "--input", input.to_str().unwrap()], "");
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).starts_with("error: waypoints: --gcode gives the program"),
        "{}",
        text(&o.stderr)
    );
    // A planner error names the program line; exit 3 for an unreachable pose.
    let o = run(&["plan", "--gcode", "-"], "G21\nN20 G0 X2000\nM2\n");
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("(gcode:2:5, N20: the move of line 2)"), "{}", text(&o.stderr));
    let o = run(&["plan", "--gcode", "-"], "G21 G0 X[1]");
    assert_eq!(
        (o.status.code(), text(&o.stderr)),
        (Some(2), "error: gcode:1:9: expressions ([...]) are not supported\n".into())
    );
    let o = run(&["plan", "--gcode", "-", "--input", "-"], "");
    assert_eq!(o.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// 8. HTTP and gRPC, through the real server on loopback
// ---------------------------------------------------------------------------------------------

use super::service::post;
use hexaslide_client::pb;

/// A server whose time budget fits a debug build's CAM plans on a loaded machine.
async fn slow_server() -> super::service::Running {
    let mut config = hexaslide::service::Config::default();
    config.limits.timeout_ms = 300_000;
    super::service::start(config).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn http_translates_plans_and_refuses_programs() {
    // The CAM program's machine-timed plan takes seconds in a debug build: more than the
    // default 30 s budget when the machine is busy.
    let s = slow_server().await;
    let program = std::fs::read_to_string(data("fusion_planes.ngc")).unwrap();
    let body = serde_json::json!({ "gcode": program }).to_string();
    let r = post(&s.url("/v1/gcode/translate"), &body).await;
    assert_eq!(r.status, 200);
    let lib = translation_json("fusion_planes.ngc");
    assert_eq!(r.json(), serde_json::from_str::<Value>(&lib).unwrap());
    // A plan: the answer has blocks, and the CLI's bytes.
    let body = serde_json::json!({ "gcode": std::fs::read_to_string(data("freecad_mm.ngc")).unwrap(), "sample_period": 0.01 }).to_string();
    let r = post(&s.url("/v1/plan"), &body).await;
    assert_eq!(r.status, 200);
    let req: api::plan::PlanRequest = api::from_json(&body).unwrap();
    let lib = api::plan::run_plan(&Robots::builtin(), &req, api::plan::MAX_SAMPLES).unwrap();
    assert_eq!(String::from_utf8(r.body.clone()).unwrap(), serde_json::to_string(&lib).unwrap() + "\n");
    // A bad program: 400, field gcode, line and column.
    for path in ["/v1/plan", "/v1/gcode/translate"] {
        let r = post(&s.url(path), r#"{"gcode":"G21\nG0 X1 K2"}"#).await;
        assert_eq!(r.status, 400);
        let p = r.problem();
        assert_eq!((p.field.as_str(), p.line, p.column), ("gcode", Some(2), Some(7)));
        assert_eq!(p.detail, "gcode:2:7: K word with no arc (G2 or G3) in force");
    }
    // Both waypoints and gcode.
    let r = post(&s.url("/v1/plan"), r#"{"gcode":"M2","waypoints":[]}"#).await;
    assert_eq!((r.status, r.problem().field), (400, "gcode".to_string()));
    // A planner error names the line.
    let r = post(&s.url("/v1/plan"), r#"{"gcode":"G21\nG0 X2000"}"#).await;
    let p = r.problem();
    assert_eq!((r.status, p.field.as_str(), p.line), (422, "waypoints[1].pose", Some(2)));
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn grpc_translates_plans_and_refuses_programs() {
    // The CAM program's machine-timed plan takes seconds in a debug build: more than the
    // default 30 s budget when the machine is busy.
    let s = slow_server().await;
    let config = hexaslide_client::ClientConfig {
        timeout: Some(std::time::Duration::from_secs(300)),
        ..Default::default()
    };
    let client = hexaslide_client::Client::connect_with(format!("http://{}", s.grpc), &config).await.unwrap();
    let program = std::fs::read_to_string(data("fusion_planes.ngc")).unwrap();
    let t = client
        .translate_gcode(pb::TranslateGcodeRequest { gcode: program.clone(), ..Default::default() })
        .await
        .unwrap();
    // The service reads the program in the robot's default work frame.
    let lib = tr_with(&program, &Options::new(HOME, G));
    assert_eq!(t.waypoints.len(), lib.waypoints.len());
    for (a, b) in t.waypoints.iter().zip(&lib.waypoints) {
        assert_eq!(a.pose, b.pose.to_vec());
    }
    assert_eq!(t.warnings.len(), lib.warnings.len());
    assert_eq!(
        t.source_map.iter().map(|e| (e.line, e.n)).collect::<Vec<_>>(),
        lib.source_map.iter().map(|e| (e.line as u32, e.n)).collect::<Vec<_>>()
    );
    // Plan and PlanStream with a program.
    let req = pb::PlanRequest {
        gcode: Some(std::fs::read_to_string(data("freecad_mm.ngc")).unwrap()),
        gcode_options: Some(pb::GcodeOptions {
            angles: pb::GcodeAngles::Direct as i32,
            ..Default::default()
        }),
        sample_period: Some(0.01),
        ..Default::default()
    };
    let r = client.plan(req.clone()).await.unwrap();
    assert_eq!(r.blocks.iter().map(|b| b.line).collect::<Vec<_>>(), [17, 19, 20, 21, 22, 23, 24, 25, 26]);
    assert!(r.warnings.iter().any(|w| w.field == "gcode" && w.line == Some(5) && w.count == Some(1)));
    let (header, _) = hexaslide_client::collect_plan(client.plan_stream(req).await.unwrap()).await.unwrap();
    assert_eq!(header.blocks, r.blocks);
    // A bad program: INVALID_ARGUMENT naming gcode:LINE:COL.
    let st = client
        .translate_gcode(pb::TranslateGcodeRequest { gcode: "G21\nG0 X1 K2".into(), ..Default::default() })
        .await
        .unwrap_err();
    assert_eq!(st.code(), hexaslide_client::Code::InvalidArgument);
    assert_eq!(hexaslide_client::bad_field(&st).as_deref(), Some("gcode:2:7"));
    assert_eq!(st.message(), "gcode:2:7: K word with no arc (G2 or G3) in force");
    let st = client
        .plan(pb::PlanRequest { gcode: Some("G21 G1 X1".into()), ..Default::default() })
        .await
        .unwrap_err();
    assert_eq!(hexaslide_client::bad_field(&st).as_deref(), Some("gcode:1:5"));
    s.stop().await;
}

// ---------------------------------------------------------------------------------------------
// 9. The README's G-code section
// ---------------------------------------------------------------------------------------------

/// The body of the first ```LANG block after `marker` in the README's G-code section.
fn readme_block(marker: &str, lang: &str) -> String {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let section = &readme[readme.find("## G-code (").expect("a G-code section")..];
    let at = section.find(marker).unwrap_or_else(|| panic!("README: no {marker:?}"));
    let rest = &section[at..];
    let open = format!("```{lang}\n");
    let body = &rest[rest.find(&open).expect("a code block") + open.len()..];
    body[..body.find("```").expect("closed")].to_string()
}

#[test]
fn the_readme_gcode_example_is_true() {
    let program = readme_block("`pocket.ngc`:", "gcode");
    for want in ["G64 P0.01", "G0 ", "G1 ", "G2 ", "M30"] {
        assert!(program.contains(want), "the README's program has {want}");
    }
    let o = run(&["gcode", "-"], &program);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let got: Value = serde_json::from_slice(&o.stdout).unwrap();
    let shown: Value = serde_json::from_str(&readme_block("(here one waypoint per line)", "json")).unwrap();
    assert_eq!(got, shown, "README: the translation of pocket.ngc");
    let dir = std::env::temp_dir().join(format!("hexaslide-readme-gcode-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("opts.json"), r#"{"sample_period":0.01}"#).unwrap();
    let o = run(&["plan", "--gcode", "-", "--input", dir.join("opts.json").to_str().unwrap()], &program);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let plan: Value = serde_json::from_slice(&o.stdout).unwrap();
    let shown: Value = serde_json::from_str(&readme_block("plus `blocks`", "json")).unwrap();
    // Lines and N numbers exactly, times to the README's last digit (0.1 ms).
    let (got, want) = (plan["blocks"].as_array().unwrap(), shown.as_array().unwrap());
    assert_eq!(got.len(), want.len(), "README: the blocks of pocket.ngc");
    for (g, w) in got.iter().zip(want) {
        assert_eq!((&g["line"], &g["n"]), (&w["line"], &w["n"]), "README: {g} vs {w}");
        for k in ["t_start", "t_end"] {
            let (a, b) = (g[k].as_f64().unwrap(), w[k].as_f64().unwrap());
            assert!((a - b).abs() <= 1e-4, "README: block {g} vs {w}");
        }
    }
    assert_eq!(plan["checks"]["ok"], true);
    assert!(plan["warnings"][0]["field"] == "gcode");
    let _ = std::fs::remove_dir_all(&dir);
}
