//! LinuxCNC's decisions the reader follows (`../shared/notes/gcode.md`, issue 26 part 2): a
//! radius-format arc of any positive radius (the 0.00127 mm small-radius check is the centre
//! format's), and F0 refused only by a feed move that would run at it. Expected centres come
//! from the chord construction written out here.

use hexaslide::gcode::{self, Options, WorkRotation};
use hexaslide::model::Pose;
use hexaslide::planner::Move;

const HZ: f64 = 0.930172230640337;
const HOME: Pose = [0.0, 0.0, HZ, 0.0, 0.0, 0.0];

fn opts() -> Options {
    Options { work_rotation: WorkRotation::IDENTITY, ..Options::new(HOME, [0.0, 0.0, -9.81]) }
}

fn error(text: &str) -> String {
    gcode::translate(text, &opts())
        .map(|t| format!("accepted: {:?}", t.waypoints))
        .unwrap_or_else(|e| e.to_string())
}

#[test]
fn radius_format_arcs_of_any_positive_radius() {
    // R 0.0012 mm (under LinuxCNC's 0.00127 mm centre-format minimum, over the planner's 1 µm)
    // over a 0.002 mm chord.
    for (block, r, right) in [
        ("G2 X0.002 Y0 R0.0012", 0.0012, true),
        ("G3 X0.002 Y0 R-0.0012", 0.0012, true),
        ("G3 X0.002 Y0 R0.0012", 0.0012, false),
    ] {
        let text = format!("G21 G0 X0 Y0\nF100 {block}\nM2");
        let t = gcode::translate(&text, &opts()).unwrap_or_else(|e| panic!("{block}: {e}"));
        let w = t.waypoints.last().unwrap();
        let Move::Arc { center, .. } = w.motion else { panic!("{block}: not an arc: {w:?}") };
        // The centre on the chord's bisector at sqrt(R² - h²), right of +X (that is -Y) for G2
        // R > 0 and G3 R < 0.
        let h: f64 = 0.001;
        let dist = (r * r - h * h).sqrt();
        let want = [h * 1e-3, if right { -dist } else { dist } * 1e-3];
        for k in 0..2 {
            assert!((center[k] - want[k]).abs() < 1e-15, "{block}: centre {center:?}, want {want:?}");
        }
    }
    // Still refused: R0, and a radius that cannot reach the end.
    assert!(
        error("G21 G0 X0 Y0\nG2 X1 Y0 R0 F100").starts_with("gcode:2:10: radius-format arc: R must not be 0")
    );
    assert!(error("G21 G0 X0 Y0\nG2 X1 Y0 R0.4 F100").contains("radius too small to reach the end point"));
    // The centre format keeps its small-radius check.
    assert!(error("G21 G3 X0 Y0.001 I0.001 J0 F1").starts_with("gcode:1:5: zero-radius arc"));
}

#[test]
fn f0_is_refused_only_by_a_feed_move_that_would_run_at_it() {
    // F0 with rapids and dwells only, or replaced before the next feed move: translated.
    for text in ["G21 F0 G0 X1\nG4 P0.5\nG0 X0\nM2", "G21 G1 F0\nG0 X1\nG1 X2 F100\nM2"] {
        assert!(gcode::translate(text, &opts()).is_ok(), "{text:?}: {}", error(text));
    }
    // A feed move at F0: refused at that move (its G word, else its first axis word).
    assert_eq!(error("G21 F0\nG0 X1\nG1 X2\nM2"), "gcode:3:1: feed move with zero feed rate (F0 in force)");
    assert_eq!(error("G21 G1 F0 X1\nM2"), "gcode:1:5: feed move with zero feed rate (F0 in force)");
    assert_eq!(error("G21 G2 X1 Y1 I1 F0"), "gcode:1:5: feed move with zero feed rate (F0 in force)");
    // A negative feed is still refused where it is written.
    assert!(error("G21 G1 X1 F-5").starts_with("gcode:1:11: the feed rate must be >= 0, got F-5"));
}
