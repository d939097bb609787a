//! The elastic elements a concept adds, read as mounts: each a body of its
//! own (an inertia m) on a linear spring-damper in the housing, with a
//! relative coordinate q (the body's motion less the housing's along the
//! element's axis). Each step of a run that records its paths
//! ([`super::Model::with_paths`]) records, for every element present, four
//! signals ([`State::mount_rec`](super::State::mount_rec)):
//!
//! - **mount force** F = k·q + b·q̇: what the element puts on the housing
//!   (the body feels −F), its preload left out;
//! - **drive** F + m·q̈: the force that moves the body relative to the
//!   housing, in the housing's frame (the mechanism's push less the inertia
//!   of the housing's own motion), so that F over the drive is the mount's
//!   transmissibility and q over the drive its receptance, whatever the
//!   housing does;
//! - **blocked force** F + m·(q̈ + a_housing): what the rest of the tool
//!   pushes the body with, the force it would put into a housing held still
//!   (zero for an absorber, which only the housing drives); F over it is the
//!   transmissibility in operation, with the housing's own motion;
//! - the deflection q, m (rad for the roll absorber).
//!
//! The mass is the one the mass matrix gives the element's coordinate: for
//! the carrier isolator the carrier and the hammer it carries (the hammer
//! rides on the carrier's cam: its lift relative to the carrier is in the
//! drive, as the mechanism's push); for the isolated handle the handle and
//! the skin of a person's hand on it (the arm behind the skin pulls on the
//! handle: in the blocked force).

use crate::params::Params;

/// The elements read as mounts (the isolated handle's mount once per axis).
pub const MOUNTS: usize = 6;
/// Signals per element and step: mount force, drive, blocked force, deflection.
pub const SIGNALS: usize = 4;
pub const CARRIER_ISOLATOR: usize = 0;
pub const AXIAL_ABSORBER: usize = 1;
pub const ROLL_ABSORBER: usize = 2;
/// The isolated handle's mount along x, y, z.
pub const HANDLE: [usize; 3] = [3, 4, 5];

/// An element as a mount: its name, what it carries, and its units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MountInfo {
    pub name: &'static str,
    /// The body on the mount, for a sentence.
    pub body: &'static str,
    /// Unit of the force signals ("N" or "N m").
    pub force_unit: &'static str,
    /// Unit of the stiffness ("N/m" or "N m/rad").
    pub stiffness_unit: &'static str,
    /// Unit of the carried inertia ("kg" or "kg m²").
    pub inertia_unit: &'static str,
}

pub const MOUNT_INFO: [MountInfo; MOUNTS] = [
    MountInfo {
        name: "carrier isolator",
        body: "the carrier (spindle, cam, spring seat) with the hammer",
        force_unit: "N",
        stiffness_unit: "N/m",
        inertia_unit: "kg",
    },
    MountInfo {
        name: "axial absorber",
        body: "the absorber's mass on the spindle axis",
        force_unit: "N",
        stiffness_unit: "N/m",
        inertia_unit: "kg",
    },
    MountInfo {
        name: "roll absorber",
        body: "the absorber's inertia about the roll axis",
        force_unit: "N m",
        stiffness_unit: "N m/rad",
        inertia_unit: "kg m²",
    },
    handle_info("isolated handle x"),
    handle_info("isolated handle y"),
    handle_info("isolated handle z"),
];

const fn handle_info(name: &'static str) -> MountInfo {
    MountInfo {
        name,
        body: "the handle with the skin of the hand that holds it",
        force_unit: "N",
        stiffness_unit: "N/m",
        inertia_unit: "kg",
    }
}

/// A mount as the parameters name it: the frequency and damping ratio it
/// is tuned to and the inertia the tuning assumes (stiffness m·(2πf)²,
/// damping 2ζ·(2πf)·m), the elements a configuration has.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NamedMount {
    pub index: usize,
    /// The named frequency, Hz, and its field.
    pub hz: f64,
    pub field: &'static str,
    pub zeta: f64,
    /// The inertia the tuning assumes, kg (kg m² for the roll absorber):
    /// carrier + hammer, the absorber's mass or inertia, the handle's mass.
    pub inertia: f64,
    /// The inertia the element carries: the tuning's, and for the isolated
    /// handle the skin of a person's hand too (it rides on the handle).
    pub carried: f64,
}

impl NamedMount {
    /// Its stiffness, N/m (N m/rad).
    pub fn stiffness(&self) -> f64 {
        let w = 2.0 * std::f64::consts::PI * self.hz;
        self.inertia * w * w
    }

    /// The elements of `p` that are mounts.
    pub fn of(p: &Params) -> Vec<NamedMount> {
        let mi = &p.mitigation;
        let mut out = vec![];
        if mi.isolator_hz > 0.0 {
            out.push(NamedMount {
                index: CARRIER_ISOLATOR,
                hz: mi.isolator_hz,
                field: "mitigation.isolator_hz",
                zeta: mi.isolator_zeta,
                inertia: mi.carrier_mass_kg + p.hammer.mass_kg,
                carried: mi.carrier_mass_kg + p.hammer.mass_kg,
            });
        }
        if mi.axial_absorber_mass_kg > 0.0 {
            out.push(NamedMount {
                index: AXIAL_ABSORBER,
                hz: mi.axial_absorber_hz,
                field: "mitigation.axial_absorber_hz",
                zeta: mi.axial_absorber_zeta,
                inertia: mi.axial_absorber_mass_kg,
                carried: mi.axial_absorber_mass_kg,
            });
        }
        if mi.absorber_inertia_kgm2 > 0.0 {
            out.push(NamedMount {
                index: ROLL_ABSORBER,
                hz: mi.absorber_hz,
                field: "mitigation.absorber_hz",
                zeta: mi.absorber_zeta,
                inertia: mi.absorber_inertia_kgm2,
                carried: mi.absorber_inertia_kgm2,
            });
        }
        if mi.handle_mass_kg > 0.0 {
            let skin = p.hand_arm().map_or([0.0; 3], |a| a.translational.map(|n| n.skin));
            let fields = [
                "mitigation.handle_x_hz",
                "mitigation.handle_y_hz",
                "mitigation.handle_z_hz",
            ];
            for (k, hz) in [mi.handle_x_hz, mi.handle_y_hz, mi.handle_z_hz].into_iter().enumerate() {
                out.push(NamedMount {
                    index: HANDLE[k],
                    hz,
                    field: fields[k],
                    zeta: mi.handle_zeta,
                    inertia: mi.handle_mass_kg,
                    carried: mi.handle_mass_kg + skin[k],
                });
            }
        }
        out
    }
}

/// The four signals of an element at a step from its mount force `force`,
/// its inertia `m`, its relative acceleration `q_acc`, the housing's
/// acceleration along the element's axis `base_acc` and its deflection `q`.
#[inline(always)]
pub(super) fn signals<T: crate::lanes::Real>(force: T, m: T, q_acc: T, base_acc: T, q: T) -> [T; SIGNALS] {
    let drive = force + m * q_acc;
    [force, drive, drive + m * base_acc, q]
}
