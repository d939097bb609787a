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
//!
//! This file holds the equations' coefficients (derived once from the model
//! and the parameters, gathered into lanes for a batch) and their
//! [`ExtendedStructure`]; [`step`] holds the step.

use super::hand_arm::ArmLinks;
use super::inertia::{Inertias, MassMatrix, CARRIER, HAM, HANDLE, MOT, N, ROLL, Z};
use super::transfer;
use super::{Model, Real};
use crate::arm::HandArm;
use crate::error::ParamError;
use crate::params::{ContactLaw, MechanismForm, Params};
use std::f64::consts::PI;

mod step;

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
    /// The mass matrix's diagonal at the carrier's deflection (carrier and
    /// hammer), kg: the carrier isolator's body as a mount ([`super::mounts`]).
    carrier_inertia: T,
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
    /// The mass matrix's diagonal at the isolated handle's x, y, z (handle
    /// and skin), kg: the handle's body as a mount ([`super::mounts`]).
    handle_inertia: [T; 3],
    /// The receiver of the path contributions (`super::transfer`): the inverse
    /// of the mass matrix's block of the housing and the handle
    /// ([`super::transfer::RECEIVER`] rows and columns), and the block coupling
    /// those rows to the mechanism's motor, hammer and carrier.
    receiver_inv: [[T; transfer::ROWS]; transfer::ROWS],
    receiver_mech: [[T; 3]; transfer::ROWS],
}

/// A mass on an axial spring-damper on the housing's spindle axis.
#[derive(Debug, Clone, Copy)]
pub(super) struct AxialAbsorber<T: Real = f64> {
    mount: SpringDamper<T>,
    mass: T,
    inv_mass: T,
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
        // the weight towards the work (the spindle down: +), N
        let weight = -p.total_mass_kg() * p.posture.gravity()[2];
        // at rest the floor presses the anvil forward with the preload and
        // the work pushes it back with the feed and the weight: the front
        // face carries the difference, or the rear face what they exceed it by
        let on_work = feed + weight;
        let carried = p.hammer.spring_preload_n - if work.is_some() { on_work } else { 0.0 };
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
            work_q_rest: work.map_or(0.0, |w| on_work.max(0.0) / w.k),
            cam_clearance: p.hammer.cam_clearance_m,
        }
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
fn receiver_inverse(m: &MassMatrix) -> Result<[[f64; transfer::ROWS]; transfer::ROWS], ParamError> {
    let r = transfer::RECEIVER;
    let block = nalgebra::SMatrix::<f64, { transfer::ROWS }, { transfer::ROWS }>::from_fn(|i, j| m[(r[i], r[j])]);
    let inv = block.try_inverse().ok_or_else(|| ParamError::Invalid {
        field: "mitigation.handle_mass_kg".into(),
        value: 0.0,
        fix: "the housing's block of the mass matrix is singular; check the handle and the tool's masses".into(),
    })?;
    Ok(std::array::from_fn(|i| std::array::from_fn(|j| inv[(i, j)])))
}

fn to_rows(m: &MassMatrix) -> [[f64; N]; N] {
    let mut out = [[0.0; N]; N];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = m[(i, j)];
        }
    }
    out
}

impl Extended {
    pub(super) fn new(model: &Model, p: &Params) -> Result<Self, ParamError> {
        let mi = &p.mitigation;
        // the floating anvil is the consistent mechanism with the anvil's axial motion of its own
        let consistent = p.mechanism.form != MechanismForm::Published;
        let floating = p.mechanism.form == MechanismForm::FloatingAnvil;
        let hand_arm = p.hand_arm();
        // a person's push preloads the arm in every form (the tip carries it
        // where there is no floating anvil on a work)
        let push = p.grip.feed_force_n;
        let arm = hand_arm
            .as_ref()
            .map(|a| ArmLinks::new(a, push, model.dt))
            .transpose()?;
        let inertias = extended_inertias(model, p, consistent, floating, hand_arm.as_ref());
        let m = inertias.matrix();
        let (m_inv, m_eff_inv) = mass_inverses(m, model.kp_dwcg, mi.handle_mass_kg)?;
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
            carrier_inertia: m[(CARRIER, CARRIER)],
            carrier_preload: if floating && inertias.carrier_mass.is_some() && p.work.stiffness_n_per_m > 0.0 {
                // the mean load it carries in operation: the push and the
                // weight towards the work, which the work returns through anvil
                // and carrier (the spring's mean force the cam carries as torque)
                p.grip.feed_force_n - p.total_mass_kg() * p.posture.gravity()[2]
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
            handle_inertia: HANDLE.map(|i| m[(i, i)]),
            receiver_inv: receiver_inverse(&m)?,
            receiver_mech: std::array::from_fn(|i| [MOT, HAM, CARRIER].map(|j| m[(transfer::RECEIVER[i], j)])),
            absorber: (mi.absorber_inertia_kgm2 > 0.0).then(|| {
                let j = mi.absorber_inertia_kgm2;
                (SpringDamper::tuned(j, mi.absorber_hz, mi.absorber_zeta), 1.0 / j)
            }),
        })
    }
}

/// The tool's inertias in the extended equations: the model's bodies, with
/// the carrier, the isolated handle and the floating anvil where the
/// configuration has them, and the skin of a person's hand.
fn extended_inertias(
    model: &Model,
    p: &Params,
    consistent: bool,
    floating: bool,
    hand_arm: Option<&HandArm>,
) -> Inertias {
    let mi = &p.mitigation;
    Inertias {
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
    }
}

/// The inverses of the mass matrix `m` and of `m` with the roll-acceleration
/// feedback `kp_dwcg` folded in ((J + Kp_dwcg) on the roll diagonal,
/// −Kp_dwcg coupling the motor), or the error of the one that is singular.
fn mass_inverses(m: MassMatrix, kp_dwcg: f64, handle_mass_kg: f64) -> Result<(MassMatrix, MassMatrix), ParamError> {
    let singular = |field: &str, value: f64, why: &str| ParamError::Invalid {
        field: field.into(),
        value,
        fix: why.into(),
    };
    let m_inv = m.lu().try_inverse().ok_or_else(|| {
        singular(
            "mitigation.handle_mass_kg",
            handle_mass_kg,
            "the mass matrix is singular; check the handle and carrier masses",
        )
    })?;
    let mut m_eff = m;
    m_eff[(MOT, ROLL)] -= kp_dwcg;
    m_eff[(ROLL, ROLL)] += kp_dwcg;
    let m_eff_inv = m_eff.lu().try_inverse().ok_or_else(|| {
        singular(
            "control.kp_dwcg",
            kp_dwcg,
            "the roll-acceleration feedback makes the mass matrix singular; lower |Kp_dwcg|",
        )
    })?;
    Ok((m_inv, m_eff_inv))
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
            carrier_inertia: g(&|e| e.carrier_inertia),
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
            handle_inertia: std::array::from_fn(|k| g(&|e| e.handle_inertia[k])),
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
    use crate::arm::impedance_bands_hz;
    use crate::model::State;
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
