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

    /// Neither a spring nor the shipped hold behind a second-order low-pass
    /// can both carry the reaction torque and stay below 2 % of the hand's
    /// own roll torsion (RZ's spring-damper fit, 10–500 Hz) about the
    /// spindle. A one-degree-of-freedom reduction: the default person's
    /// tool roll inertia and RZ under the main job's mean reaction torque,
    /// about 1.8 N m (`mitigate simulate --preset fixed-anvil --operator
    /// 80,50 --mechanism floating-anvil --orientation spindle-down`), built
    /// up over 0.1 s (an assumption); the model's roll also moves the yaw and
    /// the pinned tip, which lowers its mode. Carrying is what
    /// `tests/operators.rs` asks of the median person: after 0.5 s the mean
    /// roll within 5° and the roll within 10° of its mean. A spring that
    /// small holds the torque only at about 58°. The shipped gains (k, with
    /// or without c, and the re-levelling K) behind a Butterworth build-up
    /// stay below 2 % only for corners up to 0.8 Hz (1.2 Hz without c); for
    /// every corner from 0.03 to 2 Hz that does, the loop is unstable or too
    /// slow to stop the start-up roll. Other controllers (a tuned lead and a
    /// steep elliptic low-pass) are not covered; see
    /// docs/forms-and-validation.md.
    #[test]
    fn neither_a_spring_nor_the_low_passed_hold_below_two_percent_of_rz_carries_the_reaction() {
        use nalgebra::Complex;
        use std::f64::consts::PI;
        let mut p = Params::default();
        p.operator.hand_arm = HandArmModel::Kit;
        let a = p.hand_arm().unwrap();
        let (rz, h, j) = (a.torsional[2], a.hold, p.body.roll_inertia_kgm2);
        let torque = 1.8;
        let bands = crate::arm::impedance_bands_hz();
        let limit = crate::arm::HOLD_MAX_IMPEDANCE_CHANGE;
        let jw = |f: f64| Complex::new(0.0, 2.0 * PI * f);
        // the largest change a hold makes to RZ's impedance in the band
        let change = |hold_at: &dyn Fn(f64) -> Complex<f64>| {
            bands
                .iter()
                .map(|&f| hold_at(f).norm() / rz.impedance(f).norm())
                .fold(0.0, f64::max)
        };
        // as shipped: the hold changes the roll by more than the chains' 2 %
        let shipped = change(&|f| h.roll_impedance(f));
        assert!(shipped > 1.0, "{shipped}");
        // passive: a spring below 2 % of RZ's dynamic stiffness everywhere in the band
        let k_small = limit
            * bands
                .iter()
                .map(|&f| (jw(f) * rz.impedance(f)).norm())
                .fold(f64::INFINITY, f64::min);
        let roll = torque / (rz.k + k_small);
        assert!(roll.to_degrees() > 50.0, "{}°", roll.to_degrees());
        // active: the hold's command k·θ + c·θ̇ + K·∫θ built up through a low-pass
        let corners = [
            0.03, 0.05, 0.07, 0.1, 0.12, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0, 1.2, 1.5, 2.0,
        ];
        for damped in [true, false] {
            let mut small = 0;
            for fc in corners {
                let (wc, zc) = (2.0 * PI * fc, std::f64::consts::FRAC_1_SQRT_2);
                let c = if damped { h.c_roll } else { 0.0 };
                let command = crate::arm::Hold { c_roll: c, ..h };
                let build_up = |f: f64| wc * wc / (wc * wc + jw(f) * jw(f) + jw(f) * 2.0 * zc * wc);
                let worst = change(&|f| command.roll_impedance(f) * build_up(f));
                if worst >= limit {
                    continue;
                }
                small += 1;
                // roll, rate, ∫roll, hold torque, its rate: RK4 at 1 ms over 5.5 s
                let rate = |t: f64, y: [f64; 5]| {
                    let m = torque * (t / 0.1).min(1.0);
                    let u = h.k_roll * y[0] + c * y[1] + h.ki_roll * y[2];
                    [
                        y[1],
                        (m - rz.c * y[1] - rz.k * y[0] - y[3]) / j,
                        y[0],
                        y[4],
                        wc * wc * (u - y[3]) - 2.0 * zc * wc * y[4],
                    ]
                };
                let (dt, mut y, mut rolls) = (1e-3, [0.0; 5], Vec::new());
                for i in 0..5500 {
                    let t = i as f64 * dt;
                    let add = |y: [f64; 5], k: [f64; 5], s: f64| std::array::from_fn(|n| y[n] + s * k[n]);
                    let k1 = rate(t, y);
                    let k2 = rate(t + dt / 2.0, add(y, k1, dt / 2.0));
                    let k3 = rate(t + dt / 2.0, add(y, k2, dt / 2.0));
                    let k4 = rate(t + dt, add(y, k3, dt));
                    y = std::array::from_fn(|n| y[n] + dt / 6.0 * (k1[n] + 2.0 * k2[n] + 2.0 * k3[n] + k4[n]));
                    if t >= 0.5 {
                        rolls.push(y[0]);
                    }
                }
                let mean = rolls.iter().sum::<f64>() / rolls.len() as f64;
                let swing = rolls.iter().map(|r| (r - mean).abs()).fold(0.0, f64::max);
                let carries = mean.abs().to_degrees() <= 5.0 && swing.to_degrees() <= 10.0;
                assert!(
                    !carries,
                    "damped {damped}, {fc} Hz: change {:.2} %, mean {}°, swing {}°",
                    100.0 * worst,
                    mean.to_degrees(),
                    swing.to_degrees()
                );
            }
            // the low corners stay below 2 %: the statement is not empty
            assert!(small >= 12, "damped {damped}: {small} corners below 2 %");
        }
    }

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
