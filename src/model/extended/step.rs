//! The extended equations' step (the equations are described in
//! [`super`]): [`Model::step_extended`], one explicit or semi-implicit
//! Euler step of the published forces with every element the configuration
//! has, all rates solved through the mass matrix; the step of the transfer
//! paths' receivers in the extended equations (`receive_extended`); the
//! tool's total axial momentum; and the forces of the elements' mounts and
//! contacts the step evaluates.

use super::{AnvilAxial, AxialAbsorber, Extended, SpringDamper};
use crate::model::inertia::{CARRIER, HAM, HANDLE, MOT, N, PITCH, ROLL, X, Y, YAW, Z};
use crate::model::published::{contact, sign, Rates, Velocities};
use crate::model::{mounts, transfer, Mask, Model, Real, State, StepRecord};

impl<T: Real> AxialAbsorber<T> {
    /// Its force on the housing along +z, N, for the velocity of the
    /// housing's spindle axis `v_axis` (on the mass the opposite).
    #[inline(always)]
    fn force(&self, s: &State<T>, v_axis: T) -> T {
        self.mount.force(s.axial_absorber_q, s.axial_absorber_v - v_axis)
    }
}

impl<T: Real> AnvilAxial<T> {
    /// The compressive-only forces of the front face, the rear face and the
    /// work, N, for the anvil's rate relative to the housing `rate`. The rear
    /// face is the spindle's nose: on an isolated carrier it moves with the
    /// carrier (its deflection `s.q_iso` and rate `s.v_carrier`, 0 without).
    #[inline(always)]
    fn forces<const LOCATE: bool>(&self, s: &State<T>, rate: T, dt: f64) -> [T; 3] {
        let closed = |sd: SpringDamper<T>, dq: T| move |q: T| sd.force(q, dq).max(T::zero());
        let front = contact::<T, LOCATE>(-s.anvil_z, -rate, dt, closed(self.face, -rate));
        let rear_rate = rate - s.v_carrier;
        let rear = contact::<T, LOCATE>(
            s.anvil_z - s.q_iso - self.play,
            rear_rate,
            dt,
            closed(self.face, rear_rate),
        );
        let work = self.work.map_or(T::zero(), |w| {
            contact::<T, LOCATE>(s.work_q, -s.anvil_v, dt, closed(w, -s.anvil_v))
        });
        [front, rear, work]
    }
}

impl<T: Real> Extended<T> {
    /// The receiver's accelerations for its generalised forces `q` ([`transfer`]).
    #[inline(always)]
    fn receive(&self, q: &[T; transfer::ROWS]) -> [T; transfer::ROWS] {
        std::array::from_fn(|i| {
            let mut a = T::zero();
            for j in 0..transfer::ROWS {
                a += self.receiver_inv[i][j] * q[j];
            }
            a
        })
    }
}

#[inline(always)]
fn solve<T: Real>(inv: &[[T; N]; N], q: &[T; N]) -> [T; N] {
    let mut a = [T::zero(); N];
    for (ai, row) in a.iter_mut().zip(inv) {
        let mut sum = T::zero();
        for (m, qj) in row.iter().zip(q) {
            sum += *m * *qj;
        }
        *ai = sum;
    }
    a
}

impl<T: Real> Model<T> {
    /// The generalised velocities of the extended model.
    #[inline(always)]
    fn generalised_velocities(&self, s: &State<T>) -> [T; N] {
        let v = self.velocities(s);
        let mut u = [T::zero(); N];
        u[MOT] = v.w_mot;
        u[HAM] = v.w_ham;
        u[CARRIER] = s.v_carrier;
        u[X] = v.vtran_cg;
        u[Y] = v.vvert_cg;
        u[Z] = v.v_cg;
        u[ROLL] = v.w_cg;
        u[PITCH] = v.w_y;
        u[YAW] = v.w_vert;
        for (k, i) in HANDLE.iter().enumerate() {
            u[*i] = s.handle_v[k];
        }
        u
    }

    /// Total axial momentum of the tool (housing, carrier, hammer, the
    /// floating anvil, an isolated handle) and of a person's arm, kg m/s:
    /// the z row of the mass matrix times the velocities, the handle's and
    /// the anvil's own, and the arm's masses (the published loop: the
    /// housing's momentum state, with a person's skin and arm).
    #[inline(always)]
    pub fn axial_momentum(&self, s: &State<T>) -> T {
        match &self.ext {
            None => match &self.arm {
                None => s.p_z,
                // with a person: the skin on the grip point and the arm's masses
                Some(a) => {
                    let v_grip = s.p_z * self.inv_m_cg + self.lg_v * s.h_pitch * self.inv_j_pitch;
                    s.p_z + a.body.skin[2] * v_grip + a.links.axial_momentum(s)
                }
            },
            Some(x) => {
                let u = self.generalised_velocities(s);
                // (the sum std gives f64 iterators: from −0)
                let housing = x.z_row.iter().zip(&u).fold(T::splat(-0.0), |acc, (m, v)| acc + *m * *v);
                let tool = housing
                    + x.anvil.map_or(T::zero(), |a| a.mass * s.anvil_v)
                    + x.axial_absorber.map_or(T::zero(), |a| a.mass * s.axial_absorber_v);
                // an isolated handle (with the skin on it) and a person's arm
                let handle = x.handle.map_or(T::zero(), |_| x.handle_z_mass * s.handle_v[2]);
                tool + handle + x.arm.as_ref().map_or(T::zero(), |arm| arm.axial_momentum(s))
            }
        }
    }

    /// The hand's restraint forces for the deflection rates `dq`, with the
    /// operator's feed force on a floating anvil.
    #[inline(always)]
    fn hand_with_feed(&self, x: &Extended<T>, s: &State<T>, dq: &[T; 3]) -> [T; 3] {
        let mut f = self.hand_forces(&s.q_grip, dq);
        if let Some(a) = x.anvil {
            f[2] += a.feed;
        }
        f
    }

    /// One explicit Euler step of the extended equations.
    ///
    /// This function stays long on purpose: it is the hot loop of every
    /// extended run, and its phases (velocities, contacts, restraints, the
    /// mass-matrix solve, the update) share many locals that helper functions
    /// would pass through memory or recompute; it reads top to bottom as the
    /// published loop body does. It is one pass of the equations: split it
    /// only with a benchmark that shows the split costs nothing.
    #[inline(always)]
    pub(in crate::model) fn step_extended<const SEMI: bool>(&self, x: &Extended<T>, s: &mut State<T>) -> StepRecord<T> {
        let dt = self.dt;
        let zero = T::zero();
        let v = self.velocities(s);
        let p_axial = self.axial_momentum(s);

        // the return spring's compression rate; with a floating anvil the
        // anvil's rate relative to the housing, and the hammer's height and
        // rate over the anvil
        let dq_ham = self.spring_rate(&v, x.consistent);
        let (anvil_rate, lift, lift_rate) = match x.anvil {
            None => (zero, s.y_ham, dq_ham),
            // the hammer rides on the carrier: over the anvil it stands at its
            // lift plus the carrier's deflection (0 without an isolator)
            Some(a) => {
                let rate = s.anvil_v - (v.v_cg + self.l_cg * v.w_y);
                (
                    rate,
                    s.y_ham + s.q_iso - (s.anvil_z - a.z_rest),
                    dq_ham + s.v_carrier - rate,
                )
            }
        };
        let (f_p, dq_p) = self.strike::<SEMI>(s, &v, x.law, x.hc_factor, lift, lift_rate);
        let f_p_sum = f_p[0] + f_p[1];
        let (fp_hor, fp_ver) = Self::tooth_components(s, f_p);

        let tau_ff = self.kp_wshaft * (self.w_mot_0 - v.w_mot) + self.kp_wcg * v.w_cg;
        let tau_fric = self.bttau_fric * v.w_mot;

        // the hand holds the housing's grip point, or the handle on its mount
        let grip = self.grip_point_velocity(&v);
        let dq_hand = if x.handle.is_some() { s.handle_v } else { grip };
        // a person's arm on the handle, or the spring hand (with the feed)
        let arm = x.arm.as_ref().map(|a| a.forces(s, &s.q_grip, &dq_hand));
        let mut f_hand = match &arm {
            Some(f) => f.hand,
            None => self.hand_with_feed(x, s, &dq_hand),
        };
        // a person's re-levelling of the grip's height (0 with spring hands)
        f_hand[1] += self.restraint.ki_y * s.hold_int[1];
        let (f_body, dq_mount) = match &x.handle {
            None => (f_hand, [zero; 3]),
            Some(mount) => {
                let dq_mount = [0, 1, 2].map(|k| grip[k] - s.handle_v[k]);
                let f_mount = [0, 1, 2].map(|k| mount[k].force(s.handle_q[k], dq_mount[k]));
                (f_mount, dq_mount)
            }
        };
        let [fb_x, fb_y, fb_z] = f_body;
        let r = self.restraints(s, &v);
        let [f_tran_t, f_vert_t, mut f_long_t] = r.f_tip;
        // the work's contact replaces the tip's axial restraint
        if x.anvil.is_some_and(|a| a.work.is_some()) {
            f_long_t = zero;
        }

        // hammer spring between hammer and carrier, floor (the article's law)
        // between hammer and carrier or (floating anvil) hammer and anvil;
        // the teeth's friction opposes the hammer's sliding on the anvil
        let f_fric = self.mu * f_p_sum * sign(lift_rate);
        let dq_floor = if x.anvil.is_some() { -lift_rate } else { -dq_ham };
        let (f_ham_spring, fp_ham_spring) = self.hammer_springs::<SEMI>(s, dq_ham, dq_floor);
        // with a floating anvil the floor is not on the carrier: the bottom of
        // the cam's grooves stops the hammer's forward travel on its carrier
        // (`hammer.cam_clearance_m` past rest), a compressive-only contact of
        // the floor's law between hammer and carrier (on the lift alone)
        let f_stop = match x.anvil {
            Some(a) => {
                let stop = |q: T| (self.kp_ham * q - self.bp_ham * dq_ham).max(zero);
                contact::<T, SEMI>(-s.y_ham - a.cam_clearance, -dq_ham, dt, stop)
            }
            None => zero,
        };
        let f_spring = f_ham_spring - fp_ham_spring - f_stop;
        let f_lift = f_spring + f_fric;
        let f_mount = x
            .carrier
            .map_or(zero, |c| x.carrier_preload + c.force(s.q_iso, s.v_carrier));
        // the axial absorber on the housing's spindle axis
        let v_axis = v.v_cg + self.l_cg * v.w_y;
        let f_axial_absorber = x.axial_absorber.map_or(zero, |a| a.force(s, v_axis));
        let tau_absorber = x.absorber.map_or(zero, |(a, inv_j)| {
            a.force(s.absorber_twist, v.w_cg - s.absorber_h * inv_j)
        });
        // the published form pushes the housing with the spring + floor force
        let f_pub = if x.consistent {
            zero
        } else {
            self.axial_transmission * f_lift
        };

        // generalised forces without the roll-acceleration feedback
        let mut q = [zero; N];
        q[MOT] = tau_ff - tau_fric - self.g_p_m_theta * f_lift;
        q[HAM] = self.m_theta * f_lift - self.r_ham * f_p_sum;
        // the teeth's friction acts on the carrier when the anvil sits in it
        // (a floating anvil takes it in its pair with the hammer, below)
        q[CARRIER] = -f_mount
            - if x.carrier.is_some() && x.anvil.is_none() {
                f_fric
            } else {
                zero
            };
        q[X] = fp_hor - fb_x - f_tran_t + self.weight[0];
        q[Y] = -fp_ver - fb_y - f_vert_t + self.weight[1];
        q[Z] = f_pub - fb_z - f_long_t + f_axial_absorber + self.weight[2];
        let roll_lift = if x.consistent { f_lift } else { f_spring };
        q[ROLL] = -self.m_theta * roll_lift - self.l_cg * fp_hor - tau_ff - r.tau_grip - self.lg_v * fb_x - r.tau_long
            + self.l_cg * f_tran_t
            - tau_absorber;
        q[PITCH] = -self.lg_h * fb_y - self.lg_v * fb_z + self.l_cg * f_pub + self.lag_h * fp_ver - r.tau_tran
            + self.lag_h * f_vert_t
            - self.l_cg * f_long_t
            + self.l_cg * f_axial_absorber
            - self.wrist_moment;
        q[YAW] = self.lag_h * fp_hor - r.tau_vert - self.lag_h * f_tran_t;
        if x.handle.is_some() {
            for (k, i) in HANDLE.iter().enumerate() {
                q[*i] = f_body[k] - f_hand[k];
            }
        }
        // floating anvil: the anvil's push on the hammer (floor less the
        // teeth's friction) and the thrust faces reach the housing along the
        // axis; the work pushes the anvil alone; the hand pushes along the
        // axis (its force at the grip, and the moment with which the wrist
        // keeps the tool in line with the bolt)
        // (with an isolated carrier the pair's push on the hammer and the rear
        // face's on the spindle also move the carrier relative to the housing)
        let (f_anvil, f_work, f_faces, f_hammer) = match x.anvil {
            None => (zero, zero, zero, zero),
            Some(anv) => {
                let [front, rear, work] = anv.forces::<SEMI>(s, anvil_rate, dt);
                let f_pair = fp_ham_spring - f_fric;
                let f_housing = f_pair - front + rear;
                q[Z] += f_housing;
                q[PITCH] += self.l_cg * f_housing - (self.l_cg - self.lg_v) * anv.feed;
                // what acts on the housing itself (the faces), and on the
                // mechanism carried by it (the hammer, the carrier's spindle)
                let (f_faces, f_hammer) = if x.carrier.is_some() {
                    q[CARRIER] += f_pair + rear;
                    (-front, f_pair + rear)
                } else {
                    (rear - front, f_pair)
                };
                (-f_pair + front - rear + work, work, f_faces, f_hammer)
            }
        };
        let mut a = solve(&x.m_eff_inv, &q);
        let mut tau_mot = tau_ff + self.kp_dwcg * a[ROLL];
        let limited = tau_mot.abs().gt(self.torque_limit);
        if limited.any() {
            // the torque limit reached: the clamped torque, the feedback out of the matrix
            let clamped = tau_mot.clamp(-self.torque_limit, self.torque_limit);
            let extra = clamped - tau_ff;
            let mut q_lim = q;
            q_lim[MOT] += extra;
            q_lim[ROLL] -= extra;
            let a_lim = solve(&x.m_inv, &q_lim);
            tau_mot = T::select(limited, clamped, tau_mot);
            for k in 0..N {
                q[k] = T::select(limited, q_lim[k], q[k]);
                a[k] = T::select(limited, a_lim[k], a[k]);
            }
        }
        if self.paths {
            let mech = [a[MOT], a[HAM], a[CARRIER]];
            s.path_q = transfer::extended(&transfer::ExtendedForces {
                fp_hor,
                fp_ver,
                tau_mot,
                f_cam: -self.m_theta * roll_lift,
                f_pub,
                inertial: std::array::from_fn(|i| {
                    -(x.receiver_mech[i][0] * mech[0]
                        + x.receiver_mech[i][1] * mech[1]
                        + x.receiver_mech[i][2] * mech[2])
                }),
                f_faces,
                f_hammer,
                statics: transfer::Statics {
                    // a person's push (in every form), or the spring hand's feed on a floating anvil
                    push: x.arm.as_ref().map_or(x.anvil.map_or(zero, |a| a.feed), |a| a.push),
                    wrist: x.anvil.map_or(zero, |a| (self.l_cg - self.lg_v) * a.feed) + self.wrist_moment,
                    weight: self.weight,
                    lg_v: self.lg_v,
                },
                handle: x.handle.is_some(),
                tau_absorber,
                f_axial_absorber,
                l_cg: self.l_cg,
                lag_h: self.lag_h,
            });
            // the elements as mounts: the carrier on the spindle axis, the
            // axial absorber on it, the roll absorber about the roll axis
            let a_axis = a[Z] + self.l_cg * a[PITCH];
            if let Some(c) = x.carrier {
                s.mount_rec[mounts::CARRIER_ISOLATOR] = mounts::signals(
                    c.force(s.q_iso, s.v_carrier),
                    x.carrier_inertia,
                    a[CARRIER],
                    a_axis,
                    s.q_iso,
                );
            }
            if let Some(ax) = x.axial_absorber {
                s.mount_rec[mounts::AXIAL_ABSORBER] = mounts::signals(
                    f_axial_absorber,
                    ax.mass,
                    -f_axial_absorber * ax.inv_mass - a_axis,
                    a_axis,
                    s.axial_absorber_q,
                );
            }
            if x.handle.is_some() {
                // the grip point's acceleration: its velocity's map applied to the rates' rates
                let acc = Velocities {
                    v_cg: a[Z],
                    w_cg: a[ROLL],
                    w_y: a[PITCH],
                    vtran_cg: a[X],
                    vvert_cg: a[Y],
                    w_vert: a[YAW],
                    w_mot: zero,
                    w_ham: zero,
                    w_anv: zero,
                };
                let a_grip = self.grip_point_velocity(&acc);
                for k in 0..3 {
                    // the mount's deflection is the grip point's less the handle's
                    s.mount_rec[mounts::HANDLE[k]] = mounts::signals(
                        -f_body[k],
                        x.handle_inertia[k],
                        a[HANDLE[k]] - a_grip[k],
                        a_grip[k],
                        -s.handle_q[k],
                    );
                }
            }
            if let Some((_, inv_j)) = x.absorber {
                // the twist is the housing's less the absorber's
                s.mount_rec[mounts::ROLL_ABSORBER] = mounts::signals(
                    -tau_absorber,
                    T::splat(1.0) / inv_j,
                    tau_absorber * inv_j - a[ROLL],
                    a[ROLL],
                    -s.absorber_twist,
                );
            }
        }
        // the socket drives the joint; the joint's reaction goes to the workpiece
        let (tau_socket, w_joint) = x.joint.map_or((zero, zero), |j| {
            let w_j = s.joint_h * j.inv_j;
            (j.socket.force(s.socket_twist, v.w_anv - w_j), w_j)
        });
        let dpj_anv = -self.bttau_load * v.w_anv + self.r_ham * f_p_sum - tau_socket;

        // sensor: on the housing, or on the handle where the hand holds it
        let (ls_h, ls_v, lin) = match x.handle {
            None => (self.ls_h, self.ls_v, [a[X], a[Y], a[Z]]),
            Some(_) => (self.ls_h - self.lg_h, self.ls_v - self.lg_v, HANDLE.map(|i| a[i])),
        };
        let accel_long = lin[2] + ls_v * a[PITCH];
        let accel_tran = lin[0] - ls_v * a[ROLL] - ls_h * a[YAW];
        let accel_vert = -lin[1] - ls_h * a[PITCH];
        // what holds the tool axially from outside: the hand (or the mount of
        // the handle), or the body through a person's arm; a person's skin's
        // inertia on the grip point is in the housing's row of the matrix
        // (tool, isolated handle and arm together: the hand, or the body
        // holding the arm, is their external support)
        let (hand_ext, skin_z) = match (&arm, &x.handle) {
            (Some(f), None) => (-f.body[2], x.skin[2] * (a[Z] + self.lg_v * a[PITCH])),
            (Some(f), Some(_)) => (-f.body[2], zero),
            (None, _) => (-f_hand[2], zero),
        };
        let body_axial = hand_ext;
        // the weight is external too
        let hand_ext = hand_ext + self.weight[2];
        let (f_ext_axial, f_mech_axial) = match (x.consistent, x.carrier, x.anvil) {
            (false, _, _) => (hand_ext - f_long_t, f_pub),
            // the carrier's mount and the front face (the rear face is the carrier's)
            (true, Some(_), Some(_)) => (hand_ext - f_long_t + f_work, f_mount + f_faces),
            (true, Some(_), None) => (hand_ext - f_long_t, f_mount + f_fric),
            (true, None, None) => (hand_ext - f_long_t, self.m_cg * a[Z] + skin_z - q[Z]),
            // the hand, the tip and the work; what the mechanism (hammer,
            // anvil, with the work's push through it) does to the housing
            (true, None, Some(_)) => (
                hand_ext - f_long_t + f_work,
                self.m_cg * a[Z] + skin_z + fb_z + f_long_t - f_axial_absorber - self.weight[2],
            ),
        };
        let rec = StepRecord {
            t: s.i as f64 * dt,
            accel: [accel_tran, accel_vert, accel_long],
            y_ham: s.y_ham,
            f_impact: f_p,
            phi_ham: s.phi_ham,
            phi_anv: s.phi_anv,
            f_floor: fp_ham_spring,
            f_spring: f_ham_spring,
            w_mot: v.w_mot,
            impact_event: s.impact_event,
            f_mech_axial,
            f_ext_axial,
            f_hand_axial: -f_hand[2],
            f_body_axial: body_axial,
            f_tip_axial: -f_long_t,
            f_work_axial: f_work,
            f_gravity_axial: self.weight[2],
            p_axial,
            anvil_z: s.anvil_z,
            anvil_vz: anvil_rate,
            tau_mot,
            w_ham: v.w_ham,
            w_anv: v.w_anv,
            joint_torque: x.joint.map_or(zero, |j| j.torque(s.joint_angle)),
            pose: self.pose(s),
        };

        // the displacement rates at the step's start (explicit, as published)
        let car_rate0 = s.v_carrier;
        let anvil_v0 = s.anvil_v;
        let abs_rate0 = x.absorber.map_or(zero, |(_, inv_j)| v.w_cg - s.absorber_h * inv_j);
        let ax_rate0 = s.axial_absorber_v - v_axis;
        // Euler update of the momentum-like states (J·ω, m·v)
        s.h_mot += self.j_mot * a[MOT] * dt;
        s.h_ham += self.j_ham * a[HAM] * dt;
        s.h_anv += dpj_anv * dt;
        s.p_x += self.m_cg * a[X] * dt;
        s.p_y += self.m_cg * a[Y] * dt;
        s.p_z += self.m_cg * a[Z] * dt;
        s.h_roll += self.j_roll * a[ROLL] * dt;
        s.h_pitch += self.j_pitch * a[PITCH] * dt;
        s.h_yaw += self.j_yaw * a[YAW] * dt;
        if x.carrier.is_some() {
            s.v_carrier += a[CARRIER] * dt;
        }
        if let Some(anv) = x.anvil {
            s.anvil_v += f_anvil * anv.inv_mass * dt;
        }
        if x.handle.is_some() {
            for (k, i) in HANDLE.iter().enumerate() {
                s.handle_v[k] += a[*i] * dt;
            }
        }
        if let Some(j) = x.joint {
            // the joint turns only forward: friction holds it when the socket
            // torque falls below what the joint resists with
            s.joint_h = (s.joint_h + (tau_socket - j.torque(s.joint_angle)) * dt).max(zero);
        }
        if x.absorber.is_some() {
            s.absorber_h += tau_absorber * dt;
        }
        if let Some(ax) = x.axial_absorber {
            s.axial_absorber_v -= f_axial_absorber * ax.inv_mass * dt;
        }
        if let (Some(a), Some(f)) = (&x.arm, &arm) {
            a.advance::<SEMI>(s, f, dt);
        }
        // and of the displacements, with the starting velocities or (SEMI) the new ones
        let (v, rates, dq_mount, car_rate, abs_rate, w_joint, anvil_rates, ax_rate) = if SEMI {
            let v1 = self.velocities(s);
            let mut r1 = self.displacement_rates(s, &v1, x.consistent);
            // the hand follows the handle when there is one
            let grip = r1.grip;
            let mount = match x.handle {
                None => [zero; 3],
                Some(_) => {
                    r1.grip = s.handle_v;
                    [0, 1, 2].map(|k| grip[k] - s.handle_v[k])
                }
            };
            let abs1 = x.absorber.map_or(zero, |(_, inv_j)| v1.w_cg - s.absorber_h * inv_j);
            let w_j1 = x.joint.map_or(zero, |j| s.joint_h * j.inv_j);
            let axis1 = v1.v_cg + self.l_cg * v1.w_y;
            let anvil1 = [s.anvil_v - axis1, s.anvil_v];
            (
                v1,
                r1,
                mount,
                s.v_carrier,
                abs1,
                w_j1,
                anvil1,
                s.axial_absorber_v - axis1,
            )
        } else {
            let r0 = Rates {
                dq_ham,
                dq_p,
                grip: dq_hand,
                tip: r.dq_tip,
            };
            (
                v,
                r0,
                dq_mount,
                car_rate0,
                abs_rate0,
                w_joint,
                [anvil_rate, anvil_v0],
                ax_rate0,
            )
        };
        self.move_displacements(s, &v, &rates);
        if x.carrier.is_some() {
            s.q_iso += car_rate * dt;
        }
        if x.handle.is_some() {
            for k in 0..3 {
                s.handle_q[k] += dq_mount[k] * dt;
            }
        }
        if x.joint.is_some() {
            s.joint_angle += w_joint * dt;
            s.socket_twist += (v.w_anv - w_joint) * dt;
        }
        if x.absorber.is_some() {
            s.absorber_twist += abs_rate * dt;
        }
        if x.axial_absorber.is_some() {
            s.axial_absorber_q += ax_rate * dt;
        }
        if x.anvil.is_some() {
            // the anvil's travel in the housing also opens or closes the floor
            // (and the carrier's, which carries the hammer)
            let [rate, v_abs] = anvil_rates;
            s.anvil_z += rate * dt;
            s.q_floor += rate * dt;
            if x.carrier.is_some() {
                s.q_floor -= car_rate * dt;
            }
            s.work_q -= v_abs * dt;
        }
        s.i += 1;
        rec
    }
}

impl<T: Real> Model<T> {
    /// The extended equations' body rows (and an isolated handle's) with the
    /// restraints only, plus `q`, solved with the body block of the mass matrix.
    #[inline(always)]
    pub(in crate::model) fn receive_extended<const SEMI: bool>(
        &self,
        x: &Extended<T>,
        s: &mut State<T>,
        q: &[T; transfer::ROWS],
    ) -> [T; 3] {
        let dt = self.dt;
        let zero = T::zero();
        let v = self.velocities(s);
        let grip = self.grip_point_velocity(&v);
        let dq_hand = if x.handle.is_some() { s.handle_v } else { grip };
        let arm = x.arm.as_ref().map(|a| a.linear_forces(s, &s.q_grip, &dq_hand));
        let mut f_hand = match &arm {
            Some(f) => f.hand,
            None => self.hand_forces(&s.q_grip, &dq_hand),
        };
        f_hand[1] += self.restraint.ki_y * s.hold_int[1];
        let (f_body, dq_mount) = match &x.handle {
            None => (f_hand, [zero; 3]),
            Some(mount) => {
                let dq_mount = [0, 1, 2].map(|k| grip[k] - s.handle_v[k]);
                ([0, 1, 2].map(|k| mount[k].force(s.handle_q[k], dq_mount[k])), dq_mount)
            }
        };
        let [fb_x, fb_y, fb_z] = f_body;
        let r = self.restraints(s, &v);
        let [f_tran_t, f_vert_t, mut f_long_t] = r.f_tip;
        if x.anvil.is_some_and(|a| a.work.is_some()) {
            f_long_t = zero;
        }
        let mut qb = [
            q[0] - fb_x - f_tran_t,
            q[1] - fb_y - f_vert_t,
            q[2] - fb_z - f_long_t,
            q[3] - r.tau_grip - self.lg_v * fb_x - r.tau_long + self.l_cg * f_tran_t,
            q[4] - self.lg_h * fb_y - self.lg_v * fb_z - r.tau_tran + self.lag_h * f_vert_t - self.l_cg * f_long_t,
            q[5] - r.tau_vert - self.lag_h * f_tran_t,
            q[6],
            q[7],
            q[8],
        ];
        if x.handle.is_some() {
            for k in 0..3 {
                qb[6 + k] += f_body[k] - f_hand[k];
            }
        }
        let a = x.receive(&qb);
        let (ls_h, ls_v, lin) = match x.handle {
            None => (self.ls_h, self.ls_v, [a[0], a[1], a[2]]),
            Some(_) => (self.ls_h - self.lg_h, self.ls_v - self.lg_v, [a[6], a[7], a[8]]),
        };
        let accel = [
            lin[0] - ls_v * a[3] - ls_h * a[5],
            -lin[1] - ls_h * a[4],
            lin[2] + ls_v * a[4],
        ];
        s.p_x += self.m_cg * a[0] * dt;
        s.p_y += self.m_cg * a[1] * dt;
        s.p_z += self.m_cg * a[2] * dt;
        s.h_roll += self.j_roll * a[3] * dt;
        s.h_pitch += self.j_pitch * a[4] * dt;
        s.h_yaw += self.j_yaw * a[5] * dt;
        if x.handle.is_some() {
            for k in 0..3 {
                s.handle_v[k] += a[6 + k] * dt;
            }
        }
        if let (Some(l), Some(f)) = (&x.arm, &arm) {
            l.advance::<SEMI>(s, f, dt);
        }
        let (v, hand_rate, tip_rate, mount_rate) = if SEMI {
            let v1 = self.velocities(s);
            let g1 = self.grip_point_velocity(&v1);
            match x.handle {
                None => (v1, g1, self.tip_velocity(&v1), [zero; 3]),
                Some(_) => (
                    v1,
                    s.handle_v,
                    self.tip_velocity(&v1),
                    [0, 1, 2].map(|k| g1[k] - s.handle_v[k]),
                ),
            }
        } else {
            (v, dq_hand, r.dq_tip, dq_mount)
        };
        self.move_restraints(s, &v, &hand_rate, &tip_rate);
        if x.handle.is_some() {
            for k in 0..3 {
                s.handle_q[k] += mount_rate[k] * dt;
            }
        }
        accel
    }
}
