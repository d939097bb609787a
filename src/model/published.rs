//! The published loop body, Appendix A step for step: [`Model::step`] and
//! its generic form `step_with` (explicit Euler as published, or the
//! converged scheme: semi-implicit Euler with the contacts located inside
//! the step), and the parts of it the extended equations and the transfer
//! paths' receivers share: the velocities, the strike logic of the two
//! teeth, the hand's and the tip's restraints, the hammer's springs, the
//! `contact` of a spring-damper stop and the displacement update. Names of
//! the published code are given in brackets.

use super::{transfer, Model, State, StepRecord};
use crate::lanes::{Mask, Real};
use crate::params::ContactLaw;
use std::f64::consts::PI;

/// The housing's roll torque from its terms, left to right as published.
#[inline(always)]
fn roll_torque<T: Real>(head: T, tau_mot: T, tau_grip: T, grip_tran: T, tau_long: T, tip_tran: T) -> T {
    head - tau_mot - tau_grip - grip_tran - tau_long + tip_tran
}

impl Model {
    /// One pass of the published loop body: computes the step's outputs from
    /// `s` (resetting the impact springs as the code does) and advances `s`
    /// by one explicit Euler step.
    #[inline(always)]
    pub fn step(&self, s: &mut State) -> StepRecord {
        self.step_with::<false>(s)
    }
}

impl<T: Real> Model<T> {
    /// The state's velocities, as the published code derives them.
    #[inline(always)]
    pub(super) fn velocities(&self, s: &State<T>) -> Velocities<T> {
        Velocities {
            v_cg: s.p_z * self.inv_m_cg,
            w_cg: s.h_roll * self.inv_j_roll,
            w_y: s.h_pitch * self.inv_j_pitch,
            vtran_cg: s.p_x * self.inv_m_cg,
            vvert_cg: s.p_y * self.inv_m_cg,
            w_vert: s.h_yaw * self.inv_j_yaw,
            w_mot: s.h_mot * self.inv_j_mot,
            w_ham: s.h_ham * self.inv_j_ham,
            w_anv: s.h_anv * self.inv_j_anv,
        }
    }

    /// The strike logic of the two teeth: wraps the angles with the code's
    /// counters, updates the strike events and returns the impact forces and
    /// the impact springs' compression rates. `lift` is the hammer's height
    /// above its rest on the anvil, `lift_rate` its rate (used to locate the
    /// contact's edges inside the step, `LOCATE`).
    #[inline(always)]
    pub(super) fn strike<const LOCATE: bool>(
        &self,
        s: &mut State<T>,
        v: &Velocities<T>,
        law: ContactLaw,
        hc_factor: T,
        lift: T,
        lift_rate: T,
    ) -> ([T; 2], [T; 2]) {
        let zero = T::zero();
        let one = T::splat(1.0);
        let [n_ham, n_anv, n_anv2] = s.n_rev;
        let phiham_2pi = s.phi_ham - (n_ham - 1.0) * 2.0 * PI;
        let phianv_2pi = s.phi_anv - (n_anv - 1.0) * 2.0 * PI;
        let phi_anv2 = s.phi_anv + PI;
        let phianv2_2pi = phi_anv2 - (n_anv2 - 1.0) * 2.0 * PI;
        // the code's revolution counters
        for (k, (phi, n)) in [(s.phi_ham, n_ham), (s.phi_anv, n_anv), (phi_anv2, n_anv2)]
            .into_iter()
            .enumerate()
        {
            s.n_rev[k] = T::select(phi.ge(n * 2.0 * PI), s.n_rev[k] + 1.0, s.n_rev[k]);
        }
        let phi_rel = [phiham_2pi - phianv_2pi, phiham_2pi - phianv2_2pi];

        // the code's `lift / y_ham_max <= 1`, decided without the division:
        // for a positive, finite height (as validated) the rounded quotient
        // is at most 1 exactly when lift <= y_ham_max (see `limit_tests`)
        let below_anvil = lift.le(self.y_ham_max);
        let dq_contact = self.r_ham * (v.w_ham - v.w_anv + v.w_cg);
        let mut f_p = [zero; 2];
        let mut dq_p = [zero; 2];
        for k in 0..2 {
            let was = s.impact_event[k];
            if s.i > 0 {
                // starts within the engage angle, continues while engaged,
                // both only while the hammer is not above the anvil height
                s.impact_event[k] = below_anvil & (phi_rel[k].abs().le(self.engage_rad) | s.impact_event[k]);
            }
            let event = s.impact_event[k];
            if !event.any() {
                s.q_impact[k] = zero;
                continue;
            }
            let onset = event & !was;
            dq_p[k] = T::select(event, dq_contact, zero);
            if law == ContactLaw::HuntCrossley {
                s.onset_speed[k] = T::select(onset, dq_contact.max(T::splat(HC_MIN_ONSET_SPEED)), s.onset_speed[k]);
            }
            // where the hammer's lift goes in this step (LOCATE only)
            let dy = if LOCATE { lift_rate * self.dt } else { zero };
            if LOCATE && onset.any() {
                // the event began inside the last step, when the hammer
                // crossed the window's edge or dropped below the anvil's
                // height, whichever came later: the spring has been
                // compressing since then
                let dphi = ((v.w_ham - v.w_anv) * self.dt).abs();
                let by_angle = T::select(dphi.gt(zero), (self.engage_rad - phi_rel[k].abs()) / dphi, one);
                let by_drop = T::select(dy.lt(zero), (self.y_ham_max - lift) / -dy, one);
                let start = dq_contact * by_angle.min(by_drop).clamp(zero, one) * self.dt;
                s.q_impact[k] = T::select(onset, start, s.q_impact[k]);
            }
            let onset_speed = s.onset_speed[k];
            let force = |q: T| self.impact_force(law, q, dq_contact, hc_factor, onset_speed);
            let q = s.q_impact[k];
            let touching = event & q.gt(zero);
            if touching.any() {
                let q_end = q + dq_contact * self.dt;
                // the teeth part inside the step (zero compression, or
                // the hammer lifting over the anvil): the force acts for
                // the share of the step the contact lasts, at its mean
                // compression there
                let f = if LOCATE {
                    let to_zero = T::select(q_end.lt(zero), q / (q - q_end), one);
                    let to_lift = T::select(
                        (lift + dy).gt(self.y_ham_max),
                        ((self.y_ham_max - lift) / dy).max(zero),
                        one,
                    );
                    let share = to_zero.min(to_lift);
                    let partial = share * force(q + share * 0.5 * (q_end - q));
                    T::select(share.lt(one), partial, force(q))
                } else {
                    force(q)
                };
                f_p[k] = T::select(touching, f, zero);
            }
            s.q_impact[k] = T::select(event, s.q_impact[k], zero);
        }
        (f_p, dq_p)
    }

    /// A tooth's impact force at compression `q` and rate `dq_contact` by
    /// the contact law (Hunt-Crossley: `hc_factor` and the onset speed).
    #[inline(always)]
    fn impact_force(&self, law: ContactLaw, q: T, dq_contact: T, hc_factor: T, onset_speed: T) -> T {
        let zero = T::zero();
        match law {
            ContactLaw::Published => self.kp_hi * q + self.bp_hi * dq_contact,
            ContactLaw::ClampedLinear => (self.kp_hi * q + self.bp_hi * dq_contact).max(zero),
            ContactLaw::HuntCrossley => {
                (self.kp_hi * q * (T::splat(1.0) + hc_factor * dq_contact / onset_speed)).max(zero)
            }
        }
    }

    /// Horizontal and vertical components of the tooth forces on the housing.
    #[inline(always)]
    pub(super) fn tooth_components(s: &State<T>, f_p: [T; 2]) -> (T, T) {
        // cos(φ+π) = -cos φ, sin(φ+π) = -sin φ: two transcendental calls, not
        // four (differs from the code's cos(phi_anv2) by rounding only)
        let zero = T::zero();
        let loaded = (f_p[0] + f_p[1]).ne(zero) | f_p[0].ne(zero);
        if loaded.any() {
            let (sin_a, cos_a) = s.phi_anv.sin_cos_where(loaded);
            (
                T::select(loaded, f_p[0] * cos_a - f_p[1] * cos_a, zero),
                T::select(loaded, f_p[0] * sin_a - f_p[1] * sin_a, zero),
            )
        } else {
            (zero, zero)
        }
    }

    /// Velocity of the grip point on the housing, x / y / z (the code's
    /// `dq_tran`, `dq_vert`, `dq_long`).
    #[inline(always)]
    pub(super) fn grip_point_velocity(&self, v: &Velocities<T>) -> [T; 3] {
        [
            -self.lg_v * v.w_cg - self.lg_h * v.w_vert + v.vtran_cg,
            self.lg_h * v.w_y + v.vvert_cg,
            v.v_cg + self.lg_v * v.w_y,
        ]
    }

    /// The hand's translational restraint forces x / y / z for deflections
    /// `q` and deflection rates `dq`.
    #[inline(always)]
    pub(super) fn hand_forces(&self, q: &[T; 3], dq: &[T; 3]) -> [T; 3] {
        [
            self.restraint.k_tran * q[0] + self.restraint.b_tran * dq[0],
            self.restraint.k_vert * q[1] + self.restraint.b_vert * dq[1],
            self.restraint.k_long * q[2] + self.restraint.b_long * dq[2],
        ]
    }

    /// Velocity of the tip point x / y / z (the code's `dq_tran_T`, …).
    #[inline(always)]
    pub(super) fn tip_velocity(&self, v: &Velocities<T>) -> [T; 3] {
        [
            v.vtran_cg + self.lag_h * v.w_vert - self.l_cg * v.w_cg,
            v.vvert_cg - self.lag_h * v.w_y,
            v.v_cg + self.l_cg * v.w_y,
        ]
    }

    /// Torsional restraints at the grip (about z, x, y) and the tip's
    /// translational restraint with its deflection rates.
    #[inline(always)]
    pub(super) fn restraints(&self, s: &State<T>, v: &Velocities<T>) -> Restraints<T> {
        let dq_tip = self.tip_velocity(v);
        Restraints {
            tau_grip: self.restraint.kttau_grip * s.q_roll_grip
                + self.restraint.bttau_grip * v.w_cg
                + self.restraint.ki_roll * s.hold_int[0],
            tau_long: self.restraint.kttau[2] * s.qtau_grip[2] + self.restraint.bttau[2] * v.w_cg,
            tau_tran: self.restraint.kttau[0] * s.qtau_grip[0] + self.restraint.bttau[0] * v.w_y,
            tau_vert: self.restraint.kttau[1] * s.qtau_grip[1] + self.restraint.bttau[1] * v.w_vert,
            f_tip: [
                self.restraint.k_tip * s.q_tip[0] + self.restraint.b_tip * dq_tip[0],
                self.restraint.k_tip * s.q_tip[1] + self.restraint.b_tip * dq_tip[1],
                self.restraint.k_tip * s.q_tip[2] + self.restraint.b_tip * dq_tip[2],
            ],
            dq_tip,
        }
    }

    /// Hammer return spring and floor forces for the spring's compression
    /// rate `dq_ham` and the floor's `dq_floor` (−dq_ham on a floor in the
    /// carrier, plus the anvil's rate on a floating anvil).
    #[inline(always)]
    pub(super) fn hammer_springs<const LOCATE: bool>(&self, s: &State<T>, dq_ham: T, dq_floor: T) -> (T, T) {
        let f_ham_spring = self.k_ham * s.q_ham + self.b_ham * dq_ham;
        let floor = |q: T| self.kp_ham * q + self.bp_ham * dq_floor;
        (f_ham_spring, contact::<T, LOCATE>(s.q_floor, dq_floor, self.dt, floor))
    }

    /// The return spring's compression rate (the hammer's lift rate): the
    /// cam's lift rate relative to the carrier in the consistent form, minus
    /// the housing's axial velocity as published [`dq_ham`].
    #[inline(always)]
    pub(super) fn spring_rate(&self, v: &Velocities<T>, consistent: bool) -> T {
        let cam = self.m_theta * (self.g_p * v.w_mot - v.w_ham + v.w_cg);
        if consistent {
            cam
        } else {
            cam - (v.v_cg + self.l_cg * v.w_y)
        }
    }

    /// The displacement rates of the published states for velocities `v`
    /// (the strike events as they stand in `s`; the spring's rate of the form).
    #[inline(always)]
    pub(super) fn displacement_rates(&self, s: &State<T>, v: &Velocities<T>, consistent: bool) -> Rates<T> {
        let dq_contact = self.r_ham * (v.w_ham - v.w_anv + v.w_cg);
        Rates {
            dq_ham: self.spring_rate(v, consistent),
            dq_p: s.impact_event.map(|e| T::select(e, dq_contact, T::zero())),
            grip: self.grip_point_velocity(v),
            tip: self.tip_velocity(v),
        }
    }

    /// The motor torque with the housing-roll feedback solved within the
    /// step: `tau_ff` is the speed loop plus the roll-rate term, `roll_free`
    /// the housing's roll torque without the motor's reaction; the
    /// acceleration term sees J_cg + Kp_dwcg and the torque limit applies last.
    #[inline(always)]
    fn feedback_torque(&self, tau_ff: T, roll_free: T) -> T {
        let alpha = (roll_free - tau_ff) / (self.j_roll + self.kp_dwcg);
        (tau_ff + self.kp_dwcg * alpha).clamp(-self.torque_limit, self.torque_limit)
    }

    /// One step of the published equations: explicit Euler (`SEMI = false`,
    /// the published loop) or the converged scheme (`SEMI = true`:
    /// semi-implicit Euler with the contacts located inside the step).
    #[inline(always)]
    pub(super) fn step_with<const SEMI: bool>(&self, s: &mut State<T>) -> StepRecord<T> {
        let dt = self.dt;
        let zero = T::zero();
        let v = self.velocities(s);
        let w_cg = v.w_cg;
        let (w_mot, w_ham, w_anv) = (v.w_mot, v.w_ham, v.w_anv);

        let lift = s.y_ham;
        let (f_p, dq_p) = self.strike::<SEMI>(s, &v, ContactLaw::Published, zero, lift, self.spring_rate(&v, false));
        let f_p_sum = f_p[0] + f_p[1];
        let (fp_hor, fp_ver) = Self::tooth_components(s, f_p);

        let er_wmot = self.w_mot_0 - w_mot;
        let tau_fric = self.bttau_fric * w_mot;

        // xyz restraints at the handle (the spring hand, or a person's arm),
        // torsional restraints and the tip
        let [dq_tran, dq_vert, dq_long] = self.grip_point_velocity(&v);
        // (a match, not `Option::map`: its closure was compiled out of line,
        // a call per step that made a person's step 1.5× a spring hand's)
        #[allow(clippy::manual_map)]
        let arm = match &self.arm {
            Some(a) => Some(a.links.forces(s, &s.q_grip, &[dq_tran, dq_vert, dq_long])),
            None => None,
        };
        let [f_tran, f_vert, f_long] = match &arm {
            Some(f) => f.hand,
            None => self.hand_forces(&s.q_grip, &[dq_tran, dq_vert, dq_long]),
        };
        // a person's re-levelling of the grip's height (0 with spring hands)
        let f_vert = f_vert + self.restraint.ki_y * s.hold_int[1];
        let r = self.restraints(s, &v);
        let [f_tran_t, f_vert_t, f_long_t] = r.f_tip;

        // hammer spring and floor; the spring's compression rate is the cam
        // lift rate minus the housing's axial velocity, as published
        let dq_ham = self.spring_rate(&v, false);
        let f_fric = self.mu * f_p_sum * sign(dq_ham);
        let (f_ham_spring, fp_ham_spring) = self.hammer_springs::<SEMI>(s, dq_ham, -dq_ham);
        let f_axial = f_ham_spring - fp_ham_spring + f_fric;
        // (× 1 changes no bit: the published transmission)
        let f_axial_housing = self.axial_transmission * f_axial;

        // rigid body; the motor's reaction torque closes the roll equation
        let dpm_cg = f_axial_housing - f_long - f_long_t + self.weight[2];
        // −Mθ·(F_spring − F_floor) − l_cg·F_hor − τ_mot − τ_grip − lg_v·F_tran
        // − τ_long + l_cg·F_tran,tip, evaluated left to right as published
        // (a function, not a closure: a closure called twice may be
        // compiled apart from the batch's target-feature entry point,
        // without its vector unit)
        let head = -self.m_theta * (f_ham_spring - fp_ham_spring) - self.l_cg * fp_hor;
        let (grip_tran, tip_tran) = (self.lg_v * f_tran, self.l_cg * f_tran_t);
        let roll = |tau_mot: T| roll_torque(head, tau_mot, r.tau_grip, grip_tran, r.tau_long, tip_tran);
        let tau_mot = if self.motor_control {
            self.feedback_torque(self.kp_wshaft * er_wmot + self.kp_wcg * w_cg, roll(zero))
        } else {
            self.kp_wshaft * er_wmot
        };
        let dpj_cg = roll(tau_mot);
        let dpj_y = -self.lg_h * f_vert - self.lg_v * f_long + self.l_cg * f_axial_housing + self.lag_h * fp_ver
            - r.tau_tran
            + self.lag_h * f_vert_t
            - self.l_cg * f_long_t
            - self.wrist_moment;

        // hammer mass in derivative causality
        let rhs_11 = tau_mot - self.g_p_m_theta * f_axial - tau_fric;
        let rhs_21 = self.m_theta * f_axial - self.r_ham * f_p_sum;
        let dpj_mot = self.inv[0][0] * rhs_11 + self.inv[0][1] * rhs_21;
        let dpj_ham = self.inv[1][0] * rhs_11 + self.inv[1][1] * rhs_21;

        let dpj_anv = -self.bttau_load * w_anv + self.r_ham * f_p_sum;
        let dpcg_y = fp_hor - f_tran - f_tran_t + self.weight[0];
        let dpcg_v = -fp_ver - f_vert - f_vert_t + self.weight[1];
        let dpj_z = self.lag_h * fp_hor - r.tau_vert - self.lag_h * f_tran_t;
        if self.paths {
            s.path_q = transfer::published_loop(&transfer::PublishedForces {
                f_axial: f_axial_housing,
                f_cam: -self.m_theta * (f_ham_spring - fp_ham_spring),
                fp_hor,
                fp_ver,
                tau_mot,
                l_cg: self.l_cg,
                lag_h: self.lag_h,
                statics: transfer::Statics {
                    push: self.arm.as_ref().map_or(zero, |a| a.links.push),
                    wrist: self.wrist_moment,
                    weight: self.weight,
                    lg_v: self.lg_v,
                },
            });
        }
        // a person's skin rides on the grip point: the body's rates from its block
        let [dpcg_y, dpcg_v, dpm_cg, dpj_cg, dpj_y, dpj_z] = match &self.arm {
            None => [dpcg_y, dpcg_v, dpm_cg, dpj_cg, dpj_y, dpj_z],
            Some(a) => a.body.rates([dpcg_y, dpcg_v, dpm_cg, dpj_cg, dpj_y, dpj_z]),
        };

        // sensor accelerations
        let accel_long = dpm_cg * self.inv_m_cg + self.ls_v * dpj_y * self.inv_j_pitch;
        let accel_tran =
            dpcg_y * self.inv_m_cg - self.ls_v * dpj_cg * self.inv_j_roll - self.ls_h * dpj_z * self.inv_j_yaw;
        let accel_vert = -dpcg_v * self.inv_m_cg - self.ls_h * dpj_y * self.inv_j_pitch;

        let rec = StepRecord {
            t: s.i as f64 * dt,
            accel: [accel_tran, accel_vert, accel_long],
            y_ham: s.y_ham,
            f_impact: f_p,
            phi_ham: s.phi_ham,
            phi_anv: s.phi_anv,
            f_floor: fp_ham_spring,
            f_spring: f_ham_spring,
            w_mot,
            impact_event: s.impact_event,
            f_mech_axial: f_axial_housing,
            f_ext_axial: arm.as_ref().map_or(-f_long, |f| -f.body[2]) - f_long_t + self.weight[2],
            f_hand_axial: -f_long,
            f_body_axial: arm.as_ref().map_or(-f_long, |f| -f.body[2]),
            f_tip_axial: -f_long_t,
            f_work_axial: zero,
            f_gravity_axial: self.weight[2],
            p_axial: self.axial_momentum(s),
            anvil_z: zero,
            anvil_vz: zero,
            tau_mot,
            w_ham,
            w_anv,
            joint_torque: zero,
            pose: self.pose(s),
        };

        // Euler update of the momenta (every right-hand side is computed
        // above, so the order of the updates does not change a bit)
        s.p_z += dpm_cg * dt;
        s.h_roll += dpj_cg * dt;
        s.h_mot += dpj_mot * dt;
        s.h_ham += dpj_ham * dt;
        s.h_anv += dpj_anv * dt;
        s.h_pitch += dpj_y * dt;
        s.h_yaw += dpj_z * dt;
        s.p_y += dpcg_v * dt;
        s.p_x += dpcg_y * dt;
        // and of the displacements: with the step's starting velocities
        // (explicit, as published) or with the new ones (semi-implicit)
        let (v, rates) = if SEMI {
            let v1 = self.velocities(s);
            (v1, self.displacement_rates(s, &v1, false))
        } else {
            (
                v,
                Rates {
                    dq_ham,
                    dq_p,
                    grip: [dq_tran, dq_vert, dq_long],
                    tip: r.dq_tip,
                },
            )
        };
        self.move_displacements(s, &v, &rates);
        if let (Some(a), Some(f)) = (&self.arm, &arm) {
            a.links.advance::<SEMI>(s, f, dt);
        }
        s.i += 1;
        rec
    }

    /// The displacement part of an Euler step.
    #[inline(always)]
    pub(super) fn move_displacements(&self, s: &mut State<T>, v: &Velocities<T>, r: &Rates<T>) {
        let dt = self.dt;
        s.phi_ham += v.w_ham * dt;
        s.phi_anv += v.w_anv * dt;
        s.q_ham += r.dq_ham * dt;
        s.q_floor += -r.dq_ham * dt;
        s.y_ham += r.dq_ham * dt;
        s.q_impact[0] += r.dq_p[0] * dt;
        s.q_impact[1] += r.dq_p[1] * dt;
        self.move_restraints(s, v, &r.grip, &r.tip);
    }

    /// The housing's pose from rest: roll (about z, the spindle's direction),
    /// pitch (about x) and yaw (about y), rad, the integrated body rates (the
    /// twists of the grip's torsional restraints), and the sensor's
    /// displacement from rest x / y / z, m: the grip point's (or an isolated
    /// handle's) displacement plus the sensor's offset from it turned by the
    /// small angles, y in the sign of the sensor's acceleration (the code's
    /// `accel_vert`), so that each displacement is the double integral of
    /// its acceleration channel.
    #[inline(always)]
    pub(super) fn pose(&self, s: &State<T>) -> [T; 6] {
        let (roll, pitch, yaw) = (s.q_roll_grip, s.qtau_grip[0], s.qtau_grip[1]);
        [
            roll,
            pitch,
            yaw,
            s.q_grip[0] + (self.lg_v - self.ls_v) * roll + (self.lg_h - self.ls_h) * yaw,
            -(s.q_grip[1] + (self.ls_h - self.lg_h) * pitch),
            s.q_grip[2] + (self.ls_v - self.lg_v) * pitch,
        ]
    }

    /// The displacement part of an Euler step of the restraints at the grip
    /// and the tip: the grip's and the tip's deflections at `grip` and `tip`
    /// (m/s), the torsional twists with the body's rates.
    #[inline(always)]
    pub(super) fn move_restraints(&self, s: &mut State<T>, v: &Velocities<T>, grip: &[T; 3], tip: &[T; 3]) {
        let dt = self.dt;
        s.hold_int[0] += s.q_roll_grip * dt;
        s.hold_int[1] += s.q_grip[1] * dt;
        s.q_roll_grip += v.w_cg * dt;
        for k in 0..3 {
            s.q_grip[k] += grip[k] * dt;
            s.q_tip[k] += tip[k] * dt;
        }
        s.qtau_grip[2] += v.w_cg * dt;
        s.qtau_grip[0] += v.w_y * dt;
        s.qtau_grip[1] += v.w_vert * dt;
    }
}

/// Hunt–Crossley: smallest approach speed used as v₀, m/s (a touch at lower
/// speed is damped as if it came at this one).
const HC_MIN_ONSET_SPEED: f64 = 1.0e-3;

/// A contact of compression `q0` at the step's start, compressing at `dq`,
/// with force `law(q)` while compressed. Without `LOCATE` (the published
/// scheme) it acts with the step's starting compression, from the step after
/// it closed; with `LOCATE` (the converged scheme) the contact is located
/// inside the step: the force acts for the share of the step the contact is
/// closed, at its mean compression there.
#[inline(always)]
pub(super) fn contact<T: Real, const LOCATE: bool>(q0: T, dq: T, dt: f64, law: impl Fn(T) -> T) -> T {
    let zero = T::zero();
    if LOCATE {
        let q1 = q0 + dq * dt;
        let (closed0, closed1) = (q0.gt(zero), q1.gt(zero));
        let touching = closed0 | closed1;
        if !touching.any() {
            return zero;
        }
        // closing or opening inside the step: the share of it the contact
        // is closed, at its mean compression there
        let (edge, other) = (T::select(closed0, q0, q1), T::select(closed0, q1, q0));
        let part = edge / (edge - other) * law(edge * 0.5);
        T::select(closed0 & closed1, law(q0), T::select(touching, part, zero))
    } else {
        let open = q0.le(zero);
        if open.any() {
            T::select(open, zero, law(q0))
        } else {
            law(q0)
        }
    }
}

/// The state's velocities (names of the code).
#[derive(Debug, Clone, Copy)]
pub(super) struct Velocities<T: Real> {
    pub(super) v_cg: T,
    pub(super) w_cg: T,
    pub(super) w_y: T,
    pub(super) vtran_cg: T,
    pub(super) vvert_cg: T,
    pub(super) w_vert: T,
    pub(super) w_mot: T,
    pub(super) w_ham: T,
    pub(super) w_anv: T,
}

/// Rates of the published displacement states.
#[derive(Debug, Clone, Copy)]
pub(super) struct Rates<T: Real> {
    /// Hammer spring compression rate (the lift rate), m/s.
    pub(super) dq_ham: T,
    /// Impact spring compression rates, m/s.
    pub(super) dq_p: [T; 2],
    /// Grip and tip point velocities x / y / z, m/s.
    pub(super) grip: [T; 3],
    pub(super) tip: [T; 3],
}

/// Restraint torques at the grip and forces at the tip.
#[derive(Debug, Clone, Copy)]
pub(super) struct Restraints<T: Real> {
    pub(super) tau_grip: T,
    pub(super) tau_long: T,
    pub(super) tau_tran: T,
    pub(super) tau_vert: T,
    /// Tip forces and deflection rates x / y / z.
    pub(super) f_tip: [T; 3],
    pub(super) dq_tip: [T; 3],
}

/// MATLAB's `sign`: -1, 0 or 1.
#[inline(always)]
pub(super) fn sign<T: Real>(x: T) -> T {
    let zero = T::zero();
    T::select(x.gt(zero), T::splat(1.0), T::select(x.lt(zero), T::splat(-1.0), zero))
}

#[cfg(test)]
mod limit_tests {
    /// `x / d <= 1` in f64 arithmetic is `x <= d` for every positive,
    /// finite `d` and every `x` (±∞ and NaN too): a rounded quotient is
    /// nondecreasing in `x`, `d / d` is 1, and `next_up(d) / d` is
    /// 1 + δ with δ > 2⁻⁵³ (half an ulp of 1), which rounds above 1.
    /// Checked at the edge (ulps either side), far from it and at the
    /// specials, over divisors from 1e-300 to 1e300, subnormals and around
    /// the default anvil height.
    #[test]
    fn the_comparison_decides_what_the_division_decides() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut uniform = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut divisors = vec![4e-3, 1e-300, 1e300, 1.0, 3.0, 0.1, 5e-324, 1e-310, f64::MAX];
        divisors.extend((0..2000).map(|_| 10f64.powf(600.0 * uniform() - 300.0)));
        divisors.extend((0..2000).map(|_| 4e-3 * (0.5 + uniform())));
        for d in divisors {
            let mut xs = vec![
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NAN,
                0.0,
                -0.0,
                -d,
                2.0 * d,
                f64::MAX,
            ];
            let mut x = d;
            for _ in 0..4 {
                x = x.next_down();
            }
            for _ in 0..8 {
                xs.push(x);
                x = x.next_up();
            }
            xs.extend((0..20).map(|_| d * (2.0 * uniform())));
            for x in xs {
                assert_eq!(x / d <= 1.0, x <= d, "d {d}, x {x}");
            }
        }
    }
}

#[cfg(test)]
mod tests {
    //! The contact law of both schemes on a toy with an exact solution: a
    //! mass on a soft spring (40 Hz) that swings just far enough to touch a
    //! stiff spring-damper stop (1 200 Hz, ζ 0.03, the published impact's
    //! rate and ratio) at 1 mm — a grazing contact of about 100 µs, the
    //! kind whose occurrence and strength a step can flip.
    use super::contact;
    use std::f64::consts::PI;

    const M: f64 = 1.0;
    const GAP: f64 = 1.0e-3;
    const W0: f64 = 2.0 * PI * 40.0;
    const W1: f64 = 2.0 * PI * 1200.0;
    const ZETA: f64 = 0.03;

    fn k0() -> f64 {
        M * W0 * W0
    }
    fn k1() -> f64 {
        M * W1 * W1
    }
    fn b1() -> f64 {
        2.0 * ZETA * (k1() * M).sqrt()
    }

    /// The contact of a free swing of amplitude `amp` from x = 0 (v = amp·ω₀):
    /// its start time, duration and impulse ∫(k₁q + b₁q̇)dt, from the exact
    /// piecewise-linear solution. In contact u = x − x_e (x_e = k₁g/K,
    /// K = k₀ + k₁) is a damped oscillation that starts at u₀ = g − x_e with
    /// the touching speed and ends when it is back at u₀; there
    /// ∫u dt = −m·(v_out − v_in)/K, so the impulse is k₁·(∫u dt − u₀·τ).
    fn exact(amp: f64) -> (f64, f64, f64) {
        let t_in = (GAP / amp).asin() / W0;
        let v_in = W0 * (amp * amp - GAP * GAP).sqrt();
        let big_k = k0() + k1();
        let u0 = GAP - k1() * GAP / big_k;
        let wn = (big_k / M).sqrt();
        let zc = b1() / (2.0 * (big_k * M).sqrt());
        let (wd, s) = (wn * (1.0 - zc * zc).sqrt(), zc * wn);
        let c = (v_in + s * u0) / wd;
        let u = |t: f64| (-s * t).exp() * (u0 * (wd * t).cos() + c * (wd * t).sin());
        let du = |t: f64| {
            (-s * t).exp()
                * (-s * (u0 * (wd * t).cos() + c * (wd * t).sin()) + wd * (c * (wd * t).cos() - u0 * (wd * t).sin()))
        };
        let h = 1e-3 / wd;
        let mut t = h;
        while u(t) > u0 {
            t += h;
        }
        let (mut lo, mut hi) = (t - h, t);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if u(mid) > u0 {
                lo = mid
            } else {
                hi = mid
            }
        }
        let tau = 0.5 * (lo + hi);
        let impulse = k1() * (-M * (du(tau) - v_in) / big_k - u0 * tau);
        (t_in, tau, impulse)
    }

    /// The stop's impulse on the mass, integrated from `t0` for `span`
    /// seconds of the exact free swing: the converged scheme's step
    /// (`LOCATE`: semi-implicit, the contact located in the step, the
    /// velocity started half a step back as leapfrog needs) or the
    /// published one (explicit, switched at step boundaries).
    fn impulse<const LOCATE: bool>(amp: f64, t0: f64, span: f64, dt: f64) -> f64 {
        let (k0, k1, b1) = (k0(), k1(), b1());
        let mut x = amp * (W0 * t0).sin();
        let mut v = amp * W0 * (W0 * t0).cos();
        if LOCATE {
            v += k0 * x / M * dt / 2.0;
        }
        let mut j = 0.0;
        for _ in 0..(span / dt).round() as u64 {
            let f = contact::<f64, LOCATE>(x - GAP, v, dt, |q| k1 * q + b1 * v);
            j += f * dt;
            let a = (-k0 * x - f) / M;
            if LOCATE {
                v += a * dt;
                x += v * dt;
            } else {
                x += v * dt;
                v += a * dt;
            }
        }
        j
    }

    #[test]
    fn a_located_grazing_contact_agrees_with_fine_explicit_euler_and_the_exact_impulse() {
        let amp = GAP * (1.0 + 1e-4);
        let (t_in, tau, exact) = exact(amp);
        assert!((100e-6..110e-6).contains(&tau), "contact lasts {tau} s");
        let (t0, span) = (t_in - 200e-6, tau + 400e-6);
        let err = |j: f64| j / exact - 1.0;
        let located = err(impulse::<true>(amp, t0, span, 1e-6));
        let located_fine = err(impulse::<true>(amp, t0, span, 0.25e-6));
        let explicit_fine = err(impulse::<false>(amp, t0, span, 1e-9));
        // measured: +0.74 %, +0.18 %, +0.011 %
        assert!(located.abs() < 0.02, "located at 1 µs: {located}");
        assert!(explicit_fine.abs() < 1e-3, "explicit at 1 ns: {explicit_fine}");
        assert!((located - explicit_fine).abs() < 0.02, "{located} vs {explicit_fine}");
        // first order: a quarter of the step, about a quarter of the error
        let ratio = located_fine / located;
        assert!((0.15..0.4).contains(&ratio), "error ratio at dt/4: {ratio}");
    }

    #[test]
    fn a_near_miss_stays_a_miss_in_the_located_scheme_and_in_fine_explicit_euler() {
        // 0.01 % short of the stop: no contact. The published step gains
        // energy every step ((1 + ω₀²dt²)^½ per step, 0.08 % a period at
        // 1 µs) and touches after one swing; the located scheme and explicit
        // Euler at 1 ns do not.
        let amp = GAP * (1.0 - 1e-4);
        let period = 1.0 / 40.0;
        assert_eq!(impulse::<true>(amp, 0.0, 1.5 * period, 1e-6), 0.0);
        assert_eq!(impulse::<false>(amp, 0.0, 0.4 * period, 1e-9), 0.0);
        assert!(impulse::<false>(amp, 0.0, 1.5 * period, 1e-6) > 0.0);
    }
}
