//! The low-order bond-graph impact-wrench model of the article, Appendix A,
//! translated step for step, and its explicit Euler integrator. This file
//! holds [`Model`], the coefficients derived once from [`Params`] (the
//! restraints' and the hammer's rates, the motor/hammer mass matrix), and
//! what a model says of its configuration; its parts hold the rest:
//! `state` the [`State`] (the states of Figure 8 plus the code's
//! book-keeping) and the [`StepRecord`], `published` the published loop body
//! ([`Model::step`]), `extended` the extended equations, `observer` the
//! observers' contracts, `summary` a run's [`SimSummary`], `run` the loop
//! ([`simulate`]) that streams each step's record to an [`Observer`] and
//! keeps nothing else, `batch` the runs in SIMD lanes and [`transfer`] the
//! transfer paths. The loop allocates nothing. Axes: x = transverse, y =
//! vertical, z = longitudinal (the tool axis). Names of the published code
//! are given in brackets.

use crate::arm::HandArm;
use crate::error::ParamError;
use crate::params::{IntegrationScheme, Params};
use nalgebra::Matrix2;
use std::f64::consts::PI;

pub mod batch;
mod extended;
mod hand_arm;
pub mod inertia;
pub mod mounts;
mod observer;
mod published;
mod run;
mod state;
mod summary;
pub mod transfer;

pub use crate::lanes::{LaneMask, Lanes, Mask, Real};
pub use batch::{lane_width, simulate_batch, Structure};
pub use extended::ExtendedStructure;
pub use observer::{LaneObserver, MountSignals, Observer, Observers, PerLane};
pub use run::simulate;
pub(crate) use run::{simulate_lanes, simulate_one};
pub use state::{State, StepRecord};
pub use summary::{SimSummary, Tightening};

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
    /// The tool's weight x / y / z, N, in the states' signs (y as the
    /// code's `pcg_v`, opposite to the sensor's): `posture.*`, at the CG.
    weight: [T; 3],
    /// The moment with which a person's wrist keeps the tool in line with
    /// the bolt, N m: (l_cg − l_g,v)·push in the forms without a floating
    /// anvil (which holds its own) plus l_cg times the weight towards the
    /// work (0 with spring hands, whose torsional springs hold the pitch).
    wrist_moment: T,
    /// The tip's initial axial deflection, m: the static share of the push
    /// and the weight it carries (0 without either).
    q_tip_z_0: T,
    /// The grip's initial axial deflection, m (spring hands under weight).
    q_grip_z_0: T,
    m_ham: T,
    q_ham_0: T,
    qp_ham_0: T,
    j_mot: T,
    j_ham: T,
    phi_ham_0: T,
    phi_anv_0: T,
}

#[cfg(test)]
impl Model {
    /// Makes the grip `factor` times stiffer behind validation's back (a
    /// test's way to a run that diverges).
    pub(crate) fn stiffen_grip_for_tests(&mut self, factor: f64) {
        self.restraint.k_long *= factor;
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
    /// A person's re-levelling gains on the roll, N m/(rad s), and on the
    /// grip's vertical displacement, N/(m s) ([`crate::arm::Hold`]; 0 with spring hands).
    ki_roll: T,
    ki_y: T,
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
        // a person: the hand-arm's own torsional restraints, and the postural
        // hold about the spindle in place of the extra roll spring
        let (kttau, bttau, kttau_grip, bttau_grip, ki_roll, ki_y) = match p.hand_arm() {
            None => ([kttau_xyz; 3], [bttau_xyz; 3], kttau_grip, bttau_grip, 0.0, 0.0),
            Some(a) => (
                a.torsional.map(|t| t.k),
                a.torsional.map(|t| t.c),
                a.hold.k_roll,
                a.hold.c_roll,
                a.hold.ki_roll,
                a.hold.ki_y,
            ),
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
            ki_roll,
            ki_y,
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
        let g = p.posture.gravity();
        // (+ 0.0: weightless is +0, not the −0 of 0·(−1))
        let weight = [m_cg * g[0] + 0.0, -m_cg * g[1] + 0.0, m_cg * g[2] + 0.0];
        let person = p.operator.is_person();
        let floating = p.mechanism.form == crate::params::MechanismForm::FloatingAnvil;
        let push = if person { p.grip.feed_force_n } else { 0.0 };
        // a person's wrist keeps the tool in line with the bolt: it holds the
        // pitch couple of the push at the grip against its reaction on the
        // spindle's axis (a floating anvil holds that one itself) and of the
        // weight at the CG against its reaction there
        let l_cg = p.body.cg_to_centerline_m;
        let wrist_moment = if person {
            let push_couple = if floating {
                0.0
            } else {
                (l_cg - p.grip.vertical_m) * push
            };
            push_couple - l_cg * weight[2]
        } else {
            0.0
        };
        // the static axial deflections where the tip is the axial support (no
        // work contact): a person's chain carries the push at rest and the
        // tip the push less the weight; a spring hand and the tip share the
        // weight by their stiffness
        let tip_supports = !(floating && p.work.stiffness_n_per_m > 0.0);
        let (q_tip_z_0, q_grip_z_0) = match (tip_supports, person) {
            (false, _) => (0.0, 0.0),
            (true, true) if r.k_tip > 0.0 => ((weight[2] - push) / r.k_tip, 0.0),
            (true, false) if r.k_tip + r.k_long > 0.0 => {
                let d = weight[2] / (r.k_tip + r.k_long);
                (d, d)
            }
            _ => (0.0, 0.0),
        };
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
            weight,
            wrist_moment,
            q_tip_z_0,
            q_grip_z_0,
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
            model.arm = Some(Box::new(model.published_arm(
                &a,
                p.grip.feed_force_n,
                p.integration.dt_s,
            )?));
        }
        Ok(model)
    }

    /// A person holding the tool in the published loop (the extended
    /// equations hold theirs in `ext`): the arm's links and the rigid body's
    /// block with the skin riding on the grip point.
    fn published_arm(&self, a: &HandArm, push: f64, dt: f64) -> Result<hand_arm::PublishedArm, ParamError> {
        let inertias = inertia::Inertias {
            consistent: false,
            j_mot: self.j_mot,
            j_ham: self.j_ham,
            g_p: self.g_p,
            m_theta: self.m_theta,
            m_ham: self.m_ham,
            m_cg: self.m_cg,
            j_roll: self.j_roll,
            j_pitch: self.j_pitch,
            j_yaw: self.j_yaw,
            l_cg: self.l_cg,
            lg_h: self.lg_h,
            lg_v: self.lg_v,
            transmission: self.axial_transmission,
            carrier_mass: None,
            handle_mass: None,
            anvil_mass: None,
            skin_mass: Some(a.translational.map(|n| n.skin)),
        };
        Ok(hand_arm::PublishedArm {
            // the person's push, carried by the tip (the wrist holds its moment)
            links: hand_arm::ArmLinks::new(a, push, dt)?,
            body: hand_arm::BodyBlock::new(&inertias)?,
        })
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
}
