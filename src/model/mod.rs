//! The machine description: geometry, mass properties, friction and limits of a six-leg PUS
//! (HexaSlide) machine.
//!
//! A [`RobotSpec`] is plain data as a user writes it (every field public, SI units). A
//! [`Robot`] is a validated spec plus the quantities derived from it once (unit rail vectors,
//! strokes, the universal-joint axes, the link directions at the home pose). Every algorithm
//! takes `&Robot`; nothing mutates it.
//!
//! Frames: the base frame O is fixed to the ground; the platform frame is fixed to the platform
//! at the tool point C. See `../shared/conventions.md` and the README's "Conventions" section.

mod drive;
mod paper;

pub use drive::{Drive, DriveSpec, DrivesSpec};
pub use paper::{PAPER_HOME_Z, paper_spec};

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use crate::frames::rotation;

/// Number of legs of a HexaSlide machine.
pub const LEGS: usize = 6;

/// A platform pose `[x, y, z, psi, theta, phi]` (m, rad): the tool point C in the base frame and
/// the Euler angles of Eq. 1.
pub type Pose = [f64; 6];

/// Relative tolerance for the symmetry of an inertia matrix.
const INERTIA_SYMMETRY_TOL: f64 = 1e-9;
/// Tolerance (kg·m², relative to the largest principal moment) for positive semi-definiteness.
const INERTIA_PSD_TOL: f64 = 1e-12;
/// Smallest |n x alpha| accepted at the home pose: below it the universal joint's first axis
/// is (nearly) along the link and the joint frame of Eq. 13 is undefined.
const MIN_U_AXIS_SINE: f64 = 1e-3;

/// One leg's geometry, as the user gives it.
#[derive(Debug, Clone, PartialEq)]
pub struct LegSpec {
    /// Rail start A0 (base frame, m): the physical start of the stroke.
    pub rail_start: Vector3<f64>,
    /// Rail end A1 (base frame, m): the physical end of the stroke.
    pub rail_end: Vector3<f64>,
    /// Encoder zero (m): where lambda = 0 lies along the rail, measured from A0 towards A1.
    /// lambda is measured from A0 + zero a, so the stroke A0..A1 is lambda in
    /// [-zero, |A1 - A0| - zero]. 0 for a machine whose encoders read 0 at A0.
    pub zero: f64,
    /// This leg's link length (m); `None`: [`LinkSpec::length`].
    pub link_length: Option<f64>,
    /// Spherical-joint centre CB' in the platform frame (m, from C).
    pub platform_joint: Vector3<f64>,
    /// First axis alpha of the universal joint, fixed on the slider (base frame; normalised on
    /// validation). `None`: unit(a x n) at the home pose, as for the paper's machine.
    pub u_axis: Option<Vector3<f64>>,
}

/// The link (identical for the six legs).
#[derive(Debug, Clone, PartialEq)]
pub struct LinkSpec {
    /// Distance between the universal-joint and spherical-joint centres (m).
    pub length: f64,
    /// Mass (kg), centre of mass half-way along the link.
    pub mass: f64,
    /// Inertia about the link's centre of mass in the link frame of Eq. 13 (kg·m²): x =
    /// ((n x alpha) x n)/|n x alpha|, y = (n x alpha)/|n x alpha|, z = n.
    pub inertia: Matrix3<f64>,
}

/// The platform's mass properties.
#[derive(Debug, Clone, PartialEq)]
pub struct MassProperties {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of gravity G in the platform frame (m, from C), i.e. CG'. The paper's GC =
    /// (0, 0, -0.007) is the vector from G to C, so CG' = (0, 0, 0.007).
    pub cg: Vector3<f64>,
    /// Inertia about G in the platform frame (kg·m²).
    pub inertia: Matrix3<f64>,
}

/// Joint friction (Eqs. 30 and 31 with the Appendix's Coulomb terms).
///
/// Slider: f_s = -c_s lambdadot - mu_s |N| sign(lambdadot) - (2 pi tau_b / lead) sign(lambdadot).
/// Universal joint: f_u = -c_u omega_l - k_u |F_A| unit(omega_l).
/// Spherical joint: f_p = -c_p (omega_l - omega) - k_p |F_B| unit(omega_l - omega).
/// sign(0) = 0 and unit(0) = 0: at rest there is no Coulomb term (static friction is
/// indeterminate in an inverse-dynamics model).
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionSpec {
    /// c_s, viscous slider friction (N·s/m).
    pub slider_viscous: f64,
    /// mu_s, Coulomb coefficient of the linear guide on the normal force |N| (dimensionless).
    pub slider_coulomb: f64,
    /// tau_b, frictional torque of the ball screw (N·m).
    pub screw_torque: f64,
    /// Lead of the ball screw (m per revolution); turns tau_b into a force 2 pi tau_b / lead.
    pub screw_lead: f64,
    /// c_u, viscous friction of the universal joint (N·m·s/rad).
    pub u_viscous: f64,
    /// k_u, Coulomb friction of the universal joint: the moment is k_u |F_A| (m).
    pub u_coulomb: f64,
    /// c_p, viscous friction of the spherical joint (N·m·s/rad).
    pub s_viscous: f64,
    /// k_p, Coulomb friction of the spherical joint: the moment is k_p |F_B| (m).
    pub s_coulomb: f64,
}

/// Machine limits checked by the planner and reported by `evaluate`.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitsSpec {
    /// Keep-out at both ends of every rail (m): 0 + margin <= lambda <= stroke - margin.
    pub stroke_margin: f64,
    /// Largest |lambdadot| (m/s).
    pub slider_speed: f64,
    /// Largest |lambdaddot| (m/s²).
    pub slider_acceleration: f64,
    /// Largest |lambda'''| (m/s³), used by the planner's slider-space moves.
    pub slider_jerk: f64,
    /// Largest |tau| (N).
    pub force: f64,
    /// Largest universal-joint deflection: angle between the link and its home direction,
    /// seen from the slider (rad).
    pub u_angle: f64,
    /// Largest spherical-joint deflection: angle between the link and its home direction,
    /// seen from the platform frame (rad).
    pub s_angle: f64,
    /// Largest condition number of T1 (Eq. 26) accepted before a pose counts as near-singular.
    pub max_condition: f64,
}

/// A machine as the user describes it; [`Robot::new`] validates it.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSpec {
    /// Name under which the service lists the robot.
    pub name: String,
    /// The six legs.
    pub legs: [LegSpec; LEGS],
    /// The links.
    pub link: LinkSpec,
    /// Equivalent slider mass m_s (kg), a point mass at A_i that only translates.
    pub slider_mass: f64,
    /// The platform.
    pub platform: MassProperties,
    /// A tool (spindle, gripper, ...) permanently on the platform, in the platform frame (CG
    /// from C, inertia about its own CG): added to the platform like a request's payload, and
    /// to it when a request has one. `None`: no tool.
    pub tool: Option<MassProperties>,
    /// Gravity acceleration in the base frame (m/s²); the weight of a body of mass m is m g.
    pub gravity: Vector3<f64>,
    /// Joint friction.
    pub friction: FrictionSpec,
    /// Limits.
    pub limits: LimitsSpec,
    /// Servo drives (screw, motor, encoder), for every leg or per leg; none by default.
    pub drives: DrivesSpec,
    /// Home pose: the reference for joint deflections and the default starting guess of
    /// forward kinematics.
    pub home: Pose,
}

/// A leg after validation, with its derived quantities.
#[derive(Debug, Clone, PartialEq)]
pub struct Leg {
    /// Rail start A0 (base frame, m).
    pub rail_start: Vector3<f64>,
    /// Unit rail vector a = (A1 - A0)/|A1 - A0|.
    pub rail_axis: Vector3<f64>,
    /// Stroke |A1 - A0| (m).
    pub stroke: f64,
    /// Encoder zero (m from A0 along a), see [`LegSpec::zero`].
    pub zero: f64,
    /// The point where lambda = 0: A0 + zero a (base frame, m). The IK measures lambda from
    /// here.
    pub lambda_origin: Vector3<f64>,
    /// CB' (platform frame, m).
    pub platform_joint: Vector3<f64>,
    /// Link length l (m).
    pub link_length: f64,
    /// Unit first axis alpha of the universal joint (base frame).
    pub u_axis: Vector3<f64>,
    /// Link mass (kg).
    pub link_mass: f64,
    /// Link inertia about its centre, link frame (kg·m²).
    pub link_inertia: Matrix3<f64>,
    /// `Some((I_xx, I_zz))` when the link inertia is axisymmetric about the link axis
    /// (diagonal with I_xx = I_yy): the inertia in the base frame is then
    /// I_xx 1 + (I_zz - I_xx) n nᵀ whatever the frame's x and y axes, which the dynamics uses.
    pub link_inertia_axisymmetric: Option<(f64, f64)>,
    /// Slider mass (kg).
    pub slider_mass: f64,
    /// Link direction n at the home pose, base frame.
    pub home_dir: Vector3<f64>,
    /// Link direction n at the home pose, platform frame.
    pub home_dir_platform: Vector3<f64>,
}

impl Leg {
    /// The allowed slider range `(lo, hi)` (m) with `margin` kept clear at both physical ends
    /// of the rail: [margin - zero, stroke - zero - margin]. Every stroke check uses this.
    pub fn lambda_range(&self, margin: f64) -> (f64, f64) {
        (margin - self.zero, self.stroke - self.zero - margin)
    }

    /// Signed distance (m) of `lambda` inside [`Leg::lambda_range`]: negative outside.
    pub fn stroke_margin(&self, margin: f64, lambda: f64) -> f64 {
        let (lo, hi) = self.lambda_range(margin);
        (lambda - lo).min(hi - lambda)
    }
}

/// A validated machine.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    spec: RobotSpec,
    legs: [Leg; LEGS],
    /// What the dynamics moves with the platform: the platform, the tool, and a payload from
    /// [`Robot::with_payload`].
    platform: MassProperties,
    /// The six legs' drives, when the spec gives them.
    drives: Option<[Drive; LEGS]>,
}

/// Why a [`RobotSpec`] (or a payload) was refused. Each variant names the field, as a path
/// such as `legs[2].rail_end` or `link.inertia`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// A number is NaN or infinite.
    #[error("{field}: must be a finite number, got {value}")]
    NotFinite {
        /// Field path.
        field: String,
        /// The value.
        value: f64,
    },
    /// A length or mass that must be strictly positive.
    #[error("{field}: must be > 0, got {value}")]
    NotPositive {
        /// Field path.
        field: String,
        /// The value.
        value: f64,
    },
    /// A coefficient or limit that must not be negative.
    #[error("{field}: must be >= 0, got {value}")]
    Negative {
        /// Field path.
        field: String,
        /// The value.
        value: f64,
    },
    /// An inertia matrix that is not symmetric.
    #[error("{field}: inertia must be symmetric, largest |I[r][c] - I[c][r]| is {asymmetry}")]
    NotSymmetric {
        /// Field path.
        field: String,
        /// Largest asymmetry (kg·m²).
        asymmetry: f64,
    },
    /// An inertia matrix with a negative principal moment.
    #[error("{field}: inertia must be positive semi-definite, smallest eigenvalue is {min_eigenvalue}")]
    NotPositiveSemiDefinite {
        /// Field path.
        field: String,
        /// Smallest eigenvalue (kg·m²).
        min_eigenvalue: f64,
    },
    /// A number below its smallest allowed value.
    #[error("{field}: must be >= {min}, got {value}")]
    BelowMin {
        /// Field path.
        field: String,
        /// The value.
        value: f64,
        /// The smallest allowed value.
        min: f64,
    },
    /// A number above its largest allowed value.
    #[error("{field}: must be <= {max}, got {value}")]
    AboveMax {
        /// Field path.
        field: String,
        /// The value.
        value: f64,
        /// The largest allowed value.
        max: f64,
    },
    /// A field that must be given (after defaults and merges) is absent.
    #[error("{field}: missing field: {reason}")]
    Missing {
        /// Field path.
        field: String,
        /// Why it is needed.
        reason: String,
    },
    /// Any other inconsistency, explained.
    #[error("{field}: {reason}")]
    Invalid {
        /// Field path.
        field: String,
        /// What is wrong.
        reason: String,
    },
}

impl ModelError {
    /// Whether this is a check across fields (an inconsistent robot: a rail of zero length, a
    /// stroke margin larger than a stroke, a home pose out of reach, a locked or undefined
    /// universal joint, an inertia matrix that is not symmetric or not positive semi-definite)
    /// rather than a check of one value against its own bounds (finite, > 0, >= 0, a non-blank
    /// name, a condition number >= 1). The service answers the first with 422, the second with
    /// 400; its API description states every check of the second kind.
    pub fn is_cross_field(&self) -> bool {
        match self {
            Self::NotFinite { .. }
            | Self::NotPositive { .. }
            | Self::Negative { .. }
            | Self::AboveMax { .. }
            | Self::BelowMin { .. }
            | Self::Missing { .. } => false,
            Self::NotSymmetric { .. } | Self::NotPositiveSemiDefinite { .. } => true,
            Self::Invalid { field, .. } => !matches!(field.as_str(), "name" | "limits.max_condition"),
        }
    }

    /// The path of the offending field.
    pub fn field(&self) -> &str {
        match self {
            Self::NotFinite { field, .. }
            | Self::NotPositive { field, .. }
            | Self::Negative { field, .. }
            | Self::NotSymmetric { field, .. }
            | Self::NotPositiveSemiDefinite { field, .. }
            | Self::AboveMax { field, .. }
            | Self::BelowMin { field, .. }
            | Self::Missing { field, .. }
            | Self::Invalid { field, .. } => field,
        }
    }
}

pub(crate) fn finite(field: &str, v: f64) -> Result<f64, ModelError> {
    if v.is_finite() { Ok(v) } else { Err(ModelError::NotFinite { field: field.into(), value: v }) }
}

pub(crate) fn positive(field: &str, v: f64) -> Result<f64, ModelError> {
    finite(field, v)?;
    if v > 0.0 { Ok(v) } else { Err(ModelError::NotPositive { field: field.into(), value: v }) }
}

pub(crate) fn non_negative(field: &str, v: f64) -> Result<f64, ModelError> {
    finite(field, v)?;
    if v >= 0.0 { Ok(v) } else { Err(ModelError::Negative { field: field.into(), value: v }) }
}

pub(crate) fn finite_vec(field: &str, v: &Vector3<f64>) -> Result<(), ModelError> {
    for (i, x) in v.iter().enumerate() {
        finite(&format!("{field}[{i}]"), *x)?;
    }
    Ok(())
}

/// Checks that `m` is a finite, symmetric, positive semi-definite inertia matrix.
pub(crate) fn inertia(field: &str, m: &Matrix3<f64>) -> Result<(), ModelError> {
    for r in 0..3 {
        for c in 0..3 {
            finite(&format!("{field}[{r}][{c}]"), m[(r, c)])?;
        }
    }
    let scale = m.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
    let asymmetry = (m - m.transpose()).iter().fold(0.0_f64, |a, x| a.max(x.abs()));
    if asymmetry > INERTIA_SYMMETRY_TOL * scale.max(1e-300) {
        return Err(ModelError::NotSymmetric { field: field.into(), asymmetry });
    }
    let min_eigenvalue = SymmetricEigen::new(*m).eigenvalues.min();
    if min_eigenvalue < -INERTIA_PSD_TOL * scale {
        return Err(ModelError::NotPositiveSemiDefinite { field: field.into(), min_eigenvalue });
    }
    Ok(())
}

/// `Some((I_xx, I_zz))` for a diagonal inertia with I_xx = I_yy.
fn axisymmetric(m: &Matrix3<f64>) -> Option<(f64, f64)> {
    let diagonal = (0..3).all(|i| (0..3).all(|j| i == j || m[(i, j)] == 0.0));
    (diagonal && m[(0, 0)] == m[(1, 1)]).then_some((m[(0, 0)], m[(2, 2)]))
}

impl MassProperties {
    /// Validates mass (> 0 unless `allow_zero_mass`), CG and inertia; `field` prefixes the paths.
    pub fn validate(&self, field: &str, allow_zero_mass: bool) -> Result<(), ModelError> {
        let mf = format!("{field}.mass");
        if allow_zero_mass {
            non_negative(&mf, self.mass)?;
        } else {
            positive(&mf, self.mass)?;
        }
        finite_vec(&format!("{field}.cg"), &self.cg)?;
        inertia(&format!("{field}.inertia"), &self.inertia)
    }

    /// The rigid union of two bodies, both described in the same frame: total mass, combined
    /// centre of gravity and the inertia about it (parallel-axis theorem).
    pub fn combined(&self, other: &MassProperties) -> MassProperties {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return self.clone();
        }
        let cg = (self.cg * self.mass + other.cg * other.mass) / mass;
        let shifted = |b: &MassProperties| {
            let r = b.cg - cg;
            b.inertia + b.mass * (Matrix3::identity() * r.dot(&r) - r * r.transpose())
        };
        MassProperties { mass, cg, inertia: shifted(self) + shifted(other) }
    }
}

impl Robot {
    /// Validates `spec` and derives the per-leg quantities.
    pub fn new(spec: RobotSpec) -> Result<Self, ModelError> {
        if spec.name.trim().is_empty() {
            return Err(ModelError::Invalid { field: "name".into(), reason: "must not be empty".into() });
        }
        let link_length = positive("link.length", spec.link.length)?;
        positive("link.mass", spec.link.mass)?;
        inertia("link.inertia", &spec.link.inertia)?;
        positive("slider_mass", spec.slider_mass)?;
        spec.platform.validate("platform", false)?;
        if let Some(tool) = &spec.tool {
            tool.validate("tool", true)?;
        }
        finite_vec("gravity", &spec.gravity)?;
        let f = &spec.friction;
        non_negative("friction.slider_viscous", f.slider_viscous)?;
        non_negative("friction.slider_coulomb", f.slider_coulomb)?;
        non_negative("friction.screw_torque", f.screw_torque)?;
        positive("friction.screw_lead", f.screw_lead)?;
        non_negative("friction.u_viscous", f.u_viscous)?;
        non_negative("friction.u_coulomb", f.u_coulomb)?;
        non_negative("friction.s_viscous", f.s_viscous)?;
        non_negative("friction.s_coulomb", f.s_coulomb)?;
        let lim = &spec.limits;
        non_negative("limits.stroke_margin", lim.stroke_margin)?;
        positive("limits.slider_speed", lim.slider_speed)?;
        positive("limits.slider_acceleration", lim.slider_acceleration)?;
        positive("limits.slider_jerk", lim.slider_jerk)?;
        positive("limits.force", lim.force)?;
        positive("limits.u_angle", lim.u_angle)?;
        positive("limits.s_angle", lim.s_angle)?;
        finite("limits.max_condition", lim.max_condition)?;
        if lim.max_condition < 1.0 {
            return Err(ModelError::Invalid {
                field: "limits.max_condition".into(),
                reason: format!("a condition number is >= 1, got {}", lim.max_condition),
            });
        }
        for (i, x) in spec.home.iter().enumerate() {
            finite(&format!("home[{i}]"), *x)?;
        }

        let r_home = rotation(spec.home[3], spec.home[4], spec.home[5]);
        let c_home = Vector3::new(spec.home[0], spec.home[1], spec.home[2]);
        let mut legs = Vec::with_capacity(LEGS);
        for (i, ls) in spec.legs.iter().enumerate() {
            let p = |name: &str| format!("legs[{i}].{name}");
            finite_vec(&p("rail_start"), &ls.rail_start)?;
            finite_vec(&p("rail_end"), &ls.rail_end)?;
            finite_vec(&p("platform_joint"), &ls.platform_joint)?;
            let zero = finite(&p("zero"), ls.zero)?;
            let l = match ls.link_length {
                Some(v) => positive(&p("link_length"), v)?,
                None => link_length,
            };
            let rail = ls.rail_end - ls.rail_start;
            let stroke = rail.norm();
            if !(stroke > 1e-9) {
                return Err(ModelError::Invalid {
                    field: p("rail_end"),
                    reason: format!("the rail has zero length (|rail_end - rail_start| = {stroke} m)"),
                });
            }
            if 2.0 * lim.stroke_margin >= stroke {
                return Err(ModelError::Invalid {
                    field: "limits.stroke_margin".into(),
                    reason: format!(
                        "twice the margin ({} m) leaves nothing of leg {}'s stroke ({stroke} m)",
                        2.0 * lim.stroke_margin,
                        i + 1
                    ),
                });
            }
            let a = rail / stroke;
            let lambda_origin = ls.rail_start + zero * a;
            // Home link direction from the closed-form IK (Eq. 8), needed for alpha and limits.
            let b = c_home + r_home * ls.platform_joint;
            let d = b - lambda_origin;
            let ad = a.dot(&d);
            let k = ad * ad - d.dot(&d) + l * l;
            if !(k > 0.0) {
                return Err(ModelError::Invalid {
                    field: "home".into(),
                    reason: format!("leg {} cannot reach the home pose (discriminant {k} m²)", i + 1),
                });
            }
            let lambda = ad - k.sqrt();
            let n = (d - lambda * a) / l;
            let alpha = match &ls.u_axis {
                Some(u) => {
                    finite_vec(&p("u_axis"), u)?;
                    let norm = u.norm();
                    if !(norm > 1e-12) {
                        return Err(ModelError::Invalid {
                            field: p("u_axis"),
                            reason: "must not be the zero vector".into(),
                        });
                    }
                    u / norm
                }
                None => {
                    let u = a.cross(&n);
                    let norm = u.norm();
                    if !(norm > MIN_U_AXIS_SINE) {
                        return Err(ModelError::Invalid {
                            field: p("u_axis"),
                            reason: "cannot default to unit(a x n): the link is along the rail at home; give u_axis".into(),
                        });
                    }
                    u / norm
                }
            };
            if n.cross(&alpha).norm() < MIN_U_AXIS_SINE {
                return Err(ModelError::Invalid {
                    field: p("u_axis"),
                    reason:
                        "is (nearly) parallel to the link at the home pose; the universal joint is locked"
                            .into(),
                });
            }
            legs.push(Leg {
                rail_start: ls.rail_start,
                rail_axis: a,
                stroke,
                zero,
                lambda_origin,
                platform_joint: ls.platform_joint,
                link_length: l,
                u_axis: alpha,
                link_mass: spec.link.mass,
                link_inertia: spec.link.inertia,
                link_inertia_axisymmetric: axisymmetric(&spec.link.inertia),
                slider_mass: spec.slider_mass,
                home_dir: n,
                home_dir_platform: r_home.transpose() * n,
            });
        }
        let legs: [Leg; LEGS] = legs.try_into().expect("six legs");
        let drives = drive::resolve(&spec.drives, f.screw_lead)?;
        let platform = match &spec.tool {
            Some(tool) => spec.platform.combined(tool),
            None => spec.platform.clone(),
        };
        Ok(Self { spec, legs, platform, drives })
    }

    /// The paper's machine (Appendix A.1), named "paper".
    pub fn paper() -> Self {
        Self::new(paper_spec()).expect("the built-in paper machine is valid")
    }

    /// The spec this robot was built from.
    pub fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    /// Name.
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// The six validated legs.
    pub fn legs(&self) -> &[Leg; LEGS] {
        &self.legs
    }

    /// Mass properties of everything rigidly on the platform: the platform, the spec's tool,
    /// and a payload if built with [`Robot::with_payload`].
    pub fn platform(&self) -> &MassProperties {
        &self.platform
    }

    /// Gravity (m/s², base frame).
    pub fn gravity(&self) -> &Vector3<f64> {
        &self.spec.gravity
    }

    /// Friction parameters.
    pub fn friction(&self) -> &FrictionSpec {
        &self.spec.friction
    }

    /// Limits.
    pub fn limits(&self) -> &LimitsSpec {
        &self.spec.limits
    }

    /// The six legs' validated drives, or `None` for a robot without drives.
    pub fn drives(&self) -> Option<&[Drive; LEGS]> {
        self.drives.as_ref()
    }

    /// Home pose.
    pub fn home(&self) -> Pose {
        self.spec.home
    }

    /// Total mass of everything that moves: platform, links and sliders (kg).
    pub fn moving_mass(&self) -> f64 {
        self.platform.mass + self.legs.iter().map(|l| l.link_mass + l.slider_mass).sum::<f64>()
    }

    /// This robot with a payload (tool or workpiece) rigidly added to the platform. The
    /// payload's CG and inertia (about its own CG) are in the platform frame.
    pub fn with_payload(&self, payload: &MassProperties) -> Result<Self, ModelError> {
        payload.validate("payload", true)?;
        let mut r = self.clone();
        r.spec.platform = self.spec.platform.combined(payload);
        r.platform = self.platform.combined(payload);
        Ok(r)
    }

    /// This robot with other limits (validated like the spec's).
    pub fn with_limits(&self, limits: LimitsSpec) -> Result<Self, ModelError> {
        let mut spec = self.spec.clone();
        spec.limits = limits;
        Robot::new(spec)
    }
}
