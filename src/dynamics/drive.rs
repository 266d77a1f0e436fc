//! From the slider to its servo motor: what a drive takes as setpoints (position in encoder
//! counts, speed, torque feedforward) for a slider's motion and actuator force. The one place
//! of this conversion; every answer that carries motor numbers gets them from
//! [`motor_setpoints`].
//!
//! # The equations
//!
//! Per leg, with lambda the slider position along its rail (m, + towards A1), `lead` the
//! ball-screw lead (m per screw revolution), `n` the gear ratio (motor revolutions per screw
//! revolution), eta the screw efficiency, J_m the rotor inertia and J_s the screw inertia (on
//! the screw side, so J_s / n² on the motor), F the actuator force on the slider along +a (N,
//! the dynamics' `force`, the slider's own inertia, gravity and friction included):
//!
//! * motor angle `theta_m = 2 pi n lambda / lead` (rad);
//! * motor speed `omega_m = 2 pi n lambdadot / lead` (rad/s), answered in rpm:
//!   `60 n lambdadot / lead`;
//! * motor acceleration `alpha_m = 2 pi n lambdaddot / lead` (rad/s²);
//! * motor torque `tau_m = F lead / (2 pi n) * k + (J_m + J_s / n²) alpha_m` (N·m), with the
//!   efficiency factor `k = 1 / eta` when the motor drives the load (F lambdadot >= 0: power
//!   flows from the motor into the slider; at rest, lambdadot = 0, as driving: the torque
//!   that starts the load) and `k = eta` when the load back-drives the motor (F lambdadot < 0:
//!   the slider brakes, the screw's losses help the motor);
//! * position `counts n lambda / lead` (encoder counts from lambda = 0, a number, not rounded).
//!
//! Signs: the motor's positive direction is the one that moves the slider towards +lambda
//! (from A0 to A1); a positive torque pushes the slider that way. The efficiency is the
//! screw's (between the turning screw and the nut); the rotor's and the screw's own inertia
//! act on the turning side and are not scaled by it. The torque jumps where F lambdadot
//! changes sign (by the factor eta² on the load's share): a real screw's losses do.

use std::f64::consts::PI;

use crate::model::{Drive, LEGS};

/// A leg's motor setpoints at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotorSetpoints {
    /// tau_m per leg (N·m).
    pub torque: [f64; LEGS],
    /// Motor speed per leg (rpm).
    pub speed_rpm: [f64; LEGS],
    /// Motor position per leg (encoder counts from lambda = 0).
    pub position_counts: [f64; LEGS],
}

impl Drive {
    /// Motor revolutions per metre of slider travel, n / lead (1/m).
    fn revolutions_per_metre(&self) -> f64 {
        self.gear_ratio / self.screw_lead
    }

    /// theta_m = 2 pi n lambda / lead (rad).
    pub fn motor_angle(&self, lambda: f64) -> f64 {
        2.0 * PI * self.revolutions_per_metre() * lambda
    }

    /// omega_m = 2 pi n lambdadot / lead (rad/s).
    pub fn motor_speed(&self, lambda_dot: f64) -> f64 {
        2.0 * PI * self.revolutions_per_metre() * lambda_dot
    }

    /// 60 n lambdadot / lead (rpm).
    pub fn motor_speed_rpm(&self, lambda_dot: f64) -> f64 {
        60.0 * self.revolutions_per_metre() * lambda_dot
    }

    /// alpha_m = 2 pi n lambdaddot / lead (rad/s²).
    pub fn motor_acceleration(&self, lambda_ddot: f64) -> f64 {
        2.0 * PI * self.revolutions_per_metre() * lambda_ddot
    }

    /// The inertia the motor accelerates besides the slider's load: J_m + J_s / n² (kg·m²).
    pub fn reflected_inertia(&self) -> f64 {
        self.motor_inertia + self.screw_inertia / (self.gear_ratio * self.gear_ratio)
    }

    /// The screw's efficiency factor on the load's share of the torque: 1 / eta when the
    /// motor drives the load (`force * lambda_dot >= 0`), eta when the load back-drives it.
    pub fn efficiency_factor(&self, force: f64, lambda_dot: f64) -> f64 {
        if force * lambda_dot < 0.0 { self.efficiency } else { 1.0 / self.efficiency }
    }

    /// tau_m = F lead / (2 pi n) * k + (J_m + J_s / n²) alpha_m (N·m), for the actuator force
    /// `force` (N), the slider velocity `lambda_dot` (m/s, for the direction of the power, k
    /// from [`Drive::efficiency_factor`]) and acceleration `lambda_ddot` (m/s²).
    pub fn motor_torque(&self, force: f64, lambda_dot: f64, lambda_ddot: f64) -> f64 {
        force * self.screw_lead / (2.0 * PI * self.gear_ratio) * self.efficiency_factor(force, lambda_dot)
            + self.reflected_inertia() * self.motor_acceleration(lambda_ddot)
    }

    /// counts n lambda / lead (encoder counts from lambda = 0).
    pub fn encoder_position(&self, lambda: f64) -> f64 {
        self.encoder_counts * self.revolutions_per_metre() * lambda
    }
}

/// The six motors' setpoints for the slider positions `lambda` (m), velocities `lambda_dot`
/// (m/s), accelerations `lambda_ddot` (m/s²) and actuator forces `force` (N).
pub fn motor_setpoints(
    drives: &[Drive; LEGS],
    lambda: &[f64; LEGS],
    lambda_dot: &[f64; LEGS],
    lambda_ddot: &[f64; LEGS],
    force: &[f64; LEGS],
) -> MotorSetpoints {
    MotorSetpoints {
        torque: std::array::from_fn(|i| drives[i].motor_torque(force[i], lambda_dot[i], lambda_ddot[i])),
        speed_rpm: std::array::from_fn(|i| drives[i].motor_speed_rpm(lambda_dot[i])),
        position_counts: std::array::from_fn(|i| drives[i].encoder_position(lambda[i])),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn drive() -> Drive {
        Drive {
            screw_lead: 0.01,
            efficiency: 0.9,
            motor_inertia: 5e-5,
            screw_inertia: 2e-4,
            gear_ratio: 2.0,
            encoder_counts: 131_072.0,
        }
    }

    #[test]
    fn speed_is_the_derivative_of_the_angle_and_rpm_its_unit() {
        let d = drive();
        let (l, v, h) = (0.3, 0.7, 1e-6);
        let fd = (d.motor_angle(l + v * h) - d.motor_angle(l - v * h)) / (2.0 * h);
        assert!((fd - d.motor_speed(v)).abs() < 1e-6 * d.motor_speed(v).abs());
        assert!((d.motor_speed_rpm(v) - d.motor_speed(v) * 60.0 / (2.0 * PI)).abs() < 1e-9);
        // One screw revolution is `lead` of travel and n motor revolutions: n counts-per-rev.
        assert!((d.encoder_position(0.01) - 2.0 * 131_072.0).abs() < 1e-6);
    }

    #[test]
    fn torque_balances_the_power_at_unit_efficiency() {
        // With eta = 1 and no inertia, the motor's power tau_m omega_m is the slider's F
        // lambdadot, whichever way the power flows.
        let d = Drive { efficiency: 1.0, motor_inertia: 0.0, screw_inertia: 0.0, ..drive() };
        for (f, v) in [(123.0, 0.4), (-123.0, 0.4), (50.0, -0.2)] {
            let p = d.motor_torque(f, v, 5.0) * d.motor_speed(v);
            assert!((p - f * v).abs() < 1e-9 * (f * v).abs(), "F = {f}, v = {v}");
        }
        // The screw inertia is reflected by 1/n², and the efficiency does not scale it.
        let e = drive();
        let alpha = 2.0 * PI * 2.0 * 10.0 / 0.01;
        for v in [0.3, -0.3, 0.0] {
            let inertial = e.motor_torque(0.0, v, 10.0);
            assert!((inertial - (5e-5 + 2e-4 / 4.0) * alpha).abs() < 1e-12, "v = {v}");
        }
    }

    #[test]
    fn the_efficiency_divides_when_driving_and_multiplies_when_back_driven() {
        let d = drive();
        let (f, ideal) = (123.0, 123.0 * 0.01 / (2.0 * PI * 2.0));
        let torque = |f: f64, v: f64| d.motor_torque(f, v, 0.0);
        // Driving (F and lambdadot alike): the motor supplies the losses, |tau| = ideal / eta.
        assert!((torque(f, 0.4) - ideal / 0.9).abs() < 1e-12);
        assert!((torque(-f, -0.4) + ideal / 0.9).abs() < 1e-12);
        // At rest: as driving.
        assert!((torque(f, 0.0) - ideal / 0.9).abs() < 1e-12);
        // Back-driven (the load pushes the motor): the losses help, |tau| = ideal eta.
        assert!((torque(f, -0.4) - ideal * 0.9).abs() < 1e-12);
        assert!((torque(-f, 0.4) + ideal * 0.9).abs() < 1e-12);
        // Power: driving, the motor gives more than the slider takes; back-driven, it takes
        // back less than the slider gives.
        let p_motor = |f: f64, v: f64| torque(f, v) * d.motor_speed(v);
        assert!(p_motor(f, 0.4) > f * 0.4 && (p_motor(f, 0.4) * 0.9 - f * 0.4).abs() < 1e-9);
        assert!(p_motor(f, -0.4) < 0.0 && (p_motor(f, -0.4) - 0.9 * f * -0.4).abs() < 1e-9);
    }
}
