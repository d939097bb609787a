//! The mitigation elements that are not in the published code (axial
//! transmission share, carrier isolator, roll and axial absorbers, isolated
//! handle, the axial stroke), each field with its unit, default and range;
//! the defaults give the published behaviour bit for bit. Their rules
//! beyond the ranges are in `validate`.

use crate::params::bounds::Range;
use serde::{Deserialize, Serialize};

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
    /// mechanism rides on a free carrier of unbounded mass). (default: 1).
    pub axial_transmission: f64,
    /// Carrier isolator: natural frequency of the carrier (spindle, cam,
    /// return-spring seat, floor) plus hammer on its axial mount, Hz; 0 = no
    /// isolator (carrier rigid in the housing). Needs a momentum-consistent
    /// form: `Consistent` (the floor on the carrier) or `FloatingAnvil` (the
    /// floor on the anvil, the rear thrust face on the carrier's spindle, and
    /// the mount preloaded with the operator's push, the mean load it carries
    /// in operation, so the carrier runs centred in its mount). (default: 0).
    pub isolator_hz: f64,
    /// Carrier isolator damping ratio, -. (default: 0.2).
    pub isolator_zeta: f64,
    /// Carrier mass without the hammer, kg. (default: 0.25): a steel spindle with
    /// its planet carrier (≈ 0.15 kg), the return spring and its seat
    /// (≈ 0.05 kg) and the floor bearing race (≈ 0.05 kg) of a ½" tool of
    /// this size. Taken out of the tool's mass, not added to it.
    pub carrier_mass_kg: f64,
    /// Roll absorber: inertia on a torsional spring-damper about the housing
    /// roll axis, kg m²; 0 = none. Added to the tool. (default: 0).
    pub absorber_inertia_kgm2: f64,
    /// Roll absorber natural frequency on the housing held fixed, Hz. (default: 40).
    pub absorber_hz: f64,
    /// Roll absorber damping ratio, -. (default: 0.1).
    pub absorber_zeta: f64,
    /// Isolated handle: mass of the handle body held by the hand, kg; 0 = the
    /// hand holds the housing, as published. Taken out of the tool's mass. (default: 0).
    pub handle_mass_kg: f64,
    /// Handle mount natural frequencies (handle mass on its mount, housing
    /// held fixed, hand removed), x / y / z, Hz. (default: 200 each).
    pub handle_x_hz: f64,
    pub handle_y_hz: f64,
    pub handle_z_hz: f64,
    /// Handle mount damping ratio, -. (default: 0.2).
    pub handle_zeta: f64,
    /// Axial absorber: a mass on an axial spring-damper on the housing, on
    /// the spindle axis (where the floor blow enters), kg; 0 = none. Added to
    /// the tool along the axis; across it and in rotation it is taken as
    /// part of the housing's inertia (neglected: 0.2 kg is 6 % of the tool). (default: 0).
    pub axial_absorber_mass_kg: f64,
    /// Axial absorber natural frequency on the housing held fixed, Hz.
    /// (default: 42: the blow rate of the article's tool (`crate::arm::BLOW_RATE_HZ`)).
    pub axial_absorber_hz: f64,
    /// Axial absorber damping ratio, -. (default: 0.1).
    pub axial_absorber_zeta: f64,
    /// The axial stroke the tool has for the relative motion of an axial
    /// mount or absorber inside the gear case (an isolated carrier, an axial
    /// absorber, the floating anvil's travel on its thrust faces), m. Runs
    /// whose travel exceeds it are flagged, not refused. (default: 0.002): an
    /// assumption (no published value was found) — half the hammer's 4 mm
    /// lift (`anvil.height_m`), what a gear case of this size leaves without
    /// lengthening the tool.
    pub axial_stroke_m: f64,
}

/// The mitigation elements a tool may have: the parameter whose value
/// builds it (0 = absent), the paths of its parameters, and its name (with
/// the transform that builds it).
pub const ELEMENTS: [(&str, &[&str], &str); 4] = [
    (
        "mitigation.isolator_hz",
        &["mitigation.isolator_", "mitigation.carrier_mass_kg"],
        "a carrier isolator (AxialIsolator)",
    ),
    (
        "mitigation.absorber_inertia_kgm2",
        &["mitigation.absorber_"],
        "a roll absorber (RollAbsorber)",
    ),
    (
        "mitigation.handle_mass_kg",
        &["mitigation.handle_"],
        "an isolated handle (IsolatedHandle)",
    ),
    (
        "mitigation.axial_absorber_mass_kg",
        &["mitigation.axial_absorber_"],
        "an axial absorber (AxialAbsorber)",
    ),
];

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

/// A share of a force path: from 0 (removed) to 1 (as built).
const SHARE: Range = Range::new(0.0, false, 1.0, false)
    .with_high_fix("a transmission share lies between 0 (removed) and 1 (as published)");

/// The path of the axial transmission share (the ideal cut of `RemoveAxialImpact`).
pub const AXIAL_TRANSMISSION: &str = "mitigation.axial_transmission";

impl Mitigation {
    /// Each field's bounds (a parameter path with its range).
    pub const BOUNDS: &'static [(&'static str, Range)] = &[
        (AXIAL_TRANSMISSION, SHARE),
        ("mitigation.isolator_hz", Range::NON_NEGATIVE),
        ("mitigation.isolator_zeta", Range::DAMPING_RATIO),
        ("mitigation.carrier_mass_kg", Range::POSITIVE),
        ("mitigation.absorber_inertia_kgm2", Range::NON_NEGATIVE),
        ("mitigation.absorber_hz", Range::POSITIVE),
        ("mitigation.absorber_zeta", Range::DAMPING_RATIO),
        ("mitigation.handle_mass_kg", Range::NON_NEGATIVE),
        ("mitigation.handle_x_hz", Range::POSITIVE),
        ("mitigation.handle_y_hz", Range::POSITIVE),
        ("mitigation.handle_z_hz", Range::POSITIVE),
        ("mitigation.handle_zeta", Range::DAMPING_RATIO),
        ("mitigation.axial_absorber_mass_kg", Range::NON_NEGATIVE),
        ("mitigation.axial_absorber_hz", Range::POSITIVE),
        ("mitigation.axial_absorber_zeta", Range::DAMPING_RATIO),
        ("mitigation.axial_stroke_m", Range::POSITIVE),
    ];
}
