//! `mitigate simulate`: one configuration, its metrics (and with
//! `--trajectory` its time history, with `--error-estimate` its
//! discretization error).

use super::metrics::{metrics_config, print_metrics, MetricArgs};
use super::InputError;
use anyhow::Result;
use clap::Args;
use mitigate::metrics::{Metrics, MetricsConfig};
use mitigate::model::SimSummary;
use mitigate::params::{IntegrationScheme, MechanismForm, Params};
use mitigate::presets::Setup;
use mitigate::simulation::Outcome;
use mitigate::trajectory::TrajectoryWriter;
use std::path::PathBuf;
use std::time::Instant;

/// `--mechanism`.
#[derive(Clone, Copy, clap::ValueEnum)]
enum MechanismArg {
    Published,
    Consistent,
    FloatingAnvil,
}

impl From<MechanismArg> for MechanismForm {
    fn from(m: MechanismArg) -> Self {
        match m {
            MechanismArg::Published => MechanismForm::Published,
            MechanismArg::Consistent => MechanismForm::Consistent,
            MechanismArg::FloatingAnvil => MechanismForm::FloatingAnvil,
        }
    }
}

/// `--orientation`.
#[derive(Clone, Copy, clap::ValueEnum)]
enum OrientationArg {
    SpindleDown,
    HandleDown,
    Weightless,
}

impl From<OrientationArg> for mitigate::params::Orientation {
    fn from(o: OrientationArg) -> Self {
        match o {
            OrientationArg::SpindleDown => mitigate::params::Orientation::SpindleDown,
            OrientationArg::HandleDown => mitigate::params::Orientation::HandleDown,
            OrientationArg::Weightless => mitigate::params::Orientation::Weightless,
        }
    }
}

/// `--scheme`.
#[derive(Clone, Copy, clap::ValueEnum)]
enum SchemeArg {
    Published,
    Converged,
}

impl From<SchemeArg> for IntegrationScheme {
    fn from(m: SchemeArg) -> Self {
        match m {
            SchemeArg::Published => IntegrationScheme::PublishedEuler,
            SchemeArg::Converged => IntegrationScheme::Converged,
        }
    }
}

#[derive(Args)]
pub struct SimulateArgs {
    /// Preset (see `mitigate presets`). The default, `appendix`, is Appendix
    /// A exactly as published: its loaded anvil turns freely and the tool
    /// does not hammer (blow rate 0); the article's measured test condition is
    /// `fixed-anvil`.
    #[arg(long)]
    preset: Option<String>,
    /// Hand model sample-1 … sample-5 (Table 3: the article's spring hands).
    #[arg(long, conflicts_with_all = ["grip_hz", "operator"])]
    hand: Option<String>,
    /// Grip frequencies x,y,z in Hz (a spring hand).
    #[arg(long, value_delimiter = ',', value_name = "X,Y,Z", conflicts_with = "operator")]
    grip_hz: Option<Vec<f64>>,
    /// A person holds the tool: grip force and push force in N and, optionally,
    /// the subject factor (KIT hand-arm with mass; grip 70–95 N, push 30–65 N,
    /// factor 0.55–1.82, default 1).
    #[arg(long, value_delimiter = ',', value_name = "GRIP,PUSH[,FACTOR]")]
    operator: Option<Vec<f64>>,
    /// Parameter override group.field=value (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    sets: Vec<String>,
    /// Striking mechanism: `published` (the article's equations),
    /// `consistent` (the cam's axial reaction reaches the housing) or
    /// `floating-anvil` (consistent, the floor blow on an axial anvil that
    /// bears on the housing's thrust faces or the work).
    #[arg(long, value_enum)]
    mechanism: Option<MechanismArg>,
    /// Time stepping: `published` (the article's explicit Euler, default) or
    /// `converged` (semi-implicit Euler with the contacts located in the step).
    #[arg(long, value_enum)]
    scheme: Option<SchemeArg>,
    /// The tool in gravity: `spindle-down` (the article's test, and what a
    /// study runs by default: z vertical, socket down), `handle-down` or
    /// `weightless` (the default here: the presets are the published code,
    /// which has no gravity). Any direction: --set posture.down_x=…,
    /// posture.down_y=…, posture.down_z=… with posture.gravity_m_per_s2=9.80665.
    #[arg(long, value_enum)]
    orientation: Option<OrientationArg>,
    /// Rerun at dt/2 (and dt/4) and estimate each metric's discretization error.
    #[arg(long)]
    error_estimate: bool,
    /// Say where the vibration comes from: each transfer path's share of
    /// every axis and of a_hv (not with --trajectory).
    #[arg(long, conflicts_with = "trajectory")]
    paths: bool,
    /// Step levels of the error estimate: 3 (dt, dt/2, dt/4) or 2.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(2..=3))]
    error_levels: u8,
    /// Simulated time, s (default 5.5).
    #[arg(long)]
    duration: Option<f64>,
    /// Analysis window at the end, s (default 5 s, or 10/11 of a shorter --duration).
    #[arg(long)]
    window: Option<f64>,
    /// Stream a time history to FILE.csv or FILE.parquet.
    #[arg(long)]
    trajectory: Option<PathBuf>,
    /// Replace an existing --trajectory file that mitigate did not write.
    #[arg(long, requires = "trajectory")]
    force: bool,
    /// Write one trajectory row every N steps.
    #[arg(long, default_value_t = 1)]
    every: u64,
    /// Run even when the run is estimated to take longer than an hour (a
    /// run that cannot fit in memory is refused whatever this says).
    #[arg(long)]
    yes: bool,
    #[command(flatten)]
    metrics: MetricArgs,
}

/// The simulate arguments as the library's setup (CLI syntax checked here,
/// the rules that combine them in `presets::Setup`).
fn setup(a: &SimulateArgs) -> Result<Setup> {
    let grip_hz = match &a.grip_hz {
        None => None,
        Some(g) => Some(<[f64; 3]>::try_from(g.as_slice()).map_err(|_| {
            InputError(format!(
                "--grip-hz needs three frequencies x,y,z in Hz, got {}",
                g.len()
            ))
        })?),
    };
    let person = match a.operator.as_deref() {
        None => None,
        Some(&[grip, push]) => Some([grip, push, 1.0]),
        Some(&[grip, push, factor]) => Some([grip, push, factor]),
        Some(o) => {
            return Err(InputError(format!(
                "--operator needs GRIP,PUSH[,FACTOR] (N, N, -), got {} values",
                o.len()
            ))
            .into())
        }
    };
    let mut sets = vec![];
    for s in &a.sets {
        let (path, value) = s
            .split_once('=')
            .ok_or_else(|| InputError(format!("--set {s}: write group.field=value, e.g. --set grip.z_hz=60")))?;
        let v: f64 = value
            .trim()
            .parse()
            .map_err(|_| InputError(format!("--set {s}: `{value}` is not a number")))?;
        sets.push((path.trim().to_string(), v));
    }
    Ok(Setup {
        preset: preset_of(a).to_string(),
        hand: a.hand.clone(),
        grip_hz,
        person,
        mechanism: a.mechanism.map(Into::into),
        scheme: a.scheme.map(Into::into),
        orientation: a.orientation.map(Into::into),
        sets,
        duration_s: a.duration,
        window_s: a.window,
    })
}

/// `simulate --json`: the run's identity and summary, then its metrics.
#[derive(serde::Serialize)]
struct SimulateJson<'a> {
    preset: &'a str,
    hand: &'a str,
    steps: u64,
    wall_s: f64,
    ns_per_step: f64,
    duration_s: f64,
    blows_in_window: u64,
    mean_motor_rpm: f64,
    max_hammer_lift_m: f64,
    max_floor_penetration_m: f64,
    max_impact_penetration_m: f64,
    mechanism: MechanismForm,
    housing_axial_force_mean_n: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    isolator_travel_mm: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    handle_travel_mm: Option<f64>,
    #[serde(flatten)]
    tightening: mitigate::simulation::Tightening,
    scheme: IntegrationScheme,
    #[serde(skip_serializing_if = "Option::is_none")]
    errors: Option<mitigate::simulation::ErrorBars>,
    #[serde(skip_serializing_if = "Option::is_none")]
    paths: Option<&'a Vec<mitigate::simulation::PathContribution>>,
    #[serde(flatten)]
    metrics: &'a Metrics,
}

/// The preset when none is given: Appendix A as published.
const DEFAULT_PRESET: &str = "appendix";

fn preset_of(a: &SimulateArgs) -> &str {
    a.preset.as_deref().unwrap_or(DEFAULT_PRESET)
}

/// What the defaults chose, said on stderr, with what a study's Answer
/// runs instead: the run is the published code unless told otherwise.
fn tell_defaults(a: &SimulateArgs, p: &Params) {
    if a.preset.is_none() {
        eprintln!(
            "note: --preset {DEFAULT_PRESET} (the default): Appendix A as published, whose loaded anvil turns freely, \
             so the tool does not hammer (blow rate 0); the article's measured test is --preset fixed-anvil"
        );
    }
    if a.mechanism.is_none() && p.mechanism.form == MechanismForm::Published {
        eprintln!(
            "note: the published equations (the default, --mechanism published): compared with the article's \
             measured operators (Table 2) they are rejected (docs/forms-and-validation.md); a study's Answer runs \
             the momentum-consistent forms (--mechanism floating-anvil or consistent) with a person \
             (--operator GRIP,PUSH) in gravity (--orientation spindle-down)"
        );
    }
}

pub fn simulate(a: SimulateArgs) -> Result<u8> {
    let cfg = metrics_config(&a.metrics)?;
    let (p, hand) = setup(&a)?.resolve()?;
    tell_defaults(&a, &p);
    if a.every == 0 {
        return Err(InputError("--every 0: give a positive step count".into()).into());
    }
    check_size(&a, &p, &cfg)?;
    let t0 = Instant::now();
    let outcome = run_once(&a, &p, &cfg)?;
    let wall_s = t0.elapsed().as_secs_f64();
    let errors = if a.error_estimate {
        Some(mitigate::simulation::error_bars(
            &p,
            &cfg,
            a.metrics.daily_hours,
            a.error_levels,
            &outcome,
        )?)
    } else {
        None
    };
    if a.metrics.json {
        print_json(&a, &hand, &p, &outcome, wall_s, errors)?;
    } else {
        print_summary(&a, &hand, &p, &outcome, wall_s, errors.as_ref());
    }
    Ok(0)
}

/// The guard of `run`, for one run: refused when it cannot fit in memory,
/// and beyond an hour only with `--yes`; nothing is run or written then.
fn check_size(a: &SimulateArgs, p: &Params, cfg: &MetricsConfig) -> Result<()> {
    use mitigate::study::expand::budget::{error_estimate_factor, machine_memory_bytes, Estimate};
    let e = Estimate::of_run(p, cfg, error_estimate_factor(a.error_estimate, a.error_levels));
    let fix = "give a larger integration.dt_s (--set integration.dt_s=…), a shorter --duration or --window";
    if let Some(why) = e.why_not_fits(machine_memory_bytes()) {
        return Err(InputError(format!("the run needs {why}; {fix}; nothing was run")).into());
    }
    if let (Some(why), false) = (e.needs_confirmation(), a.yes) {
        return Err(InputError(format!(
            "the run would need {} ({why}); nothing was run: {fix}, or --yes if that is intended",
            e.describe()
        ))
        .into());
    }
    Ok(())
}

/// The simulation, streaming its time history to `--trajectory` when given.
fn run_once(a: &SimulateArgs, p: &Params, cfg: &MetricsConfig) -> Result<Outcome> {
    Ok(match &a.trajectory {
        Some(path) => {
            let mut w = TrajectoryWriter::create(path, a.every, a.force)?;
            let o = match mitigate::simulation::run_with(p, cfg, a.metrics.daily_hours, &mut w) {
                Ok(o) => o,
                Err(e) => {
                    // a failed run leaves an earlier trajectory as it was
                    w.abandon();
                    return Err(anyhow::Error::new(e).context(format!(
                        "the trajectory of the failed run was not kept; {} is as it was",
                        path.display()
                    )));
                }
            };
            let rows = w.finish()?;
            if !a.metrics.json {
                eprintln!("trajectory: {rows} rows written to {}", path.display());
            }
            o
        }
        None if a.paths => mitigate::simulation::run_paths(p, cfg, a.metrics.daily_hours)?,
        None => mitigate::simulation::run(p, cfg, a.metrics.daily_hours)?,
    })
}

/// `--json`: one object, the run's identity and summary, then its metrics.
fn print_json(
    a: &SimulateArgs,
    hand: &str,
    p: &Params,
    outcome: &Outcome,
    wall_s: f64,
    errors: Option<mitigate::simulation::ErrorBars>,
) -> Result<()> {
    let s: &SimSummary = &outcome.summary;
    let v = SimulateJson {
        preset: preset_of(a),
        hand,
        steps: s.steps,
        wall_s,
        ns_per_step: wall_s / s.steps as f64 * 1e9,
        duration_s: p.integration.duration_s,
        blows_in_window: s.blows_in_window,
        mean_motor_rpm: s.mean_motor_rpm,
        max_hammer_lift_m: s.max_hammer_lift_m,
        max_floor_penetration_m: s.max_floor_penetration_m,
        max_impact_penetration_m: s.max_impact_penetration_m,
        mechanism: p.mechanism.form,
        housing_axial_force_mean_n: s.housing_axial_force_mean_n,
        isolator_travel_mm: s.isolator_travel_mm,
        handle_travel_mm: s.handle_travel_mm,
        tightening: outcome.tightening(),
        scheme: p.integration.scheme,
        errors,
        paths: outcome.paths.as_ref(),
        metrics: &outcome.metrics,
    };
    println!("{}", serde_json::to_string(&v)?);
    Ok(())
}

/// The summary for a reader: the run, the blows and the joint, the
/// mechanism, the metrics, the scheme and (when estimated) the errors.
fn print_summary(
    a: &SimulateArgs,
    hand: &str,
    p: &Params,
    outcome: &Outcome,
    wall_s: f64,
    errors: Option<&mitigate::simulation::ErrorBars>,
) {
    let s: &SimSummary = &outcome.summary;
    println!(
        "{} with {hand}: {} steps in {wall_s:.3} s ({:.1} ns/step)",
        preset_of(a),
        s.steps,
        wall_s / s.steps as f64 * 1e9
    );
    if s.tightening.blow_rate_hz == 0.0 {
        println!(
            "  the tool does not hammer here (no blow): {}",
            if preset_of(a) == DEFAULT_PRESET {
                "the appendix preset (the default) is Appendix A as published, whose loaded anvil turns without striking; the measured test condition is --preset fixed-anvil"
            } else {
                "the load never exceeds the cam's breakaway; see `mitigate presets`"
            }
        );
    }
    print_blows(s);
    println!(
        "  mechanism {:?}: mean axial force on the housing {:.1} N{}{}",
        p.mechanism.form,
        s.housing_axial_force_mean_n,
        s.isolator_travel_mm
            .map(|t| format!(", carrier isolator travel {t:.2} mm"))
            .unwrap_or_default()
            + &s.axial_absorber_travel_mm
                .map(|t| format!(", axial absorber travel {t:.2} mm"))
                .unwrap_or_default(),
        s.handle_travel_mm
            .map(|t| format!(", handle travel {t:.2} mm"))
            .unwrap_or_default()
    );
    print_metrics(&outcome.metrics);
    if let (Some(w), Some(a)) = (outcome.metrics.wh_rms_stat_pct, outcome.metrics.a_hv_stat_pct) {
        println!(
            "  statistical error of the window (one standard error, batch means): x ±{:.2} %, y ±{:.2} %, z ±{:.2} %, a_hv ±{a:.2} %",
            w.x, w.y, w.z
        );
    }
    println!("  scheme {:?}, dt = {:e} s", p.integration.scheme, p.integration.dt_s);
    if let Some(e) = errors {
        print_errors(e);
    }
    if let Some(paths) = &outcome.paths {
        print_paths(paths);
    }
}

/// Each transfer path's share of every axis' Wh mean square and of a_hv².
fn print_paths(paths: &[mitigate::simulation::PathContribution]) {
    println!("  where the vibration comes from (share of the Wh mean square; the shares sum to 100 %):");
    println!("    {:<14} {:>8} {:>8} {:>8} {:>8}", "path", "x", "y", "z", "a_hv");
    for p in paths {
        let s = p.share.to_array();
        if s.iter().all(|v| *v == 0.0) {
            continue;
        }
        println!(
            "    {:<14} {:>7.1}% {:>7.1}% {:>7.1}% {:>7.1}%",
            p.path,
            100.0 * s[0],
            100.0 * s[1],
            100.0 * s[2],
            100.0 * p.share_a_hv
        );
    }
}

/// Blow rate, torque, motor speed and hammer lift; the per-blow quantities
/// when every blow had them; the joint's torque and time to target when a
/// joint is tightened.
fn print_blows(s: &SimSummary) {
    println!(
        "  blow rate {:.2} Hz, mean reaction torque {:.3} N m, motor {:.0} RPM, hammer lift up to {:.2} mm",
        s.tightening.blow_rate_hz,
        s.tightening.mean_reaction_torque_nm,
        s.mean_motor_rpm,
        s.max_hammer_lift_m * 1e3
    );
    let t = &s.tightening;
    if let (Some(e), Some(e0), Some(p), Some(p0), Some(i), Some(i0)) = (
        t.energy_per_blow_j,
        t.energy_per_blow_min_j,
        t.peak_torque_nm,
        t.peak_torque_min_nm,
        t.impulse_per_blow_nms,
        t.impulse_per_blow_min_nms,
    ) {
        println!(
            "  per blow: energy {e:.3} J (min {e0:.3}), peak torque {p:.1} N m (min {p0:.1}), impulse {i:.4} N m s (min {i0:.4})"
        );
    }
    if let (Some(c), Some(later)) = (t.contacts_per_blow, t.later_contact_energy_j) {
        println!("  contacts per blow {c:.2}; energy at the later contacts {later:.3} J per blow");
    }
    if let Some(tq) = t.joint_torque_nm {
        println!(
            "  joint: {tq:.1} N m at the end; target {}",
            match (t.time_to_target_s, t.blows_to_target) {
                (Some(time), Some(n)) => format!("reached after {n} blows, {time:.3} s"),
                _ => "not reached".to_string(),
            }
        );
    }
}

/// The discretization error of each axis's Wh RMS and of a_hv, with how it
/// was estimated.
fn print_errors(e: &mitigate::simulation::ErrorBars) {
    let one = |name: &str, x: Option<mitigate::convergence::Estimate>| match x {
        Some(x) => format!(
            "{name} ±{:.2} %{}",
            x.err_pct,
            match x.method {
                mitigate::convergence::Method::Richardson =>
                    format!(" (order {:.2})", x.observed_order.unwrap_or(f64::NAN)),
                mitigate::convergence::Method::FormalOrder => " (formal order, Fs 3)".to_string(),
                mitigate::convergence::Method::Propagated => " (propagated from the axes)".to_string(),
            }
        ),
        None => format!("{name} –"),
    };
    println!(
        "  discretization error ({} levels): {}, {}, {}, {}",
        e.levels,
        one("x", e.wh_rms[0]),
        one("y", e.wh_rms[1]),
        one("z", e.wh_rms[2]),
        one("a_hv", e.a_hv)
    );
    let per_blow = [
        ("energy per blow", e.energy_per_blow),
        ("peak torque", e.peak_torque),
        ("impulse per blow", e.impulse_per_blow),
        ("time to target", e.time_to_target),
    ];
    let given: Vec<String> = per_blow
        .iter()
        .filter(|(_, x)| x.is_some())
        .map(|(n, x)| one(n, *x))
        .collect();
    if !given.is_empty() {
        println!("  discretization error of the tightening: {}", given.join(", "));
    }
}
