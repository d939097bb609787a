//! The model's state and its step record: [`State`] holds the states of
//! Figure 8, the code's book-keeping for the strike logic and the extended
//! equations' states (zero where an element is absent), [`StepRecord`] what
//! one step computes before its Euler update, and
//! [`Model::initial_state`](super::Model::initial_state) the code's initial
//! conditions. Names of the published code are given in brackets.

use super::{transfer, Model};
use crate::lanes::{Mask, Real};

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
    /// A person's postural hold: the time integrals of the roll (rad s) and
    /// of the grip's vertical displacement (m s) its re-levelling acts on
    /// ([`crate::arm::Hold`]; they stay 0 with spring hands).
    pub hold_int: [T; 2],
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
    /// zeros otherwise). See [`transfer`].
    pub path_q: [[T; transfer::ROWS]; transfer::NPATHS],
    /// Each mount's signals at the step, when the model records its paths
    /// ([`super::mounts`]: mount force, drive, blocked force, deflection; 0
    /// for an element the configuration has not).
    pub mount_rec: [[T; super::mounts::SIGNALS]; super::mounts::MOUNTS],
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
    /// on the housing, (floating anvil) the work on the anvil and the weight;
    /// the sum of `f_body_axial`, `f_tip_axial`, `f_work_axial` and
    /// `f_gravity_axial` (with a person's arm, on tool and arm together: the
    /// body holds the arm).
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
    /// The tool's weight along +z, N (`posture.*`; 0 weightless).
    pub f_gravity_axial: T,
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
    /// The housing's pose at the step's start ([`Model::pose`]): roll (about
    /// z), pitch (about x) and yaw (about y) from rest, rad, and the sensor's
    /// displacement from rest x / y / z, m (y in the sign of `accel[1]`).
    pub pose: [T; 6],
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
            f_gravity_axial: self.f_gravity_axial.lane(l),
            p_axial: self.p_axial.lane(l),
            anvil_z: self.anvil_z.lane(l),
            anvil_vz: self.anvil_vz.lane(l),
            tau_mot: self.tau_mot.lane(l),
            w_ham: self.w_ham.lane(l),
            w_anv: self.w_anv.lane(l),
            joint_torque: self.joint_torque.lane(l),
            pose: self.pose.map(|v| v.lane(l)),
        }
    }
}

impl<T: Real> Model<T> {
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
            q_grip: [z, z, self.q_grip_z_0],
            hold_int: [z; 2],
            qtau_grip: [z; 3],
            q_tip: [z, z, self.q_tip_z_0],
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
            path_q: [[z; transfer::ROWS]; transfer::NPATHS],
            mount_rec: [[z; super::mounts::SIGNALS]; super::mounts::MOUNTS],
            onset_speed: [z; 2],
            n_rev: [T::splat(1.0); 3],
            impact_event: [T::Mask::splat(false); 2],
            i: 0,
        }
    }
}
