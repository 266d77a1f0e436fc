//! The G-code work frame (issue 28 item 4): program +Z against gravity by default, so a CAM
//! retract `G0 Z5` moves away from the work; `gcode_options.work_rotation` (rows, column k =
//! program axis k) maps positions, arc centres, normals, I/J/K, incremental moves, A/B/C and
//! the start; bad rotations are refused naming the field; the translation echoes the rotation.
//! Expected values come from the rule written out here (the frame from gravity, the half
//! turn's sign flips, matrix products), from the previous translation of the README's program
//! (axes parallel to the base's), and from the planned samples (the sweep of an arc).

use std::f64::consts::FRAC_PI_2;

use hexaslide::api::{self, Robots};
use hexaslide::gcode::{self, AngleConvention, Options, WorkRotation};
use hexaslide::model::{Pose, Robot};
use hexaslide::planner::Move;
use serde_json::{Value, json};

use super::cli::run;
use super::service::{post, start_default};
use hexaslide_client::pb;

const HZ: f64 = 0.930172230640337;
const HOME: Pose = [0.0, 0.0, HZ, 0.0, 0.0, 0.0];
type M3 = [[f64; 3]; 3];
const HALF_TURN_X: M3 = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]];
const IDENTITY: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn mat_vec(m: &M3, v: [f64; 3]) -> [f64; 3] {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}

fn mul(a: &M3, b: &M3) -> M3 {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

fn transpose(m: &M3) -> M3 {
    let mut t = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            t[i][j] = m[j][i];
        }
    }
    t
}

fn rot(axis: usize, a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    match axis {
        0 => [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]],
        1 => [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
        _ => [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
    }
}

/// R = R_Y(theta) R_X(psi) R_Z(phi) (conventions.md).
fn pose_matrix(p: &Pose) -> M3 {
    mul(&rot(1, p[4]), &mul(&rot(0, p[3]), &rot(2, p[5])))
}

fn assert_near3(got: [f64; 3], want: [f64; 3], tol: f64, what: &str) {
    for k in 0..3 {
        assert!((got[k] - want[k]).abs() <= tol, "{what}: got {got:?}, want {want:?}");
    }
}

fn assert_matrix(got: &M3, want: &M3, tol: f64, what: &str) {
    for i in 0..3 {
        assert_near3(got[i], want[i], tol, &format!("{what}, row {i}"));
    }
}

fn xyz(p: &Pose) -> [f64; 3] {
    [p[0], p[1], p[2]]
}

fn paper_gravity() -> [f64; 3] {
    let g = Robot::paper().gravity().to_owned();
    [g[0], g[1], g[2]]
}

/// The translation through the API (the robot's default frame unless `options` says).
fn translate(text: &str, options: Value) -> Result<api::gcode::TranslateResponse, api::ApiError> {
    let req = json!({ "gcode": text, "gcode_options": options }).to_string();
    let req: api::gcode::TranslateRequest = api::from_json(&req)?;
    api::gcode::translate(&Robots::builtin(), &req, None)
}

fn pose_of(t: &api::gcode::TranslateResponse, i: usize) -> Pose {
    t.waypoints[i].pose
}

// ---------------------------------------------------------------------------------------------
// The default frame
// ---------------------------------------------------------------------------------------------

#[test]
fn g0_z5_from_home_moves_the_tool_5_mm_against_gravity() {
    let t = translate("G21 G0 Z5\nM2", json!({})).unwrap();
    let (a, b) = (pose_of(&t, 0), pose_of(&t, 1));
    assert_eq!(a, HOME);
    let g = paper_gravity();
    let gn = dot(g, g).sqrt();
    let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    // Along gravity: -5 mm (up, away from the work); nothing across it.
    let along = dot(d, g) / gn;
    assert!((along - -0.005).abs() <= 1e-15, "displacement along g/|g|: {along}");
    let across = [d[0] - along * g[0] / gn, d[1] - along * g[1] / gn, d[2] - along * g[2] / gn];
    assert!(dot(across, across).sqrt() <= 1e-15, "{across:?}");
    // The README's example: base z = z_home - 0.005 m; G1 X10 Y10 goes to base (+0.01, -0.01).
    assert_eq!(b[2], HZ - 0.005);
    let t = translate("G21 G1 X10 Y10 F600\nM2", json!({})).unwrap();
    assert_eq!(pose_of(&t, 1), [0.01, -0.01, HZ, 0.0, 0.0, 0.0]);
    // A plunge Z-1 goes down, along gravity.
    let t = translate("G21 G1 Z-1 F100\nM2", json!({})).unwrap();
    let d = [0.0, 0.0, pose_of(&t, 1)[2] - HZ];
    assert!((dot(d, g) / gn - 0.001).abs() <= 1e-15);
}

/// The rule, written out: Z_w = -g/|g|; X_w = base x projected onto the plane normal to Z_w,
/// normalised (base y if x is along g); Y_w = Z_w × X_w; zero gravity: the identity.
fn frame_of(g: [f64; 3]) -> M3 {
    let n = dot(g, g).sqrt();
    if n == 0.0 {
        return IDENTITY;
    }
    let z = g.map(|x| -x / n);
    let proj = |b: [f64; 3]| {
        let h = dot(b, z);
        [b[0] - h * z[0], b[1] - h * z[1], b[2] - h * z[2]]
    };
    let mut x = proj([1.0, 0.0, 0.0]);
    if dot(x, x).sqrt() < 1e-6 {
        x = proj([0.0, 1.0, 0.0]);
    }
    let xn = dot(x, x).sqrt();
    let x = x.map(|v| v / xn);
    let y = cross(z, x);
    [[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]]
}

#[test]
fn the_default_frame_follows_gravity() {
    // The paper machine: the base turned half a turn about x, exactly.
    assert_eq!(Options::new(HOME, paper_gravity()).work_rotation.rows(), HALF_TURN_X);
    assert_eq!(frame_of(paper_gravity()), HALF_TURN_X);
    // Gravity along -z already: the identity (and G0 Z5 goes to base +z).
    let w = Options::new(HOME, [0.0, 0.0, -9.81]).work_rotation;
    assert!(w.is_identity());
    assert_eq!(w.rows(), IDENTITY);
    // Zero gravity: the identity.
    assert!(Options::new(HOME, [0.0; 3]).work_rotation.is_identity());
    // Tilted gravity, gravity along x (base y projected), a tiny gravity (as its direction).
    for (g, direction) in [
        ([1.0, 2.0, 9.0], [1.0, 2.0, 9.0]),
        ([-3.0, 0.5, -9.0], [-3.0, 0.5, -9.0]),
        ([9.81, 0.0, 0.0], [9.81, 0.0, 0.0]),
        ([0.0, -9.81, 0.0], [0.0, -9.81, 0.0]),
        ([1e-300, 0.0, 2e-300], [1.0, 0.0, 2.0]),
    ] {
        let got = Options::new(HOME, g).work_rotation.rows();
        assert_matrix(&got, &frame_of(direction), 1e-15, &format!("gravity {g:?}"));
        // Program +Z against gravity, right-handed.
        let z = [got[0][2], got[1][2], got[2][2]];
        assert!(dot(z, direction) < 0.0, "{g:?}: {got:?}");
        let (x, y) = ([got[0][0], got[1][0], got[2][0]], [got[0][1], got[1][1], got[2][1]]);
        assert_near3(cross(x, y), z, 1e-15, "X × Y = Z");
    }
    // Gravity along base x: X_w is base y.
    let w = Options::new(HOME, [9.81, 0.0, 0.0]).work_rotation.rows();
    assert_eq!([w[0][0], w[1][0], w[2][0]], [0.0, 1.0, 0.0]);
}

#[test]
fn a_robot_whose_gravity_is_minus_z_gets_the_identity_by_default() {
    let mut file = api::RobotFile::from_spec(Robot::paper().spec());
    file.gravity = [0.0, 0.0, -9.81];
    let req = api::gcode::TranslateRequest {
        robot: api::RobotRef::Inline(Box::new(file)),
        gcode: "G21 G0 Z5\nG1 X10 Y10 F600\nM2".into(),
        gcode_options: None,
    };
    let t = api::gcode::translate(&Robots::builtin(), &req, None).unwrap();
    assert_eq!(t.work_rotation, IDENTITY);
    assert_eq!(pose_of(&t, 1), [0.0, 0.0, HZ + 0.005, 0.0, 0.0, 0.0]);
    assert_eq!(pose_of(&t, 2), [0.01, 0.01, HZ + 0.005, 0.0, 0.0, 0.0]);
}

/// The signed sweep (rad) about `axis` of the planned tool point around `centre` over the
/// block of `line`, accumulated from samples every 1 ms.
fn planned_sweep(text: &str, line: usize, centre: [f64; 3], axis: [f64; 3]) -> f64 {
    let req: api::plan::PlanRequest =
        api::from_json(&json!({ "gcode": text, "sample_period": 0.01 }).to_string()).unwrap();
    let p = api::plan::prepare_plan(&Robots::builtin(), &req, api::plan::MAX_SAMPLES, None).unwrap();
    let plan = p.plan().unwrap_or_else(|e| panic!("{e}"));
    let resp = p.response(&plan);
    let b = resp.blocks.as_ref().unwrap().iter().find(|b| b.line == line).unwrap();
    let robot = Robot::paper();
    // Two directions across the axis.
    let e1 = if axis[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let h = dot(e1, axis);
    let e1 = [e1[0] - h * axis[0], e1[1] - h * axis[1], e1[2] - h * axis[2]];
    let n = dot(e1, e1).sqrt();
    let e1 = e1.map(|x| x / n);
    let e2 = cross(axis, e1);
    let angle = |t: f64| {
        let p = xyz(&plan.trajectory.state_at(&robot, t).unwrap().pose);
        let v = [p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]];
        dot(v, e2).atan2(dot(v, e1))
    };
    let steps = ((b.t_end - b.t_start) / 1e-3).ceil() as usize;
    let mut total = 0.0;
    let mut prev = angle(b.t_start);
    for k in 1..=steps {
        let a = angle(b.t_start + (b.t_end - b.t_start) * k as f64 / steps as f64);
        let mut d = a - prev;
        if d > std::f64::consts::PI {
            d -= std::f64::consts::TAU;
        } else if d < -std::f64::consts::PI {
            d += std::f64::consts::TAU;
        }
        total += d;
        prev = a;
    }
    total
}

#[test]
fn g2_in_g17_turns_clockwise_seen_from_the_work_frames_plus_z() {
    // From program (10, 0) about (15, 0) to (15, 5): clockwise (seen from program +Z) is the
    // short way, -90°; counter-clockwise would be +270°.
    let text = "G21 G1 X10 F600\nG17 G2 X15 Y5 I5 J0\nM2";
    let g = paper_gravity();
    let gn = dot(g, g).sqrt();
    let work_z = g.map(|x| -x / gn);
    // The centre in the base frame: home + 15 mm along program X = base x.
    let centre = [0.015, 0.0, HZ];
    let cw = planned_sweep(text, 2, centre, work_z);
    assert!((cw - -FRAC_PI_2).abs() <= 1e-3, "G2 sweep about the work +Z: {} deg", cw.to_degrees());
    let ccw = planned_sweep(&text.replace("G2 ", "G3 "), 2, centre, work_z);
    assert!((ccw - 3.0 * FRAC_PI_2).abs() <= 1e-3, "G3 sweep: {} deg", ccw.to_degrees());
    // The waypoint's normal is -Z_w for G2.
    let t = translate(text, json!({})).unwrap();
    assert_eq!(t.waypoints[2].normal, Some(work_z.map(|x| -x)));
}

// ---------------------------------------------------------------------------------------------
// An explicit work_rotation
// ---------------------------------------------------------------------------------------------

/// The README's pocket.ngc and its translation before the work frame (axes parallel to the
/// base's), as the README showed it.
const POCKET: &str = "%\n(pocket corner, FreeCAD-style post, mm)\nG17 G21 G90 G94 G54 G40 G49 G80\nG64 P0.01\nT1 M6\nS12000 M3\nG0 X0 Y0 Z5\nG1 Z-1 F300\nG1 X20 F600\nG2 X30 Y-10 I0 J-10\nG1 Y-20\nG0 Z5\nM5\nM30\n%\n";
const POCKET_BEFORE: &str = r#"[
    {"pose":[0.0,0.0,0.930172230640337,0.0,0.0,0.0],"move":"linear"},
    {"pose":[0.0,0.0,0.935172230640337,0.0,0.0,0.0],"move":"linear","blend_tolerance":0.0},
    {"pose":[0.0,0.0,0.929172230640337,0.0,0.0,0.0],"move":"linear","feed":0.005,"blend_tolerance":1e-05},
    {"pose":[0.02,0.0,0.929172230640337,0.0,0.0,0.0],"move":"linear","feed":0.01,"blend_tolerance":1e-05},
    {"pose":[0.03,-0.01,0.929172230640337,0.0,0.0,0.0],"move":"arc","center":[0.02,-0.01,0.929172230640337],"normal":[0.0,0.0,-1.0],"feed":0.01},
    {"pose":[0.03,-0.02,0.929172230640337,0.0,0.0,0.0],"move":"linear","feed":0.01,"blend_tolerance":0.0},
    {"pose":[0.03,-0.02,0.935172230640337,0.0,0.0,0.0],"move":"linear","blend_tolerance":0.0}
]"#;

#[test]
fn an_explicit_identity_reproduces_the_old_mapping() {
    let t = translate(POCKET, json!({ "work_rotation": IDENTITY })).unwrap();
    let got = serde_json::to_value(&t.waypoints).unwrap();
    let want: Value = serde_json::from_str(POCKET_BEFORE).unwrap();
    assert_eq!(got, want);
    assert_eq!(t.work_rotation, IDENTITY);
    // The default on the paper machine is the same program turned half a turn about x around
    // the work origin (home): y -> -y, z -> 2 z_home - z, normals (x, -y, -z).
    let d = translate(POCKET, json!({})).unwrap();
    assert_eq!(d.work_rotation, HALF_TURN_X);
    for (a, b) in d.waypoints.iter().zip(&t.waypoints) {
        let turn = |p: [f64; 3]| [p[0], -p[1], 2.0 * HZ - p[2]];
        assert_near3(xyz(&a.pose), turn(xyz(&b.pose)), 1e-15, "pose");
        assert_eq!(a.center.map(|_| ()), b.center.map(|_| ()));
        if let (Some(ca), Some(cb)) = (a.center, b.center) {
            assert_near3(ca, turn(cb), 1e-15, "centre");
            let nb = b.normal.unwrap();
            assert_eq!(a.normal.unwrap(), [nb[0], -nb[1], -nb[2]]);
        }
        assert_eq!((a.feed, a.blend_tolerance, a.motion), (b.feed, b.blend_tolerance, b.motion));
    }
}

/// The golden files are the translation with axes parallel to the base's turned half a turn
/// about x around the work origin (home): positions and centres (x, -y, 2 z_home - z), normals
/// (x, -y, -z), angles (psi, -theta, -phi); everything else the same.
#[test]
fn the_golden_files_are_the_identity_translation_turned_half_a_turn_about_x() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/gcode");
    for name in ["freecad_mm", "freecad_inch", "fusion_planes"] {
        let text = std::fs::read_to_string(dir.join(format!("{name}.ngc"))).unwrap();
        let golden: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join(format!("{name}.json"))).unwrap())
                .unwrap();
        let id =
            serde_json::to_value(translate(&text, json!({ "work_rotation": IDENTITY })).unwrap()).unwrap();
        assert_eq!(golden["work_rotation"], json!(HALF_TURN_X), "{name}");
        assert_eq!(id["work_rotation"], json!(IDENTITY), "{name}");
        for k in ["warnings", "source_map"] {
            assert_eq!(golden[k], id[k], "{name}: {k}");
        }
        let (g, i) = (golden["waypoints"].as_array().unwrap(), id["waypoints"].as_array().unwrap());
        assert_eq!(g.len(), i.len(), "{name}");
        let num = |v: &Value| v.as_f64().unwrap();
        for (gw, iw) in g.iter().zip(i) {
            let keys = |w: &Value| w.as_object().unwrap().keys().cloned().collect::<Vec<_>>();
            assert_eq!(keys(gw), keys(iw), "{name}: {gw} vs {iw}");
            let (gp, ip) = (gw["pose"].as_array().unwrap(), iw["pose"].as_array().unwrap());
            let want =
                [num(&ip[0]), -num(&ip[1]), 2.0 * HZ - num(&ip[2]), num(&ip[3]), -num(&ip[4]), -num(&ip[5])];
            for k in 0..6 {
                assert!((num(&gp[k]) - want[k]).abs() <= 1e-15, "{name}: {gw} vs {iw}");
            }
            if let Some(c) = iw["center"].as_array() {
                let gc = gw["center"].as_array().unwrap();
                let want = [num(&c[0]), -num(&c[1]), 2.0 * HZ - num(&c[2])];
                for k in 0..3 {
                    assert!((num(&gc[k]) - want[k]).abs() <= 1e-15, "{name}: {gw} vs {iw}");
                }
                let n = iw["normal"].as_array().unwrap();
                assert_eq!(gw["normal"], json!([num(&n[0]), -num(&n[1]) + 0.0, -num(&n[2]) + 0.0]), "{name}");
            }
            for k in ["move", "feed", "blend_tolerance", "dwell", "turns", "radius_tolerance"] {
                assert_eq!(gw.get(k), iw.get(k), "{name}: {k} of {gw}");
            }
        }
    }
}

/// A quarter turn about base z after the half turn about x: program X = base y, Y = base x,
/// Z = base -z (written out, not computed).
const QUARTER: M3 = [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]];

#[test]
fn a_custom_rotation_maps_positions_offsets_arcs_and_angles() {
    assert_matrix(&mul(&rot(2, FRAC_PI_2), &HALF_TURN_X), &QUARTER, 1e-16, "Rz(90°) Rx(180°)");
    // And a rotation with no zero entry: 30° about (1, 2, 3)/|..| by Rodrigues' formula.
    let k = [1.0, 2.0, 3.0].map(|x: f64| x / 14f64.sqrt());
    let (s, c) = 30f64.to_radians().sin_cos();
    let mut oblique = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let kx = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]][i][j];
            oblique[i][j] = if i == j { c } else { 0.0 } + s * kx + (1.0 - c) * k[i] * k[j];
        }
    }
    let origin = [0.01, -0.02, 0.92];
    // Absolute, incremental (G91), I/J offsets, and A/B/C (absolute, then incremental).
    let text = "G21 G90\nG1 X10 Y-4 Z2 F600\nG2 X14 Y0 I0 J4\nG91 G1 X1 Y2 Z-3\nG90 G0 A5 B-7 C20\nG91 G0 A1 C-2\nM2";
    // Program positions (mm) after each line, the arc's centre, and A B C (degrees).
    let prog = [[10.0, -4.0, 2.0], [14.0, 0.0, 2.0], [15.0, 2.0, -1.0], [15.0, 2.0, -1.0], [15.0, 2.0, -1.0]];
    let abc = [[0.0; 3], [0.0; 3], [0.0; 3], [5.0, -7.0, 20.0], [6.0, -7.0, 18.0]];
    for w in [QUARTER, oblique] {
        for conv in ["direct", "linuxcnc_rpy", "pi_uvw"] {
            let t = translate(text, json!({ "work_rotation": w, "work_origin": origin, "angles": conv }))
                .unwrap_or_else(|e| panic!("{conv}: {e}"));
            assert_eq!(t.work_rotation, w);
            let base = |p: [f64; 3]| {
                let v = mat_vec(&w, p.map(|x| x * 1e-3));
                [origin[0] + v[0], origin[1] + v[1], origin[2] + v[2]]
            };
            // The start (home) seen from the program: Wᵀ (home - origin); so the first move's
            // unprogrammed coordinates... all are programmed here, and the angles start at 0.
            for (i, (p, a)) in prog.iter().zip(&abc).enumerate() {
                let wp = &t.waypoints[i + 1];
                assert_near3(xyz(&wp.pose), base(*p), 1e-15, &format!("{conv}: waypoint {}", i + 1));
                let [a, b, cc] = a.map(f64::to_radians);
                let r_prog = match conv {
                    "direct" => mul(&rot(1, b), &mul(&rot(0, a), &rot(2, cc))),
                    "linuxcnc_rpy" => mul(&rot(2, cc), &mul(&rot(1, b), &rot(0, a))),
                    _ => mul(&rot(0, a), &mul(&rot(1, b), &rot(2, cc))),
                };
                let r_base = mul(&w, &mul(&r_prog, &transpose(&w)));
                assert_matrix(
                    &pose_matrix(&wp.pose),
                    &r_base,
                    1e-14,
                    &format!("{conv}: R of waypoint {}", i + 1),
                );
            }
            // The arc: centre = start + (I, J) in the program, normal W (0, 0, -1) for G2.
            let arc = &t.waypoints[2];
            assert_eq!(arc.motion, api::waypoint::MoveDto::Arc);
            assert_near3(arc.center.unwrap(), base([10.0, 0.0, 2.0]), 1e-15, "centre");
            assert_near3(arc.normal.unwrap(), mat_vec(&w, [0.0, 0.0, -1.0]), 1e-15, "normal");
        }
    }
}

#[test]
fn the_half_turn_maps_the_direct_angles_exactly() {
    for (a, b, c) in [(5.0, -7.0, 20.0), (-33.3, 12.5, 181.0), (0.1, 0.0, -400.0)] {
        let t = translate(&format!("G21 G0 A{a} B{b} C{c}\nM2"), json!({})).unwrap();
        let p = pose_of(&t, 1);
        let (a, b, c) = (f64::to_radians(a), f64::to_radians(b), f64::to_radians(c));
        assert_eq!([p[3], p[4], p[5]], [a, -b + 0.0, -c + 0.0]);
    }
    // The identity: psi = A, theta = B, phi = C, as before.
    let t = translate("G21 G0 A5 B-7 C20\nM2", json!({ "work_rotation": IDENTITY })).unwrap();
    assert_eq!(&pose_of(&t, 1)[3..], &[5f64.to_radians(), (-7f64).to_radians(), 20f64.to_radians()]);
}

#[test]
fn the_start_maps_back_into_program_coordinates() {
    // A start pose off home, tilted: a G91 move along X only goes along program X (= W's first
    // column) and keeps the orientation; a G90 move of Y only keeps the start's program X, Z
    // (in program coordinates Wᵀ (start - origin)).
    let start = [0.004, -0.003, 0.925, 0.05, -0.04, 0.3];
    let origin = [0.001, 0.002, 0.93];
    let r0 = pose_matrix(&start);
    for w in [HALF_TURN_X, QUARTER] {
        for conv in ["direct", "linuxcnc_rpy", "pi_uvw"] {
            let o = json!({ "work_rotation": w, "work_origin": origin, "start": start, "angles": conv });
            let t = translate("G21 G91 G0 X10\nG90 G0 Y4\nM2", o).unwrap();
            let p1 = pose_of(&t, 1);
            let col0 = [w[0][0], w[1][0], w[2][0]];
            assert_near3(
                xyz(&p1),
                [start[0] + 0.01 * col0[0], start[1] + 0.01 * col0[1], start[2] + 0.01 * col0[2]],
                1e-15,
                conv,
            );
            assert_matrix(&pose_matrix(&p1), &r0, 1e-14, conv);
            // Program coordinates of the start: Wᵀ (start - origin).
            let s =
                mat_vec(&transpose(&w), [start[0] - origin[0], start[1] - origin[1], start[2] - origin[2]]);
            let want = mat_vec(&w, [s[0] + 0.01, 0.004, s[2]]);
            let p2 = pose_of(&t, 2);
            assert_near3(
                xyz(&p2),
                [origin[0] + want[0], origin[1] + want[1], origin[2] + want[2]],
                1e-15,
                conv,
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Refused, and echoed
// ---------------------------------------------------------------------------------------------

#[test]
fn bad_work_rotations_are_refused_naming_the_field() {
    let field = "gcode_options.work_rotation";
    for (w, kind, want) in [
        (json!([[1, 0, 0], [0, 1, 0], [0, 0, 2]]), api::ErrorKind::Infeasible, "not orthonormal"),
        (json!([[1, 0, 0], [0, 1, 1e-8], [0, 0, 1]]), api::ErrorKind::Infeasible, "within 1e-9"),
        (
            json!([[1, 0, 0], [0, 1, 0], [0, 0, -1]]),
            api::ErrorKind::Infeasible,
            "left-handed (determinant -1)",
        ),
        (json!([[0, 1, 0], [1, 0, 0], [0, 0, 1]]), api::ErrorKind::Infeasible, "left-handed"),
        (
            json!([[1, 0, 0], [0, 1, 0]]),
            api::ErrorKind::InvalidInput,
            "invalid length 2, expected an array of length 3",
        ),
        (json!([[1, 0, 0], [0, 1, 0], [0, 0]]), api::ErrorKind::InvalidInput, "invalid length 2"),
        (json!([1, 0, 0, 0, 1, 0, 0, 0, 1]), api::ErrorKind::InvalidInput, "invalid type"),
    ] {
        let e = translate("G21 G0 X1\nM2", json!({ "work_rotation": w })).unwrap_err();
        assert!(e.field.starts_with(field), "{w}: {e}");
        assert_eq!(e.kind, kind, "{w}: {e}");
        assert!(e.message.contains(want), "{w}: {e}");
    }
    // Within the tolerance: accepted as given.
    let w = [[1.0, 0.0, 0.0], [0.0, 1.0, 4e-10], [0.0, -4e-10, 1.0]];
    assert_eq!(translate("G21 G0 X1\nM2", json!({ "work_rotation": w })).unwrap().work_rotation, w);
    // NaN (no JSON for it): the DTO, and over gRPC below.
    let dto = api::gcode::GcodeOptionsDto {
        work_rotation: Some([[1.0, 0.0, 0.0], [0.0, f64::NAN, 0.0], [0.0, 0.0, 1.0]]),
        ..Default::default()
    };
    let e = api::gcode::options(&Robot::paper(), Some(&dto)).unwrap_err();
    assert_eq!((e.kind, e.field.as_str()), (api::ErrorKind::InvalidInput, field));
    assert_eq!(e.message, "row 2, column 2 is NaN: every entry must be a finite number");
    // The core type refuses the same.
    assert!(WorkRotation::new([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, f64::INFINITY]]).is_err());
    // In a plan request too.
    let req: api::plan::PlanRequest = api::from_json(
        &json!({ "gcode": "G21 G0 X1\nM2", "gcode_options": { "work_rotation": [[1, 0, 0], [0, 1, 0], [0, 0, -1]] } })
            .to_string(),
    )
    .unwrap();
    let e = api::plan::run_plan(&Robots::builtin(), &req, 1000).unwrap_err();
    assert_eq!(e.field, field, "{e}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn http_grpc_and_the_command_line_echo_and_refuse_work_rotations() {
    let s = start_default().await;
    // HTTP: the default and a given one echoed; a bad one 422 (a check the schema cannot
    // state), a wrong shape 400, both naming the field.
    let r = post(&s.url("/v1/gcode/translate"), r#"{"gcode":"G21 G0 Z5\nM2"}"#).await;
    assert_eq!(r.status, 200);
    let v = r.json();
    assert_eq!(v["work_rotation"], json!(HALF_TURN_X));
    assert_eq!(v["waypoints"][1]["pose"], json!([0.0, 0.0, HZ - 0.005, 0.0, 0.0, 0.0]));
    let body = json!({ "gcode": "G21 G0 X1\nM2", "gcode_options": { "work_rotation": QUARTER } }).to_string();
    let v = post(&s.url("/v1/gcode/translate"), &body).await.json();
    assert_eq!(v["work_rotation"], json!(QUARTER));
    assert_eq!(v["waypoints"][1]["pose"], json!([0.0, 0.001, HZ, 0.0, 0.0, 0.0]));
    for (w, status, detail) in [
        (json!([[1, 0, 0], [0, 1, 0], [0, 0, -1]]), 422, "left-handed"),
        (json!([[1, 0, 0], [0, 2, 0], [0, 0, 1]]), 422, "not orthonormal"),
        (json!([[1, 0, 0]]), 400, "invalid length 1"),
    ] {
        for path in ["/v1/gcode/translate", "/v1/plan"] {
            let body =
                json!({ "gcode": "G21 G0 X1\nM2", "gcode_options": { "work_rotation": w } }).to_string();
            let r = post(&s.url(path), &body).await;
            assert_eq!(r.status, status, "{path} {w}");
            let p = r.problem();
            assert!(p.field.starts_with("gcode_options.work_rotation"), "{path}: {}", p.field);
            assert!(p.detail.contains(detail), "{path}: {}", p.detail);
        }
    }
    // gRPC: 9 numbers, rows; echoed; NaN and a wrong length refused naming the field.
    let client = s.client().await;
    let t = client
        .translate_gcode(pb::TranslateGcodeRequest { gcode: "G21 G0 Z5\nM2".into(), ..Default::default() })
        .await
        .unwrap();
    assert_eq!(t.work_rotation, HALF_TURN_X.concat());
    assert_eq!(t.waypoints[1].pose, vec![0.0, 0.0, HZ - 0.005, 0.0, 0.0, 0.0]);
    let with = |v: Vec<f64>| pb::TranslateGcodeRequest {
        gcode: "G21 G0 X1\nM2".into(),
        gcode_options: Some(pb::GcodeOptions { work_rotation: v, ..Default::default() }),
        ..Default::default()
    };
    let t = client.translate_gcode(with(QUARTER.concat())).await.unwrap();
    assert_eq!((t.work_rotation.clone(), t.waypoints[1].pose[1]), (QUARTER.concat(), 0.001));
    for (v, code, message) in [
        (
            vec![1.0, 0.0, 0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0, 1.0],
            hexaslide_client::Code::InvalidArgument,
            "row 2, column 2 is NaN",
        ),
        (
            vec![1.0, 0.0, 0.0],
            hexaslide_client::Code::InvalidArgument,
            "invalid length 3, expected 9 numbers",
        ),
        (
            vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0],
            hexaslide_client::Code::FailedPrecondition,
            "left-handed",
        ),
    ] {
        let st = client.translate_gcode(with(v)).await.unwrap_err();
        assert_eq!(st.code(), code, "{}", st.message());
        assert_eq!(hexaslide_client::bad_field(&st).as_deref(), Some("gcode_options.work_rotation"));
        assert!(st.message().contains(message), "{}", st.message());
    }
    s.stop().await;
    // The command line: --options with a work_rotation, echoed.
    let dir = std::env::temp_dir().join(format!("hexaslide-gcode-frame-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let options = dir.join("options.json");
    std::fs::write(&options, json!({ "units": "mm", "work_rotation": QUARTER }).to_string()).unwrap();
    let o = run(&["gcode", "-", "--options", options.to_str().unwrap()], "G0 Y2 Z1\nM2\n");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["work_rotation"], json!(QUARTER));
    assert_eq!(v["waypoints"][1]["pose"], json!([0.002, 0.0, HZ - 0.001, 0.0, 0.0, 0.0]));
    std::fs::write(&options, json!({ "work_rotation": [[1, 0, 0], [0, 1, 0], [0, 0, -1]] }).to_string())
        .unwrap();
    let o = run(&["gcode", "-", "--options", options.to_str().unwrap()], "G21 G0 X1\nM2\n");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.starts_with("error: gcode_options.work_rotation: left-handed"), "{err}");
    assert_ne!(o.status.code(), Some(0));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_core_reads_a_program_in_the_frame_of_its_options() {
    // Without the API: Options::new takes the gravity; G91 moves and I/J/K rotate with W.
    let o = Options::new(HOME, [0.0, 0.0, 9.81]);
    let t = gcode::translate("G21 G91 G1 X1 Y1 Z1 F60\nG3 X2 Y0 I1 J0\nM2", &o).unwrap();
    assert_near3(xyz(&t.waypoints[1].pose), [0.001, -0.001, HZ - 0.001], 1e-15, "G91");
    let Move::Arc { center, normal, .. } = t.waypoints[2].motion else { panic!("an arc") };
    assert_near3(center, [0.002, -0.001, HZ - 0.001], 1e-15, "centre");
    assert_eq!(normal, [0.0, 0.0, -1.0]);
    assert_near3(xyz(&t.waypoints[2].pose), [0.003, -0.001, HZ - 0.001], 1e-15, "end");
    let pi = Options { angles: AngleConvention::PiUvw, ..o };
    let t = gcode::translate("G21 G0 A90\nM2", &pi).unwrap_err().to_string();
    assert!(t.starts_with("gcode:1:5: A90 B0 C0 gives psi = 90"), "{t}");
}

/// `Options::max_moves`: a program is refused at the line of its first move beyond the limit
/// (counted here by hand: comments, blank lines, modal words and dwell-free lines are not
/// moves), and one exactly at the limit is translated whole.
#[test]
fn the_move_limit_stops_the_translation_at_the_line_of_the_first_move_beyond_it() {
    let text = "G21 G90 G1 F600\n(a comment)\n\nX1\nY1\nG4 P0.5\nX0\nM2\n";
    // Moves: X1 (line 4), Y1 (line 5), X0 (line 7), and the dwell (line 6) if it is a waypoint
    // of its own: either way X0 is the last.
    let mut o = Options::new(HOME, [0.0, 0.0, -9.81]);
    o.units = None;
    let whole = gcode::translate(text, &o).unwrap();
    let moves = whole.waypoints.len() - 1;
    o.max_moves = Some(moves);
    assert_eq!(gcode::translate(text, &o).unwrap().waypoints.len() - 1, moves, "at the limit: whole");
    o.max_moves = Some(moves - 1);
    let e = gcode::translate(text, &o).unwrap_err();
    assert!(e.too_large, "{e}");
    assert_eq!((e.line, e.column), (7, 1), "the last move, X0, is the first beyond: {e}");
    assert!(e.message.contains(&format!("more than {} moves", moves - 1)), "{e}");
    o.max_moves = Some(1);
    let e = gcode::translate(text, &o).unwrap_err();
    assert_eq!((e.line, e.too_large), (5, true), "the second move, Y1: {e}");
}
