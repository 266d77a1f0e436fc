//! The robot file format (TOML or JSON, same fields) and its conversion to and from
//! [`RobotSpec`]. The only place where serde meets the machine model.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::error::{ApiError, from_json, from_toml};
use crate::model::{
    DriveSpec, DrivesSpec, FrictionSpec, LegSpec, LimitsSpec, LinkSpec, MassProperties, Robot, RobotSpec,
    paper_spec,
};

/// `friction.screw_lead` when neither it nor a drive gives a lead (m/rev).
pub const DEFAULT_SCREW_LEAD: f64 = 0.01;

/// An inertia matrix: either its diagonal `[Ixx, Iyy, Izz]` or the full 3x3 rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged, expecting = "an inertia in kg·m²: [Ixx, Iyy, Izz] or three rows of three numbers")]
pub enum InertiaFile {
    /// Principal moments on the diagonal (kg·m²).
    Diagonal([f64; 3]),
    /// Full matrix, rows (kg·m²).
    Full([[f64; 3]; 3]),
}

impl InertiaFile {
    /// As a matrix.
    pub fn matrix(&self) -> Matrix3<f64> {
        match self {
            Self::Diagonal(d) => Matrix3::from_diagonal(&Vector3::from(*d)),
            Self::Full(r) => Matrix3::from_fn(|i, j| r[i][j]),
        }
    }

    /// The one check of the diagonal form on its own: each principal moment >= 0 (a full
    /// matrix is checked as a whole by the model: symmetric, positive semi-definite).
    pub fn check(&self, field: &str) -> Result<(), ApiError> {
        if let Self::Diagonal(d) = self {
            for (i, x) in d.iter().enumerate() {
                if !(*x >= 0.0) {
                    return Err(ApiError::invalid(
                        format!("{field}[{i}]"),
                        format!("a principal moment of inertia must be >= 0, got {x}"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The shortest faithful form of `m`.
    pub fn from_matrix(m: &Matrix3<f64>) -> Self {
        let off_diagonal_zero = (0..3).all(|i| (0..3).all(|j| i == j || m[(i, j)] == 0.0));
        if off_diagonal_zero {
            Self::Diagonal([m[(0, 0)], m[(1, 1)], m[(2, 2)]])
        } else {
            Self::Full(std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)])))
        }
    }
}

/// One leg.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegFile {
    /// A0, base frame (m).
    pub rail_start: [f64; 3],
    /// A1, base frame (m).
    pub rail_end: [f64; 3],
    /// CB', platform frame (m).
    pub platform_joint: [f64; 3],
    /// Universal joint's fixed axis (base frame); default unit(a x n) at the home pose.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u_axis: Option<[f64; 3]>,
    /// Encoder zero: where lambda = 0 lies along the rail, m from `rail_start` towards
    /// `rail_end` (default 0). The stroke keeps its ends: lambda in [-zero, |A1 - A0| - zero].
    #[serde(default, skip_serializing_if = "is_zero")]
    pub zero: f64,
    /// This leg's link length (m); default `[link] length`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link_length: Option<f64>,
    /// This leg's drive: its fields replace the robot's `[drive]` field by field.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drive: Option<DriveFile>,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// A servo drive on a ball screw (`[drive]` for every leg, `legs[i].drive` per leg). After
/// the merge `efficiency`, `motor_inertia`, `screw_inertia` and `encoder_counts` are needed;
/// `screw_lead` defaults to `friction.screw_lead` and `gear_ratio` to 1.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveFile {
    /// m per screw revolution.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub screw_lead: Option<f64>,
    /// 0 < efficiency <= 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub efficiency: Option<f64>,
    /// Rotor inertia (kg·m²).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motor_inertia: Option<f64>,
    /// Screw inertia, screw side (kg·m²).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub screw_inertia: Option<f64>,
    /// Motor revolutions per screw revolution.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gear_ratio: Option<f64>,
    /// Counts per motor revolution.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub encoder_counts: Option<f64>,
}

impl DriveFile {
    /// As the core's drive (checked by the model).
    pub fn to_core(&self) -> DriveSpec {
        DriveSpec {
            screw_lead: self.screw_lead,
            efficiency: self.efficiency,
            motor_inertia: self.motor_inertia,
            screw_inertia: self.screw_inertia,
            gear_ratio: self.gear_ratio,
            encoder_counts: self.encoder_counts,
        }
    }

    /// The file form of a core drive.
    pub fn from_core(d: &DriveSpec) -> Self {
        Self {
            screw_lead: d.screw_lead,
            efficiency: d.efficiency,
            motor_inertia: d.motor_inertia,
            screw_inertia: d.screw_inertia,
            gear_ratio: d.gear_ratio,
            encoder_counts: d.encoder_counts,
        }
    }
}

/// The links.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkFile {
    /// Joint-to-joint length (m).
    pub length: f64,
    /// Mass (kg).
    pub mass: f64,
    /// Inertia about the link centre, link frame (kg·m²).
    pub inertia: InertiaFile,
}

/// The sliders.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SliderFile {
    /// Equivalent moving mass (kg).
    pub mass: f64,
}

/// A rigid body: platform or payload.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyFile {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of gravity in the platform frame, from C (m).
    pub cg: [f64; 3],
    /// Inertia about the centre of gravity, platform frame (kg·m²).
    pub inertia: InertiaFile,
}

impl BodyFile {
    /// As core mass properties (not validated).
    pub fn to_core(&self) -> MassProperties {
        MassProperties { mass: self.mass, cg: Vector3::from(self.cg), inertia: self.inertia.matrix() }
    }

    fn from_core(m: &MassProperties) -> Self {
        Self { mass: m.mass, cg: m.cg.into(), inertia: InertiaFile::from_matrix(&m.inertia) }
    }
}

/// Friction; every field defaults to 0 (no friction) except `screw_lead` (the drive's lead,
/// else 0.01 m/rev).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrictionFile {
    /// c_s (N·s/m).
    pub slider_viscous: f64,
    /// mu_s (1).
    pub slider_coulomb: f64,
    /// tau_b (N·m).
    pub screw_torque: f64,
    /// Ball-screw lead (m/rev). Absent: the drive's `screw_lead`, else 0.01.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub screw_lead: Option<f64>,
    /// c_u (N·m·s/rad).
    pub u_viscous: f64,
    /// k_u (m).
    pub u_coulomb: f64,
    /// c_p (N·m·s/rad).
    pub s_viscous: f64,
    /// k_p (m).
    pub s_coulomb: f64,
}

impl Default for FrictionFile {
    fn default() -> Self {
        Self {
            slider_viscous: 0.0,
            slider_coulomb: 0.0,
            screw_torque: 0.0,
            screw_lead: None,
            u_viscous: 0.0,
            u_coulomb: 0.0,
            s_viscous: 0.0,
            s_coulomb: 0.0,
        }
    }
}

/// Limits; every field defaults to the built-in machine's value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LimitsFile {
    /// m.
    pub stroke_margin: f64,
    /// m/s.
    pub slider_speed: f64,
    /// m/s².
    pub slider_acceleration: f64,
    /// m/s³.
    pub slider_jerk: f64,
    /// N.
    pub force: f64,
    /// rad.
    pub u_angle: f64,
    /// rad.
    pub s_angle: f64,
    /// Largest accepted condition number of T1.
    pub max_condition: f64,
}

impl Default for LimitsFile {
    fn default() -> Self {
        Self::from_core(&paper_spec().limits)
    }
}

impl LimitsFile {
    /// From core limits.
    pub fn from_core(l: &LimitsSpec) -> Self {
        Self {
            stroke_margin: l.stroke_margin,
            slider_speed: l.slider_speed,
            slider_acceleration: l.slider_acceleration,
            slider_jerk: l.slider_jerk,
            force: l.force,
            u_angle: l.u_angle,
            s_angle: l.s_angle,
            max_condition: l.max_condition,
        }
    }

    /// To core limits (not validated).
    pub fn to_core(&self) -> LimitsSpec {
        LimitsSpec {
            stroke_margin: self.stroke_margin,
            slider_speed: self.slider_speed,
            slider_acceleration: self.slider_acceleration,
            slider_jerk: self.slider_jerk,
            force: self.force,
            u_angle: self.u_angle,
            s_angle: self.s_angle,
            max_condition: self.max_condition,
        }
    }
}

/// A robot file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    /// Name.
    pub name: String,
    /// Exactly six legs.
    pub legs: Vec<LegFile>,
    /// Links.
    pub link: LinkFile,
    /// Sliders.
    pub slider: SliderFile,
    /// Platform.
    pub platform: BodyFile,
    /// A tool permanently on the platform (mass, CG from C and inertia about it, platform
    /// frame): added to every request's payload. Absent: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tool: Option<BodyFile>,
    /// Gravity, base frame (m/s²).
    pub gravity: [f64; 3],
    /// Home pose [x, y, z, psi, theta, phi].
    pub home: [f64; 6],
    /// Friction (none if absent).
    #[serde(default)]
    pub friction: FrictionFile,
    /// Limits (the built-in defaults if absent).
    #[serde(default)]
    pub limits: LimitsFile,
    /// The drive of every leg (absent: none, unless the legs give their own).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drive: Option<DriveFile>,
}

impl RobotFile {
    /// Parses a TOML robot file.
    pub fn from_toml_str(text: &str) -> Result<Self, ApiError> {
        from_toml(text)
    }

    /// Parses a JSON robot file.
    pub fn from_json_str(text: &str) -> Result<Self, ApiError> {
        from_json(text)
    }

    /// The file form of a spec.
    pub fn from_spec(s: &RobotSpec) -> Self {
        let f = &s.friction;
        Self {
            name: s.name.clone(),
            legs: s
                .legs
                .iter()
                .zip(&s.drives.legs)
                .map(|(l, d)| LegFile {
                    rail_start: l.rail_start.into(),
                    rail_end: l.rail_end.into(),
                    platform_joint: l.platform_joint.into(),
                    u_axis: l.u_axis.map(Into::into),
                    zero: l.zero,
                    link_length: l.link_length,
                    drive: d.as_ref().map(DriveFile::from_core),
                })
                .collect(),
            link: LinkFile {
                length: s.link.length,
                mass: s.link.mass,
                inertia: InertiaFile::from_matrix(&s.link.inertia),
            },
            slider: SliderFile { mass: s.slider_mass },
            platform: BodyFile::from_core(&s.platform),
            tool: s.tool.as_ref().map(BodyFile::from_core),
            gravity: s.gravity.into(),
            home: s.home,
            friction: FrictionFile {
                slider_viscous: f.slider_viscous,
                slider_coulomb: f.slider_coulomb,
                screw_torque: f.screw_torque,
                screw_lead: Some(f.screw_lead),
                u_viscous: f.u_viscous,
                u_coulomb: f.u_coulomb,
                s_viscous: f.s_viscous,
                s_coulomb: f.s_coulomb,
            },
            limits: LimitsFile::from_core(&s.limits),
            drive: s.drives.common.as_ref().map(DriveFile::from_core),
        }
    }

    /// Converts and validates.
    pub fn to_robot(&self) -> Result<Robot, ApiError> {
        let legs: [LegFile; 6] = self.legs.clone().try_into().map_err(|v: Vec<LegFile>| {
            ApiError::invalid("legs", format!("a HexaSlide has exactly 6 legs, got {}", v.len()))
        })?;
        self.link.inertia.check("link.inertia")?;
        self.platform.inertia.check("platform.inertia")?;
        if let Some(t) = &self.tool {
            t.inertia.check("tool.inertia")?;
        }
        let f = &self.friction;
        let drives = DrivesSpec {
            common: self.drive.as_ref().map(DriveFile::to_core),
            legs: std::array::from_fn(|i| legs[i].drive.as_ref().map(DriveFile::to_core)),
        };
        // One lead for the screw friction and the drives: given in either place, it is both.
        let screw_lead = f.screw_lead.or(drives.screw_lead()).unwrap_or(DEFAULT_SCREW_LEAD);
        let spec = RobotSpec {
            name: self.name.clone(),
            legs: legs.map(|l| LegSpec {
                rail_start: l.rail_start.into(),
                rail_end: l.rail_end.into(),
                zero: l.zero,
                link_length: l.link_length,
                platform_joint: l.platform_joint.into(),
                u_axis: l.u_axis.map(Into::into),
            }),
            link: LinkSpec {
                length: self.link.length,
                mass: self.link.mass,
                inertia: self.link.inertia.matrix(),
            },
            slider_mass: self.slider.mass,
            platform: self.platform.to_core(),
            tool: self.tool.as_ref().map(BodyFile::to_core),
            gravity: self.gravity.into(),
            friction: FrictionSpec {
                slider_viscous: f.slider_viscous,
                slider_coulomb: f.slider_coulomb,
                screw_torque: f.screw_torque,
                screw_lead,
                u_viscous: f.u_viscous,
                u_coulomb: f.u_coulomb,
                s_viscous: f.s_viscous,
                s_coulomb: f.s_coulomb,
            },
            limits: self.limits.to_core(),
            drives,
            home: self.home,
        };
        Robot::new(spec).map_err(|e| {
            let e = ApiError::from(e);
            // Core paths name the spec's fields; the file spells two of them differently.
            let field = e.field.replace("slider_mass", "slider.mass");
            ApiError { field, ..e }
        })
    }
}

/// The unit (and frame) of each robot-file value, by table (`""` for the top level) and key.
fn unit_of(table: &str, key: &str) -> Option<&'static str> {
    Some(match (table, key) {
        ("", "gravity") => "m/s², base frame",
        ("", "home") => "x, y, z (m) of C in the base frame; psi, theta, phi (rad)",
        ("legs", "rail_start") => "m, base frame: A0 (the stroke's start)",
        ("legs", "zero") => "m from rail_start along the rail: where lambda = 0",
        ("legs", "link_length") => "m, this leg's link",
        ("legs", "rail_end") => "m, base frame: A1 (the stroke is |A1 - A0|)",
        ("legs", "platform_joint") => "m, platform frame, from C",
        ("legs", "u_axis") => "direction, base frame",
        ("link", "length") | ("friction", "u_coulomb") | ("friction", "s_coulomb") => "m",
        ("link" | "slider" | "platform" | "tool", "mass") => "kg",
        ("link", "inertia") => "kg·m², about the link's centre, link frame",
        ("platform" | "tool", "cg") => "m, platform frame, from C",
        ("platform" | "tool", "inertia") => "kg·m², about the CG, platform frame",
        ("friction", "slider_viscous") => "N·s/m",
        ("friction", "slider_coulomb") => "1 (on |N|)",
        ("friction", "screw_torque") => "N·m",
        ("friction", "screw_lead") => "m/rev",
        ("friction", "u_viscous" | "s_viscous") => "N·m·s/rad",
        ("limits", "stroke_margin") => "m, at each end of every rail",
        ("limits", "slider_speed") => "m/s",
        ("limits", "slider_acceleration") => "m/s²",
        ("limits", "slider_jerk") => "m/s³",
        ("limits", "force") => "N",
        ("limits", "u_angle" | "s_angle") => "rad, from the home link direction",
        ("limits", "max_condition") => "1 (largest condition number of T1)",
        ("drive" | "legs.drive", "screw_lead") => "m per screw revolution (default friction.screw_lead)",
        ("drive" | "legs.drive", "efficiency") => {
            "1, 0.01 <= efficiency <= 1 (1/eta driving, eta back-driven)"
        }
        ("drive" | "legs.drive", "motor_inertia") => "kg·m², rotor, on the motor shaft",
        ("drive" | "legs.drive", "screw_inertia") => "kg·m², screw side of the gear",
        ("drive" | "legs.drive", "gear_ratio") => "motor revolutions per screw revolution (default 1)",
        ("drive" | "legs.drive", "encoder_counts") => "counts per motor revolution",
        _ => return None,
    })
}

impl RobotFile {
    /// The file as TOML, each value followed by its unit as a comment (`force = 400.0  # N`):
    /// what `hexaslide robot` prints. Comments do not change what the file says.
    pub fn to_toml_with_units(&self) -> Result<String, toml::ser::Error> {
        let text = toml::to_string(self)?;
        let mut out = String::with_capacity(text.len() * 2);
        let mut table = String::new();
        for line in text.lines() {
            let trimmed = line.trim();
            if trimmed.starts_with('[') {
                table = trimmed.trim_matches(|c| c == '[' || c == ']').to_string();
            }
            out.push_str(line);
            let key = trimmed.split_once(" = ").map(|(k, _)| k.trim());
            if let Some(unit) = key.and_then(|k| unit_of(&table, k)) {
                out.push_str("  # ");
                out.push_str(unit);
            }
            out.push('\n');
        }
        Ok(out)
    }
}
