//! The low-order bond-graph impact-wrench model of the article, Appendix A,
//! translated step for step, and its explicit Euler integrator.
//!
//! [`Model`] holds the coefficients derived once from [`Params`]; [`State`]
//! holds the states of Figure 8 plus the code's book-keeping; [`Model::step`]
//! computes what the published loop body computes at step `i` and applies
//! its Euler update. The loop allocates nothing; [`simulate`] streams each
//! step's [`StepRecord`] to an [`Observer`] and keeps nothing else.
//!
//! Axes: x = transverse, y = vertical, z = longitudinal (the tool axis).
//! Names of the published code are given in brackets.

use crate::error::{ParamError, SimError};
use crate::params::{ContactLaw, IntegrationScheme, Params};
use nalgebra::Matrix2;
use std::f64::consts::PI;

pub mod batch;
mod extended;
mod hand_arm;
pub mod inertia;
pub mod paths;

pub use crate::lanes::{LaneMask, Lanes, Mask, Real};
pub use batch::{lane_width, simulate_batch, Structure};
pub use extended::ExtendedStructure;

/// Coefficients of one configuration, derived from [`Params`] exactly the way
/// the published script derives them.
#[derive(Debug, Clone)]
pub struct Model<T: Real = f64> {
    pub dt: f64,
    pub steps: u64,
    pub window_start: u64,
    m_cg: T,
    inv_m_cg: T,
    j_roll: T,
    inv_j_roll: T,
    j_pitch: T,
    inv_j_pitch: T,
    j_yaw: T,
    inv_j_yaw: T,
    inv_j_mot: T,
    inv_j_ham: T,
    inv_j_anv: T,
    g_p: T,
    g_p_m_theta: T,
    m_theta: T,
    r_ham: T,
    y_ham_max: T,
    l_cg: T,
    lag_h: T,
    lg_h: T,
    lg_v: T,
    ls_h: T,
    ls_v: T,
    /// The grip and tip restraints' spring and damper rates.
    restraint: RestraintRates<T>,
    k_ham: T,
    b_ham: T,
    kp_ham: T,
    bp_ham: T,
    kp_hi: T,
    bp_hi: T,
    bttau_load: T,
    bttau_fric: T,
    mu: T,
    w_mot_0: T,
    kp_wshaft: T,
    kp_wcg: T,
    kp_dwcg: T,
    torque_limit: T,
    motor_control: bool,
    engage_rad: T,
    inv: [[T; 2]; 2],
    axial_transmission: T,
    /// The converged scheme (semi-implicit Euler, contacts located in the step).
    converged: bool,
    /// The extended equations (consistent mechanism, carrier isolator, roll
    /// absorber, isolated handle, contact laws); `None` = the published loop.
    ext: Option<Box<extended::Extended<T>>>,
    /// A person holding the tool in the published loop (the extended
    /// equations hold theirs in `ext`); `None` = the spring hand.
    arm: Option<Box<hand_arm::PublishedArm<T>>>,
    /// Whether each step records the forces of every transfer path on the
    /// housing ([`State::path_q`], `paths`): for the path contributions.
    paths: bool,
    m_ham: T,
    q_ham_0: T,
    qp_ham_0: T,
    j_mot: T,
    j_ham: T,
    phi_ham_0: T,
    phi_anv_0: T,
}

/// The states of Figure 8 (and the code's book-keeping for the strike logic).
#[derive(Debug, Clone, PartialEq)]
pub struct State<T: Real = f64> {
    /// Transverse (x) momentum of the CG, kg m/s [`pcg_y`].
    pub p_x: T,
    /// Vertical (y) momentum of the CG, kg m/s [`pcg_v`].
    pub p_y: T,
    /// Longitudinal (z) momentum of the CG, kg m/s [`pm_cg`].
    pub p_z: T,
    /// Roll angular momentum (about z), N m s [`pJ_cg`].
    pub h_roll: T,
    /// Pitch angular momentum (about x), N m s [`pJ_y`].
    pub h_pitch: T,
    /// Yaw angular momentum (about y), N m s [`pJ_z`].
    pub h_yaw: T,
    /// Motor angular momentum, N m s [`pJ_mot`].
    pub h_mot: T,
    /// Hammer angular momentum, N m s [`pJ_ham`].
    pub h_ham: T,
    /// Anvil angular momentum, N m s [`pJ_anv`].
    pub h_anv: T,
    /// Hammer return spring compression, m [`q_ham`].
    pub q_ham: T,
    /// Floor spring compression, m [`qp_ham`].
    pub q_floor: T,
    /// Hammer lift, m [`y_ham`].
    pub y_ham: T,
    /// Impact spring compressions at the two anvil teeth, m [`q_p1`, `q_p2`].
    pub q_impact: [T; 2],
    /// Hammer angle, rad [`phi_ham`].
    pub phi_ham: T,
    /// Anvil angle, rad [`phi_anv`].
    pub phi_anv: T,
    /// Extra roll restraint twist at the grip, rad [`qtau_grip`].
    pub q_roll_grip: T,
    /// Grip restraint displacements x, y, z, m [`q_tran`, `q_vert`, `q_long`].
    pub q_grip: [T; 3],
    /// Grip torsional restraint twists about x, y, z, rad [`qtau_tran`, `qtau_vert`, `qtau_long`].
    pub qtau_grip: [T; 3],
    /// Tip restraint displacements x, y, z, m [`q_tran_T`, `q_vert_T`, `q_long_T`].
    pub q_tip: [T; 3],
    /// Carrier isolator deflection (carrier relative to the housing), m (0 without isolator).
    pub q_iso: T,
    /// Carrier velocity relative to the housing, m/s (0 without isolator).
    pub v_carrier: T,
    /// Isolated handle: mount deflections x, y, z (grip point of the housing minus handle), m.
    pub handle_q: [T; 3],
    /// Isolated handle: absolute velocities x, y, z (y in the code's sign of `pcg_v`), m/s.
    pub handle_v: [T; 3],
    /// Roll absorber: twist of the housing relative to the absorber inertia, rad.
    pub absorber_twist: T,
    /// Roll absorber angular momentum, N m s.
    pub absorber_h: T,
    /// Joint: angle turned past snug, rad (0 without a joint).
    pub joint_angle: T,
    /// Joint: angular momentum of the joint's side of the socket, N m s (never negative: the joint only turns forward).
    pub joint_h: T,
    /// Socket twist, anvil minus joint side, rad.
    pub socket_twist: T,
    /// Floating anvil: axial position relative to the housing, m, 0 with its
    /// flange on the front thrust face at no force, `anvil.axial_play_m` on the
    /// rear face (0 in the other forms).
    pub anvil_z: T,
    /// Floating anvil: absolute axial velocity (the code's sign of z), m/s.
    pub anvil_v: T,
    /// Floating anvil: compression of the work contact under the socket, m.
    pub work_q: T,
    /// Axial absorber: its mass's displacement relative to the housing's
    /// spindle axis, m (along +z; 0 without an axial absorber).
    pub axial_absorber_q: T,
    /// Axial absorber: its mass's absolute axial velocity (the code's sign of z), m/s.
    pub axial_absorber_v: T,
    /// A person's hand-arm: the internal masses' displacements from rest, per
    /// tool axis x / y / z and mass, m (the code's sign of y, as `q_grip`; 0
    /// with spring hands).
    pub arm_x: [[T; crate::arm::MAX_MASSES]; 3],
    /// Their velocities, m/s.
    pub arm_v: [[T; crate::arm::MAX_MASSES]; 3],
    /// Approach speed at first touch of the two teeth, m/s (Hunt–Crossley law).
    pub onset_speed: [T; 2],
    /// The generalised forces each transfer path put on the housing (x, y,
    /// z, roll, pitch, yaw) and an isolated handle (x, y, z) at the last
    /// step, N and N m, when the model records them ([`Model::with_paths`];
    /// zeros otherwise). See [`paths`].
    pub path_q: [[T; paths::ROWS]; paths::NPATHS],
    /// Revolution counters of the code [`n_ham`, `n_anv`, `n_anv2`].
    pub n_rev: [T; 3],
    /// Strike events in progress at the two teeth [`imp_event1`, `imp_event2`].
    pub impact_event: [T::Mask; 2],
    /// Step index (0 for the code's `i = 1`).
    pub i: u64,
}

/// What the published loop computes at one step, before the Euler update.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepRecord<T: Real = f64> {
    /// Time of the step, s.
    pub t: f64,
    /// Sensor accelerations x, y, z, m/s² [`accel_tran`, `accel_vert`, `accel_long`].
    pub accel: [T; 3],
    /// Hammer lift, m.
    pub y_ham: T,
    /// Impact forces at the two teeth, N [`F_p1`, `F_p2`].
    pub f_impact: [T; 2],
    /// Hammer and anvil angles, rad.
    pub phi_ham: T,
    pub phi_anv: T,
    /// Floor spring force, N [`Fp_ham_spring`].
    pub f_floor: T,
    /// Hammer return spring force, N [`F_ham_spring`].
    pub f_spring: T,
    /// Motor speed, rad/s [`w_mot`].
    pub w_mot: T,
    /// Strike events in progress.
    pub impact_event: [T::Mask; 2],
    /// Net axial force of the striking mechanism on the housing, N: the
    /// spring + floor force in the published form; minus the rate of change
    /// of the mechanism's relative axial momentum in the consistent form
    /// (the mount force with a carrier isolator; with a floating anvil what
    /// the anvil's front face and the carrier's mount, or the rigid
    /// carrier's mechanism, put on the housing).
    pub f_mech_axial: T,
    /// External axial force on the tool, N, along +z: hand and tip restraints
    /// on the housing, and (floating anvil) the work on the anvil; the sum of
    /// `f_body_axial`, `f_tip_axial` and `f_work_axial` (with a person's arm,
    /// on tool and arm together: the body holds the arm).
    pub f_ext_axial: T,
    /// Axial force of the hand on the tool along +z, N (its restraint and,
    /// floating anvil, the feed force: about −feed at rest).
    pub f_hand_axial: T,
    /// Axial force of the operator's body on what it holds along +z, N: on
    /// a person's arm at its ground end, or (spring hands) on the tool or its
    /// isolated handle through the spring, `f_hand_axial`. With the tip and
    /// the work the external axial forces of tool, handle and arm, whose
    /// momentum `p_axial` counts.
    pub f_body_axial: T,
    /// Axial force of the tip restraint on the housing along +z, N (0 where
    /// the work contact replaces it).
    pub f_tip_axial: T,
    /// Axial force of the work on the anvil along +z, N (floating anvil; 0 otherwise).
    pub f_work_axial: T,
    /// Total axial momentum of the tool at the step's start, kg m/s
    /// ([`Model::axial_momentum`]): its change over the step is
    /// `dt·f_ext_axial`.
    pub p_axial: T,
    /// Floating anvil: axial position and velocity relative to the housing,
    /// m and m/s (see [`State::anvil_z`]; 0 in the other forms).
    pub anvil_z: T,
    pub anvil_vz: T,
    /// Motor torque, N m [`tau_mot`].
    pub tau_mot: T,
    /// Hammer and anvil angular velocities, rad/s [`w_ham`, `w_anv`].
    pub w_ham: T,
    pub w_anv: T,
    /// Torque the joint holds (snug + stiffness × angle turned), N m; 0 without a joint.
    pub joint_torque: T,
}

impl<T: Real> StepRecord<T> {
    /// Lane `l`'s record.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> StepRecord {
        let two = |v: [T; 2]| [v[0].lane(l), v[1].lane(l)];
        StepRecord {
            t: self.t,
            accel: [self.accel[0].lane(l), self.accel[1].lane(l), self.accel[2].lane(l)],
            y_ham: self.y_ham.lane(l),
            f_impact: two(self.f_impact),
            phi_ham: self.phi_ham.lane(l),
            phi_anv: self.phi_anv.lane(l),
            f_floor: self.f_floor.lane(l),
            f_spring: self.f_spring.lane(l),
            w_mot: self.w_mot.lane(l),
            impact_event: [self.impact_event[0].lane(l), self.impact_event[1].lane(l)],
            f_mech_axial: self.f_mech_axial.lane(l),
            f_ext_axial: self.f_ext_axial.lane(l),
            f_hand_axial: self.f_hand_axial.lane(l),
            f_body_axial: self.f_body_axial.lane(l),
            f_tip_axial: self.f_tip_axial.lane(l),
            f_work_axial: self.f_work_axial.lane(l),
            p_axial: self.p_axial.lane(l),
            anvil_z: self.anvil_z.lane(l),
            anvil_vz: self.anvil_vz.lane(l),
            tau_mot: self.tau_mot.lane(l),
            w_ham: self.w_ham.lane(l),
            w_anv: self.w_anv.lane(l),
            joint_torque: self.joint_torque.lane(l),
        }
    }
}

/// The housing's roll torque from its terms, left to right as published.
#[inline(always)]
fn roll_torque<T: Real>(head: T, tau_mot: T, tau_grip: T, grip_tran: T, tau_long: T, tip_tran: T) -> T {
    head - tau_mot - tau_grip - grip_tran - tau_long + tip_tran
}

#[cfg(test)]
impl Model {
    /// Makes the grip `factor` times stiffer behind validation's back (a
    /// test's way to a run that diverges).
    pub(crate) fn stiffen_grip_for_tests(&mut self, factor: f64) {
        self.restraint.k_long *= factor;
    }
}

/// Receives every step of a simulation.
pub trait Observer {
    fn observe(&mut self, i: u64, rec: &StepRecord);

    /// Lane `l`'s step in a batch ([`batch`]): by default its whole record
    /// to [`Observer::observe`]; an observer that reads a few fields may
    /// take just those.
    #[inline(always)]
    fn observe_lane<T: Real>(&mut self, i: u64, rec: &StepRecord<T>, l: usize) {
        self.observe(i, &rec.lane(l));
    }

    /// Each transfer path's contribution to the sensor's acceleration at
    /// step `i` (see [`LaneObserver::observe_paths`]); by default ignored.
    #[inline(always)]
    fn observe_paths(&mut self, _i: u64, _contributions: &[[f64; 3]; paths::NPATHS]) {}
}

impl Observer for () {
    #[inline(always)]
    fn observe(&mut self, _: u64, _: &StepRecord) {}
    #[inline(always)]
    fn observe_lane<T: Real>(&mut self, _: u64, _: &StepRecord<T>, _: usize) {}
}

impl<A: Observer, B: Observer> Observer for (A, B) {
    #[inline(always)]
    fn observe(&mut self, i: u64, rec: &StepRecord) {
        self.0.observe(i, rec);
        self.1.observe(i, rec);
    }
    #[inline(always)]
    fn observe_lane<T: Real>(&mut self, i: u64, rec: &StepRecord<T>, l: usize) {
        self.0.observe_lane(i, rec, l);
        self.1.observe_lane(i, rec, l);
    }
    #[inline(always)]
    fn observe_paths(&mut self, i: u64, c: &[[f64; 3]; paths::NPATHS]) {
        self.0.observe_paths(i, c);
        self.1.observe_paths(i, c);
    }
}

impl<O: Observer> Observer for &mut O {
    #[inline(always)]
    fn observe(&mut self, i: u64, rec: &StepRecord) {
        (**self).observe(i, rec);
    }
    #[inline(always)]
    fn observe_lane<T: Real>(&mut self, i: u64, rec: &StepRecord<T>, l: usize) {
        (**self).observe_lane(i, rec, l);
    }
    #[inline(always)]
    fn observe_paths(&mut self, i: u64, c: &[[f64; 3]; paths::NPATHS]) {
        (**self).observe_paths(i, c);
    }
}

/// Receives every step of a batch's lanes at once ([`batch`]): an observer
/// that keeps its state in lane vectors too (the metrics stream) processes
/// all lanes with the same vector operations. `live` says which lanes are
/// still running: a lane that diverged is not (its run's error is
/// reported), padding lanes are (they repeat a run and are not reported).
pub trait LaneObserver<T: Real> {
    fn observe_lanes(&mut self, i: u64, rec: &StepRecord<T>, live: T::Mask);

    /// Each transfer path's contribution to the sensor's acceleration at
    /// step `i` (x, y, z, m/s², per path of [`paths::PATHS`]), right after
    /// [`LaneObserver::observe_lanes`] of the same step, when the model
    /// records the paths ([`Model::with_paths`]).
    #[inline(always)]
    fn observe_paths(&mut self, _i: u64, _contributions: &[[T; 3]; paths::NPATHS], _live: T::Mask) {}

    /// The lanes' runs have ended (an observer that holds lane state hands
    /// each run its own here).
    fn close(self)
    where
        Self: Sized,
    {
    }
}

/// The observers of a batch's runs, taken lanes at a time.
pub trait Observers {
    /// The observer of some runs on the lanes of `T`.
    type Lanes<'a, T: Real>: LaneObserver<T>
    where
        Self: 'a;
    /// The runs observed.
    fn runs(&self) -> usize;
    /// The observer of runs `range`, run `range.start + l` on lane `l`
    /// (lanes past the range are padding).
    fn lanes<T: Real>(&mut self, range: std::ops::Range<usize>) -> Self::Lanes<'_, T>;
}

impl<O: Observer> Observers for [O] {
    type Lanes<'a, T: Real>
        = PerLane<'a, O>
    where
        O: 'a;
    fn runs(&self) -> usize {
        self.len()
    }
    fn lanes<T: Real>(&mut self, range: std::ops::Range<usize>) -> PerLane<'_, O> {
        PerLane(&mut self[range])
    }
}

/// Observers of single runs as one [`LaneObserver`]: lane `l`'s steps go to
/// `self.0[l]` while it is live (lanes past the slice are padding).
pub struct PerLane<'a, O>(pub &'a mut [O]);

impl<T: Real, O: Observer> LaneObserver<T> for PerLane<'_, O> {
    #[inline(always)]
    fn observe_lanes(&mut self, i: u64, rec: &StepRecord<T>, live: T::Mask) {
        for (l, o) in self.0.iter_mut().enumerate() {
            if live.lane(l) {
                o.observe_lane(i, rec, l);
            }
        }
    }
    #[inline(always)]
    fn observe_paths(&mut self, i: u64, c: &[[T; 3]; paths::NPATHS], live: T::Mask) {
        for (l, o) in self.0.iter_mut().enumerate() {
            if live.lane(l) {
                o.observe_paths(i, &c.map(|p| p.map(|v| v.lane(l))));
            }
        }
    }
}

/// The grip and tip restraints' spring and damper rates, as the script
/// derives them from their natural frequencies and damping ratios.
#[derive(Debug, Clone, Copy)]
struct RestraintRates<T: Real = f64> {
    k_long: T,
    b_long: T,
    k_tran: T,
    b_tran: T,
    k_vert: T,
    b_vert: T,
    /// Torsional restraint rates about x (pitch), y (yaw), z (roll) [`kttau_xyz`, `bttau_xyz`
    /// for all three as published; a person's own per axis].
    kttau: [T; 3],
    bttau: [T; 3],
    kttau_grip: T,
    bttau_grip: T,
    k_tip: T,
    b_tip: T,
}

impl RestraintRates {
    fn of(p: &Params, m_cg: f64, j_cg: f64) -> Self {
        let wttau_grip = 2.0 * PI * p.grip.roll_hz;
        let kttau_grip = j_cg * wttau_grip * wttau_grip;
        let bttau_grip = 2.0 * p.grip.roll_damping_ratio * wttau_grip * j_cg;

        let w_long = 2.0 * PI * p.grip.z_hz;
        let w_tran = 2.0 * PI * p.grip.x_hz;
        let w_vert = 2.0 * PI * p.grip.y_hz;
        let zg = p.grip.damping_ratio;
        let k_long = m_cg * w_long * w_long;
        let b_long = 2.0 * zg * w_long * m_cg;
        let k_tran = m_cg * w_tran * w_tran;
        let b_tran = 2.0 * zg * w_tran * m_cg;
        let k_vert = m_cg * w_vert * w_vert;
        let b_vert = 2.0 * zg * w_vert * m_cg;

        let w_tors = p.grip.torsional_hz.map(|f| 2.0 * PI * f).unwrap_or(w_long);
        let kttau_xyz = j_cg * w_tors * w_tors;
        let bttau_xyz = 2.0 * p.grip.torsional_damping_ratio * w_tors * j_cg;
        // a person: the hand-arm's own torsional restraints, and no extra roll spring
        let (kttau, bttau, kttau_grip, bttau_grip) = match p.hand_arm() {
            None => ([kttau_xyz; 3], [bttau_xyz; 3], kttau_grip, bttau_grip),
            Some(a) => (a.torsional.map(|t| t.k), a.torsional.map(|t| t.c), 0.0, 0.0),
        };

        let w_tip = 2.0 * PI * p.tip.hz;
        let k_tip = m_cg * w_tip * w_tip;
        let b_tip = 2.0 * p.tip.damping_ratio * w_tip * m_cg;

        RestraintRates {
            k_long,
            b_long,
            k_tran,
            b_tran,
            k_vert,
            b_vert,
            kttau,
            bttau,
            kttau_grip,
            bttau_grip,
            k_tip,
            b_tip,
        }
    }
}

/// The hammer's return spring, floor contact and impact contact rates and
/// the spring's and floor's initial compressions, as the script derives them.
struct HammerRates {
    k_ham: f64,
    b_ham: f64,
    kp_ham: f64,
    bp_ham: f64,
    q_ham_0: f64,
    qp_ham_0: f64,
    kp_hi: f64,
    bp_hi: f64,
}

impl HammerRates {
    fn of(p: &Params) -> Self {
        let m_ham = p.hammer.mass_kg;
        let j_ham = p.hammer.inertia_kgm2;
        let r_ham = p.hammer.radius_m;
        let k_ham = p.hammer.spring_stiffness_n_per_m;
        let b_ham = 2.0 * p.hammer.spring_damping_ratio * (k_ham * m_ham).sqrt();
        let preload = p.hammer.spring_preload_n;
        let kp_ham = preload / p.hammer.floor_penetration_m;
        let bp_ham = 2.0 * p.hammer.floor_damping_ratio * (kp_ham * m_ham).sqrt();
        let q_ham_0 = preload / k_ham;
        let qp_ham_0 = preload / kp_ham;

        let w_ham_imp = 2.0 * PI * p.impact.frequency_hz;
        let kp_hi = j_ham * w_ham_imp * w_ham_imp / (r_ham * r_ham);
        let bp_hi = 2.0 * p.impact.damping_ratio * w_ham_imp * j_ham / (r_ham * r_ham);

        HammerRates {
            k_ham,
            b_ham,
            kp_ham,
            bp_ham,
            q_ham_0,
            qp_ham_0,
            kp_hi,
            bp_hi,
        }
    }
}

/// The inverse of the code's 2×2 motor/hammer mass matrix (the hammer's
/// mass in derivative causality), or an error when it is singular.
fn motor_hammer_inverse(p: &Params) -> Result<[[f64; 2]; 2], ParamError> {
    let j_mot = p.motor.inertia_kgm2;
    let j_ham = p.hammer.inertia_kgm2;
    let g_p = 1.0 / p.gear.reduction;
    let m_theta = p.hammer.cam_lead_m_per_rad;
    let m_ham = p.hammer.mass_kg;
    let a_11 = 1.0 + g_p * g_p * m_theta * m_theta * m_ham / j_mot;
    let a_12 = g_p * m_theta * m_theta * m_ham / j_ham;
    let a_21 = -m_ham * m_theta * m_theta * g_p / j_mot;
    let a_22 = 1.0 + m_ham * m_theta * m_theta / j_ham;
    let inv_m = Matrix2::new(a_11, a_12, a_21, a_22)
        .try_inverse()
        .ok_or_else(|| ParamError::Invalid {
            field: "hammer.cam_lead_m_per_rad".into(),
            value: m_theta,
            fix: "the motor/hammer mass matrix is singular; check the cam lead and inertias".into(),
        })?;
    Ok([[inv_m[(0, 0)], inv_m[(0, 1)]], [inv_m[(1, 0)], inv_m[(1, 1)]]])
}

impl Model {
    /// Derives the coefficients; validates the parameters first.
    pub fn new(p: &Params) -> Result<Self, ParamError> {
        p.validate()?;
        let m_cg = p.total_mass_kg();
        let j_cg = p.body.roll_inertia_kgm2;
        let j_y = p.body.pitch_inertia_kgm2;
        let j_z = p.body.yaw_inertia_kgm2;
        let j_mot = p.motor.inertia_kgm2;
        let j_ham = p.hammer.inertia_kgm2;
        let j_anv = p.anvil.inertia_kgm2;
        let g_p = 1.0 / p.gear.reduction;
        let m_theta = p.hammer.cam_lead_m_per_rad;
        let m_ham = p.hammer.mass_kg;
        let r_ham = p.hammer.radius_m;
        let r = RestraintRates::of(p, m_cg, j_cg);
        let h = HammerRates::of(p);
        let inv_m = motor_hammer_inverse(p)?;

        let steps = p.steps();
        let mut model = Self {
            dt: p.integration.dt_s,
            steps,
            window_start: steps - p.window_steps(),
            m_cg,
            inv_m_cg: 1.0 / m_cg,
            j_roll: j_cg,
            inv_j_roll: 1.0 / j_cg,
            j_pitch: j_y,
            inv_j_pitch: 1.0 / j_y,
            j_yaw: j_z,
            inv_j_yaw: 1.0 / j_z,
            inv_j_mot: 1.0 / j_mot,
            inv_j_ham: 1.0 / j_ham,
            inv_j_anv: 1.0 / j_anv,
            g_p,
            g_p_m_theta: g_p * m_theta,
            m_theta,
            r_ham,
            y_ham_max: p.anvil.height_m,
            l_cg: p.body.cg_to_centerline_m,
            lag_h: p.body.cg_to_tip_m,
            lg_h: p.grip.horizontal_m,
            lg_v: p.grip.vertical_m,
            ls_h: p.sensor.horizontal_m,
            ls_v: p.sensor.vertical_m,
            restraint: r,
            k_ham: h.k_ham,
            b_ham: h.b_ham,
            kp_ham: h.kp_ham,
            bp_ham: h.bp_ham,
            kp_hi: h.kp_hi,
            bp_hi: h.bp_hi,
            bttau_load: j_anv / p.anvil.load_time_constant_s,
            bttau_fric: p.motor.friction_nms,
            mu: p.hammer.friction_coefficient,
            w_mot_0: p.motor.speed_rpm * 2.0 * PI / 60.0,
            kp_wshaft: p.control.speed_gain_nms,
            kp_wcg: p.control.kp_wcg,
            kp_dwcg: p.control.kp_dwcg,
            torque_limit: p.control.torque_limit_nm.unwrap_or(f64::INFINITY),
            motor_control: p.control.kp_wcg != 0.0 || p.control.kp_dwcg != 0.0 || p.control.torque_limit_nm.is_some(),
            engage_rad: p.impact.engage_deg * PI / 180.0,
            inv: inv_m,
            axial_transmission: p.mitigation.axial_transmission,
            converged: p.integration.scheme == IntegrationScheme::Converged,
            ext: None,
            arm: None,
            paths: false,
            m_ham,
            q_ham_0: h.q_ham_0,
            qp_ham_0: h.qp_ham_0,
            j_mot,
            j_ham,
            phi_ham_0: p.hammer.initial_angle_deg * PI / 180.0,
            phi_anv_0: p.anvil.initial_angle_deg * PI / 180.0,
        };
        if p.uses_extended_model() {
            model.ext = Some(Box::new(extended::Extended::new(&model, p)?));
        } else if let Some(a) = p.hand_arm() {
            let inertias = inertia::Inertias {
                consistent: false,
                j_mot,
                j_ham,
                g_p,
                m_theta,
                m_ham,
                m_cg,
                j_roll: j_cg,
                j_pitch: j_y,
                j_yaw: j_z,
                l_cg: p.body.cg_to_centerline_m,
                lg_h: p.grip.horizontal_m,
                lg_v: p.grip.vertical_m,
                transmission: p.mitigation.axial_transmission,
                carrier_mass: None,
                handle_mass: None,
                anvil_mass: None,
                skin_mass: Some(a.translational.map(|n| n.skin)),
            };
            model.arm = Some(Box::new(hand_arm::PublishedArm {
                // the push acts with a floating anvil only, which is extended
                links: hand_arm::ArmLinks::new(&a, 0.0, p.integration.dt_s)?,
                body: hand_arm::BodyBlock::new(&inertias)?,
            }));
        }
        Ok(model)
    }

    /// Hammer-to-anvil angular impulse arm, m [`r_ham`].
    pub fn hammer_radius(&self) -> f64 {
        self.r_ham
    }

    /// Total tool mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.m_cg
    }

    /// Roll, pitch and yaw inertias, kg m².
    pub fn body_inertias(&self) -> [f64; 3] {
        [self.j_roll, self.j_pitch, self.j_yaw]
    }

    /// Advances `s` by one step: the published loop body, or the extended
    /// equations when the configuration has elements beyond the article.
    #[inline(always)]
    pub fn advance(&self, s: &mut State) -> StepRecord {
        match (&self.ext, self.converged) {
            (None, false) => self.step(s),
            (None, true) => self.step_with::<true>(s),
            (Some(x), false) => self.step_extended::<false>(x, s),
            (Some(x), true) => self.step_extended::<true>(x, s),
        }
    }

    /// One pass of the published loop body: computes the step's outputs from
    /// `s` (resetting the impact springs as the code does) and advances `s`
    /// by one explicit Euler step.
    #[inline(always)]
    pub fn step(&self, s: &mut State) -> StepRecord {
        self.step_with::<false>(s)
    }
}

impl<T: Real> Model<T> {
    /// Whether the configuration has a carrier isolator.
    pub fn has_isolator(&self) -> bool {
        self.ext.as_ref().is_some_and(|x| x.carrier.is_some())
    }

    /// Whether the configuration has a floating anvil (`MechanismForm::FloatingAnvil`).
    pub fn has_floating_anvil(&self) -> bool {
        self.ext.as_ref().is_some_and(|x| x.anvil.is_some())
    }

    /// Whether the configuration has an axial absorber on the housing.
    pub fn has_axial_absorber(&self) -> bool {
        self.ext.as_ref().is_some_and(|x| x.axial_absorber.is_some())
    }

    /// Whether the configuration has an isolated handle.
    pub fn has_handle(&self) -> bool {
        self.ext.as_ref().is_some_and(|x| x.handle.is_some())
    }

    /// Whether this configuration integrates the extended equations
    /// (`model::extended`) instead of the published loop.
    pub fn is_extended(&self) -> bool {
        self.ext.is_some()
    }

    /// The code's initial conditions.
    pub fn initial_state(&self) -> State<T> {
        let z = T::zero();
        let anvil = self.ext.as_ref().and_then(|x| x.anvil);
        State {
            p_x: z,
            p_y: z,
            p_z: z,
            h_roll: z,
            h_pitch: z,
            h_yaw: z,
            h_mot: self.j_mot * self.w_mot_0,
            h_ham: self.j_ham * self.g_p * self.w_mot_0,
            h_anv: z,
            q_ham: self.q_ham_0,
            q_floor: self.qp_ham_0,
            y_ham: z,
            q_impact: [z; 2],
            phi_ham: self.phi_ham_0,
            phi_anv: self.phi_anv_0,
            q_roll_grip: z,
            q_grip: [z; 3],
            qtau_grip: [z; 3],
            q_tip: [z; 3],
            q_iso: z,
            v_carrier: z,
            handle_q: [z; 3],
            handle_v: [z; 3],
            absorber_twist: z,
            absorber_h: z,
            joint_angle: z,
            joint_h: z,
            socket_twist: z,
            anvil_z: anvil.map_or(z, |a| a.z_rest),
            anvil_v: z,
            work_q: anvil.map_or(z, |a| a.work_q_rest),
            axial_absorber_q: z,
            axial_absorber_v: z,
            arm_x: [[z; crate::arm::MAX_MASSES]; 3],
            arm_v: [[z; crate::arm::MAX_MASSES]; 3],
            path_q: [[z; paths::ROWS]; paths::NPATHS],
            onset_speed: [z; 2],
            n_rev: [T::splat(1.0); 3],
            impact_event: [T::Mask::splat(false); 2],
            i: 0,
        }
    }

    /// The state's velocities, as the published code derives them.
    #[inline(always)]
    fn velocities(&self, s: &State<T>) -> Velocities<T> {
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
    fn strike<const LOCATE: bool>(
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
    fn tooth_components(s: &State<T>, f_p: [T; 2]) -> (T, T) {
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
    fn grip_point_velocity(&self, v: &Velocities<T>) -> [T; 3] {
        [
            -self.lg_v * v.w_cg - self.lg_h * v.w_vert + v.vtran_cg,
            self.lg_h * v.w_y + v.vvert_cg,
            v.v_cg + self.lg_v * v.w_y,
        ]
    }

    /// The hand's translational restraint forces x / y / z for deflections
    /// `q` and deflection rates `dq`.
    #[inline(always)]
    fn hand_forces(&self, q: &[T; 3], dq: &[T; 3]) -> [T; 3] {
        [
            self.restraint.k_tran * q[0] + self.restraint.b_tran * dq[0],
            self.restraint.k_vert * q[1] + self.restraint.b_vert * dq[1],
            self.restraint.k_long * q[2] + self.restraint.b_long * dq[2],
        ]
    }

    /// Velocity of the tip point x / y / z (the code's `dq_tran_T`, …).
    #[inline(always)]
    fn tip_velocity(&self, v: &Velocities<T>) -> [T; 3] {
        [
            v.vtran_cg + self.lag_h * v.w_vert - self.l_cg * v.w_cg,
            v.vvert_cg - self.lag_h * v.w_y,
            v.v_cg + self.l_cg * v.w_y,
        ]
    }

    /// Torsional restraints at the grip (about z, x, y) and the tip's
    /// translational restraint with its deflection rates.
    #[inline(always)]
    fn restraints(&self, s: &State<T>, v: &Velocities<T>) -> Restraints<T> {
        let dq_tip = self.tip_velocity(v);
        Restraints {
            tau_grip: self.restraint.kttau_grip * s.q_roll_grip + self.restraint.bttau_grip * v.w_cg,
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
    fn hammer_springs<const LOCATE: bool>(&self, s: &State<T>, dq_ham: T, dq_floor: T) -> (T, T) {
        let f_ham_spring = self.k_ham * s.q_ham + self.b_ham * dq_ham;
        let floor = |q: T| self.kp_ham * q + self.bp_ham * dq_floor;
        (f_ham_spring, contact::<T, LOCATE>(s.q_floor, dq_floor, self.dt, floor))
    }

    /// The return spring's compression rate (the hammer's lift rate): the
    /// cam's lift rate relative to the carrier in the consistent form, minus
    /// the housing's axial velocity as published [`dq_ham`].
    #[inline(always)]
    fn spring_rate(&self, v: &Velocities<T>, consistent: bool) -> T {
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
    fn displacement_rates(&self, s: &State<T>, v: &Velocities<T>, consistent: bool) -> Rates<T> {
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
    fn step_with<const SEMI: bool>(&self, s: &mut State<T>) -> StepRecord<T> {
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
        let arm = self
            .arm
            .as_ref()
            .map(|a| a.links.forces(s, &s.q_grip, &[dq_tran, dq_vert, dq_long]));
        let [f_tran, f_vert, f_long] = match &arm {
            Some(f) => f.hand,
            None => self.hand_forces(&s.q_grip, &[dq_tran, dq_vert, dq_long]),
        };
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
        let dpm_cg = f_axial_housing - f_long - f_long_t;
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
            - self.l_cg * f_long_t;

        // hammer mass in derivative causality
        let rhs_11 = tau_mot - self.g_p_m_theta * f_axial - tau_fric;
        let rhs_21 = self.m_theta * f_axial - self.r_ham * f_p_sum;
        let dpj_mot = self.inv[0][0] * rhs_11 + self.inv[0][1] * rhs_21;
        let dpj_ham = self.inv[1][0] * rhs_11 + self.inv[1][1] * rhs_21;

        let dpj_anv = -self.bttau_load * w_anv + self.r_ham * f_p_sum;
        let dpcg_y = fp_hor - f_tran - f_tran_t;
        let dpcg_v = -fp_ver - f_vert - f_vert_t;
        let dpj_z = self.lag_h * fp_hor - r.tau_vert - self.lag_h * f_tran_t;
        if self.paths {
            s.path_q = paths::published_loop(&paths::PublishedForces {
                f_axial: f_axial_housing,
                f_cam: -self.m_theta * (f_ham_spring - fp_ham_spring),
                fp_hor,
                fp_ver,
                tau_mot,
                l_cg: self.l_cg,
                lag_h: self.lag_h,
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
            f_ext_axial: arm.as_ref().map_or(-f_long, |f| -f.body[2]) - f_long_t,
            f_hand_axial: -f_long,
            f_body_axial: arm.as_ref().map_or(-f_long, |f| -f.body[2]),
            f_tip_axial: -f_long_t,
            f_work_axial: zero,
            p_axial: self.axial_momentum(s),
            anvil_z: zero,
            anvil_vz: zero,
            tau_mot,
            w_ham,
            w_anv,
            joint_torque: zero,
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
    fn move_displacements(&self, s: &mut State<T>, v: &Velocities<T>, r: &Rates<T>) {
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

    /// The displacement part of an Euler step of the restraints at the grip
    /// and the tip: the grip's and the tip's deflections at `grip` and `tip`
    /// (m/s), the torsional twists with the body's rates.
    #[inline(always)]
    fn move_restraints(&self, s: &mut State<T>, v: &Velocities<T>, grip: &[T; 3], tip: &[T; 3]) {
        let dt = self.dt;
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
fn contact<T: Real, const LOCATE: bool>(q0: T, dq: T, dt: f64, law: impl Fn(T) -> T) -> T {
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
struct Velocities<T: Real> {
    v_cg: T,
    w_cg: T,
    w_y: T,
    vtran_cg: T,
    vvert_cg: T,
    w_vert: T,
    w_mot: T,
    w_ham: T,
    w_anv: T,
}

/// Rates of the published displacement states.
#[derive(Debug, Clone, Copy)]
struct Rates<T: Real> {
    /// Hammer spring compression rate (the lift rate), m/s.
    dq_ham: T,
    /// Impact spring compression rates, m/s.
    dq_p: [T; 2],
    /// Grip and tip point velocities x / y / z, m/s.
    grip: [T; 3],
    tip: [T; 3],
}

/// Restraint torques at the grip and forces at the tip.
#[derive(Debug, Clone, Copy)]
struct Restraints<T: Real> {
    tau_grip: T,
    tau_long: T,
    tau_tran: T,
    tau_vert: T,
    /// Tip forces and deflection rates x / y / z.
    f_tip: [T; 3],
    dq_tip: [T; 3],
}

/// MATLAB's `sign`: -1, 0 or 1.
#[inline(always)]
fn sign<T: Real>(x: T) -> T {
    let zero = T::zero();
    T::select(x.gt(zero), T::splat(1.0), T::select(x.lt(zero), T::splat(-1.0), zero))
}

/// What a simulation returns besides what its observer recorded.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimSummary {
    /// Euler steps taken.
    pub steps: u64,
    /// Strikes whose first contact falls in the window.
    pub blows_in_window: u64,
    /// What the blows deliver (per blow, the old proxy, the joint).
    #[serde(flatten)]
    pub tightening: Tightening,
    /// Largest floor and impact spring penetrations seen, m.
    pub max_floor_penetration_m: f64,
    pub max_impact_penetration_m: f64,
    /// Largest hammer lift, m.
    pub max_hammer_lift_m: f64,
    /// Mean motor speed in the window, RPM.
    pub mean_motor_rpm: f64,
    /// Mean net axial force of the striking mechanism on the housing over the
    /// window, N (see [`StepRecord::f_mech_axial`]).
    #[serde(default)]
    pub housing_axial_force_mean_n: f64,
    /// Carrier isolator travel: the span of its deflection over the window
    /// (largest less smallest), mm (with an isolator).
    #[serde(default)]
    pub isolator_travel_mm: Option<f64>,
    /// Isolated handle travel: largest mount deflection (length of the x/y/z vector) over the run, mm.
    #[serde(default)]
    pub handle_travel_mm: Option<f64>,
    /// Axial absorber travel: the span of its mass's displacement relative to
    /// the housing over the window (largest less smallest), mm (with an axial absorber).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axial_absorber_travel_mm: Option<f64>,
    /// Floating anvil: mean axial forces over the window along +z, N, of the
    /// work on the anvil, of the hand (restraint and feed) and of the tip
    /// restraint on the housing. In steady operation they sum to zero (the
    /// tool's axial momentum does not grow): the work carries the feed and
    /// what the restraints add.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub work_axial_force_mean_n: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hand_axial_force_mean_n: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip_axial_force_mean_n: Option<f64>,
    /// Floating anvil: its axial travel relative to the housing over the
    /// window, from the front thrust face (0) back towards the rear one
    /// (`anvil.axial_play_m`), smallest and largest, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub anvil_travel_mm: Option<[f64; 2]>,
}

impl SimSummary {
    /// The span of a floating anvil's axial travel, mm (largest less smallest position).
    pub fn anvil_span_mm(&self) -> Option<f64> {
        self.anvil_travel_mm.map(|[lo, hi]| hi - lo)
    }

    /// The largest travel of the axial elements that need stroke in the
    /// gear case (carrier mount, axial absorber, the floating anvil's span), mm.
    pub fn axial_travel_mm(&self) -> Option<f64> {
        [
            self.isolator_travel_mm,
            self.axial_absorber_travel_mm,
            self.anvil_span_mm(),
        ]
        .into_iter()
        .flatten()
        .reduce(f64::max)
    }
}

/// What a run delivers to the bolt: strike statistics, the per-blow
/// quantities over the blows whose first contact falls in the window (a blow
/// is a strike event at one tooth with contact force, the count of
/// `blows_in_window`; the two teeth lie π apart, so during a blow the other
/// tooth carries no force) and, with a joint load, the tightening itself.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Tightening {
    /// Strikes per second in the window, Hz.
    pub blow_rate_hz: f64,
    /// Mean angular impulse on the anvil per second, r_ham·∫(F_p1+F_p2)dt / T,
    /// N m: in periodic operation m_θ·mean(F_spring − F_floor), the mean motor
    /// torque times the reduction (less friction) — the mean reaction torque,
    /// what the motor draws, not what reaches a bolt; not a guard.
    #[serde(alias = "anvil_impulse")]
    pub mean_reaction_torque_nm: f64,
    /// Hammer kinetic energy relative to the anvil at impact onset (the first
    /// step of the strike event), ½·J_ham·(ω_ham − ω_anv)², J: mean and smallest.
    #[serde(default)]
    pub energy_per_blow_j: Option<f64>,
    #[serde(default)]
    pub energy_per_blow_min_j: Option<f64>,
    /// Peak impact torque r_ham·max(F_p1 + F_p2) over the blow, N m: mean and smallest.
    #[serde(default)]
    pub peak_torque_nm: Option<f64>,
    #[serde(default)]
    pub peak_torque_min_nm: Option<f64>,
    /// Angular impulse of the blow, r_ham·∫(F_p1 + F_p2) dt, N m s: mean and smallest.
    #[serde(default)]
    pub impulse_per_blow_nms: Option<f64>,
    #[serde(default)]
    pub impulse_per_blow_min_nms: Option<f64>,
    /// What a blow is: a strike event (the teeth engaged, until the hammer
    /// lifts clear) with all its contacts. Mean number of separate
    /// hammer/anvil contacts per blow in the window (1: one clean strike).
    #[serde(default)]
    pub contacts_per_blow: Option<f64>,
    /// Mean kinetic energy of the hammer relative to the anvil at the onset
    /// of a blow's later contacts (after the first), per blow, J.
    #[serde(default)]
    pub later_contact_energy_j: Option<f64>,
    /// Joint load: the torque it holds at the end of the run, N m.
    #[serde(default)]
    pub joint_torque_nm: Option<f64>,
    /// Joint load: blows and time from the start of the run until it holds its target torque (s).
    #[serde(default)]
    pub blows_to_target: Option<u64>,
    #[serde(default)]
    pub time_to_target_s: Option<f64>,
    /// Joint or brake load: the mean speed of the socket's output side over
    /// the window, min⁻¹ (the type test's brake asks for at most 10).
    #[serde(default)]
    pub output_rpm: Option<f64>,
}

/// Book-keeping of the blows of a run (per tooth: the blow in progress).
#[derive(Debug, Clone)]
struct BlowTally {
    onset_w_rel: [f64; 2],
    open: [bool; 2],
    peak: [f64; 2],
    impulse: [f64; 2],
    onset_energy: [f64; 2],
    n: u64,
    sum: [f64; 3],
    min: [f64; 3],
    /// Whether tooth k touched at the previous step of its open blow.
    touching: [bool; 2],
    contacts_in_blow: [u64; 2],
    /// Separate contacts of the blows closed so far, and the energy at the
    /// onsets of their later contacts.
    contacts: u64,
    later_energy: f64,
}

impl BlowTally {
    fn new() -> Self {
        Self {
            onset_w_rel: [0.0; 2],
            open: [false; 2],
            peak: [0.0; 2],
            impulse: [0.0; 2],
            onset_energy: [0.0; 2],
            n: 0,
            sum: [0.0; 3],
            min: [f64::INFINITY; 3],
            touching: [false; 2],
            contacts_in_blow: [0; 2],
            contacts: 0,
            later_energy: 0.0,
        }
    }

    /// Counts a contact of the open blow at tooth `k` when it starts
    /// (`touch`: the tooth carries force at this step; `w_rel`: the hammer's
    /// speed relative to the anvil, rad/s).
    fn contact(&mut self, k: usize, touch: bool, w_rel: f64, j_ham: f64) {
        if touch && !self.touching[k] {
            self.contacts += 1;
            // the blow's first contact was counted at its onset
            if self.contacts_in_blow[k] > 0 {
                self.later_energy += 0.5 * j_ham * w_rel * w_rel;
            }
            self.contacts_in_blow[k] += 1;
        }
        self.touching[k] = touch;
    }

    /// Mean contacts per blow and energy of the later contacts per blow.
    fn contacts_summary(&self) -> (Option<f64>, Option<f64>) {
        if self.n == 0 {
            (None, None)
        } else {
            let n = self.n as f64;
            (Some(self.contacts as f64 / n), Some(self.later_energy / n))
        }
    }

    /// Ends the blow in progress at tooth `k`, if any.
    fn close(&mut self, k: usize, r_ham: f64, dt: f64) {
        self.touching[k] = false;
        self.contacts_in_blow[k] = 0;
        if std::mem::take(&mut self.open[k]) {
            let vals = [self.onset_energy[k], r_ham * self.peak[k], r_ham * self.impulse[k] * dt];
            self.n += 1;
            for (j, v) in vals.into_iter().enumerate() {
                self.sum[j] += v;
                self.min[j] = self.min[j].min(v);
            }
        }
    }

    /// Mean and smallest of quantity `j` (energy, peak torque, impulse).
    fn mean_min(&self, j: usize) -> (Option<f64>, Option<f64>) {
        if self.n == 0 {
            (None, None)
        } else {
            (Some(self.sum[j] / self.n as f64), Some(self.min[j]))
        }
    }
}

/// How often the state is checked for divergence, in steps.
const DIVERGENCE_CHECK_EVERY: u64 = 1000;
/// A body velocity beyond this (m/s or rad/s) is taken as divergence.
const DIVERGENCE_LIMIT: f64 = 1.0e6;

/// Runs one configuration from the code's initial state to the end, streaming
/// every step to `obs`.
pub fn simulate<O: Observer>(model: &Model, obs: &mut O) -> Result<SimSummary, SimError> {
    simulate_one(model, &mut PerLane(std::slice::from_mut(obs)))
}

/// One run, its steps to `obs` (a loop of its own, not inlined into its
/// caller: the compiler gives the loop its registers).
#[inline(never)]
pub(crate) fn simulate_one<O: LaneObserver<f64>>(model: &Model, obs: &mut O) -> Result<SimSummary, SimError> {
    let [out] = simulate_lanes(model, obs, 1);
    out
}

/// Runs `model`'s lanes (one run per lane, see [`batch`]) from the code's
/// initial state to the end, streaming each step to `obs`; the first `n`
/// lanes are runs, the others padding (computed, not reported). A lane
/// that diverges is reported at the check that finds it, exactly as its
/// scalar run, and is no longer live from then on.
#[inline(always)]
pub(crate) fn simulate_lanes<T: Real, O: LaneObserver<T>, const L: usize>(
    model: &Model<T>,
    obs: &mut O,
    n: usize,
) -> [Result<SimSummary, SimError>; L] {
    // one monomorphised loop per form, so the published loop has no branch
    match (&model.ext, model.converged) {
        (None, false) => simulate_with(model, obs, n, Published::<false>),
        (None, true) => simulate_with(model, obs, n, Published::<true>),
        (Some(_), false) => simulate_with(model, obs, n, Extended::<false>),
        (Some(_), true) => simulate_with(model, obs, n, Extended::<true>),
    }
}

/// One step of a form's equations (a type, not a closure, so that the
/// step inlines into the lane batches' target-feature entry points).
trait Step<T: Real> {
    fn step(&self, model: &Model<T>, s: &mut State<T>) -> StepRecord<T>;
}

/// The published equations, explicit (`false`) or converged (`true`).
struct Published<const SEMI: bool>;
/// The extended equations, explicit or converged.
struct Extended<const SEMI: bool>;

impl<T: Real, const SEMI: bool> Step<T> for Published<SEMI> {
    #[inline(always)]
    fn step(&self, model: &Model<T>, s: &mut State<T>) -> StepRecord<T> {
        model.step_with::<SEMI>(s)
    }
}

impl<T: Real, const SEMI: bool> Step<T> for Extended<SEMI> {
    #[inline(always)]
    fn step(&self, model: &Model<T>, s: &mut State<T>) -> StepRecord<T> {
        let x = model.ext.as_deref().expect("the extended equations' coefficients");
        model.step_extended::<SEMI>(x, s)
    }
}

/// One lane's strike counting and per-blow book-keeping.
struct LaneTally {
    blows: u64,
    all_blows: u64,
    counted: [bool; 2],
    was_event: [bool; 2],
    tally: BlowTally,
    to_target: Option<(u64, f64)>,
    /// The lane diverged (its error); nothing more is recorded for it.
    failed: Option<SimError>,
}

impl LaneTally {
    fn new() -> Self {
        Self {
            blows: 0,
            all_blows: 0,
            counted: [false; 2],
            was_event: [false; 2],
            tally: BlowTally::new(),
            to_target: None,
            failed: None,
        }
    }

    /// Counts the strikes and blows of lane `l`'s step (`in_window`: the
    /// step lies in the metrics window; `j_ham`, `r_ham`: the lane's hammer).
    #[inline(always)]
    fn record<T: Real>(&mut self, rec: &StepRecord<T>, l: usize, in_window: bool, model: &Model<T>) {
        for k in 0..2 {
            let event = rec.impact_event[k].lane(l);
            // outside strike events (and after the step that ended one, which
            // closed its blow) a step changes nothing here
            if !event && !self.was_event[k] {
                continue;
            }
            let (j_ham, r_ham) = (model.j_ham.lane(l), model.r_ham.lane(l));
            let (f_impact, w_rel) = (rec.f_impact[k].lane(l), rec.w_ham.lane(l) - rec.w_anv.lane(l));
            let tally = &mut self.tally;
            if event && !self.was_event[k] {
                tally.onset_w_rel[k] = w_rel;
            }
            self.was_event[k] = event;
            if !event {
                self.counted[k] = false;
                tally.close(k, r_ham, model.dt);
            } else if f_impact > 0.0 && !self.counted[k] {
                self.counted[k] = true;
                self.all_blows += 1;
                if in_window {
                    self.blows += 1;
                    let w = tally.onset_w_rel[k];
                    tally.open[k] = true;
                    tally.onset_energy[k] = 0.5 * j_ham * w * w;
                    tally.peak[k] = 0.0;
                    tally.impulse[k] = 0.0;
                }
            }
            if tally.open[k] {
                tally.peak[k] = tally.peak[k].max(f_impact);
                tally.impulse[k] += f_impact;
                tally.contact(k, f_impact > 0.0, w_rel, j_ham);
            }
        }
    }
}

/// Sums and extremes over the steps, one lane each.
struct LaneSums<T: Real> {
    impulse: T,
    speed: T,
    max_floor: T,
    max_impact: T,
    max_lift: T,
    mech_force: T,
    iso_range: [T; 2],
    handle_travel: T,
    absorber_range: [T; 2],
    axial: [T; 3],
    anvil_range: [T; 2],
    output_angle_0: T,
}

#[inline(always)]
fn simulate_with<T: Real, O: LaneObserver<T>, S: Step<T>, const L: usize>(
    model: &Model<T>,
    obs: &mut O,
    n: usize,
    step: S,
) -> [Result<SimSummary, SimError>; L] {
    assert!(n <= T::LANES && L == T::LANES, "{n} runs on {} lanes", T::LANES);
    let mut s = model.initial_state();
    let mut lanes: [LaneTally; L] = std::array::from_fn(|_| LaneTally::new());
    let joint = model.ext.as_ref().and_then(|x| x.joint);
    let z = T::zero();
    let mut sums = LaneSums {
        impulse: z,
        speed: z,
        max_floor: z,
        max_impact: z,
        max_lift: z,
        mech_force: z,
        iso_range: [T::splat(f64::INFINITY), T::splat(f64::NEG_INFINITY)],
        handle_travel: z,
        absorber_range: [T::splat(f64::INFINITY), T::splat(f64::NEG_INFINITY)],
        axial: [z; 3],
        anvil_range: [T::splat(f64::INFINITY), T::splat(f64::NEG_INFINITY)],
        output_angle_0: z,
    };
    let extended = model.is_extended();
    let floating = model.has_floating_anvil();
    // the lanes still running as a mask (padding lanes too, unreported)
    // and the runs still running as bits (for the loops over lanes; none
    // left ends the loop), the lanes whose joint has not yet reached its
    // target, and the live lanes in a strike event at the last step
    let mut live = T::Mask::splat(true);
    let mut live_bits = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
    let mut short_of_target = T::Mask::splat(true);
    let mut was_event = 0u64;
    // a receiver per transfer path, when the model records them
    let mut receivers = model.paths.then(|| paths::Receivers::new(model));
    for i in 0..model.steps {
        if i == model.window_start {
            sums.output_angle_0 = s.joint_angle;
        }
        let rec = step.step(model, &mut s);
        let in_window = i >= model.window_start;
        obs.observe_lanes(i, &rec, live);
        if let Some(r) = &mut receivers {
            obs.observe_paths(i, &r.step(model, &s), live);
        }
        // outside strike events (and after the step that ended one, which
        // closed its blow) a step changes no lane's tally: only the live
        // lanes in an event now or at the last step are looked at
        let event = (rec.impact_event[0] | rec.impact_event[1]).bits() & live_bits;
        let mut todo = (event | was_event) & live_bits;
        while todo != 0 {
            let l = todo.trailing_zeros() as usize;
            todo &= todo - 1;
            lanes[l].record(&rec, l, in_window, model);
        }
        was_event = event;
        if let Some(j) = joint {
            let reached = rec.joint_torque.ge(j.target) & short_of_target & live;
            if reached.any() {
                for (l, lane) in lanes[..n].iter_mut().enumerate() {
                    if reached.lane(l) {
                        lane.to_target = Some((lane.all_blows, rec.t));
                    }
                }
                short_of_target = short_of_target & !reached;
            }
        }
        sums.max_lift = sums.max_lift.max(rec.y_ham);
        sums.max_floor = sums.max_floor.max(s.q_floor);
        sums.max_impact = sums.max_impact.max(s.q_impact[0].max(s.q_impact[1]));
        if in_window {
            sums.impulse += rec.f_impact[0] + rec.f_impact[1];
            sums.speed += rec.w_mot;
            sums.mech_force += rec.f_mech_axial;
        }
        if floating && in_window {
            sums.axial[0] += rec.f_work_axial;
            sums.axial[1] += rec.f_hand_axial;
            sums.axial[2] += rec.f_tip_axial;
            sums.anvil_range = [
                sums.anvil_range[0].min(rec.anvil_z),
                sums.anvil_range[1].max(rec.anvil_z),
            ];
        }
        if extended {
            if in_window {
                sums.iso_range = [sums.iso_range[0].min(s.q_iso), sums.iso_range[1].max(s.q_iso)];
                sums.absorber_range = [
                    sums.absorber_range[0].min(s.axial_absorber_q),
                    sums.absorber_range[1].max(s.axial_absorber_q),
                ];
            }
            let [a, b, c] = s.handle_q;
            sums.handle_travel = sums.handle_travel.max((a * a + b * b + c * c).sqrt());
        }
        if i % DIVERGENCE_CHECK_EVERY == 0 && check_lanes(&s, rec.t, &mut lanes[..n], &mut live, &mut live_bits) {
            break;
        }
    }
    check_lanes(
        &s,
        model.steps as f64 * model.dt,
        &mut lanes[..n],
        &mut live,
        &mut live_bits,
    );
    let mut lane = 0;
    lanes.map(|t| {
        let l = lane;
        lane += 1;
        match t.failed {
            Some(e) => Err(e),
            None => Ok(summary(model, l, t, &sums, &s)),
        }
    })
}

/// Checks every live lane for divergence, marks the lanes that diverged
/// (and takes them out of `live` and `live_bits`); true when no run is left.
#[inline(always)]
fn check_lanes<T: Real>(
    s: &State<T>,
    t_s: f64,
    lanes: &mut [LaneTally],
    live: &mut T::Mask,
    live_bits: &mut u64,
) -> bool {
    let ok = [s.p_z, s.h_roll, s.h_mot, s.h_ham, s.y_ham, s.p_x, s.p_y]
        .into_iter()
        .fold(T::Mask::splat(true), |m, v| m & v.within(DIVERGENCE_LIMIT));
    if (!ok).any() {
        for (l, lane) in lanes.iter_mut().enumerate() {
            if lane.failed.is_none() && !ok.lane(l) {
                lane.failed = check_finite(s, l, t_s).err();
            }
        }
        *live = *live & ok;
        *live_bits &= ok.bits();
    }
    *live_bits == 0
}

/// Lane `l`'s summary at the end of its run.
fn summary<T: Real>(model: &Model<T>, l: usize, t: LaneTally, sums: &LaneSums<T>, s: &State<T>) -> SimSummary {
    // the blows still open at the end closed
    let mut tally = t.tally;
    for k in 0..2 {
        tally.close(k, model.r_ham.lane(l), model.dt);
    }
    let joint = model.ext.as_ref().and_then(|x| x.joint);
    let joint_angle = s.joint_angle.lane(l);
    let n_win = (model.steps - model.window_start) as f64;
    let t_win = n_win * model.dt;
    let ((e, e_min), (pk, pk_min), (imp, imp_min)) = (tally.mean_min(0), tally.mean_min(1), tally.mean_min(2));
    let (contacts_per_blow, later_contact_energy_j) = tally.contacts_summary();
    let floating = model.has_floating_anvil();
    let r_ham = model.r_ham.lane(l);
    SimSummary {
        steps: model.steps,
        blows_in_window: t.blows,
        tightening: Tightening {
            blow_rate_hz: t.blows as f64 / t_win,
            mean_reaction_torque_nm: r_ham * sums.impulse.lane(l) * model.dt / t_win,
            energy_per_blow_j: e,
            energy_per_blow_min_j: e_min,
            peak_torque_nm: pk,
            peak_torque_min_nm: pk_min,
            impulse_per_blow_nms: imp,
            impulse_per_blow_min_nms: imp_min,
            contacts_per_blow,
            later_contact_energy_j,
            joint_torque_nm: joint.map(|j| j.torque(s.joint_angle).lane(l)),
            blows_to_target: t.to_target.map(|t| t.0),
            time_to_target_s: t.to_target.map(|t| t.1),
            output_rpm: joint.map(|_| (joint_angle - sums.output_angle_0.lane(l)) / t_win * 60.0 / (2.0 * PI)),
        },
        max_floor_penetration_m: sums.max_floor.lane(l),
        max_impact_penetration_m: sums.max_impact.lane(l),
        max_hammer_lift_m: sums.max_lift.lane(l),
        mean_motor_rpm: sums.speed.lane(l) / n_win * 60.0 / (2.0 * PI),
        housing_axial_force_mean_n: sums.mech_force.lane(l) / n_win,
        isolator_travel_mm: model
            .has_isolator()
            .then(|| (sums.iso_range[1].lane(l) - sums.iso_range[0].lane(l)) * 1e3),
        handle_travel_mm: model.has_handle().then_some(sums.handle_travel.lane(l) * 1e3),
        axial_absorber_travel_mm: model
            .has_axial_absorber()
            .then(|| (sums.absorber_range[1].lane(l) - sums.absorber_range[0].lane(l)) * 1e3),
        work_axial_force_mean_n: floating.then(|| sums.axial[0].lane(l) / n_win),
        hand_axial_force_mean_n: floating.then(|| sums.axial[1].lane(l) / n_win),
        tip_axial_force_mean_n: floating.then(|| sums.axial[2].lane(l) / n_win),
        anvil_travel_mm: floating.then(|| sums.anvil_range.map(|z| z.lane(l) * 1e3)),
    }
}

/// Lane `l`'s divergence check: the first of its momenta (and the hammer's
/// lift) that is not finite or beyond [`DIVERGENCE_LIMIT`].
fn check_finite<T: Real>(s: &State<T>, l: usize, t_s: f64) -> Result<(), SimError> {
    let checks: [(&'static str, T); 7] = [
        ("longitudinal momentum", s.p_z),
        ("roll momentum", s.h_roll),
        ("motor momentum", s.h_mot),
        ("hammer momentum", s.h_ham),
        ("hammer lift", s.y_ham),
        ("transverse momentum", s.p_x),
        ("vertical momentum", s.p_y),
    ];
    for (what, value) in checks {
        let value = value.lane(l);
        if !value.is_finite() || value.abs() > DIVERGENCE_LIMIT {
            return Err(SimError::Diverged { t_s, what, value });
        }
    }
    Ok(())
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
