//! The extended equations: the published model's forces and restraints with
//! the elements a designer can build added as bodies of their own, every
//! rate solved from one constant mass matrix ([`super::inertia`]):
//!
//! - the **consistent mechanism** (the cam's axial reaction reaches the
//!   housing; the spring's compression rate is the cam lift rate relative
//!   to the carrier);
//! - a **carrier isolator**: spindle, cam, return-spring seat and floor on
//!   an axial spring-damper in the housing (stiffness (m_car + m_ham)·ω²);
//! - a **roll absorber**: an inertia J_a on a torsional spring-damper about
//!   the housing's roll axis (stiffness J_a·ω²), reacting on the housing;
//! - an **isolated handle**: a handle body of its own mass on a
//!   spring-damper per axis (stiffness m_hdl·ω²) between the housing's grip
//!   point and the hand; the operator's hand model (Table 3) holds the
//!   handle unchanged and the sensor sits on the handle, as ISO 5349-2
//!   measures (the handle's rotation follows the housing: the mount is
//!   taken stiff in torsion, so the hand's torsional restraints still act
//!   on the housing and the sensor's offset from the grip point turns with it);
//! - the **floating anvil** ([`MechanismForm::FloatingAnvil`]): the anvil's
//!   axial motion as a body of its own (mass m_anv, absolute velocity
//!   v_anv, position s relative to the housing) with compressive-only
//!   spring-dampers, each F = max(0, k·δ + b·δ̇) while δ > 0:
//!
//!   ```text
//!   floor  (hammer on anvil)    δ = δ₀ − y_ham − q_c + (s − s₀) on the hammer +F, on the anvil −F (the article's law)
//!   cam stop (groove bottom)    δ = −y_ham − clearance       on the hammer +F, on the carrier −F (the floor's law)
//!   front thrust face (nose)    δ = −s                       on the anvil +F, on the housing −F
//!   rear thrust face (spindle)  δ = s − q_c − play           on the anvil −F, on the carrier +F
//!   work (socket on the bolt)   δ = δ_w0 − ∫ v_anv dt        on the anvil +F (external)
//!   feed (hand on the grip)     F_feed, constant             on the housing −F (external), along the axis
//!   ```
//!
//!   The floor keeps the article's law (spring-damper while compressed,
//!   which may pull while the hammer leaves), the same in all three forms,
//!   so that the floating anvil differs from the consistent form only in
//!   where the floor's reaction goes (clamping it compressive shifts the Wh
//!   RMS by ≈ 0.5 %); the new contacts never pull. The feed acts along the
//!   spindle axis: the hand's force at the grip plus the moment
//!   (l_cg − l_g,v)·F_feed with which the wrist keeps the tool in line with
//!   the bolt, so that at rest the work's reaction on the axis makes no
//!   pitch couple.
//!
//!   so m_anv·v̇_anv = −F_floor + F_front − F_rear + F_work (less the teeth's
//!   friction), and the housing side enters the mass-matrix equations along
//!   the axis (z, pitch arm l_cg). The work replaces the tip restraint's z
//!   part (a socket pushes on a bolt and cannot pull it); without a work
//!   (`work.stiffness_n_per_m = 0`) the tip acts as published. The carrier
//!   is the housing (q_c = 0) unless it is isolated (q_c its deflection
//!   `q_iso`, its mount preloaded with the push, the mean load it carries in
//!   operation). The cam stop (`hammer.cam_clearance_m` past the hammer's
//!   rest): with the floor on the anvil, it keeps the hammer from running
//!   down its cam past the grooves' bottom when the anvil or the carrier
//!   gives way. The
//!   hammer's height over the anvil (strike window, lift-over) is its lift
//!   plus q_c less the anvil's travel from rest. At rest the spring's preload P is carried by
//!   floor and front face, inside the tool; the feed F by the work (P > F:
//!   the front face carries P − F). The hand and the work are the only
//!   external axial forces, so the tool's axial momentum changes by
//!   `dt·(F_hand + F_tip + F_work)` and nothing else;
//! - a **person's hand-arm** ([`crate::arm`]): per tool axis the arm's
//!   internal masses as states, tied by the source's spring-dampers to the
//!   handle (the grip point, or the isolated handle) and to the operator's
//!   body; the skin that moves with the handle sits in the mass matrix. With
//!   a floating anvil the axial chain is preloaded by the push at rest, the
//!   feed force of the spring hands; the body is then the arm's only
//!   external axial support, so the momentum of tool and arm changes by
//!   `dt·(F_body + F_tip + F_work)`;
//! - the **contact laws** of [`ContactLaw`];
//! - the motor's roll feedback solved within the step through the mass
//!   matrix ((J + Kp_dwcg) on the roll diagonal, −Kp_dwcg coupling the motor).
//!
//! Explicit Euler at the published step on the velocities, like the
//! published loop; with none of the elements and the published form the
//! equations are the published ones (tested against [`Model::step`]).

use super::hand_arm::ArmLinks;
use super::inertia::{Inertias, CARRIER, HAM, HANDLE, MOT, N, PITCH, ROLL, X, Y, YAW, Z};
use super::paths;
use super::{contact, sign, Mask, Model, Real, State, StepRecord};
use crate::error::ParamError;
use crate::params::{ContactLaw, MechanismForm, Params};
use std::f64::consts::PI;

/// A linear spring-damper, N/m and N s/m (or N m/rad and N m s/rad).
#[derive(Debug, Clone, Copy)]
pub(super) struct SpringDamper<T: Real = f64> {
    k: T,
    b: T,
}

impl SpringDamper {
    /// The spring-damper that puts `mass` at `hz` with damping ratio `zeta`.
    fn tuned(mass: f64, hz: f64, zeta: f64) -> Self {
        let w = 2.0 * PI * hz;
        Self {
            k: mass * w * w,
            b: 2.0 * zeta * w * mass,
        }
    }
}

impl<T: Real> SpringDamper<T> {
    #[inline(always)]
    pub(super) fn force(&self, q: T, dq: T) -> T {
        self.k * q + self.b * dq
    }
}

/// Coefficients of the extended equations.
#[derive(Debug, Clone)]
pub(super) struct Extended<T: Real = f64> {
    pub(super) consistent: bool,
    pub(super) law: ContactLaw,
    /// (3/2)·(1 − e) of the Hunt–Crossley law.
    hc_factor: T,
    /// Inverse of the mass matrix with the roll-acceleration feedback folded in.
    m_eff_inv: [[T; N]; N],
    /// Inverse of the mass matrix (when the torque limit is reached).
    m_inv: [[T; N]; N],
    /// The mass matrix's row of the housing's z (total axial momentum).
    z_row: [T; N],
    pub(super) carrier: Option<SpringDamper<T>>,
    /// The carrier mount's preload, N: with a floating anvil and a work the
    /// operator's push, the mean load the mount carries in operation (the
    /// floor is on the anvil, the spring's seat on the carrier, and the cam
    /// carries the spring's mean force as torque), so that the carrier runs
    /// centred in its mount; 0 in the consistent form (spring and floor both
    /// on the carrier: nothing to carry).
    carrier_preload: T,
    /// An axial absorber on the housing's spindle axis.
    pub(super) axial_absorber: Option<AxialAbsorber<T>>,
    pub(super) handle: Option<[SpringDamper<T>; 3]>,
    pub(super) absorber: Option<(SpringDamper<T>, T)>,
    pub(super) joint: Option<JointLoad<T>>,
    pub(super) anvil: Option<AnvilAxial<T>>,
    pub(super) arm: Option<ArmLinks<T>>,
    /// The skin's masses x / y / z riding on the handle, kg (0 with spring hands).
    skin: [T; 3],
    /// An isolated handle's axial mass with the skin on it, kg (its entry of the mass matrix).
    handle_z_mass: T,
    /// The receiver of the path contributions (`super::paths`): the inverse
    /// of the mass matrix's block of the housing and the handle
    /// ([`super::paths::RECEIVER`] rows and columns), and the block coupling
    /// those rows to the mechanism's motor, hammer and carrier.
    receiver_inv: [[T; paths::ROWS]; paths::ROWS],
    receiver_mech: [[T; 3]; paths::ROWS],
}

/// A mass on an axial spring-damper on the housing's spindle axis.
#[derive(Debug, Clone, Copy)]
pub(super) struct AxialAbsorber<T: Real = f64> {
    mount: SpringDamper<T>,
    mass: T,
    inv_mass: T,
}

impl<T: Real> AxialAbsorber<T> {
    /// Its force on the housing along +z, N, for the velocity of the
    /// housing's spindle axis `v_axis` (on the mass the opposite).
    #[inline(always)]
    fn force(&self, s: &State<T>, v_axis: T) -> T {
        self.mount.force(s.axial_absorber_q, s.axial_absorber_v - v_axis)
    }
}

/// The floating anvil's axial body and its contacts (see the module doc).
#[derive(Debug, Clone, Copy)]
pub(super) struct AnvilAxial<T: Real = f64> {
    mass: T,
    inv_mass: T,
    /// Axial play between the front and the rear thrust face, m.
    play: T,
    /// Each thrust face's spring-damper (compressive only).
    face: SpringDamper<T>,
    /// The work's contact through the socket; `None` = no work.
    pub(super) work: Option<SpringDamper<T>>,
    /// The operator's feed force, N.
    feed: T,
    /// Position relative to the housing at rest, m (front face at no force = 0).
    pub(super) z_rest: T,
    /// How far the hammer runs down its cam past rest before its stop, m.
    cam_clearance: T,
    /// Work contact compression at rest (the feed on it), m.
    pub(super) work_q_rest: T,
}

impl AnvilAxial {
    fn new(p: &Params) -> Self {
        let a = &p.anvil;
        let tuned = |k: f64, zeta: f64| SpringDamper {
            k,
            b: 2.0 * zeta * (k * a.mass_kg).sqrt(),
        };
        let work = (p.work.stiffness_n_per_m > 0.0).then(|| tuned(p.work.stiffness_n_per_m, p.work.damping_ratio));
        let feed = p.grip.feed_force_n;
        let k = a.thrust_stiffness_n_per_m;
        // at rest the floor presses the anvil forward with the preload and
        // the work pushes it back with the feed: the front face carries the
        // difference, or the rear face what the feed exceeds it by
        let carried = p.hammer.spring_preload_n - if work.is_some() { feed } else { 0.0 };
        let z_rest = if carried >= 0.0 {
            -carried / k
        } else {
            a.axial_play_m - carried / k
        };
        Self {
            mass: a.mass_kg,
            inv_mass: 1.0 / a.mass_kg,
            play: a.axial_play_m,
            face: tuned(k, a.thrust_damping_ratio),
            work,
            feed,
            z_rest,
            work_q_rest: work.map_or(0.0, |w| feed / w.k),
            cam_clearance: p.hammer.cam_clearance_m,
        }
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

/// The bolted joint of [`crate::params::Joint`] behind the socket.
#[derive(Debug, Clone, Copy)]
pub(super) struct JointLoad<T: Real = f64> {
    socket: SpringDamper<T>,
    inv_j: T,
    /// Snug torque, N m, and stiffness, N m/rad.
    snug: T,
    k: T,
    pub(super) target: T,
}

impl JointLoad {
    /// The bolt of `joint.target_torque_nm` (snug torque rising with the
    /// joint's stiffness to the target) or the brake of
    /// `joint.brake_torque_nm` (a constant friction torque and no target),
    /// behind the socket; `None` without either.
    fn of(p: &Params) -> Option<Self> {
        let j = &p.joint;
        let (snug, k, target) = match (j.target_torque_nm, j.brake_torque_nm) {
            (Some(target), _) => (j.snug_share * target, j.stiffness_nm_per_rad().unwrap_or(0.0), target),
            (None, Some(brake)) => (brake, 0.0, f64::INFINITY),
            (None, None) => return None,
        };
        let k_s = j.socket_stiffness_nm_per_rad;
        let j_red = p.socket_reduced_inertia_kgm2();
        Some(JointLoad {
            socket: SpringDamper {
                k: k_s,
                b: 2.0 * j.socket_damping_ratio * (k_s * j_red).sqrt(),
            },
            inv_j: 1.0 / j.inertia_kgm2,
            snug,
            k,
            target,
        })
    }
}

impl<T: Real> JointLoad<T> {
    /// The torque the joint holds at `angle` past snug, N m.
    #[inline(always)]
    pub(super) fn torque(&self, angle: T) -> T {
        self.snug + self.k * angle
    }
}

/// The inverse of the mass matrix's block of the path receiver's rows.
fn receiver_inverse(m: &super::inertia::MassMatrix) -> Result<[[f64; paths::ROWS]; paths::ROWS], ParamError> {
    let r = paths::RECEIVER;
    let block = nalgebra::SMatrix::<f64, { paths::ROWS }, { paths::ROWS }>::from_fn(|i, j| m[(r[i], r[j])]);
    let inv = block.try_inverse().ok_or_else(|| ParamError::Invalid {
        field: "mitigation.handle_mass_kg".into(),
        value: 0.0,
        fix: "the housing's block of the mass matrix is singular; check the handle and the tool's masses".into(),
    })?;
    Ok(std::array::from_fn(|i| std::array::from_fn(|j| inv[(i, j)])))
}

impl<T: Real> Extended<T> {
    /// The receiver's accelerations for its generalised forces `q` (`super::paths`).
    #[inline(always)]
    pub(super) fn receive(&self, q: &[T; paths::ROWS]) -> [T; paths::ROWS] {
        std::array::from_fn(|i| {
            let mut a = T::zero();
            for j in 0..paths::ROWS {
                a += self.receiver_inv[i][j] * q[j];
            }
            a
        })
    }
}

fn to_rows(m: &super::inertia::MassMatrix) -> [[f64; N]; N] {
    let mut out = [[0.0; N]; N];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = m[(i, j)];
        }
    }
    out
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

impl Extended {
    pub(super) fn new(model: &Model, p: &Params) -> Result<Self, ParamError> {
        let mi = &p.mitigation;
        // the floating anvil is the consistent mechanism with the anvil's axial motion of its own
        let consistent = p.mechanism.form != MechanismForm::Published;
        let floating = p.mechanism.form == MechanismForm::FloatingAnvil;
        let hand_arm = p.hand_arm();
        // the push preloads the arm where it acts: with a floating anvil
        let push = if floating { p.grip.feed_force_n } else { 0.0 };
        let arm = hand_arm
            .as_ref()
            .map(|a| ArmLinks::new(a, push, model.dt))
            .transpose()?;
        let inertias = Inertias {
            consistent,
            j_mot: model.j_mot,
            j_ham: model.j_ham,
            g_p: model.g_p,
            m_theta: model.m_theta,
            m_ham: model.m_ham,
            m_cg: model.m_cg,
            j_roll: model.j_roll,
            j_pitch: model.j_pitch,
            j_yaw: model.j_yaw,
            l_cg: model.l_cg,
            lg_h: model.lg_h,
            lg_v: model.lg_v,
            transmission: mi.axial_transmission,
            carrier_mass: (mi.isolator_hz > 0.0).then_some(mi.carrier_mass_kg),
            handle_mass: (mi.handle_mass_kg > 0.0).then_some(mi.handle_mass_kg),
            anvil_mass: floating.then_some(p.anvil.mass_kg),
            skin_mass: hand_arm.map(|a| a.translational.map(|n| n.skin)),
        };
        let m = inertias.matrix();
        let singular = |field: &str, value: f64, why: &str| ParamError::Invalid {
            field: field.into(),
            value,
            fix: why.into(),
        };
        let m_inv = m.lu().try_inverse().ok_or_else(|| {
            singular(
                "mitigation.handle_mass_kg",
                mi.handle_mass_kg,
                "the mass matrix is singular; check the handle and carrier masses",
            )
        })?;
        let mut m_eff = m;
        m_eff[(MOT, ROLL)] -= model.kp_dwcg;
        m_eff[(ROLL, ROLL)] += model.kp_dwcg;
        let m_eff_inv = m_eff.lu().try_inverse().ok_or_else(|| {
            singular(
                "control.kp_dwcg",
                model.kp_dwcg,
                "the roll-acceleration feedback makes the mass matrix singular; lower |Kp_dwcg|",
            )
        })?;
        let zeta = p.impact.damping_ratio;
        let restitution = if zeta < 1.0 {
            (-PI * zeta / (1.0 - zeta * zeta).sqrt()).exp()
        } else {
            0.0
        };
        let mut z_row = [0.0; N];
        for (j, v) in z_row.iter_mut().enumerate() {
            *v = m[(Z, j)];
        }
        Ok(Self {
            consistent,
            law: p.impact.law,
            hc_factor: 1.5 * (1.0 - restitution),
            m_eff_inv: to_rows(&m_eff_inv),
            m_inv: to_rows(&m_inv),
            z_row,
            carrier: inertias
                .carrier_mass
                .map(|mc| SpringDamper::tuned(mc + model.m_ham, mi.isolator_hz, mi.isolator_zeta)),
            carrier_preload: if floating && inertias.carrier_mass.is_some() && p.work.stiffness_n_per_m > 0.0 {
                // the mean load it carries in operation: the push, which the
                // work returns through anvil and carrier (the spring's mean
                // force the cam carries as torque)
                p.grip.feed_force_n
            } else {
                0.0
            },
            axial_absorber: (mi.axial_absorber_mass_kg > 0.0).then(|| {
                let m = mi.axial_absorber_mass_kg;
                AxialAbsorber {
                    mount: SpringDamper::tuned(m, mi.axial_absorber_hz, mi.axial_absorber_zeta),
                    mass: m,
                    inv_mass: 1.0 / m,
                }
            }),
            handle: inertias.handle_mass.map(|mh| {
                [mi.handle_x_hz, mi.handle_y_hz, mi.handle_z_hz].map(|hz| SpringDamper::tuned(mh, hz, mi.handle_zeta))
            }),
            joint: JointLoad::of(p),
            anvil: floating.then(|| AnvilAxial::new(p)),
            arm,
            skin: inertias.skin_mass.unwrap_or([0.0; 3]),
            handle_z_mass: m[(HANDLE[2], HANDLE[2])],
            receiver_inv: receiver_inverse(&m)?,
            receiver_mech: std::array::from_fn(|i| [MOT, HAM, CARRIER].map(|j| m[(paths::RECEIVER[i], j)])),
            absorber: (mi.absorber_inertia_kgm2 > 0.0).then(|| {
                let j = mi.absorber_inertia_kgm2;
                (SpringDamper::tuned(j, mi.absorber_hz, mi.absorber_zeta), 1.0 / j)
            }),
        })
    }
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
    /// published loop body does.
    #[inline(always)]
    pub(super) fn step_extended<const SEMI: bool>(&self, x: &Extended<T>, s: &mut State<T>) -> StepRecord<T> {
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
        let f_hand = match &arm {
            Some(f) => f.hand,
            None => self.hand_with_feed(x, s, &dq_hand),
        };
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
        q[X] = fp_hor - fb_x - f_tran_t;
        q[Y] = -fp_ver - fb_y - f_vert_t;
        q[Z] = f_pub - fb_z - f_long_t + f_axial_absorber;
        let roll_lift = if x.consistent { f_lift } else { f_spring };
        q[ROLL] = -self.m_theta * roll_lift - self.l_cg * fp_hor - tau_ff - r.tau_grip - self.lg_v * fb_x - r.tau_long
            + self.l_cg * f_tran_t
            - tau_absorber;
        q[PITCH] = -self.lg_h * fb_y - self.lg_v * fb_z + self.l_cg * f_pub + self.lag_h * fp_ver - r.tau_tran
            + self.lag_h * f_vert_t
            - self.l_cg * f_long_t
            + self.l_cg * f_axial_absorber;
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
            s.path_q = paths::extended(&paths::ExtendedForces {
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
                push: x.anvil.map_or(zero, |a| a.feed),
                handle: x.handle.is_some(),
                tau_absorber,
                f_axial_absorber,
                l_cg: self.l_cg,
                lag_h: self.lag_h,
                lg_v: self.lg_v,
            });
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
                self.m_cg * a[Z] + skin_z + fb_z + f_long_t - f_axial_absorber,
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
            p_axial,
            anvil_z: s.anvil_z,
            anvil_vz: anvil_rate,
            tau_mot,
            w_ham: v.w_ham,
            w_anv: v.w_anv,
            joint_torque: x.joint.map_or(zero, |j| j.torque(s.joint_angle)),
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
            let r0 = super::Rates {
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
    pub(super) fn receive_extended<const SEMI: bool>(
        &self,
        x: &Extended<T>,
        s: &mut State<T>,
        q: &[T; paths::ROWS],
    ) -> [T; 3] {
        let dt = self.dt;
        let zero = T::zero();
        let v = self.velocities(s);
        let grip = self.grip_point_velocity(&v);
        let dq_hand = if x.handle.is_some() { s.handle_v } else { grip };
        let arm = x.arm.as_ref().map(|a| a.linear_forces(s, &s.q_grip, &dq_hand));
        let f_hand = match &arm {
            Some(f) => f.hand,
            None => self.hand_forces(&s.q_grip, &dq_hand),
        };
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

/// What of the extended equations changes their control flow: runs that
/// share it can step in lanes (see [`super::batch`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ExtendedStructure {
    consistent: bool,
    law: ContactLaw,
    /// Carrier isolator, isolated handle, roll absorber, joint, floating anvil, work contact, axial absorber.
    elements: [bool; 7],
    /// A person's hand-arm.
    arm: bool,
}

impl Extended {
    pub(super) fn structure(&self) -> ExtendedStructure {
        ExtendedStructure {
            consistent: self.consistent,
            law: self.law,
            elements: [
                self.carrier.is_some(),
                self.handle.is_some(),
                self.absorber.is_some(),
                self.joint.is_some(),
                self.anvil.is_some(),
                self.anvil.is_some_and(|a| a.work.is_some()),
                self.axial_absorber.is_some(),
            ],
            arm: self.arm.is_some(),
        }
    }
}

impl<T: Real> Extended<T> {
    /// The lanes' coefficients, lane `l` from `parts[l]` (all of one structure).
    pub(super) fn gather(parts: &[&Extended]) -> Self {
        let g = |f: &dyn Fn(&Extended) -> f64| T::from_fn(|l| f(parts[l]));
        let sd = |f: &dyn Fn(&Extended) -> SpringDamper| SpringDamper {
            k: T::from_fn(|l| f(parts[l]).k),
            b: T::from_fn(|l| f(parts[l]).b),
        };
        let x = parts[0];
        let matrix = |f: &dyn Fn(&Extended) -> &[[f64; N]; N]| {
            std::array::from_fn(|i| std::array::from_fn(|j| T::from_fn(|l| f(parts[l])[i][j])))
        };
        Extended {
            consistent: x.consistent,
            law: x.law,
            hc_factor: g(&|e| e.hc_factor),
            m_eff_inv: matrix(&|e| &e.m_eff_inv),
            m_inv: matrix(&|e| &e.m_inv),
            z_row: std::array::from_fn(|j| g(&|e| e.z_row[j])),
            carrier: x.carrier.map(|_| sd(&|e| e.carrier.expect("one structure"))),
            carrier_preload: g(&|e| e.carrier_preload),
            axial_absorber: x.axial_absorber.map(|_| {
                let a = |e: &Extended| e.axial_absorber.expect("one structure");
                AxialAbsorber {
                    mount: sd(&|e| a(e).mount),
                    mass: g(&|e| a(e).mass),
                    inv_mass: g(&|e| a(e).inv_mass),
                }
            }),
            handle: x
                .handle
                .map(|_| std::array::from_fn(|k| sd(&|e| e.handle.expect("one structure")[k]))),
            absorber: x.absorber.map(|_| {
                (
                    sd(&|e| e.absorber.expect("one structure").0),
                    g(&|e| e.absorber.expect("one structure").1),
                )
            }),
            joint: x.joint.map(|_| {
                let j = |e: &Extended| e.joint.expect("one structure");
                JointLoad {
                    socket: sd(&|e| j(e).socket),
                    inv_j: g(&|e| j(e).inv_j),
                    snug: g(&|e| j(e).snug),
                    k: g(&|e| j(e).k),
                    target: g(&|e| j(e).target),
                }
            }),
            arm: x.arm.map(|_| {
                let arms: Vec<&ArmLinks> = parts.iter().map(|e| e.arm.as_ref().expect("one structure")).collect();
                ArmLinks::gather(&arms)
            }),
            skin: std::array::from_fn(|k| g(&|e| e.skin[k])),
            handle_z_mass: g(&|e| e.handle_z_mass),
            receiver_inv: std::array::from_fn(|i| std::array::from_fn(|j| g(&|e| e.receiver_inv[i][j]))),
            receiver_mech: std::array::from_fn(|i| std::array::from_fn(|j| g(&|e| e.receiver_mech[i][j]))),
            anvil: x.anvil.map(|a0| {
                let a = |e: &Extended| e.anvil.expect("one structure");
                AnvilAxial {
                    mass: g(&|e| a(e).mass),
                    inv_mass: g(&|e| a(e).inv_mass),
                    play: g(&|e| a(e).play),
                    face: sd(&|e| a(e).face),
                    work: a0.work.map(|_| sd(&|e| a(e).work.expect("one structure"))),
                    feed: g(&|e| a(e).feed),
                    z_rest: g(&|e| a(e).z_rest),
                    work_q_rest: g(&|e| a(e).work_q_rest),
                    cam_clearance: g(&|e| a(e).cam_clearance),
                }
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::{impedance_bands_hz, HandArm};
    use crate::params::HandArmModel;
    use nalgebra::Complex;

    /// The arm of a person at rest in a state of the extended equations.
    fn person_state() -> (ArmLinks, State) {
        let mut p = crate::presets::preset("fixed-anvil").unwrap();
        p.operator.hand_arm = HandArmModel::Kit;
        let model = Model::new(&p).unwrap();
        let arm = ArmLinks::new(&p.hand_arm().unwrap(), 0.0, 1e-6).unwrap();
        (arm, model.initial_state())
    }

    /// The force the links put on a handle driven at `f_hz` (velocity
    /// amplitude 1 mm/s), stepped in time at 1 µs, as a complex amplitude
    /// over whole periods once the arm has settled: its impedance.
    fn stepped_impedance<const SEMI: bool>(axis: usize, f_hz: f64) -> Complex<f64> {
        let (arm, mut s) = person_state();
        let dt = 1e-6;
        let w = 2.0 * std::f64::consts::PI * f_hz;
        let v_amp = 1e-3;
        let period = (1.0 / (f_hz * dt)).round() as usize;
        let settle = (0.6 / dt) as usize / period * period;
        let measure = (0.2 / dt) as usize / period * period + period;
        let mut acc = Complex::new(0.0, 0.0);
        for n in 0..settle + measure {
            let t = n as f64 * dt;
            let mut xh = [0.0; 3];
            let mut vh = [0.0; 3];
            xh[axis] = v_amp / w * (w * t).sin();
            vh[axis] = v_amp * (w * t).cos();
            let f = arm.forces(&s, &xh, &vh);
            arm.advance::<SEMI>(&mut s, &f, dt);
            if n >= settle {
                acc += f.hand[axis] * Complex::new(0.0, -w * t).exp();
            }
        }
        acc * (2.0 / measure as f64) / v_amp
    }

    #[test]
    fn a_chain_stepped_in_time_presents_its_impedance() {
        // the arm's internal masses stepped as the model steps them give the
        // driving-point impedance the frequency-domain network gives, in
        // every direction (the yh chain's 1 g mass decays within 3 µs)
        let a = HandArm::kit(crate::arm::DEFAULT_GRIP_FORCE_N, 50.0, 1.0);
        for axis in 0..3 {
            for f in [10.0, 42.0, 125.0, 500.0] {
                // the skin rides on the handle (in the tool's mass matrix):
                // the links alone present Z − jω·m_skin
                let net = &a.translational[axis];
                let z = net.impedance(f) - Complex::new(0.0, 2.0 * std::f64::consts::PI * f * net.skin);
                for (scheme, zt) in [
                    ("explicit", stepped_impedance::<false>(axis, f)),
                    ("semi-implicit", stepped_impedance::<true>(axis, f)),
                ] {
                    assert!(
                        (zt - z).norm() <= 0.01 * z.norm(),
                        "axis {axis}, {f} Hz, {scheme}: stepped {zt:.2}, network {z:.2}"
                    );
                }
            }
        }
        assert!(impedance_bands_hz().contains(&500.0));
    }
}
