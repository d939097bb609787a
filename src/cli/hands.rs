//! `mitigate hands`: the driving-point impedance each operator presents at
//! the grip, per tool axis and one-third-octave band (10–500 Hz), beside the
//! range people present at the blow rate.

use anyhow::{Context, Result};
use clap::Args;
use mitigate::arm::{
    human_impedance_range, impedance_bands_hz, modulus_phase, BASICENTRIC, BLOW_RATE_HZ, ROTATIONAL_MEASURED_HZ,
};
use mitigate::params::Params;
use mitigate::presets::{self, Person};
use std::path::PathBuf;

#[derive(Args)]
pub struct HandsArgs {
    /// A study file: every operator of its populations (each form's too).
    /// Without one: the article's five spring hands and the default person.
    study: Option<PathBuf>,
    /// One person instead: grip force and push force in N, optionally the subject factor.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "GRIP,PUSH[,FACTOR]",
        conflicts_with = "study"
    )]
    operator: Option<Vec<f64>>,
    /// Print JSON instead of tables.
    #[arg(long)]
    json: bool,
}

/// One operator's impedance.
#[derive(serde::Serialize)]
struct OperatorJson {
    /// The form whose population holds it (empty: the study's).
    form: String,
    name: String,
    /// `person` (a hand-arm with mass) or `springs` (the article's spring hand).
    kind: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    grip_force_n: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    push_force_n: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    subject_factor: Option<f64>,
    /// Grip frequencies x, y, z (Hz) and damping ratio of a spring hand.
    #[serde(skip_serializing_if = "Option::is_none")]
    grip_hz: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    damping_ratio: Option<f64>,
    /// Whether |Z| at the blow rate lies within people's range on every axis.
    human: bool,
    /// A person's postural hold (`mitigate::arm::Hold`): what it adds below
    /// the chains' measured band.
    #[serde(skip_serializing_if = "Option::is_none")]
    hold: Option<HoldJson>,
    bands: Vec<BandJson>,
}

#[derive(serde::Serialize)]
struct HoldJson {
    /// The posture it is set by: horizontal distance ankles–handle, m, and the re-levelling time, s.
    horizontal_distance_m: f64,
    relevel_s: f64,
    /// Roll spring about the spindle, N m/rad, and its damping, N m s/rad.
    roll_stiffness_nm_per_rad: f64,
    roll_damping_nms_per_rad: f64,
    /// Re-levelling gains: on the roll, N m/(rad s); on the grip's height, N/(m s).
    relevel_roll_nm_per_rad_s: f64,
    relevel_y_n_per_m_s: f64,
}

#[derive(serde::Serialize)]
struct BandJson {
    f_hz: f64,
    /// |Z| (N s/m) and phase (degrees) on x, y, z (a person: chains and hold together).
    modulus_nspm: [f64; 3],
    phase_deg: [f64; 3],
    /// A person: |Z| of the hand-arm chains alone, N s/m (without the hold).
    #[serde(skip_serializing_if = "Option::is_none")]
    chain_modulus_nspm: Option<[f64; 3]>,
    /// A person: per axis, whether the band lies outside the frequencies its
    /// chain was measured over (`measured_hz`), where the fit extrapolates.
    #[serde(skip_serializing_if = "Option::is_none")]
    extrapolated: Option<[bool; 3]>,
}

#[derive(serde::Serialize)]
struct HandsJson {
    blow_rate_hz: f64,
    /// The basicentric axis of each tool axis x, y, z.
    basicentric: [&'static str; 3],
    /// The range of |Z| people present at the blow rate, per axis, N s/m.
    human_range_nspm: [[f64; 2]; 3],
    /// The frequencies each axis's chain was measured and fitted over, Hz
    /// (a person's bands outside it extrapolate), and the rotational chains'.
    measured_hz: [[f64; 2]; 3],
    rotational_measured_hz: [f64; 2],
    operators: Vec<OperatorJson>,
}

fn operators(a: &HandsArgs) -> Result<Vec<(String, String, Params)>> {
    if let Some(o) = &a.operator {
        let point = match o.as_slice() {
            [g, p] => [*g, *p, 1.0],
            [g, p, f] => [*g, *p, *f],
            _ => return Err(super::InputError("--operator needs GRIP,PUSH[,FACTOR] (N, N, -)".into()).into()),
        };
        let person = Person::operator(point)?;
        let mut p = presets::preset("fixed-anvil")?;
        person.apply(&mut p);
        return Ok(vec![(String::new(), person.name, p)]);
    }
    match &a.study {
        Some(path) => {
            let file =
                mitigate::study::expand::read_study(path).with_context(|| format!("reading {}", path.display()))?;
            Ok(mitigate::study::expand::operators(&file)?)
        }
        None => {
            let base = presets::preset("fixed-anvil")?;
            let mut out = vec![];
            for h in presets::table3_hands() {
                let mut p = base.clone();
                h.apply(&mut p);
                out.push((String::new(), h.name.clone(), p));
            }
            let person = Person {
                name: "default person".into(),
                grip_force_n: mitigate::arm::DEFAULT_GRIP_FORCE_N,
                push_force_n: 50.0,
                subject_factor: 1.0,
            };
            let mut p = base;
            person.apply(&mut p);
            out.push((String::new(), person.name, p));
            Ok(out)
        }
    }
}

fn describe(form: String, name: String, p: &Params) -> OperatorJson {
    let person = p.operator.is_person();
    let human = (0..3).all(|k| {
        let (lo, hi) = human_impedance_range(k, BLOW_RATE_HZ);
        let z = p.hand_impedance(k, BLOW_RATE_HZ).norm();
        z >= lo && z <= hi
    });
    let bands = impedance_bands_hz()
        .iter()
        .map(|&f| {
            let zp: [(f64, f64); 3] = std::array::from_fn(|k| modulus_phase(p.hand_impedance(k, f)));
            BandJson {
                f_hz: f,
                modulus_nspm: zp.map(|z| z.0),
                phase_deg: zp.map(|z| z.1),
                chain_modulus_nspm: p
                    .hand_arm()
                    .map(|a| std::array::from_fn(|k| a.translational[k].impedance(f).norm())),
                extrapolated: person.then(|| {
                    BASICENTRIC.map(|b| {
                        let (lo, hi) = b.measured_hz();
                        f < lo || f > hi
                    })
                }),
            }
        })
        .collect();
    OperatorJson {
        form,
        name,
        kind: if person { "person" } else { "springs" },
        grip_force_n: person.then_some(p.operator.grip_force_n),
        push_force_n: person.then_some(p.grip.feed_force_n),
        subject_factor: person.then_some(p.operator.subject_factor),
        grip_hz: (!person).then_some([p.grip.x_hz, p.grip.y_hz, p.grip.z_hz]),
        damping_ratio: (!person).then_some(p.grip.damping_ratio),
        human,
        hold: p.hand_arm().map(|a| HoldJson {
            horizontal_distance_m: p.posture.horizontal_distance_m,
            relevel_s: p.posture.relevel_s,
            roll_stiffness_nm_per_rad: a.hold.k_roll,
            roll_damping_nms_per_rad: a.hold.c_roll,
            relevel_roll_nm_per_rad_s: a.hold.ki_roll,
            relevel_y_n_per_m_s: a.hold.ki_y,
        }),
        bands,
    }
}

pub fn hands(a: HandsArgs) -> Result<u8> {
    let out = HandsJson {
        blow_rate_hz: BLOW_RATE_HZ,
        basicentric: BASICENTRIC.map(|b| b.name()),
        human_range_nspm: std::array::from_fn(|k| {
            let (lo, hi) = human_impedance_range(k, BLOW_RATE_HZ);
            [lo, hi]
        }),
        measured_hz: BASICENTRIC.map(|b| {
            let (lo, hi) = b.measured_hz();
            [lo, hi]
        }),
        rotational_measured_hz: [ROTATIONAL_MEASURED_HZ.0, ROTATIONAL_MEASURED_HZ.1],
        operators: operators(&a)?.into_iter().map(|(f, n, p)| describe(f, n, &p)).collect(),
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(0);
    }
    let r = out.human_range_nspm;
    println!(
        "driving-point impedance at the grip; tool x, y, z = basicentric {}, {}, {}",
        out.basicentric[0], out.basicentric[1], out.basicentric[2]
    );
    println!(
        "people present at the blow rate ({} Hz): x {:.0}–{:.0}, y {:.0}–{:.0}, z {:.0}–{:.0} N s/m",
        BLOW_RATE_HZ, r[0][0], r[0][1], r[1][0], r[1][1], r[2][0], r[2][1]
    );
    if out.operators.iter().any(|o| o.grip_force_n.is_some()) {
        let m = out.measured_hz;
        println!(
            "a person's chains were measured over x {}–{} Hz, y {}–{} Hz, z {}–{} Hz (the roll restraint {}–{} Hz); \
             a value marked * lies outside its axis's range: the fit extrapolates there",
            m[0][0],
            m[0][1],
            m[1][0],
            m[1][1],
            m[2][0],
            m[2][1],
            out.rotational_measured_hz[0],
            out.rotational_measured_hz[1]
        );
    }
    for o in &out.operators {
        let what = match (o.grip_force_n, o.grip_hz) {
            (Some(g), _) => format!(
                "person: grip {} N, push {} N, subject factor {}",
                trim(g),
                trim(o.push_force_n.unwrap_or(0.0)),
                trim(o.subject_factor.unwrap_or(1.0))
            ),
            (None, Some(hz)) => format!(
                "spring hand: {}/{}/{} Hz on the whole tool, damping ratio {}",
                trim(hz[0]),
                trim(hz[1]),
                trim(hz[2]),
                trim(o.damping_ratio.unwrap_or(0.0))
            ),
            _ => String::new(),
        };
        let form = if o.form.is_empty() {
            String::new()
        } else {
            format!(" [form {}]", o.form)
        };
        println!();
        println!(
            "{}{form} ({what}){}",
            o.name,
            if o.human {
                ""
            } else {
                " — not within people's range at the blow rate"
            }
        );
        println!(
            "  {:>6}  {:>9}  {:>7}  {:>9}  {:>7}  {:>9}  {:>7}",
            "f Hz", "|Z| x", "phase", "|Z| y", "phase", "|Z| z", "phase"
        );
        for b in &o.bands {
            let mark = |k: usize| if b.extrapolated.is_some_and(|e| e[k]) { "*" } else { " " };
            println!(
                "  {:>6}  {:>9.1}{} {:>6.1}°  {:>9.1}{} {:>6.1}°  {:>9.1}{} {:>6.1}°",
                trim(b.f_hz),
                b.modulus_nspm[0],
                mark(0),
                b.phase_deg[0],
                b.modulus_nspm[1],
                mark(1),
                b.phase_deg[1],
                b.modulus_nspm[2],
                mark(2),
                b.phase_deg[2]
            );
        }
    }
    Ok(0)
}

/// A number at its shortest round-trip form, whole numbers without a point.
fn trim(v: f64) -> String {
    format!("{v}")
}
