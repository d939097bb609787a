//! The transformations of the model a study file declares (`Transform`):
//! each mitigation an element a designer could build, the retired ones
//! that name their replacement, and `Set` / `Scale` on any parameter; how
//! each applies to the parameters, its name and the paths it names.

use super::numbers::{
    absorber_hz, absorber_inertia_kgm2, absorber_zeta, axial_absorber_hz, axial_absorber_mass_kg, axial_absorber_zeta,
    carrier_mass_kg, contact_damping_ratio, handle_hz, handle_mass_kg, handle_zeta, isolator_hz, isolator_zeta,
    kp_dwcg, kp_wcg, scale_factor, set_value, speed_gain_nms, thrust_damping_ratio, thrust_stiffness, torque_limit_nm,
};
use crate::params::{ContactLaw, MechanismForm, ParamPath, Params};
use serde::{Deserialize, Serialize};

/// designer could build; the published model's hooks stay reachable with
/// `Set` / `Scale`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Transform {
    /// The form of the striking mechanism: `Mechanism(Published)` (the
    /// article's equations, default) or `Mechanism(Consistent)` (the cam's
    /// axial reaction reaches the housing; momentum-consistent).
    Mechanism(MechanismForm),
    /// Cuts the mechanism's axial force path into the housing
    /// (`mitigation.axial_transmission = 0`): the article's main
    /// recommendation, since the z impact does not tighten the bolt. The
    /// ideal; `AxialIsolator` is the hardware. Published form: the spring's
    /// and floor's push on the housing removed; consistent form: the
    /// mechanism on a free carrier of unbounded mass. With a floating anvil
    /// it has no physical meaning (the blow reaches the housing through
    /// hardware, the faces and the seat) and is not defined: the path
    /// contributions (`paths`) give the axial blow's share instead.
    RemoveAxialImpact,
    /// Mounts the carrier (spindle, cam, return-spring seat and floor, mass
    /// `carrier_mass_kg`, default 0.25 kg) with the hammer on an axial
    /// spring-damper in the housing: natural frequency `hz` of carrier plus
    /// hammer on the mount, damping ratio `zeta`. Needs a momentum-consistent
    /// form, `Mechanism(Consistent)` or `Mechanism(FloatingAnvil)` (there the
    /// floor is on the anvil, the spindle's rear thrust face on the carrier,
    /// and the mount is preloaded with the hammer spring's preload).
    AxialIsolator {
        #[serde(deserialize_with = "isolator_hz")]
        hz: f64,
        #[serde(deserialize_with = "isolator_zeta")]
        zeta: f64,
        #[serde(default, deserialize_with = "carrier_mass_kg")]
        carrier_mass_kg: Option<f64>,
    },
    /// Compliant thrust faces for the floating anvil: the housing's front
    /// face (nose bushing) and the spindle's rear face as axial
    /// spring-dampers of `stiffness_n_per_m` (N/m, compressive only; built
    /// 2e8) with damping ratio `damping_ratio` on the anvil's mass (built
    /// 0.5). Needs `Mechanism(FloatingAnvil)`; elsewhere the anvil is fixed
    /// in the housing and the concept is not defined.
    ThrustFaces {
        #[serde(deserialize_with = "thrust_stiffness")]
        stiffness_n_per_m: f64,
        #[serde(default, deserialize_with = "thrust_damping_ratio")]
        damping_ratio: Option<f64>,
    },
    /// A tuned axial absorber: a mass (`mass_kg`, added to the tool) on an
    /// axial spring-damper on the housing's spindle axis, natural frequency
    /// `hz` with the housing held, damping ratio `zeta`. Defined in every form.
    AxialAbsorber {
        #[serde(deserialize_with = "axial_absorber_mass_kg")]
        mass_kg: f64,
        #[serde(deserialize_with = "axial_absorber_hz")]
        hz: f64,
        #[serde(deserialize_with = "axial_absorber_zeta")]
        zeta: f64,
    },
    /// A tuned roll absorber: an inertia (`inertia_kgm2`, kg m²) on a
    /// torsional spring-damper (`hz` with the housing held, damping ratio
    /// `zeta`) about the housing's roll axis, reacting on the housing.
    RollAbsorber {
        #[serde(deserialize_with = "absorber_inertia_kgm2")]
        inertia_kgm2: f64,
        #[serde(deserialize_with = "absorber_hz")]
        hz: f64,
        #[serde(deserialize_with = "absorber_zeta")]
        zeta: f64,
    },
    /// The hammer/anvil contact law (`Published`, `ClampedLinear`,
    /// `HuntCrossley`) and optionally its damping ratio (published 0.03).
    ContactModel {
        law: ContactLaw,
        #[serde(default, deserialize_with = "contact_damping_ratio")]
        damping_ratio: Option<f64>,
    },
    /// Additive motor torque from the housing roll rate (`kp_wcg`, N m s/rad)
    /// and roll acceleration (`kp_dwcg`, N m s²/rad, solved within the
    /// step), positive gains opposing housing roll; optionally a motor torque
    /// limit (N m) and the speed-loop gain (N m s/rad, published 2).
    MotorTorqueControl {
        #[serde(deserialize_with = "kp_wcg")]
        kp_wcg: f64,
        #[serde(deserialize_with = "kp_dwcg")]
        kp_dwcg: f64,
        #[serde(default, deserialize_with = "torque_limit_nm")]
        torque_limit_nm: Option<f64>,
        #[serde(default, deserialize_with = "speed_gain_nms")]
        speed_gain_nms: Option<f64>,
    },
    /// A handle body of `mass_kg` (taken out of the tool) on a spring-damper
    /// per axis between housing and hand, natural frequencies `hz` (x, y, z)
    /// of the handle on its mount, damping ratio `zeta`; the operator holds
    /// the handle and the sensor sits on it.
    IsolatedHandle {
        #[serde(deserialize_with = "handle_mass_kg")]
        mass_kg: f64,
        #[serde(deserialize_with = "handle_hz")]
        hz: (f64, f64, f64),
        #[serde(deserialize_with = "handle_zeta")]
        zeta: f64,
    },
    /// Retired: damped the housing roll against the ground. Reading it is an
    /// error that names the replacement (`RollAbsorber`, `ContactModel`).
    RotationalDamping(#[serde(deserialize_with = "retired_rotational_damping")] Retired),
    /// Retired: scaled the operator's own hand. Reading it is an error that
    /// names the replacement (`IsolatedHandle`, or `Scale` on `grip.*` for
    /// another operator).
    HandleImpedance(#[serde(deserialize_with = "retired_handle_impedance")] Retired),
    /// Sets any parameter by its documented path.
    Set {
        path: ParamPath,
        #[serde(deserialize_with = "set_value")]
        value: f64,
    },
    /// Multiplies any parameter by a factor.
    Scale {
        path: ParamPath,
        #[serde(deserialize_with = "scale_factor")]
        factor: f64,
    },
}

/// The transformations that are retired: read only to say what replaces
/// them, never offered as a name to use.
pub const RETIRED: [&str; 2] = ["RotationalDamping", "HandleImpedance"];

/// The named families of concepts a designer asks about (the brief's
/// "decouple the axial hammer blow, add rotational damping, use the motor to
/// cancel housing roll, soften the handle").
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum ConceptFamily {
    AxialDecoupling,
    RotationalDamping,
    MotorTorqueControl,
    HandleImpedance,
}

impl ConceptFamily {
    /// The family's name as the report writes it.
    pub fn name(self) -> &'static str {
        match self {
            ConceptFamily::AxialDecoupling => "axial decoupling",
            ConceptFamily::RotationalDamping => "rotational damping",
            ConceptFamily::MotorTorqueControl => "motor-torque control",
            ConceptFamily::HandleImpedance => "handle impedance",
        }
    }

    /// The family a parameter path belongs to, by the element it sets.
    fn of_path(path: &str) -> Option<ConceptFamily> {
        const BY_PREFIX: [(&str, ConceptFamily); 8] = [
            ("mitigation.axial_", ConceptFamily::AxialDecoupling),
            ("mitigation.isolator_", ConceptFamily::AxialDecoupling),
            ("mitigation.carrier_", ConceptFamily::AxialDecoupling),
            ("anvil.thrust_", ConceptFamily::AxialDecoupling),
            ("mitigation.absorber_", ConceptFamily::RotationalDamping),
            ("impact.", ConceptFamily::RotationalDamping),
            ("control.", ConceptFamily::MotorTorqueControl),
            ("mitigation.handle_", ConceptFamily::HandleImpedance),
        ];
        BY_PREFIX
            .iter()
            .find(|(prefix, _)| path.starts_with(prefix))
            .map(|(_, f)| *f)
            .or_else(|| path.starts_with("grip.").then_some(ConceptFamily::HandleImpedance))
    }
}

impl Transform {
    /// The concept family the transform's hardware belongs to (`None`: a
    /// change of the model, not a concept, e.g. `Mechanism`).
    pub fn family(&self) -> Option<ConceptFamily> {
        match self {
            Transform::RemoveAxialImpact
            | Transform::AxialIsolator { .. }
            | Transform::ThrustFaces { .. }
            | Transform::AxialAbsorber { .. } => Some(ConceptFamily::AxialDecoupling),
            Transform::RollAbsorber { .. } | Transform::ContactModel { .. } => Some(ConceptFamily::RotationalDamping),
            Transform::MotorTorqueControl { .. } => Some(ConceptFamily::MotorTorqueControl),
            Transform::IsolatedHandle { .. } => Some(ConceptFamily::HandleImpedance),
            Transform::Set { path, .. } | Transform::Scale { path, .. } => ConceptFamily::of_path(path.as_str()),
            Transform::Mechanism(_) | Transform::RotationalDamping(_) | Transform::HandleImpedance(_) => None,
        }
    }
}

/// A retired transformation: no value of it exists.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Retired {}

fn retired_rotational_damping<'de, D: serde::Deserializer<'de>>(_: D) -> Result<Retired, D::Error> {
    Err(serde::de::Error::custom(
        "RotationalDamping is retired: its roll damper reacted against the ground, which a hand-held tool cannot do. \
         Use RollAbsorber(inertia_kgm2: …, hz: …, zeta: …) for the housing roll, and \
         ContactModel(law: ClampedLinear, damping_ratio: Some(…)) for the hammer/anvil contact",
    ))
}

fn retired_handle_impedance<'de, D: serde::Deserializer<'de>>(_: D) -> Result<Retired, D::Error> {
    Err(serde::de::Error::custom(
        "HandleImpedance is retired: it scaled the operator's own hand, i.e. modelled a different operator, not a different tool. \
         Use IsolatedHandle(mass_kg: …, hz: (x, y, z), zeta: …) for a handle on a mount, \
         Scale(path: \"grip.x_hz\", factor: …) for another operator, and Set(path: \"grip.horizontal_m\", …) to move the grip",
    ))
}

impl Transform {
    /// Applies the transformation to `p`.
    pub fn apply(&self, p: &mut Params) -> Result<(), crate::error::ParamError> {
        match self {
            Transform::Mechanism(form) => p.mechanism.form = *form,
            Transform::RemoveAxialImpact => p.mitigation.axial_transmission = 0.0,
            Transform::AxialIsolator {
                hz,
                zeta,
                carrier_mass_kg,
            } => {
                p.mitigation.isolator_hz = *hz;
                p.mitigation.isolator_zeta = *zeta;
                if let Some(m) = carrier_mass_kg {
                    p.mitigation.carrier_mass_kg = *m;
                }
            }
            Transform::ThrustFaces {
                stiffness_n_per_m,
                damping_ratio,
            } => {
                p.anvil.thrust_stiffness_n_per_m = *stiffness_n_per_m;
                if let Some(z) = damping_ratio {
                    p.anvil.thrust_damping_ratio = *z;
                }
            }
            Transform::AxialAbsorber { mass_kg, hz, zeta } => {
                p.mitigation.axial_absorber_mass_kg = *mass_kg;
                p.mitigation.axial_absorber_hz = *hz;
                p.mitigation.axial_absorber_zeta = *zeta;
            }
            Transform::RollAbsorber { inertia_kgm2, hz, zeta } => {
                p.mitigation.absorber_inertia_kgm2 = *inertia_kgm2;
                p.mitigation.absorber_hz = *hz;
                p.mitigation.absorber_zeta = *zeta;
            }
            Transform::ContactModel { law, damping_ratio } => {
                p.impact.law = *law;
                if let Some(z) = damping_ratio {
                    p.impact.damping_ratio = *z;
                }
            }
            Transform::MotorTorqueControl {
                kp_wcg,
                kp_dwcg,
                torque_limit_nm,
                speed_gain_nms,
            } => {
                p.control.kp_wcg = *kp_wcg;
                p.control.kp_dwcg = *kp_dwcg;
                if torque_limit_nm.is_some() {
                    p.control.torque_limit_nm = *torque_limit_nm;
                }
                if let Some(k) = speed_gain_nms {
                    p.control.speed_gain_nms = *k;
                }
            }
            Transform::IsolatedHandle { mass_kg, hz, zeta } => {
                let m = &mut p.mitigation;
                m.handle_mass_kg = *mass_kg;
                (m.handle_x_hz, m.handle_y_hz, m.handle_z_hz) = *hz;
                m.handle_zeta = *zeta;
            }
            Transform::RotationalDamping(r) | Transform::HandleImpedance(r) => match *r {},
            Transform::Set { path, value } => p.set(path.as_str(), *value)?,
            Transform::Scale { path, factor } => p.scale(path.as_str(), *factor)?,
        }
        Ok(())
    }

    /// The transformation's name as the study file writes it.
    pub fn name(&self) -> &'static str {
        match self {
            Transform::Mechanism(_) => "Mechanism",
            Transform::RemoveAxialImpact => "RemoveAxialImpact",
            Transform::AxialIsolator { .. } => "AxialIsolator",
            Transform::RollAbsorber { .. } => "RollAbsorber",
            Transform::ThrustFaces { .. } => "ThrustFaces",
            Transform::AxialAbsorber { .. } => "AxialAbsorber",
            Transform::ContactModel { .. } => "ContactModel",
            Transform::MotorTorqueControl { .. } => "MotorTorqueControl",
            Transform::IsolatedHandle { .. } => "IsolatedHandle",
            Transform::RotationalDamping(_) => "RotationalDamping",
            Transform::HandleImpedance(_) => "HandleImpedance",
            Transform::Set { .. } => "Set",
            Transform::Scale { .. } => "Scale",
        }
    }

    /// Parameter paths the transformation names (for error locations).
    pub fn paths(&self) -> Vec<&str> {
        match self {
            Transform::Set { path, .. } | Transform::Scale { path, .. } => vec![path.as_str()],
            _ => vec![],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::expand::spec::LhsDim;

    #[test]
    fn numbers_are_refused_at_their_position() {
        let e = ron::from_str::<Transform>("RollAbsorber(inertia_kgm2: 0.003,\n hz: NaN, zeta: 0.1)").unwrap_err();
        assert_eq!(e.span.start.line, 2, "{e}");
        assert!(e.code.to_string().contains("`RollAbsorber.hz` = NaN"), "{e}");
        let e = ron::from_str::<Transform>("IsolatedHandle(mass_kg: 0.3, hz: (1, 2, inf), zeta: 0)").unwrap_err();
        assert!(e.code.to_string().contains("`IsolatedHandle.hz.z` = inf"), "{e}");
        let e = ron::from_str::<LhsDim>("LhsDim(path: \"tip.hz\", low: 5, high: 5)").unwrap_err();
        assert!(e.code.to_string().contains("low < high"), "{e}");
        let ok: Transform = ron::from_str("MotorTorqueControl(kp_wcg: -1, kp_dwcg: 0.01)").unwrap();
        assert_eq!(ok.name(), "MotorTorqueControl");
    }

    #[test]
    fn every_concept_belongs_to_its_named_family() {
        use ConceptFamily::*;
        let family = |t: &str| ron::from_str::<Transform>(t).unwrap().family();
        assert_eq!(family("RemoveAxialImpact"), Some(AxialDecoupling));
        assert_eq!(family("AxialIsolator(hz: 40, zeta: 0.2)"), Some(AxialDecoupling));
        assert_eq!(family("ThrustFaces(stiffness_n_per_m: 2e7)"), Some(AxialDecoupling));
        assert_eq!(
            family("AxialAbsorber(mass_kg: 0.2, hz: 42, zeta: 0.1)"),
            Some(AxialDecoupling)
        );
        assert_eq!(
            family("RollAbsorber(inertia_kgm2: 0.003, hz: 60, zeta: 0.1)"),
            Some(RotationalDamping)
        );
        assert_eq!(family("ContactModel(law: ClampedLinear)"), Some(RotationalDamping));
        assert_eq!(
            family("MotorTorqueControl(kp_wcg: 1, kp_dwcg: 0)"),
            Some(MotorTorqueControl)
        );
        assert_eq!(
            family("IsolatedHandle(mass_kg: 0.3, hz: (60, 60, 60), zeta: 0.2)"),
            Some(HandleImpedance)
        );
        // a Set or Scale by the element its path sets
        assert_eq!(
            family("Set(path: \"mitigation.axial_transmission\", value: 0.5)"),
            Some(AxialDecoupling)
        );
        assert_eq!(family("Scale(path: \"grip.z_hz\", factor: 0.5)"), Some(HandleImpedance));
        assert_eq!(
            family("Set(path: \"control.kp_wcg\", value: 10)"),
            Some(MotorTorqueControl)
        );
        assert_eq!(
            family("Set(path: \"impact.damping_ratio\", value: 0.1)"),
            Some(RotationalDamping)
        );
        // a change of the model is no concept
        assert_eq!(family("Mechanism(Consistent)"), None);
        assert_eq!(family("Set(path: \"tip.hz\", value: 100)"), None);
        assert_eq!(
            [AxialDecoupling, RotationalDamping, MotorTorqueControl, HandleImpedance].map(ConceptFamily::name),
            [
                "axial decoupling",
                "rotational damping",
                "motor-torque control",
                "handle impedance"
            ]
        );
    }
}
