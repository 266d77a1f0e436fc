//! G-code translation benchmark: a CAM-style program of 100,000 lines (N numbers, modal
//! continuation lines of X Y with four decimals, arcs in IJK form with F, plane and Z changes,
//! comments), translated into waypoints (`hexaslide::gcode::translate`; lexing, parsing, the
//! modal interpreter and the arc checks; no planning).
//!
//! Run: `cargo bench --bench gcode`. Figure and machine in README.md ("G-code").

use std::fmt::Write;
use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use hexaslide::gcode::{Options, translate};
use hexaslide::model::{PAPER_HOME_Z, Pose};

/// `lines` lines: a preamble, then passes of a 20 mm square with rounded corners (G1 and G3
/// with I J), stepping down in Z, with comments; M30.
fn program(lines: usize) -> String {
    let mut s = String::with_capacity(lines * 32);
    s.push_str("%\nO1001 (BENCH)\nG17 G21 G90 G94 G54 G40 G49 G80 G91.1\nG64 P0.01\nT1 M6\nS10000 M3\nG0 X0. Y0. Z5.\n");
    let mut n = 10;
    let mut z = 0.0;
    // 7 preamble lines and 4 closing ones.
    for k in 0..lines.saturating_sub(11) {
        let line = match k % 10 {
            0 => {
                z -= 0.001;
                format!("N{n} G1 Z{z:.4} F300.")
            }
            1 => "X18.0000 Y0.0000 F1200.".to_string(),
            2 => format!("G3 X20.0000 Y2.0000 I0. J2. (corner {k})"),
            3 => "G1 X20.0000 Y18.0000".to_string(),
            4 => "G3 X18.0000 Y20.0000 I-2. J0.".to_string(),
            5 => "G1 X2.0000 Y20.0000".to_string(),
            6 => "G3 X0.0000 Y18.0000 I0. J-2.".to_string(),
            7 => "G1 X0.0000 Y2.0000 ; left side".to_string(),
            8 => "G3 X2.0000 Y0.0000 I2. J0.".to_string(),
            _ => "G1 X10.1234 Y0.0000".to_string(),
        };
        let _ = writeln!(s, "{line}");
        n += 10;
    }
    s.push_str("G0 Z5.\nM5\nM30\n%\n");
    s
}

fn gcode(c: &mut Criterion) {
    let text = program(100_000);
    let home: Pose = [0.0, 0.0, PAPER_HOME_Z, 0.0, 0.0, 0.0];
    // The paper machine's gravity (base z down): the default work frame turned about x.
    let opts = Options::new(home, [0.0, 0.0, 9.81]);
    let lines = text.lines().count();
    let t = translate(&text, &opts).expect("the bench program translates");
    eprintln!("{lines} lines, {} bytes -> {} waypoints", text.len(), t.waypoints.len());
    c.bench_function("translate 100,000 lines", |b| {
        b.iter(|| translate(black_box(&text), &opts).map(|t| t.waypoints.len()))
    });
}

criterion_group!(benches, gcode);
criterion_main!(benches);
