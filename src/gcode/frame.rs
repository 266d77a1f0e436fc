//! The work frame: how program axes X, Y, Z lie in the base frame.
//!
//! A [`WorkRotation`] `W` (3x3, rows; column k is the base-frame direction of program axis k)
//! maps a program position `p` (m) to the base position `work_origin + W p`, arc centres and
//! normals the same way, and a program orientation `R_prog` (from A, B, C by the angle
//! convention, in work axes) to `R_base = W R_prog Wᵀ`.
//!
//! The default ([`WorkRotation::from_gravity`]) makes program +Z point against gravity (away
//! from the work, as CAM assumes) and keeps X, Y, Z right-handed: `Z_w = -g/|g|`;
//! `X_w` = base x projected onto the plane normal to `Z_w`, normalised (base y when base x is
//! within [`PARALLEL_LIMIT`] of gravity's line); `Y_w = Z_w × X_w`. Zero gravity: the identity.
//! On the built-in paper machine (g = (0, 0, 9.81), base z down) that is the base turned half a
//! turn about x: program X = base x, Y = base -y, Z = base -z.
//!
//! Arithmetic: the identity maps exactly as if there were no rotation (bit for bit), and a
//! diagonal W (the identity or a half turn about a base axis) flips signs exactly, angles
//! included; any other W goes through the matrices (angles read back as in [`super::angles`]).

use core::fmt;

use super::angles::{
    AngleConvention, M3, gimbal, mul, pose_angles, pose_matrix, read_pose_angles, read_word_angles,
    word_angles, word_matrix,
};

/// Largest accepted deviation of `WᵀW` from the identity (any entry).
pub const ORTHONORMAL_TOLERANCE: f64 = 1e-9;

/// The length under which base x's projection onto the plane normal to gravity counts as
/// zero (base x along gravity's line): base y is projected instead.
pub const PARALLEL_LIMIT: f64 = 1e-6;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Identity,
    /// Diagonal with these signs (±1, product +1): exact sign flips.
    Diagonal([f64; 3]),
    General,
}

/// A right-handed orthonormal 3x3 matrix: program axes in the base frame. Only valid ones
/// can be made ([`WorkRotation::new`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkRotation {
    rows: M3,
    kind: Kind,
}

/// Why a matrix is not a work rotation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FrameError {
    /// An entry is NaN or infinite: `rows[row][col]`.
    NotFinite { row: usize, col: usize, value: f64 },
    /// `WᵀW` differs from the identity by `deviation` (> [`ORTHONORMAL_TOLERANCE`]).
    NotOrthonormal { deviation: f64 },
    /// Orthonormal but a reflection: the determinant is -1.
    LeftHanded,
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NotFinite { row, col, value } => {
                write!(f, "row {row}, column {col} is {value}: every entry must be a finite number")
            }
            Self::NotOrthonormal { deviation } => write!(
                f,
                "not orthonormal: its columns (the program axes in the base frame) must be unit vectors at right angles, within {ORTHONORMAL_TOLERANCE:e} (WᵀW differs from the identity by {deviation:e})"
            ),
            Self::LeftHanded => write!(
                f,
                "left-handed (determinant -1): program X, Y, Z must be right-handed (column 3 = column 1 × column 2)"
            ),
        }
    }
}

impl std::error::Error for FrameError {}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// `v` over its length, scaled first so that tiny or huge vectors do not under- or overflow;
/// `None` for a zero vector.
fn unit(v: [f64; 3]) -> Option<[f64; 3]> {
    let m = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if !(m > 0.0) {
        return None;
    }
    let s = v.map(|x| x / m);
    let n = dot(s, s).sqrt();
    Some(s.map(|x| x / n))
}

fn transpose(m: &M3) -> M3 {
    core::array::from_fn(|i| core::array::from_fn(|j| m[j][i]))
}

/// -0 to +0, everything else unchanged.
fn plus_zero(v: [f64; 3]) -> [f64; 3] {
    v.map(|x| x + 0.0)
}

impl WorkRotation {
    /// Program axes parallel to the base's (what the program frame was before the work frame).
    pub const IDENTITY: Self =
        Self { rows: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], kind: Kind::Identity };

    /// `rows` if it is a rotation: finite, orthonormal within [`ORTHONORMAL_TOLERANCE`],
    /// determinant +1.
    pub fn new(rows: M3) -> Result<Self, FrameError> {
        for (row, r) in rows.iter().enumerate() {
            for (col, &value) in r.iter().enumerate() {
                if !value.is_finite() {
                    return Err(FrameError::NotFinite { row: row + 1, col: col + 1, value });
                }
            }
        }
        let wtw = mul(&transpose(&rows), &rows);
        let mut deviation = 0.0f64;
        for (i, r) in wtw.iter().enumerate() {
            for (j, &x) in r.iter().enumerate() {
                let want = if i == j { 1.0 } else { 0.0 };
                deviation = deviation.max((x - want).abs());
            }
        }
        // Not `<=`: a NaN deviation (overflow) is refused too.
        if !(deviation <= ORTHONORMAL_TOLERANCE) {
            return Err(FrameError::NotOrthonormal { deviation });
        }
        let c = |k: usize| [rows[0][k], rows[1][k], rows[2][k]];
        if dot(cross(c(0), c(1)), c(2)) < 0.0 {
            return Err(FrameError::LeftHanded);
        }
        let rows = rows.map(plus_zero);
        let off_diagonal_zero = (0..3).all(|i| (0..3).all(|j| i == j || rows[i][j] == 0.0));
        let signs = [rows[0][0], rows[1][1], rows[2][2]];
        let kind = if off_diagonal_zero && signs.iter().all(|s| s.abs() == 1.0) {
            if signs == [1.0; 3] { Kind::Identity } else { Kind::Diagonal(signs) }
        } else {
            Kind::General
        };
        Ok(Self { rows, kind })
    }

    /// The default for a robot whose gravity is `g` (base frame): program +Z against gravity,
    /// X along base x projected (base y if x is along gravity), right-handed. Zero or
    /// non-finite gravity: the identity.
    pub fn from_gravity(g: [f64; 3]) -> Self {
        if !g.iter().all(|x| x.is_finite()) {
            return Self::IDENTITY;
        }
        let Some(down) = unit(g) else { return Self::IDENTITY };
        let z = down.map(|x| -x);
        let project = |b: [f64; 3]| {
            let h = dot(b, z);
            [b[0] - h * z[0], b[1] - h * z[1], b[2] - h * z[2]]
        };
        let px = project([1.0, 0.0, 0.0]);
        let x = if dot(px, px).sqrt() < PARALLEL_LIMIT { project([0.0, 1.0, 0.0]) } else { px };
        let x = unit(x).unwrap_or([1.0, 0.0, 0.0]);
        let y = cross(z, x);
        let rows = [[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]];
        // Orthonormal to rounding by construction.
        Self::new(rows).unwrap_or(Self::IDENTITY)
    }

    /// The matrix, rows (column k: program axis k in the base frame).
    pub fn rows(&self) -> M3 {
        self.rows
    }

    /// Whether program axes are the base's.
    pub fn is_identity(&self) -> bool {
        self.kind == Kind::Identity
    }

    /// `W v`: a program-frame vector in the base frame.
    pub fn to_base(&self, v: [f64; 3]) -> [f64; 3] {
        match self.kind {
            Kind::Identity => v,
            _ => plus_zero(core::array::from_fn(|i| dot(self.rows[i], v))),
        }
    }

    /// `Wᵀ v`: a base-frame vector in the program frame.
    pub fn to_work(&self, v: [f64; 3]) -> [f64; 3] {
        match self.kind {
            Kind::Identity => v,
            _ => {
                let c = |k: usize| [self.rows[0][k], self.rows[1][k], self.rows[2][k]];
                plus_zero(core::array::from_fn(|k| dot(c(k), v)))
            }
        }
    }

    /// The base-frame orientation of the words `abc` (rad) under `conv`, as either the same
    /// convention's words in base axes (`Ok`: exact, for the identity and a diagonal W) or a
    /// matrix to read back (`Err`).
    pub(crate) fn base_orientation(&self, conv: AngleConvention, abc: [f64; 3]) -> Result<[f64; 3], M3> {
        match self.kind {
            Kind::Identity => Ok(abc),
            // W R_n(t) Wᵀ = R_{W n}(t) for a rotation W; W e_k = s_k e_k.
            Kind::Diagonal(s) => Ok([s[0] * abc[0], s[1] * abc[1], s[2] * abc[2]]),
            Kind::General => {
                let r = word_matrix(conv, abc[0], abc[1], abc[2]);
                Err(mul(&self.rows, &mul(&r, &transpose(&self.rows))))
            }
        }
    }

    /// The program-frame orientation of base pose angles (rad): as pose angles of the program
    /// axes (`Ok`, exact for a diagonal W) or the matrix `Wᵀ R W` (`Err`).
    pub(crate) fn work_orientation(&self, angles: [f64; 3]) -> Result<[f64; 3], M3> {
        match self.kind {
            Kind::Identity => Ok(angles),
            Kind::Diagonal(s) => Ok([s[0] * angles[0], s[1] * angles[1], s[2] * angles[2]]),
            Kind::General => {
                let r = pose_matrix(angles[0], angles[1], angles[2]);
                Err(mul(&transpose(&self.rows), &mul(&r, &self.rows)))
            }
        }
    }
}

/// The pose angles (rad, base frame) of the words `abc` (degrees, about the axes of the work
/// frame `w`); as [`pose_angles`], which it is for the identity.
pub fn pose_angles_in(
    conv: AngleConvention,
    w: &WorkRotation,
    abc: [f64; 3],
    previous: [f64; 3],
) -> Result<[f64; 3], String> {
    if w.is_identity() {
        return pose_angles(conv, abc, previous);
    }
    let rad = abc.map(f64::to_radians);
    let angles = match w.base_orientation(conv, rad) {
        // The same convention's words about the base axes (exact sign flips).
        Ok([a, b, c]) if conv == AngleConvention::Direct => Ok([a, b, c]),
        Ok([a, b, c]) => read_pose_angles(&word_matrix(conv, a, b, c), previous),
        Err(r) => read_pose_angles(&r, previous),
    }
    .map_err(|psi| gimbal(abc, psi))?;
    Ok(angles.map(|x| x + 0.0))
}

/// The words A, B, C (degrees, about the axes of the work frame `w`) of base pose angles
/// (rad); as [`word_angles`], which it is for the identity.
pub fn word_angles_in(conv: AngleConvention, w: &WorkRotation, angles: [f64; 3]) -> [f64; 3] {
    if w.is_identity() {
        return word_angles(conv, angles);
    }
    let abc = match w.work_orientation(angles) {
        Ok(a) => word_angles(conv, a),
        Err(r) => read_word_angles(conv, &r).map(f64::to_degrees),
    };
    abc.map(|x| x + 0.0)
}
