//! The drive side of a leg: the ball screw and the servo motor that turn a slider's motion
//! and force into a motor's angle, speed, torque and encoder counts. This module holds the
//! data and its validation; the conversion itself (the equations) is in
//! `crate::dynamics::drive`.
//!
//! A robot has either no drive at all or one on each of its six legs. A drive is written once
//! for every leg ([`DrivesSpec::common`], the robot file's `[drive]`), per leg
//! ([`DrivesSpec::legs`], `legs[i].drive`), or both: a leg's fields replace the common ones
//! field by field. After that merge every leg needs `efficiency`, `motor_inertia`,
//! `screw_inertia` and `encoder_counts`; `gear_ratio` defaults to 1 and `screw_lead` to
//! `friction.screw_lead`.
//!
//! The machine has one screw lead: the screw friction (`friction.screw_torque`, a force
//! 2 pi tau_b / lead) uses `friction.screw_lead`, so a drive whose lead differs from it is
//! refused (the robot file fills an absent `friction.screw_lead` from the drive's lead, so
//! giving the lead in either place is enough).

use super::{LEGS, ModelError, finite, non_negative, positive};

/// A drive as the user writes it: every field optional, merged with the common drive and
/// checked by `resolve`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DriveSpec {
    /// Ball-screw lead: slider travel per screw revolution (m/rev). Default
    /// `friction.screw_lead`.
    pub screw_lead: Option<f64>,
    /// Efficiency of the screw, 0 < eta <= 1: the motor torque is divided by it.
    pub efficiency: Option<f64>,
    /// Rotor inertia, on the motor shaft (kg·m²).
    pub motor_inertia: Option<f64>,
    /// Screw inertia (and whatever turns with it), on the screw side of the gear (kg·m²).
    pub screw_inertia: Option<f64>,
    /// Motor revolutions per screw revolution (> 0). Default 1 (direct drive).
    pub gear_ratio: Option<f64>,
    /// Encoder counts per motor revolution (> 0; need not be an integer).
    pub encoder_counts: Option<f64>,
}

impl DriveSpec {
    /// This drive with the fields `over` gives replacing its own.
    pub fn merged(&self, over: &DriveSpec) -> DriveSpec {
        DriveSpec {
            screw_lead: over.screw_lead.or(self.screw_lead),
            efficiency: over.efficiency.or(self.efficiency),
            motor_inertia: over.motor_inertia.or(self.motor_inertia),
            screw_inertia: over.screw_inertia.or(self.screw_inertia),
            gear_ratio: over.gear_ratio.or(self.gear_ratio),
            encoder_counts: over.encoder_counts.or(self.encoder_counts),
        }
    }
}

/// The drives of a robot as written: for every leg, per leg, both or none.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DrivesSpec {
    /// The drive of every leg (the robot file's `[drive]`).
    pub common: Option<DriveSpec>,
    /// Per-leg drives (`legs[i].drive`), replacing `common` field by field.
    pub legs: [Option<DriveSpec>; LEGS],
}

impl DrivesSpec {
    /// Whether any drive is given.
    pub fn is_some(&self) -> bool {
        self.common.is_some() || self.legs.iter().any(Option::is_some)
    }

    /// The lead the drives give, for a robot file that leaves `friction.screw_lead` out: the
    /// common drive's, else the first leg's that has one.
    pub fn screw_lead(&self) -> Option<f64> {
        self.common
            .as_ref()
            .and_then(|d| d.screw_lead)
            .or_else(|| self.legs.iter().flatten().find_map(|d| d.screw_lead))
    }
}

/// A validated drive of one leg, every field known (SI units, see [`DriveSpec`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    /// m per screw revolution.
    pub screw_lead: f64,
    /// 0 < eta <= 1.
    pub efficiency: f64,
    /// J_m, kg·m² on the motor shaft.
    pub motor_inertia: f64,
    /// J_s, kg·m² on the screw.
    pub screw_inertia: f64,
    /// n, motor revolutions per screw revolution.
    pub gear_ratio: f64,
    /// Counts per motor revolution.
    pub encoder_counts: f64,
}

/// The range of each drive field (min, max, inclusive; the efficiency's and the counts' lower
/// ends exclusive of 0 by [`positive`]): wide enough for any real drive, narrow enough that no
/// motor number of a finite motion overflows.
pub const SCREW_LEAD_RANGE: (f64, f64) = (1e-6, 10.0);
/// 0.01 <= eta <= 1.
pub const EFFICIENCY_RANGE: (f64, f64) = (0.01, 1.0);
/// 0 <= J <= 1000 kg·m² (rotor and screw alike).
pub const INERTIA_RANGE: (f64, f64) = (0.0, 1e3);
/// 1e-3 <= n <= 1e6.
pub const GEAR_RATIO_RANGE: (f64, f64) = (1e-3, 1e6);
/// 0 < counts <= 1e12 per motor revolution.
pub const ENCODER_COUNTS_MAX: f64 = 1e12;

/// `v` within `(min, max)`, finite, named `field`.
fn within(field: &str, v: f64, (min, max): (f64, f64)) -> Result<(), ModelError> {
    finite(field, v)?;
    if v < min {
        return Err(ModelError::BelowMin { field: field.into(), value: v, min });
    }
    if v > max {
        return Err(ModelError::AboveMax { field: field.into(), value: v, max });
    }
    Ok(())
}

/// Checks the fields `d` gives, each under `prefix.NAME` (`drive.efficiency`,
/// `legs[2].drive.gear_ratio`).
fn check_given(prefix: &str, d: &DriveSpec) -> Result<(), ModelError> {
    let p = |name: &str| format!("{prefix}.{name}");
    if let Some(v) = d.screw_lead {
        within(&p("screw_lead"), v, SCREW_LEAD_RANGE)?;
    }
    if let Some(v) = d.efficiency {
        within(&p("efficiency"), v, EFFICIENCY_RANGE)?;
    }
    if let Some(v) = d.motor_inertia {
        non_negative(&p("motor_inertia"), v)?;
        within(&p("motor_inertia"), v, INERTIA_RANGE)?;
    }
    if let Some(v) = d.screw_inertia {
        non_negative(&p("screw_inertia"), v)?;
        within(&p("screw_inertia"), v, INERTIA_RANGE)?;
    }
    if let Some(v) = d.gear_ratio {
        positive(&p("gear_ratio"), v)?;
        within(&p("gear_ratio"), v, GEAR_RATIO_RANGE)?;
    }
    if let Some(v) = d.encoder_counts {
        positive(&p("encoder_counts"), v)?;
        within(&p("encoder_counts"), v, (0.0, ENCODER_COUNTS_MAX))?;
    }
    Ok(())
}

/// The six drives of `spec` (none when no drive is given), checked: each given field against
/// its bounds, every leg's drive complete after the merge, and every lead equal to
/// `friction_lead` (`friction.screw_lead`, m/rev).
pub fn resolve(spec: &DrivesSpec, friction_lead: f64) -> Result<Option<[Drive; LEGS]>, ModelError> {
    if !spec.is_some() {
        return Ok(None);
    }
    if let Some(c) = &spec.common {
        check_given("drive", c)?;
    }
    for (i, d) in spec.legs.iter().enumerate() {
        if let Some(d) = d {
            check_given(&format!("legs[{i}].drive"), d)?;
        }
    }
    // The drives turn through the machine's one lead: friction.screw_lead's range is the
    // drive's when the drives take it from there.
    within("friction.screw_lead", friction_lead, SCREW_LEAD_RANGE)?;
    let mut out = Vec::with_capacity(LEGS);
    for (i, own) in spec.legs.iter().enumerate() {
        let leg_path = format!("legs[{i}].drive");
        let merged = match (&spec.common, own) {
            (Some(c), Some(o)) => c.merged(o),
            (Some(c), None) => c.clone(),
            (None, Some(o)) => o.clone(),
            (None, None) => {
                let with: Vec<String> =
                    (0..LEGS).filter(|&k| spec.legs[k].is_some()).map(|k| (k + 1).to_string()).collect();
                return Err(ModelError::Invalid {
                    field: leg_path,
                    reason: format!(
                        "leg {} has no drive while legs {} have one: give a [drive] for every leg, or a drive on each of the six",
                        i + 1,
                        with.join(", ")
                    ),
                });
            }
        };
        // Where a missing or conflicting field would be written: the leg's own drive when
        // there is no common one.
        let at = |name: &str| {
            if spec.common.is_some() { format!("drive.{name}") } else { format!("{leg_path}.{name}") }
        };
        let need = |v: Option<f64>, name: &str| {
            v.ok_or_else(|| ModelError::Missing {
                field: at(name),
                reason: format!("the drive of leg {} has no {name}", i + 1),
            })
        };
        let lead = merged.screw_lead.unwrap_or(friction_lead);
        if lead != friction_lead {
            let given_by_leg = own.as_ref().is_some_and(|o| o.screw_lead.is_some());
            let field = if given_by_leg { format!("{leg_path}.screw_lead") } else { at("screw_lead") };
            return Err(ModelError::Invalid {
                field,
                reason: format!(
                    "{lead} m/rev differs from friction.screw_lead ({friction_lead} m/rev): the machine has one screw lead (the screw friction acts through it); give the same number or leave one of them out"
                ),
            });
        }
        out.push(Drive {
            screw_lead: finite("friction.screw_lead", lead)?,
            efficiency: need(merged.efficiency, "efficiency")?,
            motor_inertia: need(merged.motor_inertia, "motor_inertia")?,
            screw_inertia: need(merged.screw_inertia, "screw_inertia")?,
            gear_ratio: merged.gear_ratio.unwrap_or(1.0),
            encoder_counts: need(merged.encoder_counts, "encoder_counts")?,
        });
    }
    Ok(Some(out.try_into().expect("six drives")))
}
