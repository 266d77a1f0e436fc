//! The geometric parameters calibration fits: nine per leg, 54 in all, and how a parameter
//! vector becomes a [`RobotSpec`].
//!
//! Per leg i, with a_nom the nominal unit rail vector and (u1, u2) a fixed orthonormal pair
//! perpendicular to it ([`rail_basis`]):
//!
//! | index | name | unit | meaning |
//! |---|---|---|---|
//! | 0, 1 | `legs[i].rail_point[0]`, `[1]` | m | A0 = A0_nom + p0 u1 + p1 u2 (the rail line moved across itself) |
//! | 2, 3 | `legs[i].rail_direction[0]`, `[1]` | rad | a = unit(a_nom + q0 u1 + q1 u2) (tilts of the rail) |
//! | 4 | `legs[i].zero` | m | encoder zero: lambda = 0 at A0 + zero a |
//! | 5..8 | `legs[i].platform_joint[0..3]` | m | CB' in the platform frame |
//! | 8 | `legs[i].link_length` | m | the leg's link length |
//!
//! A point's motion along the rail is the zero's business (the two are one parameter), so the
//! rail point has two components only. The rail's far end sets the stroke length, which poses
//! cannot see: the calibrated rail keeps the nominal stroke |A1 - A0| from the new A0 along the
//! new a, so the physical travel stays the same length.

use nalgebra::Vector3;

use crate::model::{LEGS, RobotSpec};

/// Parameters per leg.
pub const PER_LEG: usize = 9;
/// Parameters of the machine.
pub const COUNT: usize = PER_LEG * LEGS;

/// Offsets of the parameters within a leg's nine.
pub(crate) const RAIL_POINT: usize = 0;
pub(crate) const RAIL_DIRECTION: usize = 2;
pub(crate) const ZERO: usize = 4;
pub(crate) const PLATFORM_JOINT: usize = 5;
pub(crate) const LINK_LENGTH: usize = 8;

/// Groups of parameters a fit may include.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Groups {
    /// Rail points and directions (4 per leg).
    pub rails: bool,
    /// Encoder zeros (1 per leg).
    pub zeros: bool,
    /// Platform joints (3 per leg).
    pub platform_joints: bool,
    /// Link lengths (1 per leg).
    pub link_lengths: bool,
}

impl Default for Groups {
    /// Every group.
    fn default() -> Self {
        Self { rails: true, zeros: true, platform_joints: true, link_lengths: true }
    }
}

impl Groups {
    /// Whether parameter `index` (0..[`COUNT`]) belongs to a selected group.
    pub fn contains(&self, index: usize) -> bool {
        match index % PER_LEG {
            0..=3 => self.rails,
            4 => self.zeros,
            5..=7 => self.platform_joints,
            _ => self.link_lengths,
        }
    }

    /// The indices of the selected parameters, in order.
    pub fn indices(&self) -> Vec<usize> {
        (0..COUNT).filter(|&j| self.contains(j)).collect()
    }
}

/// The name of parameter `index`, e.g. `legs[2].platform_joint[1]`.
pub fn name(index: usize) -> String {
    let (leg, k) = (index / PER_LEG, index % PER_LEG);
    let what = match k {
        0 | 1 => format!("rail_point[{k}]"),
        2 | 3 => format!("rail_direction[{}]", k - 2),
        4 => "zero".to_string(),
        5..=7 => format!("platform_joint[{}]", k - 5),
        _ => "link_length".to_string(),
    };
    format!("legs[{leg}].{what}")
}

/// The unit of parameter `index`: "rad" for rail directions, "m" otherwise.
pub fn unit(index: usize) -> &'static str {
    if matches!(index % PER_LEG, 2 | 3) { "rad" } else { "m" }
}

/// A fixed orthonormal pair (u1, u2) perpendicular to the unit vector `a`: u1 = unit(a x e)
/// with e the base axis least aligned with a, u2 = a x u1.
pub fn rail_basis(a: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let k = (0..3).min_by(|&i, &j| a[i].abs().total_cmp(&a[j].abs())).unwrap_or(0);
    let e = Vector3::ith(k, 1.0);
    let u1 = a.cross(&e).normalize();
    (u1, a.cross(&u1))
}

/// One leg's geometry as calibration sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegGeometry {
    /// A0 (base frame, m).
    pub rail_start: Vector3<f64>,
    /// Unit rail vector a.
    pub rail_axis: Vector3<f64>,
    /// |a_nom + q0 u1 + q1 u2|: the derivative of a in q_j is (1 - a aᵀ) u_j / this.
    pub direction_norm: f64,
    /// Encoder zero (m).
    pub zero: f64,
    /// CB' (platform frame, m).
    pub platform_joint: Vector3<f64>,
    /// Link length (m).
    pub link_length: f64,
    /// The nominal rail's basis (u1, u2).
    pub basis: (Vector3<f64>, Vector3<f64>),
}

/// The parameter vector relative to a nominal machine.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameters {
    nominal: RobotSpec,
    axes: [Vector3<f64>; LEGS],
    bases: [(Vector3<f64>, Vector3<f64>); LEGS],
    strokes: [f64; LEGS],
    values: Vec<f64>,
}

impl Parameters {
    /// The nominal parameters of `nominal` (rail offsets and tilts 0, the spec's zeros, joints
    /// and link lengths). The spec's rails must have non-zero length (a validated spec has).
    pub fn nominal(nominal: &RobotSpec) -> Self {
        let mut values = vec![0.0; COUNT];
        let mut axes = [Vector3::zeros(); LEGS];
        let mut bases = [(Vector3::zeros(), Vector3::zeros()); LEGS];
        let mut strokes = [0.0; LEGS];
        for (i, leg) in nominal.legs.iter().enumerate() {
            let rail = leg.rail_end - leg.rail_start;
            strokes[i] = rail.norm();
            axes[i] = rail / strokes[i];
            bases[i] = rail_basis(&axes[i]);
            let v = &mut values[i * PER_LEG..(i + 1) * PER_LEG];
            v[ZERO] = leg.zero;
            for c in 0..3 {
                v[PLATFORM_JOINT + c] = leg.platform_joint[c];
            }
            v[LINK_LENGTH] = leg.link_length.unwrap_or(nominal.link.length);
        }
        Self { nominal: nominal.clone(), axes, bases, strokes, values }
    }

    /// The nominal machine.
    pub fn nominal_spec(&self) -> &RobotSpec {
        &self.nominal
    }

    /// The values, in the order of [`name`].
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Parameter `index`.
    pub fn get(&self, index: usize) -> f64 {
        self.values[index]
    }

    /// Sets parameter `index`.
    pub fn set(&mut self, index: usize, value: f64) {
        self.values[index] = value;
    }

    /// Adds `step[k]` to parameter `indices[k]`.
    pub fn add(&mut self, indices: &[usize], step: &[f64]) {
        for (&j, &s) in indices.iter().zip(step) {
            self.values[j] += s;
        }
    }

    /// Leg `i`'s geometry.
    pub fn leg(&self, i: usize) -> LegGeometry {
        let v = &self.values[i * PER_LEG..(i + 1) * PER_LEG];
        let (u1, u2) = self.bases[i];
        let rail_start = self.nominal.legs[i].rail_start + v[RAIL_POINT] * u1 + v[RAIL_POINT + 1] * u2;
        let w = self.axes[i] + v[RAIL_DIRECTION] * u1 + v[RAIL_DIRECTION + 1] * u2;
        let direction_norm = w.norm();
        LegGeometry {
            rail_start,
            rail_axis: w / direction_norm,
            direction_norm,
            zero: v[ZERO],
            platform_joint: Vector3::new(v[PLATFORM_JOINT], v[PLATFORM_JOINT + 1], v[PLATFORM_JOINT + 2]),
            link_length: v[LINK_LENGTH],
            basis: (u1, u2),
        }
    }

    /// The machine these parameters describe: the nominal spec with each leg's rail start,
    /// rail end (nominal stroke along the new direction), zero, platform joint and link length
    /// replaced. A link length equal to `[link] length` is written as the default (`None`).
    pub fn spec(&self) -> RobotSpec {
        let mut spec = self.nominal.clone();
        for i in 0..LEGS {
            let g = self.leg(i);
            let leg = &mut spec.legs[i];
            leg.rail_start = g.rail_start;
            leg.rail_end = g.rail_start + self.strokes[i] * g.rail_axis;
            leg.zero = g.zero;
            leg.platform_joint = g.platform_joint;
            leg.link_length = (g.link_length != spec.link.length).then_some(g.link_length);
        }
        spec
    }
}
