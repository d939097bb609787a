//! The model's physical parameters: one typed structure, grouped the way an
//! engineer thinks about the tool, every field in SI units with its unit in
//! its name, its default (from the article's Appendix A code) in its doc
//! and in the `impl Default` under its structure, and its range in the
//! group's `BOUNDS` beside it. This file holds [`Params`] and the
//! quantities derived from it; the groups are in `tool` (motor to control),
//! `hand` (grip, operator), `work` (tip, work, joint), `mitigation`,
//! `integration` and `posture` (gravity, the operator's stance); the path machinery in `path`, the ranges in `bounds`, the
//! rules beyond them in `validate`.
//!
//! Parameters are addressed by dotted paths (`grip.z_hz`, `motor.speed_rpm`)
//! in `--set`, in study files (`Set`, `Scale`) and in error messages; the
//! paths are exactly the serde field names, so the list of valid paths
//! is derived from the structure itself ([`Params::paths`]).
//!
//! Names of the published code are given in brackets, e.g. [`J_mot`].

pub mod bounds;
mod hand;
mod integration;
mod mitigation;
mod path;
mod posture;
mod tool;
mod validate;
mod work;

pub use bounds::{Range, MAX_DAMPING_RATIO};
pub use hand::{Grip, HandArmModel, Operator};
pub use integration::{Integration, IntegrationScheme};
pub use mitigation::{Mitigation, AXIAL_TRANSMISSION, ELEMENTS};
pub use path::ParamPath;
pub use posture::{Orientation, Posture, HORIZONTAL_DISTANCE_M, STANDARD_GRAVITY};
pub use tool::{Anvil, Body, ContactLaw, Control, Gear, Hammer, Impact, Mechanism, MechanismForm, Motor, Sensor};
pub use work::{Joint, Tip, Work};

use serde::{Deserialize, Serialize};

/// Bound on ω·dt for the stiffest spring of the model: explicit Euler on a
/// lightly damped oscillator loses accuracy (and then stability) beyond it.
pub const MAX_OMEGA_DT: f64 = 0.2;

/// Bound on dt·c/m for the fastest damping decay of a mass: explicit Euler
/// decays monotonically below 1 (and diverges beyond 2).
pub const MAX_DECAY_DT: f64 = 1.0;

/// All parameters of one simulation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    pub motor: Motor,
    pub gear: Gear,
    pub hammer: Hammer,
    pub anvil: Anvil,
    pub body: Body,
    pub grip: Grip,
    pub operator: Operator,
    pub tip: Tip,
    pub work: Work,
    pub sensor: Sensor,
    pub impact: Impact,
    pub control: Control,
    pub mechanism: Mechanism,
    pub mitigation: Mitigation,
    pub joint: Joint,
    pub integration: Integration,
    pub posture: Posture,
}

impl Params {
    /// Whether any element beyond the published model is present (the
    /// model then integrates the extended equations, `model::extended`).
    pub fn uses_extended_model(&self) -> bool {
        let m = &self.mitigation;
        self.mechanism.form != MechanismForm::Published
            || self.impact.law != ContactLaw::Published
            || m.isolator_hz > 0.0
            || m.absorber_inertia_kgm2 > 0.0
            || m.axial_absorber_mass_kg > 0.0
            || m.handle_mass_kg > 0.0
            || self.joint.target_torque_nm.is_some()
            || self.joint.brake_torque_nm.is_some()
            // the published loop holds a person with the grip on the CG's
            // height (its rigid-body block then leaves the roll alone, which
            // the roll feedback solved within the step needs)
            || (self.operator.is_person() && self.grip.vertical_m != 0.0)
    }

    /// Reduced inertia of the anvil and the joint's side of the socket, kg m².
    pub fn socket_reduced_inertia_kgm2(&self) -> f64 {
        let (a, j) = (self.anvil.inertia_kgm2, self.joint.inertia_kgm2);
        // a held anvil (1e20) leaves the joint's side alone
        j / (1.0 + j / a)
    }

    /// Total mass of the tool, kg [`m_cg`].
    pub fn total_mass_kg(&self) -> f64 {
        self.body.tool_mass_kg + self.body.battery_mass_kg
    }

    /// Number of Euler steps of the run (the code's `0:dt:t_final`).
    pub fn steps(&self) -> u64 {
        // a float cast saturates; the step count must not wrap past it
        ((self.integration.duration_s / self.integration.dt_s).round() as u64).saturating_add(1)
    }

    /// Number of steps in the analysis window (the last `window_s`).
    pub fn window_steps(&self) -> u64 {
        ((self.integration.window_s / self.integration.dt_s).round() as u64).min(self.steps())
    }

    /// The driving-point impedance the operator presents on tool axis
    /// `axis` (x, y, z) at `f_hz`, N s/m: a person's hand-arm, or the spring
    /// hand's spring-damper to ground on the whole tool (eq. 1–2).
    pub fn hand_impedance(&self, axis: usize, f_hz: f64) -> nalgebra::Complex<f64> {
        match self.hand_arm() {
            Some(a) => a.impedance(axis, f_hz),
            None => {
                let hz = [self.grip.x_hz, self.grip.y_hz, self.grip.z_hz][axis];
                crate::arm::spring_hand_impedance(self.total_mass_kg(), hz, self.grip.damping_ratio, f_hz)
            }
        }
    }

    /// The operator's hand-arm with its postural hold, when the operator is a person.
    pub fn hand_arm(&self) -> Option<crate::arm::HandArm> {
        self.operator.is_person().then(|| {
            let o = &self.operator;
            crate::arm::HandArm::kit(o.grip_force_n, self.grip.feed_force_n, o.subject_factor).held(self.hold())
        })
    }

    /// A person's postural hold ([`crate::arm::Hold`]): set by the posture,
    /// the subject factor and the grip's lever from the spindle axis.
    pub fn hold(&self) -> crate::arm::Hold {
        let q = &self.posture;
        let lever = (self.body.cg_to_centerline_m - self.grip.vertical_m).abs();
        crate::arm::Hold::with_stiffness(
            q.hold_stiffness_n_per_m
                .unwrap_or_else(|| crate::arm::lin_stiffness(q.horizontal_distance_m)),
            lever,
            self.operator.subject_factor,
            q.relevel_s,
            q.hold_damping_ratio,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_appendix_values() {
        let p = Params::default();
        assert_eq!(p.total_mass_kg(), 3.5);
        assert_eq!(p.hammer.cam_lead_m_per_rad, 0.0133 / 2.359);
        assert_eq!(p.anvil.inertia_kgm2, 1.5 * 10.5e-6);
        assert_eq!(p.steps(), 5_500_001);
        assert_eq!(p.window_steps(), 5_000_000);
        p.validate().unwrap();
    }
}
