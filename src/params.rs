//! The model's physical parameters: one typed structure, grouped the way an
//! engineer thinks about the tool, every field in SI units with its unit in
//! its name and its default taken from the article's Appendix A code.
//!
//! Parameters are addressed by dotted paths (`grip.z_hz`, `motor.speed_rpm`)
//! in `--set`, in study files (`Set`, `Scale`) and in error messages; the
//! paths are exactly the serde field names below, so the list of valid paths
//! is derived from the structure itself ([`Params::paths`]).
//!
//! Names of the published code are given in brackets, e.g. [`J_mot`].

use crate::error::ParamError;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// Motor and its speed controller's set point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Motor {
    /// Rotor inertia, kg m² [`J_mot`]. Default 15e-6.
    pub inertia_kgm2: f64,
    /// Speed set point, RPM [`w_mot_0` = RPM·2π/60]. Default 18 000 (13 500 in the test).
    pub speed_rpm: f64,
    /// Viscous motor friction, N m s/rad [`bttau_fric`]. Default 0 (as published).
    pub friction_nms: f64,
}

/// Planetary gear between motor and shaft.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Gear {
    /// Reduction, motor turns per shaft turn [`g_p` = 1/reduction]. Default 10.29.
    pub reduction: f64,
}

/// Hammer, its ball-cam, return spring and "floor" contact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Hammer {
    /// Hammer mass, kg [`m_ham`]. Default 0.18.
    pub mass_kg: f64,
    /// Hammer inertia about the tool axis, kg m² [`J_ham`]. Default 70e-6.
    pub inertia_kgm2: f64,
    /// Radius of the striking tine, m [`r_ham`]. Default 0.027.
    pub radius_m: f64,
    /// Ball-cam lead: hammer rise per radian of shaft-hammer twist, m/rad [`m_theta`]. Default 0.0133/2.359.
    pub cam_lead_m_per_rad: f64,
    /// Return spring stiffness, N/m [`k_ham_spring`]. Default 70 000.
    pub spring_stiffness_n_per_m: f64,
    /// Return spring damping ratio, - [`zeta`]. Default 4.
    pub spring_damping_ratio: f64,
    /// Return spring preload, N [`ham_spring_preload`]. Default 200.
    pub spring_preload_n: f64,
    /// Floor penetration under the preload, m (sets the floor stiffness preload/penetration). Default 1e-6.
    pub floor_penetration_m: f64,
    /// Floor contact damping ratio, - [`bp_ham_spring` = 2·ratio·√(k m)]. Default 0.5.
    pub floor_damping_ratio: f64,
    /// Hammer/anvil friction coefficient, - [`mu`]. Default 0 (as published).
    pub friction_coefficient: f64,
    /// How far the hammer can run down its cam past its rest position before
    /// the balls reach the bottom of their grooves (the cam's stop, a contact
    /// of the floor's law between hammer and carrier), m. Acts in
    /// `FloatingAnvil` only, where the floor is on the anvil and the hammer
    /// would otherwise follow an anvil or a carrier that gives way without
    /// end (in the other forms the floor on the carrier stops it). Default
    /// 0.2e-3: an assumption (no published value), the anvil's axial play;
    /// the floating anvil's baseline never reaches it (its hammer runs at
    /// most 0.04 mm past rest), an isolated carrier does.
    pub cam_clearance_m: f64,
    /// Initial hammer angle, degrees [`phi_ham(1)`]. Default 1.
    pub initial_angle_deg: f64,
}

/// Anvil (output) and the load on it.
///
/// Its rotation carries the load (`inertia_kgm2`: 1e20 holds it in rotation,
/// as the code's comment for the test condition); its axial motion is a
/// degree of freedom of its own in [`MechanismForm::FloatingAnvil`] only
/// (`mass_kg`, `axial_play_m`, `thrust_*`), where it sits between the
/// hammer's floor blow, the housing's two thrust faces and the work.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Anvil {
    /// Anvil inertia including the load, kg m² [`J_anv`]. Default 1.5·10.5e-6; 1e20 holds the anvil.
    pub inertia_kgm2: f64,
    /// Load decay time constant, s [`bttau_load` = J_anv/τ]. Default 0.005.
    pub load_time_constant_s: f64,
    /// Anvil tooth height the hammer must clear, m [`y_ham_max`]. Default 0.004.
    pub height_m: f64,
    /// Initial anvil angle, degrees [`phi_anv(1)`]. Default 20.
    pub initial_angle_deg: f64,
    /// Anvil mass (its axial motion), kg [`m_anv`]. Default 0.05 (the code's
    /// `m_anv=50/1000`, Table 1). Used by `FloatingAnvil` only; taken out of the
    /// tool's mass, not added to it.
    pub mass_kg: f64,
    /// Axial play of the anvil between the housing's front thrust face (the
    /// nose bushing, which stops it going forward) and its rear face (the
    /// spindle's nose, which stops it going back), m. Default 0.2e-3: an
    /// engineering estimate of the end play of a ½" anvil in its bushing (no
    /// published value was found); 0 holds it between the faces.
    pub axial_play_m: f64,
    /// Stiffness of each thrust face (compressive only), N/m. Default 2e8: the
    /// article's rule for its stiff contacts (§3: stiff enough that the
    /// penetration stays a fraction of a millimetre), the stiffness of its
    /// hammer floor (preload/penetration = 200 N / 1 µm).
    pub thrust_stiffness_n_per_m: f64,
    /// Thrust face damping ratio on the anvil's mass, - (b = 2ζ√(k·m_anv)).
    /// Default 0.5, the article's floor contact ratio [`bp_ham_spring`].
    pub thrust_damping_ratio: f64,
}

/// Rigid tool body (housing + battery).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Body {
    /// Tool mass without battery, kg [`m_tot`]. Default 2.0.
    pub tool_mass_kg: f64,
    /// Battery mass, kg [`m_bat`]. Default 1.5.
    pub battery_mass_kg: f64,
    /// Distance from CG to the tool centre line, m [`l_cg`]. Default 0.0743.
    pub cg_to_centerline_m: f64,
    /// Longitudinal distance from CG to the anvil/tip, m [`lag_h`]. Default 0.101.
    pub cg_to_tip_m: f64,
    /// Roll inertia (about z, longitudinal), kg m² [`J_cg`]. Default 0.026.
    pub roll_inertia_kgm2: f64,
    /// Pitch inertia (about x, transverse), kg m² [`J_y`]. Default 0.032.
    pub pitch_inertia_kgm2: f64,
    /// Yaw inertia (about y, vertical), kg m² [`J_z`]. Default 0.076.
    pub yaw_inertia_kgm2: f64,
}

/// Hand restraint at the grip: translational and torsional spring-dampers
/// defined by frequencies on the whole tool mass/roll inertia (eq. 1-4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Grip {
    /// Transverse (x) restraint frequency, Hz [`w_xyz_tran`]. Default 70.
    pub x_hz: f64,
    /// Vertical (y) restraint frequency, Hz [`w_xyz_vert`]. Default 55.
    pub y_hz: f64,
    /// Longitudinal (z) restraint frequency, Hz [`w_xyz_long`]. Default 120.
    pub z_hz: f64,
    /// Translational damping ratio, - (the code's 0.7). Default 0.7.
    pub damping_ratio: f64,
    /// Torsional restraint frequency, Hz [`kttau_xyz` = J_cg·ω²]; `None` follows `z_hz` as published. Default None.
    pub torsional_hz: Option<f64>,
    /// Torsional damping ratio, - [`bttau_xyz`, the code's 0.01]. Default 0.01.
    pub torsional_damping_ratio: f64,
    /// Extra roll restraint frequency, Hz [`wttau_grip`]. Default 60.
    pub roll_hz: f64,
    /// Extra roll restraint damping ratio, - [`bttau_grip`, the code's 0.5]. Default 0.5.
    pub roll_damping_ratio: f64,
    /// Longitudinal distance from CG to the grip point, m [`lg_h`]. Default 0.054.
    pub horizontal_m: f64,
    /// Vertical distance from CG to the grip point, m [`lg_v`]. Default 0.
    pub vertical_m: f64,
    /// The operator's feed force: a constant axial push of the hand on the
    /// grip towards the work (−z), N, on top of the restraint's spring-damper.
    /// Default 50: the push force of the standardised hand-tool coupling of
    /// ISO 10819:2013 (glove transmissibility: push 50 ± 8 N at a grip of
    /// 30 ± 5 N), the reference for a hand pressing a vibrating handle (the
    /// feed force of the impact-wrench type test, ISO 28927-2:2009, could not
    /// be consulted). It pushes along the spindle axis: the force at the
    /// grip with the moment by which the wrist keeps the tool in line with
    /// the bolt. Acts in `FloatingAnvil` only: the published and
    /// consistent forms have no axial path to the work, where a constant push
    /// would only shift the tool on its linear restraints. With a person
    /// (`operator.hand_arm = Kit`) it is the person's push force: it sets
    /// the hand-arm's impedance in every form (30–65 N, the range the KIT
    /// chains were fitted over) and, with a floating anvil, preloads the
    /// arm's axial chain, so that the mean hand force is the push.
    pub feed_force_n: f64,
}

/// The hand-arm model of the operator who holds the grip.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum HandArmModel {
    /// The article's massless spring-dampers to ground at the grip
    /// (eq. 1–4: translational and torsional, set by `grip.*` as natural
    /// frequencies of the whole tool): its Table 3 operators. Published.
    #[default]
    Springs,
    /// A person: the KIT IPEK hand-arm chains with mass of [`crate::arm`]
    /// (translational per direction, torsional as spring-dampers), set by
    /// `operator.grip_force_n`, the push `grip.feed_force_n` and
    /// `operator.subject_factor`. The grip frequencies, damping ratio and
    /// torsional restraints of `grip.*` are not used.
    Kit,
}

/// The operator: the article's spring hands, or a person given by grip and
/// push force (`grip.feed_force_n`) and a subject factor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Operator {
    /// `Springs` (default, as published) or `Kit` (a person).
    pub hand_arm: HandArmModel,
    /// The person's grip force on the handle, N, within the range every KIT
    /// chain was fitted over ([`crate::arm::GRIP_FORCE_N`], 70–95).
    /// Default 80 ([`crate::arm::DEFAULT_GRIP_FORCE_N`]). `Kit` only.
    pub grip_force_n: f64,
    /// The person's impedance relative to the KIT population's at the same
    /// forces (every mass, stiffness and damping of the hand-arm times it),
    /// -, within [`crate::arm::SUBJECT_FACTOR`] (0.55–1.82, ±2σ of a
    /// log-normal spread with σ = 0.3). Default 1. `Kit` only.
    pub subject_factor: f64,
}

impl Default for Operator {
    fn default() -> Self {
        Self {
            hand_arm: HandArmModel::Springs,
            grip_force_n: crate::arm::DEFAULT_GRIP_FORCE_N,
            subject_factor: 1.0,
        }
    }
}

impl Operator {
    /// Whether the operator is a person (a hand-arm model with mass).
    pub fn is_person(&self) -> bool {
        self.hand_arm == HandArmModel::Kit
    }
}

/// Translational restraint at the tool tip (the bolt head).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Tip {
    /// Restraint frequency, Hz [`w_xyz_T`]; 0 = free. Default 0.
    pub hz: f64,
    /// Damping ratio, - (the code's 0.005). Default 0.005.
    pub damping_ratio: f64,
}

/// The work under the socket, axially: in the test of §5 the socket on the
/// anvil bears on a bolt bottomed in a 20 mm steel plate. A compressive-only
/// stiff contact between the anvil's front end (through the socket) and the
/// fixed work; it replaces the tip restraint's z part (the tip restrains x
/// and y only then: a socket pushes on a bolt but cannot pull it). Acts in
/// `FloatingAnvil` only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Work {
    /// Axial contact stiffness of socket, bolt and plate, N/m; 0 = no work
    /// (the tool in the air: the tip's z restraint acts as published). Default
    /// 2e8, the article's rule for its stiff contacts (§3), as its floor;
    /// below the socket's own axial stiffness (≈ 2.5e9 N/m for a 40 mm long
    /// steel wall of 480 mm²), so the contact, not the steel, is the limit.
    pub stiffness_n_per_m: f64,
    /// Damping ratio on the anvil's mass, - (b = 2ζ√(k·m_anv)). Default 0.5, as the article's floor.
    pub damping_ratio: f64,
}

/// Accelerometer position relative to the CG.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sensor {
    /// Longitudinal distance from the CG, m [`ls_h`]. Default 0.054.
    pub horizontal_m: f64,
    /// Vertical distance from the CG, m [`ls_v`]. Default 0.0193.
    pub vertical_m: f64,
}

/// Hammer/anvil impact spring.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Impact {
    /// Frequency that sets the impact stiffness J_ham·ω²/r², Hz [`w_ham_imp`]. Default 1200.
    pub frequency_hz: f64,
    /// Impact damping ratio, - [`bp_hi`, the code's 0.03]. Default 0.03.
    pub damping_ratio: f64,
    /// Angular separation at which a strike starts, degrees (code 2°, text 1°). Default 2.
    pub engage_deg: f64,
    /// Contact law of the hammer/anvil impact spring. Default `Published`.
    pub law: ContactLaw,
}

/// The hammer/anvil contact law. All three share the stiffness
/// J_ham·ω²/r² of `impact.frequency_hz`; they differ in the damping part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum ContactLaw {
    /// As published: F = k·δ + b·δ̇ while δ > 0, b = 2·ζ·ω·J_ham/r². The
    /// damping part can pull (F < 0 while the teeth separate) and the force
    /// steps by b·δ̇ at first touch.
    #[default]
    Published,
    /// The published spring-damper, clamped at zero: F = max(0, k·δ + b·δ̇).
    /// Compressive only; still steps at first touch.
    ClampedLinear,
    /// Hunt–Crossley: F = max(0, k·δ·(1 + (3/2)·(1 − e)·δ̇/v₀)), v₀ the
    /// approach speed at first touch, e = exp(−π·ζ/√(1 − ζ²)) the restitution
    /// the published linear law has at the same `impact.damping_ratio` ζ
    /// (e = 0.91 at ζ = 0.03). Continuous at touch, compressive only.
    HuntCrossley,
}

/// Which form of the striking mechanism's axial force path the model uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum MechanismForm {
    /// As published: the hammer's axial inertia sits in the 2×2 motor/hammer
    /// matrix of the code, the hammer spring and floor push the housing, the
    /// cam's axial reaction on the spindle does not (so the 200 N preload
    /// loads the hand), and the spring's compression rate is the cam lift
    /// rate minus the housing's velocity.
    #[default]
    Published,
    /// Momentum-consistent: the mechanism is carried by the housing; the
    /// kinetic energy of the hammer's axial motion (relative to its carrier,
    /// which is the housing or an isolated carrier) couples motor, hammer,
    /// carrier and housing (z, pitch) in one symmetric mass matrix, so the
    /// net axial force of the mechanism on the housing is minus the rate of
    /// change of the mechanism's own axial momentum, and the preload is
    /// self-equilibrated. See `model::inertia`.
    Consistent,
    /// Momentum-consistent with the anvil as an axial body of its own (mass
    /// `anvil.mass_kg`): the hammer's floor blow lands on the anvil (the
    /// code's "impact with anvil floor"), and the anvil bears on whichever of
    /// its compressive-only contacts is closed — the housing's front thrust
    /// face, its rear thrust face (`anvil.axial_play_m` behind it), the work
    /// (`work.*`, through the socket) — while the operator's feed force
    /// (`grip.feed_force_n`) closes the path through the grip. One form
    /// rather than one per bearing, because the bearing changes within a
    /// blow cycle: at rest the preload holds the anvil on the front face,
    /// during the lift the feed brings the rear face onto it, and the floor
    /// blow drives it into the work (onto the front face only once the play
    /// is taken up). The hand and the work are the only external axial
    /// forces. Without a work it is the consistent form with the anvil
    /// riding in its play; see `model::extended`.
    FloatingAnvil,
}

/// The striking mechanism's form.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Mechanism {
    /// `Published` (default), `Consistent` or `FloatingAnvil`.
    pub form: MechanismForm,
}

/// Motor torque control.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Control {
    /// Speed loop gain, N m s/rad [`Kp_wshaft`]. Default 2.
    pub speed_gain_nms: f64,
    /// Additive housing roll-rate feedback, N m s/rad [`Kp_wcg`]: τ_mot += Kp_wcg·ω_roll;
    /// the motor's reaction −τ_mot acts on the housing, so a positive gain opposes housing roll. Default 0.
    pub kp_wcg: f64,
    /// Additive housing roll-acceleration feedback, N m s²/rad [`Kp_dwcg`]. Default 0.
    /// Solved within the step: (J_cg + Kp_dwcg)·α = (other roll torques), so a
    /// positive gain opposes housing roll like added inertia; J_cg + Kp_dwcg
    /// must stay positive. (The published code's hint used the previous
    /// step's acceleration, an algebraic loop that diverges for |Kp_dwcg| > J_cg.)
    pub kp_dwcg: f64,
    /// Motor torque limit, N m (|τ_mot| ≤ limit); `None` = unlimited, as published. Default None.
    pub torque_limit_nm: Option<f64>,
}

/// Mitigation elements that are not in the published code; the defaults
/// give the published behaviour bit for bit. Each element is hardware: it
/// has mass, stiffness and damping and reacts against the tool or the hand.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Mitigation {
    /// Share of the mechanism's axial force path that reaches the housing, -
    /// (1 = as built, 0 = ideal cut). Published form: scales the hammer-spring
    /// and floor force on the housing. Consistent form: scales the inertial
    /// coupling between the mechanism's axial motion and the housing (0 = the
    /// mechanism rides on a free carrier of unbounded mass). Default 1.
    pub axial_transmission: f64,
    /// Carrier isolator: natural frequency of the carrier (spindle, cam,
    /// return-spring seat, floor) plus hammer on its axial mount, Hz; 0 = no
    /// isolator (carrier rigid in the housing). Needs a momentum-consistent
    /// form: `Consistent` (the floor on the carrier) or `FloatingAnvil` (the
    /// floor on the anvil, the rear thrust face on the carrier's spindle, and
    /// the mount preloaded with the operator's push, the mean load it carries
    /// in operation, so the carrier runs centred in its mount). Default 0.
    pub isolator_hz: f64,
    /// Carrier isolator damping ratio, -. Default 0.2.
    pub isolator_zeta: f64,
    /// Carrier mass without the hammer, kg. Default 0.25: a steel spindle with
    /// its planet carrier (≈ 0.15 kg), the return spring and its seat
    /// (≈ 0.05 kg) and the floor bearing race (≈ 0.05 kg) of a ½" tool of
    /// this size. Taken out of the tool's mass, not added to it.
    pub carrier_mass_kg: f64,
    /// Roll absorber: inertia on a torsional spring-damper about the housing
    /// roll axis, kg m²; 0 = none. Added to the tool. Default 0.
    pub absorber_inertia_kgm2: f64,
    /// Roll absorber natural frequency on the housing held fixed, Hz. Default 40.
    pub absorber_hz: f64,
    /// Roll absorber damping ratio, -. Default 0.1.
    pub absorber_zeta: f64,
    /// Isolated handle: mass of the handle body held by the hand, kg; 0 = the
    /// hand holds the housing, as published. Taken out of the tool's mass. Default 0.
    pub handle_mass_kg: f64,
    /// Handle mount natural frequencies (handle mass on its mount, housing
    /// held fixed, hand removed), x / y / z, Hz. Default 200 each.
    pub handle_x_hz: f64,
    pub handle_y_hz: f64,
    pub handle_z_hz: f64,
    /// Handle mount damping ratio, -. Default 0.2.
    pub handle_zeta: f64,
    /// Axial absorber: a mass on an axial spring-damper on the housing, on
    /// the spindle axis (where the floor blow enters), kg; 0 = none. Added to
    /// the tool along the axis; across it and in rotation it is taken as
    /// part of the housing's inertia (neglected: 0.2 kg is 6 % of the tool). Default 0.
    pub axial_absorber_mass_kg: f64,
    /// Axial absorber natural frequency on the housing held fixed, Hz.
    /// Default 42: the blow rate of the article's tool (`crate::arm::BLOW_RATE_HZ`).
    pub axial_absorber_hz: f64,
    /// Axial absorber damping ratio, -. Default 0.1.
    pub axial_absorber_zeta: f64,
    /// The axial stroke the tool has for the relative motion of an axial
    /// mount or absorber inside the gear case (an isolated carrier, an axial
    /// absorber, the floating anvil's travel on its thrust faces), m. Runs
    /// whose travel exceeds it are flagged, not refused. Default 0.002: an
    /// assumption (no published value was found) — half the hammer's 4 mm
    /// lift (`anvil.height_m`), what a gear case of this size leaves without
    /// lengthening the tool.
    pub axial_stroke_m: f64,
}

/// A bolted joint on the anvil, with the joint rates of the ISO 5393:2017
/// convention (ISO 5393 excludes impact wrenches: this is not its test): the anvil drives
/// it through the socket's torsional spring-damper; the joint only turns
/// forward (thread and under-head friction hold the angle it was driven to)
/// and resists with a torque rising linearly with the angle turned, from
/// its snug torque. Its joint rate is the angle over which the torque rises
/// from 10 % to 100 % of the target: ISO 5393:2017 calls a joint hard at 27°
/// and soft at 324° or more (the 1994 edition spoke of 30° and 720° from
/// snug). Without a target torque there is no joint: the anvil drives the
/// viscous load of [`Anvil`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Joint {
    /// Target torque, N m; `None` = no joint. Default None (presets
    /// `hard-joint`, `soft-joint`: 50 N m, see [`crate::presets`]).
    pub target_torque_nm: Option<f64>,
    /// Behind the socket a friction brake instead of a bolt: the loading
    /// device of the vibration type test (ISO 28927-2, its Annex C as
    /// amended in 2017: a socket pressed against a brake block, the output
    /// turning slowly). The brake's side of the socket (`inertia_kgm2`)
    /// slips against a constant friction torque of this many N m and sticks
    /// while the socket's torque stays below it; it turns forward only, as
    /// the joint does. `None` = no brake. Default None (preset `brake`).
    /// Not with `target_torque_nm`.
    #[serde(default)]
    pub brake_torque_nm: Option<f64>,
    /// Snug torque as a share of the target: the joint's torque when the run
    /// starts (the joint has been run down to snug), -. Default 0.1.
    pub snug_share: f64,
    /// Joint rate: angle over which the torque rises from 10 % to 100 % of
    /// the target, degrees. Default 27 (ISO 5393:2017 hard joint).
    pub rate_deg: f64,
    /// Torsional stiffness of the socket between the anvil's square drive and
    /// the bolt head, N m/rad. Default 5 000: a ½" square drive (shear
    /// modulus 80 GPa, polar constant 0.141·a⁴ of a 12.7 mm square, 40 mm
    /// engaged length: 7 300 N m/rad) in series with the socket's body.
    pub socket_stiffness_nm_per_rad: f64,
    /// Socket damping ratio on the anvil-joint two-inertia mode, -. Default 0.1.
    pub socket_damping_ratio: f64,
    /// Inertia on the joint's side of the socket (bolt head, the socket's
    /// hexagon), kg m². Default 1e-5 (≈ 0.1 kg at a radius of gyration of 10 mm).
    pub inertia_kgm2: f64,
}

impl Joint {
    /// The joint's stiffness: 90 % of the target over the joint rate, N m/rad
    /// (`None` without a joint).
    pub fn stiffness_nm_per_rad(&self) -> Option<f64> {
        self.target_torque_nm
            .map(|t| 0.9 * t / (self.rate_deg * std::f64::consts::PI / 180.0))
    }
}

impl Default for Joint {
    fn default() -> Self {
        Self {
            target_torque_nm: None,
            brake_torque_nm: None,
            snug_share: 0.1,
            rate_deg: 27.0,
            socket_stiffness_nm_per_rad: 5000.0,
            socket_damping_ratio: 0.1,
            inertia_kgm2: 1e-5,
        }
    }
}

/// How the equations are stepped in time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum IntegrationScheme {
    /// The published explicit Euler: every state from the step's starting
    /// velocities and forces, contacts switched at step boundaries. Faithful,
    /// but not converged at 1 µs on every axis.
    #[default]
    PublishedEuler,
    /// Semi-implicit (symplectic) Euler — momenta first, displacements with
    /// the new velocities — with the model's contacts located inside the
    /// step: a tooth contact that starts or ends within a step contributes
    /// for the part of the step it lasts (linear crossing of the strike
    /// window edge, of zero compression, of the floor), so the stiff springs
    /// neither gain energy nor switch a step late.
    Converged,
}

/// Time integration and the analysis window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Integration {
    /// `PublishedEuler` (default) or `Converged`.
    pub scheme: IntegrationScheme,
    /// Euler step, s [`dt`]. Default 1e-6.
    pub dt_s: f64,
    /// Simulated time, s [`t_final`]. Default 5.5.
    pub duration_s: f64,
    /// Analysis window at the end of the run, s. Default 5.
    pub window_s: f64,
}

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
}

impl Default for Motor {
    fn default() -> Self {
        Self {
            inertia_kgm2: 15.0e-6,
            speed_rpm: 18000.0,
            friction_nms: 0.0,
        }
    }
}
impl Default for Gear {
    fn default() -> Self {
        Self { reduction: 10.29 }
    }
}
impl Default for Hammer {
    fn default() -> Self {
        Self {
            mass_kg: 0.18,
            inertia_kgm2: 70.0e-6,
            radius_m: 27.0 / 1000.0,
            cam_lead_m_per_rad: 0.0133 / 2.359,
            spring_stiffness_n_per_m: 70.0 * 1000.0,
            spring_damping_ratio: 4.0,
            spring_preload_n: 200.0,
            floor_penetration_m: 0.001 / 1000.0,
            floor_damping_ratio: 0.5,
            friction_coefficient: 0.0,
            cam_clearance_m: 0.2e-3,
            initial_angle_deg: 1.0,
        }
    }
}
impl Default for Anvil {
    fn default() -> Self {
        Self {
            inertia_kgm2: 1.5 * 10.5e-6,
            load_time_constant_s: 0.005,
            height_m: 4.0 / 1000.0,
            initial_angle_deg: 20.0,
            mass_kg: 50.0 / 1000.0,
            axial_play_m: 0.2e-3,
            thrust_stiffness_n_per_m: 2.0e8,
            thrust_damping_ratio: 0.5,
        }
    }
}
impl Default for Body {
    fn default() -> Self {
        Self {
            tool_mass_kg: 2.0,
            battery_mass_kg: 1.5,
            cg_to_centerline_m: 74.3 / 1000.0,
            cg_to_tip_m: 101.0 / 1000.0,
            roll_inertia_kgm2: 0.026,
            pitch_inertia_kgm2: 0.032,
            yaw_inertia_kgm2: 0.076,
        }
    }
}
impl Default for Grip {
    fn default() -> Self {
        Self {
            x_hz: 70.0,
            y_hz: 55.0,
            z_hz: 120.0,
            damping_ratio: 0.7,
            torsional_hz: None,
            torsional_damping_ratio: 0.01,
            roll_hz: 60.0,
            roll_damping_ratio: 0.5,
            horizontal_m: 54.0 / 1000.0,
            vertical_m: 0.0 / 1000.0,
            feed_force_n: 50.0,
        }
    }
}
impl Default for Tip {
    fn default() -> Self {
        Self {
            hz: 0.0,
            damping_ratio: 0.005,
        }
    }
}
impl Default for Work {
    fn default() -> Self {
        Self {
            stiffness_n_per_m: 2.0e8,
            damping_ratio: 0.5,
        }
    }
}
impl Default for Sensor {
    fn default() -> Self {
        Self {
            horizontal_m: 54.0 / 1000.0,
            vertical_m: 19.3 / 1000.0,
        }
    }
}
impl Default for Impact {
    fn default() -> Self {
        Self {
            frequency_hz: 1200.0,
            damping_ratio: 0.03,
            engage_deg: 2.0,
            law: ContactLaw::Published,
        }
    }
}
impl Default for Control {
    fn default() -> Self {
        Self {
            speed_gain_nms: 2.0,
            kp_wcg: 0.0,
            kp_dwcg: 0.0,
            torque_limit_nm: None,
        }
    }
}
impl Default for Mitigation {
    fn default() -> Self {
        Self {
            axial_transmission: 1.0,
            isolator_hz: 0.0,
            isolator_zeta: 0.2,
            carrier_mass_kg: 0.25,
            absorber_inertia_kgm2: 0.0,
            absorber_hz: 40.0,
            absorber_zeta: 0.1,
            handle_mass_kg: 0.0,
            handle_x_hz: 200.0,
            handle_y_hz: 200.0,
            handle_z_hz: 200.0,
            handle_zeta: 0.2,
            axial_absorber_mass_kg: 0.0,
            axial_absorber_hz: crate::arm::BLOW_RATE_HZ,
            axial_absorber_zeta: 0.1,
            axial_stroke_m: 2e-3,
        }
    }
}
impl Default for Integration {
    fn default() -> Self {
        Self {
            scheme: IntegrationScheme::PublishedEuler,
            dt_s: 1.0e-6,
            duration_s: 5.5,
            window_s: 5.0,
        }
    }
}

/// The path of the axial transmission share (the ideal cut of `RemoveAxialImpact`).
pub const AXIAL_TRANSMISSION: &str = "mitigation.axial_transmission";

/// Bound on ω·dt for the stiffest spring of the model: explicit Euler on a
/// lightly damped oscillator loses accuracy (and then stability) beyond it.
pub const MAX_OMEGA_DT: f64 = 0.2;

/// Bound on dt·c/m for the fastest damping decay of a mass: explicit Euler
/// decays monotonically below 1 (and diverges beyond 2).
pub const MAX_DECAY_DT: f64 = 1.0;

/// A dotted parameter path (`grip.z_hz`) known to name a parameter:
/// checked when made or read (in a study file the parser reports a bad
/// path at its own position), so code that holds one never looks up a path
/// that does not exist.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(transparent)]
pub struct ParamPath(String);

impl ParamPath {
    /// The path, if it names a parameter.
    pub fn new(path: &str) -> Result<Self, ParamError> {
        Params::default().get(path)?;
        Ok(Self(path.to_string()))
    }
    pub fn as_str(&self) -> &str {
        &self.0
    }
    /// The last component (`z_hz` of `grip.z_hz`).
    pub fn leaf(&self) -> &str {
        self.0.rsplit('.').next().unwrap_or(&self.0)
    }
}

impl std::fmt::Display for ParamPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl PartialEq<str> for ParamPath {
    fn eq(&self, other: &str) -> bool {
        self.0 == other
    }
}

impl<'de> Deserialize<'de> for ParamPath {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        ParamPath::new(&s).map_err(serde::de::Error::custom)
    }
}

/// Parameters that must be greater than zero (paths of the serde
/// structure; a unit test checks that each exists).
const POSITIVE: &[&str] = &[
    "motor.inertia_kgm2",
    "motor.speed_rpm",
    "gear.reduction",
    "hammer.mass_kg",
    "hammer.inertia_kgm2",
    "hammer.radius_m",
    "hammer.cam_lead_m_per_rad",
    "hammer.spring_stiffness_n_per_m",
    "hammer.floor_penetration_m",
    "anvil.inertia_kgm2",
    "anvil.load_time_constant_s",
    "anvil.height_m",
    "anvil.mass_kg",
    "body.tool_mass_kg",
    "body.roll_inertia_kgm2",
    "body.pitch_inertia_kgm2",
    "body.yaw_inertia_kgm2",
    "impact.frequency_hz",
    "impact.engage_deg",
    "integration.dt_s",
    "integration.duration_s",
    "integration.window_s",
    "mitigation.carrier_mass_kg",
    "mitigation.absorber_hz",
    "mitigation.axial_absorber_hz",
    "mitigation.axial_stroke_m",
    "mitigation.handle_x_hz",
    "mitigation.handle_y_hz",
    "mitigation.handle_z_hz",
    "control.torque_limit_nm",
    "joint.target_torque_nm",
    "joint.brake_torque_nm",
    "joint.rate_deg",
    "joint.socket_stiffness_nm_per_rad",
    "joint.inertia_kgm2",
];

/// Parameters that must be zero or positive.
const NON_NEGATIVE: &[&str] = &[
    "motor.friction_nms",
    "hammer.spring_damping_ratio",
    "hammer.spring_preload_n",
    "hammer.floor_damping_ratio",
    "hammer.friction_coefficient",
    "hammer.cam_clearance_m",
    "body.battery_mass_kg",
    "grip.x_hz",
    "grip.y_hz",
    "grip.z_hz",
    "grip.damping_ratio",
    "grip.torsional_hz",
    "grip.torsional_damping_ratio",
    "grip.roll_hz",
    "grip.roll_damping_ratio",
    "tip.hz",
    "tip.damping_ratio",
    "anvil.axial_play_m",
    "anvil.thrust_stiffness_n_per_m",
    "anvil.thrust_damping_ratio",
    "grip.feed_force_n",
    "operator.grip_force_n",
    "operator.subject_factor",
    "work.stiffness_n_per_m",
    "work.damping_ratio",
    "impact.damping_ratio",
    "control.speed_gain_nms",
    "mitigation.axial_transmission",
    "mitigation.isolator_hz",
    "mitigation.isolator_zeta",
    "mitigation.absorber_inertia_kgm2",
    "mitigation.absorber_zeta",
    "mitigation.handle_mass_kg",
    "mitigation.handle_zeta",
    "mitigation.axial_absorber_mass_kg",
    "mitigation.axial_absorber_zeta",
    "joint.snug_share",
    "joint.socket_damping_ratio",
];

impl Params {
    /// All dotted parameter paths, in declaration order.
    pub fn paths() -> Vec<String> {
        let mut out = Vec::new();
        collect_paths(
            &serde_json::to_value(Params::default()).expect("params serialise"),
            "",
            &mut out,
        );
        out
    }

    /// Value of a parameter by path (`None` for an unset optional).
    pub fn get(&self, path: &str) -> Result<Option<f64>, ParamError> {
        let v = serde_json::to_value(self).expect("params serialise");
        let leaf = lookup(&v, path).ok_or_else(|| unknown_path(path))?;
        if leaf.is_string() {
            return Err(not_numeric(path));
        }
        Ok(leaf.as_f64())
    }

    /// Sets a parameter by path.
    pub fn set(&mut self, path: &str, value: f64) -> Result<(), ParamError> {
        if !value.is_finite() {
            return Err(ParamError::Invalid {
                field: path.to_string(),
                value,
                fix: "give a finite number".into(),
            });
        }
        let mut v = serde_json::to_value(&*self).expect("params serialise");
        let leaf = lookup_mut(&mut v, path).ok_or_else(|| unknown_path(path))?;
        if leaf.is_string() {
            return Err(not_numeric(path));
        }
        *leaf = serde_json::json!(value);
        // a parameter made non-finite before (JSON writes it as null) would
        // not read back: name it instead of failing
        let mut leaves = Vec::new();
        collect_leaves(&v, "", &mut leaves);
        if let Some((field, bad)) = leaves.into_iter().find(|(_, x)| !x.is_finite()) {
            return Err(ParamError::Invalid {
                field,
                value: bad,
                fix: format!(
                    "is not a finite number, so `{path}` cannot be set beside it; give it a finite value first"
                ),
            });
        }
        *self = serde_json::from_value(v).map_err(|e| ParamError::Invalid {
            field: path.to_string(),
            value,
            fix: format!("the parameters do not read back with this value ({e})"),
        })?;
        Ok(())
    }

    /// Multiplies a parameter by a factor (an unset optional is resolved first).
    pub fn scale(&mut self, path: &str, factor: f64) -> Result<(), ParamError> {
        let current = match self.get(path)? {
            Some(v) => v,
            None => self.resolved_optional(path).ok_or_else(|| unknown_path(path))?,
        };
        self.set(path, current * factor)
    }

    fn resolved_optional(&self, path: &str) -> Option<f64> {
        match path {
            "grip.torsional_hz" => Some(self.grip.z_hz),
            _ => None,
        }
    }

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

    /// Rejects impossible values, naming the field, the value and the fix.
    pub fn validate(&self) -> Result<(), ParamError> {
        let leaves = self.numeric_leaves();
        check_finite(&leaves)?;
        check_signs(&leaves)?;
        self.check_mitigation()?;
        self.check_operator()?;
        self.check_roll_inertia()?;
        self.check_joint_and_strike()?;
        self.check_window()?;
        self.check_step()
    }

    /// Every number of the parameters with its dotted path (an unset
    /// optional has none).
    fn numeric_leaves(&self) -> Vec<(String, f64)> {
        let all = serde_json::to_value(self).expect("params serialise");
        let mut leaves = Vec::new();
        collect_leaves(&all, "", &mut leaves);
        leaves
    }

    /// The mitigation elements within their physical range: a transmission
    /// share at most 1; a carrier isolator only on a consistent mechanism,
    /// with the transmission left at 1 and lighter than the tool; a handle
    /// lighter than half the tool.
    fn check_mitigation(&self) -> Result<(), ParamError> {
        if self.mitigation.axial_transmission > 1.0 {
            return Err(ParamError::Invalid {
                field: "mitigation.axial_transmission".into(),
                value: self.mitigation.axial_transmission,
                fix: "a transmission share lies between 0 (removed) and 1 (as published)".into(),
            });
        }
        let m = &self.mitigation;
        if m.isolator_hz > 0.0 && self.mechanism.form == MechanismForm::Published {
            return Err(ParamError::Invalid {
                field: "mitigation.isolator_hz".into(),
                value: m.isolator_hz,
                fix: "the carrier isolator is defined on the momentum-consistent forms (in the published form the cam's axial reaction never reaches the carrier): in a study it is not defined in a published form, run it in a form with Mechanism(Consistent) or Mechanism(FloatingAnvil); with `simulate` add --mechanism consistent or --mechanism floating-anvil".into(),
            });
        }
        let default_anvil = Anvil::default();
        if self.mechanism.form != MechanismForm::FloatingAnvil {
            for (field, value, default) in [
                (
                    "anvil.thrust_stiffness_n_per_m",
                    self.anvil.thrust_stiffness_n_per_m,
                    default_anvil.thrust_stiffness_n_per_m,
                ),
                (
                    "anvil.thrust_damping_ratio",
                    self.anvil.thrust_damping_ratio,
                    default_anvil.thrust_damping_ratio,
                ),
            ] {
                if value != default {
                    return Err(ParamError::Invalid {
                        field: field.into(),
                        value,
                        fix: format!(
                            "the thrust faces hold a floating anvil: they exist with Mechanism(FloatingAnvil) only (the published and consistent forms have the anvil fixed in the housing): in a study with forms the concept is not defined outside a FloatingAnvil form; in one without, put Mechanism(FloatingAnvil) before it; with `simulate` add --mechanism floating-anvil; or leave the field at {default}"
                        ),
                    });
                }
            }
        }
        if self.mechanism.form == MechanismForm::FloatingAnvil {
            if m.axial_transmission != 1.0 {
                return Err(ParamError::Invalid {
                    field: AXIAL_TRANSMISSION.into(),
                    value: m.axial_transmission,
                    fix: "a transmission share has no physical meaning with a floating anvil (the floor blow reaches the housing through the anvil's thrust faces and the spring's seat, not through a share): leave it at 1; the axial blow's share of the vibration is its path contribution (`paths: Baseline`), its hardware AxialIsolator, ThrustFaces and AxialAbsorber".into(),
                });
            }
            if m.isolator_hz > 0.0
                && m.carrier_mass_kg + self.anvil.mass_kg + self.hammer.mass_kg >= self.total_mass_kg()
            {
                return Err(ParamError::Invalid {
                    field: "mitigation.carrier_mass_kg".into(),
                    value: m.carrier_mass_kg,
                    fix: format!(
                        "carrier, hammer and anvil are parts of the tool: together less than its mass ({} kg)",
                        self.total_mass_kg()
                    ),
                });
            }
            if self.anvil.mass_kg + self.hammer.mass_kg >= self.total_mass_kg() {
                return Err(ParamError::Invalid {
                    field: "anvil.mass_kg".into(),
                    value: self.anvil.mass_kg,
                    fix: format!(
                        "anvil and hammer are parts of the tool: together less than its mass ({} kg); the article's anvil weighs 0.05 kg",
                        self.total_mass_kg()
                    ),
                });
            }
            if self.anvil.thrust_stiffness_n_per_m <= 0.0 {
                return Err(ParamError::Invalid {
                    field: "anvil.thrust_stiffness_n_per_m".into(),
                    value: self.anvil.thrust_stiffness_n_per_m,
                    fix: "the housing's thrust faces hold the floating anvil: give a stiffness greater than zero (default 2e8 N/m)".into(),
                });
            }
        }
        if m.isolator_hz > 0.0 && m.axial_transmission != 1.0 {
            return Err(ParamError::Invalid {
                field: "mitigation.axial_transmission".into(),
                value: m.axial_transmission,
                fix: "an isolated carrier is the physical form of the cut; leave axial_transmission at 1 with AxialIsolator".into(),
            });
        }
        if m.isolator_hz > 0.0 && m.carrier_mass_kg + self.hammer.mass_kg >= self.total_mass_kg() {
            return Err(ParamError::Invalid {
                field: "mitigation.carrier_mass_kg".into(),
                value: m.carrier_mass_kg,
                fix: format!(
                    "carrier and hammer must weigh less than the tool ({} kg)",
                    self.total_mass_kg()
                ),
            });
        }
        if m.axial_absorber_mass_kg > 0.0 && m.axial_absorber_mass_kg >= 0.5 * self.total_mass_kg() {
            return Err(ParamError::Invalid {
                field: "mitigation.axial_absorber_mass_kg".into(),
                value: m.axial_absorber_mass_kg,
                fix: format!(
                    "an absorber is added to the tool the operator carries; give less than half the tool's mass ({} kg)",
                    0.5 * self.total_mass_kg()
                ),
            });
        }
        if m.handle_mass_kg > 0.0 && m.handle_mass_kg >= 0.5 * self.total_mass_kg() {
            return Err(ParamError::Invalid {
                field: "mitigation.handle_mass_kg".into(),
                value: m.handle_mass_kg,
                fix: format!(
                    "the handle is part of the tool; give less than half its mass ({} kg)",
                    0.5 * self.total_mass_kg()
                ),
            });
        }
        Ok(())
    }

    /// A person's grip and push forces inside the range the hand-arm chains
    /// were fitted over, the subject factor inside the population's, and a
    /// push that the arm's axial chain can carry statically; a spring hand
    /// with a person's properties set is a mistake.
    fn check_operator(&self) -> Result<(), ParamError> {
        if !self.operator.is_person() {
            let d = Operator::default();
            for (field, value, default) in [
                ("operator.grip_force_n", self.operator.grip_force_n, d.grip_force_n),
                (
                    "operator.subject_factor",
                    self.operator.subject_factor,
                    d.subject_factor,
                ),
            ] {
                if value != default {
                    return Err(ParamError::Invalid {
                        field: field.into(),
                        value,
                        fix: "is a person's property, but the operator is a spring hand: make the operator a person \
                              (`--operator GRIP,PUSH[,FACTOR]`, `Person(…)` in a study's hands)"
                            .into(),
                    });
                }
            }
            return Ok(());
        }
        use crate::arm::{GRIP_FORCE_N, PUSH_FORCE_N, SUBJECT_FACTOR};
        let checks = [
            (
                "operator.grip_force_n",
                self.operator.grip_force_n,
                GRIP_FORCE_N,
                "the range of grip forces every KIT hand-arm chain was fitted over",
            ),
            (
                "grip.feed_force_n",
                self.grip.feed_force_n,
                PUSH_FORCE_N,
                "the person's push force: the range of push forces every KIT hand-arm chain was fitted over",
            ),
            (
                "operator.subject_factor",
                self.operator.subject_factor,
                SUBJECT_FACTOR,
                "the central 95 % of the population's spread between subjects (σ = 0.3 on its log)",
            ),
        ];
        for (field, value, (lo, hi), what) in checks {
            if !(value >= lo && value <= hi) {
                return Err(ParamError::Invalid {
                    field: field.into(),
                    value,
                    fix: format!("give {} to {} ({what})", bound_text(lo), bound_text(hi)),
                });
            }
        }
        Ok(())
    }

    /// The driving-point impedance the operator presents on tool axis
    /// `axis` (x, y, z) at `f_hz`, N s/m: a person's hand-arm, or the spring
    /// hand's spring-damper to ground on the whole tool (eq. 1–2).
    pub fn hand_impedance(&self, axis: usize, f_hz: f64) -> nalgebra::Complex<f64> {
        match self.hand_arm() {
            Some(a) => a.translational[axis].impedance(f_hz),
            None => {
                let hz = [self.grip.x_hz, self.grip.y_hz, self.grip.z_hz][axis];
                crate::arm::spring_hand_impedance(self.total_mass_kg(), hz, self.grip.damping_ratio, f_hz)
            }
        }
    }

    /// The operator's hand-arm, when the operator is a person.
    pub fn hand_arm(&self) -> Option<crate::arm::HandArm> {
        self.operator.is_person().then(|| {
            crate::arm::HandArm::kit(
                self.operator.grip_force_n,
                self.grip.feed_force_n,
                self.operator.subject_factor,
            )
        })
    }

    /// The effective roll inertia J_cg + Kp_dwcg stays positive.
    fn check_roll_inertia(&self) -> Result<(), ParamError> {
        if self.body.roll_inertia_kgm2 + self.control.kp_dwcg <= 0.0 {
            return Err(ParamError::Invalid {
                field: "control.kp_dwcg".into(),
                value: self.control.kp_dwcg,
                fix: format!(
                    "the effective roll inertia J_cg + Kp_dwcg must stay positive: give Kp_dwcg > {} N m s²/rad (−J_cg)",
                    -self.body.roll_inertia_kgm2
                ),
            });
        }
        Ok(())
    }

    /// A joint's snug torque below its target, a strike window below 90°.
    fn check_joint_and_strike(&self) -> Result<(), ParamError> {
        if let (Some(_), Some(b)) = (self.joint.target_torque_nm, self.joint.brake_torque_nm) {
            return Err(ParamError::Invalid {
                field: "joint.brake_torque_nm".into(),
                value: b,
                fix: "the socket drives a bolt (joint.target_torque_nm) or the type test's brake, not both: unset one"
                    .into(),
            });
        }
        if self.joint.target_torque_nm.is_some() && self.joint.snug_share >= 1.0 {
            return Err(ParamError::Invalid {
                field: "joint.snug_share".into(),
                value: self.joint.snug_share,
                fix: "the snug torque is a share of the target below 1 (ISO 5393 measures the rate from 10 %)".into(),
            });
        }
        if self.impact.engage_deg >= 90.0 {
            return Err(ParamError::Invalid {
                field: "impact.engage_deg".into(),
                value: self.impact.engage_deg,
                fix: "the strike window must be narrower than 90° (the code uses 2°)".into(),
            });
        }
        Ok(())
    }

    /// The analysis window fits in the run and holds at least two steps.
    fn check_window(&self) -> Result<(), ParamError> {
        if self.integration.window_s > self.integration.duration_s {
            return Err(ParamError::Invalid {
                field: "integration.window_s".into(),
                value: self.integration.window_s,
                fix: format!(
                    "the window cannot be longer than the run (integration.duration_s = {} s); shorten the window or lengthen the run",
                    self.integration.duration_s
                ),
            });
        }
        if self.window_steps() < 2 {
            return Err(ParamError::Invalid {
                field: "integration.window_s".into(),
                value: self.integration.window_s,
                fix: "the window must hold at least two steps".into(),
            });
        }
        Ok(())
    }

    /// The step resolves the stiffest spring (explicit Euler's stability)
    /// and the hand-arm's fastest damping decay.
    fn check_step(&self) -> Result<(), ParamError> {
        if let Some(a) = self.hand_arm() {
            let mut decay = a.translational.iter().map(|n| n.fastest_decay()).fold(0.0, f64::max);
            if self.mitigation.handle_mass_kg > 0.0 {
                // the handle with the skin on it, between its mount and the arm's first link
                let m = &self.mitigation;
                for (k, hz) in [m.handle_x_hz, m.handle_y_hz, m.handle_z_hz].into_iter().enumerate() {
                    let mass = m.handle_mass_kg + a.translational[k].skin;
                    let mount = 2.0 * m.handle_zeta * (2.0 * std::f64::consts::PI * hz) * m.handle_mass_kg;
                    decay = decay.max((mount + a.translational[k].link[0].c) / mass);
                }
            }
            let dt = self.integration.dt_s;
            if decay * dt > MAX_DECAY_DT {
                return Err(ParamError::Invalid {
                    field: "integration.dt_s".into(),
                    value: dt,
                    fix: format!(
                        "too large for the damping of the operator's hand-arm (decay {decay:.0} 1/s): explicit Euler needs dt ≤ {:.3e} s",
                        MAX_DECAY_DT / decay
                    ),
                });
            }
        }
        let (omega, which) = self.stiffest_spring();
        let dt = self.integration.dt_s;
        if omega * dt > MAX_OMEGA_DT {
            return Err(ParamError::Invalid {
                field: "integration.dt_s".into(),
                value: dt,
                fix: format!(
                    "too large for the stiffest spring ({which}, ω = {omega:.0} rad/s): explicit Euler needs dt ≤ {:.3e} s; the published value is 1e-6",
                    MAX_OMEGA_DT / omega
                ),
            });
        }
        Ok(())
    }

    /// Highest natural frequency (rad/s) among the model's springs, and its name.
    pub fn stiffest_spring(&self) -> (f64, &'static str) {
        let two_pi = 2.0 * std::f64::consts::PI;
        let k_floor = self.hammer.spring_preload_n / self.hammer.floor_penetration_m;
        let mut cands = vec![
            ((k_floor / self.hammer.mass_kg).sqrt(), "hammer floor spring"),
            (two_pi * self.impact.frequency_hz, "hammer/anvil impact spring"),
            (
                (self.hammer.spring_stiffness_n_per_m / self.hammer.mass_kg).sqrt(),
                "hammer return spring",
            ),
            (two_pi * self.tip.hz, "tip restraint"),
            (two_pi * self.mitigation.isolator_hz, "carrier isolator"),
        ];
        let arm = self.hand_arm();
        match &arm {
            None => {
                for hz in [self.grip.x_hz, self.grip.y_hz, self.grip.z_hz] {
                    cands.push((two_pi * hz, "grip restraint"));
                }
            }
            Some(a) => {
                for n in &a.translational {
                    cands.push((n.stiffest_mode(), "operator's hand-arm"));
                }
            }
        }
        if self.mechanism.form == MechanismForm::FloatingAnvil {
            // the anvil's axial mode with every contact closed at once (floor,
            // one thrust face, work), and the floor between hammer and anvil
            let a = &self.anvil;
            let k = k_floor + a.thrust_stiffness_n_per_m + self.work.stiffness_n_per_m;
            cands.push(((k / a.mass_kg).sqrt(), "floating anvil on its contacts"));
            let reduced = a.mass_kg * self.hammer.mass_kg / (a.mass_kg + self.hammer.mass_kg);
            cands.push(((k_floor / reduced).sqrt(), "hammer floor on the floating anvil"));
        }
        if self.joint.target_torque_nm.is_some() || self.joint.brake_torque_nm.is_some() {
            let w = (self.joint.socket_stiffness_nm_per_rad / self.socket_reduced_inertia_kgm2()).sqrt();
            cands.push((w, "socket between anvil and joint"));
        }
        if self.mitigation.absorber_inertia_kgm2 > 0.0 {
            cands.push((two_pi * self.mitigation.absorber_hz, "roll absorber"));
        }
        if self.mitigation.axial_absorber_mass_kg > 0.0 {
            cands.push((two_pi * self.mitigation.axial_absorber_hz, "axial absorber"));
        }
        if let (Some(a), true) = (&arm, self.mitigation.handle_mass_kg > 0.0) {
            // the handle on its mount, with the skin that rides on it
            let m = &self.mitigation;
            for (k, hz) in [m.handle_x_hz, m.handle_y_hz, m.handle_z_hz].into_iter().enumerate() {
                let k_mount = m.handle_mass_kg * (two_pi * hz).powi(2);
                let k_hand: f64 = a.translational[k]
                    .links()
                    .iter()
                    .filter(|l| l.a == crate::arm::Node::Handle)
                    .map(|l| l.k)
                    .sum();
                let w = ((k_mount + k_hand) / (m.handle_mass_kg + a.translational[k].skin)).sqrt();
                cands.push((w, "isolated handle on its mount and the hand"));
            }
        }
        if self.mitigation.handle_mass_kg > 0.0 && arm.is_none() {
            // the handle carries its mount and the operator's hand spring
            let m = &self.mitigation;
            let hand_share = self.total_mass_kg() / m.handle_mass_kg;
            for (hz, grip_hz) in [
                (m.handle_x_hz, self.grip.x_hz),
                (m.handle_y_hz, self.grip.y_hz),
                (m.handle_z_hz, self.grip.z_hz),
            ] {
                let w = two_pi * (hz * hz + hand_share * grip_hz * grip_hz).sqrt();
                cands.push((w, "isolated handle on its mount and the hand"));
            }
        }
        cands
            .into_iter()
            .fold((0.0, "none"), |a, b| if b.0 > a.0 { b } else { a })
    }
}

/// A bound as an error message gives it: whole numbers as they are, others to three significant digits.
fn bound_text(v: f64) -> String {
    if v.fract() == 0.0 {
        format!("{v}")
    } else {
        format!("{v:.3}")
    }
}

fn not_numeric(path: &str) -> ParamError {
    let fix = match path {
        "mechanism.form" => "give the form as a study's `forms: [Form(name: …, overrides: [Mechanism(Consistent)])]` (or the transform Mechanism(Consistent) in a study without forms), or `simulate --mechanism consistent`",
        "impact.law" => "use the transform ContactModel(law: ClampedLinear) (or HuntCrossley)",
        "integration.scheme" => "use the study field `scheme: Converged` or `--scheme converged`",
        "operator.hand_arm" => "give the operator as a person in the study's hands (`Person(name: …, grip_force_n: …, push_force_n: …)`) or `simulate --operator GRIP,PUSH[,FACTOR]`",
        _ => "set it in the study file's transforms",
    };
    ParamError::NotNumeric {
        path: path.to_string(),
        fix: fix.to_string(),
    }
}

/// Numeric parameters that may be unset (`None`).
const OPTIONAL: &[&str] = &[
    "grip.torsional_hz",
    "control.torque_limit_nm",
    "joint.target_torque_nm",
    "joint.brake_torque_nm",
];

fn unknown_path(path: &str) -> ParamError {
    let paths = Params::paths();
    let suggestion = crate::error::closest(path, paths.iter().map(String::as_str));
    ParamError::UnknownPath {
        path: path.to_string(),
        suggestion: suggestion
            .map(|s| format!(" (did you mean `{s}`?)"))
            .unwrap_or_default(),
    }
}

/// Calls `f` with the dotted path of every leaf (non-object value) of `v`.
fn walk_leaves(v: &Value, prefix: &str, f: &mut dyn FnMut(String, &Value)) {
    match v {
        Value::Object(map) => {
            for (k, child) in map {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                walk_leaves(child, &p, f);
            }
        }
        leaf => f(prefix.to_string(), leaf),
    }
}

/// The numeric parameters' paths (choices such as `mechanism.form` are set by transforms).
fn collect_paths(v: &Value, prefix: &str, out: &mut Vec<String>) {
    walk_leaves(v, prefix, &mut |p, leaf| {
        if !leaf.is_string() {
            out.push(p)
        }
    });
}
/// Every number is finite (the first that is not is named).
fn check_finite(leaves: &[(String, f64)]) -> Result<(), ParamError> {
    if let Some((field, value)) = leaves.iter().find(|(_, v)| !v.is_finite()) {
        return Err(ParamError::Invalid {
            field: field.clone(),
            value: *value,
            fix: "give a finite number".into(),
        });
    }
    Ok(())
}

/// The fields of [`POSITIVE`] are above zero, those of [`NON_NEGATIVE`] not below.
fn check_signs(leaves: &[(String, f64)]) -> Result<(), ParamError> {
    let value_of = |path: &str| leaves.iter().find(|(p, _)| p == path).map(|(_, v)| *v);
    for field in POSITIVE {
        // an unset optional (None) has no leaf and nothing to check
        if let Some(value) = value_of(field).filter(|v| *v <= 0.0) {
            return Err(ParamError::Invalid {
                field: field.to_string(),
                value,
                fix: "must be greater than zero".into(),
            });
        }
    }
    for field in NON_NEGATIVE {
        if let Some(value) = value_of(field).filter(|v| *v < 0.0) {
            return Err(ParamError::Invalid {
                field: field.to_string(),
                value,
                fix: "must be zero or positive".into(),
            });
        }
    }
    Ok(())
}

fn collect_leaves(v: &Value, prefix: &str, out: &mut Vec<(String, f64)>) {
    walk_leaves(v, prefix, &mut |p, leaf| match leaf {
        Value::Number(n) => out.push((p, n.as_f64().unwrap_or(f64::NAN))),
        // serde_json writes non-finite floats as null; an Option that is None is also null.
        Value::Null if !OPTIONAL.contains(&p.as_str()) => out.push((p, f64::NAN)),
        _ => {}
    });
}

fn lookup<'a>(v: &'a Value, path: &str) -> Option<&'a Value> {
    let mut cur = v;
    for part in path.split('.') {
        cur = cur.as_object()?.get(part)?;
    }
    (!cur.is_object()).then_some(cur)
}

fn lookup_mut<'a>(v: &'a mut Value, path: &str) -> Option<&'a mut Value> {
    let mut cur = v;
    for part in path.split('.') {
        cur = cur.as_object_mut()?.get_mut(part)?;
    }
    (!cur.is_object()).then_some(cur)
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

    #[test]
    fn paths_cover_every_field_and_set_scale_work() {
        let paths = Params::paths();
        assert!(paths.contains(&"grip.z_hz".to_string()));
        assert!(paths.contains(&"integration.dt_s".to_string()));
        assert!(paths.contains(&"grip.torsional_hz".to_string()));
        let mut p = Params::default();
        p.set("grip.z_hz", 60.0).unwrap();
        assert_eq!(p.grip.z_hz, 60.0);
        p.scale("motor.speed_rpm", 0.75).unwrap();
        assert_eq!(p.motor.speed_rpm, 13500.0);
        p.scale("grip.torsional_hz", 2.0).unwrap();
        assert_eq!(p.grip.torsional_hz, Some(120.0));
        let err = p.set("grip.zhz", 1.0).unwrap_err().to_string();
        assert!(err.contains("grip.zhz") && err.contains("grip.z_hz"), "{err}");
        assert!(p.set("grip", 1.0).is_err());
    }

    #[test]
    fn set_and_scale_refuse_non_finite_values_without_panicking() {
        let mut p = Params::default();
        let e = p.set("control.kp_wcg", f64::INFINITY).unwrap_err().to_string();
        assert!(e.contains("control.kp_wcg") && e.contains("inf"), "{e}");
        let e = p.scale("motor.speed_rpm", 1e305).unwrap_err().to_string();
        assert!(e.contains("motor.speed_rpm") && e.contains("inf"), "{e}");
        // a field made non-finite directly is named when another is set
        p.mitigation.absorber_hz = f64::NAN;
        let e = p.set("grip.z_hz", 60.0).unwrap_err().to_string();
        assert!(e.contains("mitigation.absorber_hz"), "{e}");
        let e = p.scale("grip.z_hz", 2.0).unwrap_err().to_string();
        assert!(e.contains("mitigation.absorber_hz"), "{e}");
    }

    #[test]
    fn validation_names_the_field() {
        let mut p = Params::default();
        p.hammer.mass_kg = 0.0;
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("hammer.mass_kg") && e.contains('0'), "{e}");
        let mut p = Params::default();
        p.integration.dt_s = 1e-4;
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("integration.dt_s") && e.contains("floor"), "{e}");
        let mut p = Params::default();
        p.integration.window_s = 6.0;
        assert!(p.validate().unwrap_err().to_string().contains("integration.window_s"));
        let mut p = Params::default();
        p.grip.damping_ratio = -0.1;
        assert!(p.validate().unwrap_err().to_string().contains("grip.damping_ratio"));
        let mut p = Params::default();
        p.integration.dt_s = 0.0;
        assert!(p.validate().unwrap_err().to_string().contains("integration.dt_s"));
    }

    #[test]
    fn floating_anvil_parameters_have_defaults_and_checks() {
        // (their paths: every_constrained_path_is_a_parameter)
        let p = Params::default();
        assert_eq!(p.anvil.mass_kg, 0.05);
        assert_eq!(p.grip.feed_force_n, 50.0);
        let mut p = Params::default();
        p.mechanism.form = MechanismForm::FloatingAnvil;
        p.validate().unwrap();
        p.set("grip.feed_force_n", -10.0).unwrap();
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("grip.feed_force_n") && e.contains("-10"), "{e}");
        let mut p = Params::default();
        p.mechanism.form = MechanismForm::FloatingAnvil;
        p.anvil.mass_kg = 0.0;
        assert!(p.validate().unwrap_err().to_string().contains("anvil.mass_kg"));
    }

    #[test]
    fn every_constrained_path_is_a_parameter() {
        let paths = Params::paths();
        for p in POSITIVE.iter().chain(NON_NEGATIVE) {
            assert!(paths.iter().any(|q| q == p), "{p} is not a parameter path");
        }
        let mut p = Params::default();
        p.grip.torsional_hz = Some(-1.0);
        assert!(p.validate().unwrap_err().to_string().contains("grip.torsional_hz"));
    }
}
