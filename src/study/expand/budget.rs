//! What a study will cost, estimated from its file before anything is
//! expanded or allocated: runs, Euler steps, time and memory. A study that
//! cannot fit in memory is refused; one beyond the confirmation limits runs
//! only when the user says so (`--yes` or `confirm_large: true`).

use crate::params::{IntegrationScheme, Params};
use crate::study::expand::spec::Sweep;
use crate::study::StudyError;

// The cost of one step with the streaming metrics, ns, on one core of the
// 2-core CI machine class (AMD EPYC), as `mitigate simulate --json` prints
// it (`ns_per_step`: wall time of the run over its steps) for a 5.5 s
// `fixed-anvil` run with sample-1's hand, release build. The idle-machine
// figures are the README's (December 2026): published 66, `--mechanism
// consistent` 113-119 (1.8×), `--scheme converged` 79, converged extended
// (`hard-joint`) 182. Remeasured for this table on the same machine while
// it was loaded (load average 6.5 on 2 cores; best of three): 104,
// 165 (1.6×), 154 (1.5×), 199 (1.9×) — the ratios hold. Each constant is
// the idle figure rounded up by about 5 %. The `appendix` preset, whose
// contact geometry runs every step, costs up to 1.4× these, so estimates
// for it are low. An error estimate's reruns at dt/2 (and dt/4) are
// counted as steps ([`error_estimate_factor`]).

/// The published equations, published explicit Euler.
pub const NS_PER_STEP: f64 = 70.0;
/// The extended equations (`Mechanism(Consistent)`, any mitigation element
/// but the axial cut, another contact law or a joint load): 1.8× the
/// published step.
pub const NS_PER_STEP_EXTENDED: f64 = 125.0;
/// The converged scheme on the published equations.
pub const NS_PER_STEP_CONVERGED: f64 = 85.0;
/// The converged scheme on the extended equations.
pub const NS_PER_STEP_CONVERGED_EXTENDED: f64 = 190.0;

/// The cost of one step of a run with these parameters, ns: by the form
/// of its equations and its scheme, one run at a time.
pub fn scalar_ns_per_step(p: &Params) -> f64 {
    match (p.integration.scheme, p.uses_extended_model()) {
        (IntegrationScheme::PublishedEuler, false) => NS_PER_STEP,
        (IntegrationScheme::PublishedEuler, true) => NS_PER_STEP_EXTENDED,
        (IntegrationScheme::Converged, false) => NS_PER_STEP_CONVERGED,
        (IntegrationScheme::Converged, true) => NS_PER_STEP_CONVERGED_EXTENDED,
    }
}

/// What a run costs less on `width` SIMD lanes than alone, with its
/// metrics: (width, published equations, extended equations). Measured with
/// `cargo bench --bench step -- lanes` (eight 0.5 s fixed-anvil runs with
/// their metrics, one at a time and in one batch, one thread; 15 December
/// 2026, the 2-core CI machine class, the model and the metrics stream in
/// lanes): published 145 ms alone, 89.5 on 4 lanes, 49.6 on 8 (1.62×,
/// 2.92×; the converged scheme 164 / 88.9 / 52.4, 1.85×, 3.14×);
/// consistent 289 / 136 / 78.3 (2.13×, 3.70×); floating anvil 301 / 145 /
/// 87.4 (2.08×, 3.44×). Each figure is the lower of its forms and schemes.
pub const LANE_SPEEDUP: [(usize, f64, f64); 2] = [(4, 1.62, 2.08), (8, 2.92, 3.44)];

/// The cost of one step of a run with these parameters, ns, as the
/// executor runs it on this CPU: [`scalar_ns_per_step`] over the speed-up
/// of its lanes ([`LANE_SPEEDUP`], at [`crate::model::lane_width`]). A
/// batch the study cannot fill (fewer runs of one structure than lanes)
/// costs more per run than this.
pub fn ns_per_step(p: &Params) -> f64 {
    let width = crate::model::lane_width();
    let speedup = LANE_SPEEDUP
        .iter()
        .find(|(w, _, _)| *w == width)
        .map_or(
            1.0,
            |(_, published, extended)| if p.uses_extended_model() { *extended } else { *published },
        );
    scalar_ns_per_step(p) / speedup
}

/// Steps of an error estimate's runs per step of the run itself: the run
/// again at dt/2 (2 levels: 1 + 2) and at dt/4 (3 levels: 1 + 2 + 4).
pub fn error_estimate_factor(error_estimate: bool, levels: u8) -> f64 {
    match (error_estimate, levels) {
        (false, _) => 1.0,
        (true, 2) => 3.0,
        (true, _) => 7.0,
    }
}
/// Memory of the process before any run (binary, allocator, tables), bytes.
const BASE_BYTES: f64 = 64.0e6;
/// More runs than this need confirmation.
pub const CONFIRM_RUNS: u128 = 20_000;
/// A longer estimated wall time (at the threads used) needs confirmation, s.
pub const CONFIRM_WALL_S: f64 = 3600.0;
/// Fixed memory per run held by the plan and its result, bytes (resolved
/// parameters, names, metrics, bookkeeping, table rows).
const BYTES_PER_RUN: f64 = 8192.0;

/// The estimated cost of a study.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub runs: u128,
    pub steps: u128,
    /// Single-core computing time, s.
    pub cpu_s: f64,
    /// Wall time at `threads`, s.
    pub wall_s: f64,
    pub threads: usize,
    /// Peak memory, bytes.
    pub memory_bytes: f64,
    /// The settings that size each run's memory (for the refusal's words).
    pub window_s: f64,
    pub spectrum_max_hz: f64,
}

/// Number of points of a sweep, without expanding it (saturating).
pub fn sweep_points(sw: &Sweep) -> u128 {
    match sw {
        Sweep::Values { values, .. } => values.len() as u128,
        Sweep::Linear { steps, .. } | Sweep::Log { steps, .. } => *steps as u128,
        Sweep::Grid(axes) if axes.is_empty() => 0,
        Sweep::Grid(axes) => axes.iter().map(sweep_points).fold(1u128, u128::saturating_mul),
        Sweep::LatinHypercube { dims, .. } if dims.is_empty() => 0,
        Sweep::LatinHypercube { samples, .. } => *samples as u128,
        Sweep::Morris { dims, trajectories, .. } => crate::sensitivity::morris_runs(dims.len(), *trajectories) as u128,
        Sweep::Sobol {
            dims, n, second_order, ..
        } => crate::sensitivity::saltelli_runs(dims.len(), *n, *second_order) as u128,
    }
}

/// Threads a run would use: the request clamped to the machine's cores.
pub fn machine_threads() -> usize {
    std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
}

/// Memory of this machine, bytes (`/proc/meminfo`; 24 GiB when unknown).
pub fn machine_memory_bytes() -> f64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("MemTotal:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<f64>().ok())
        })
        .map(|kb| kb * 1024.0)
        .unwrap_or(24.0 * 1024.0 * 1024.0 * 1024.0)
}

/// The inputs of an estimate.
#[derive(Debug, Clone, Copy)]
pub struct Shape {
    pub runs: u128,
    /// Euler steps per run (with an error estimate's reruns).
    pub steps_per_run: f64,
    /// Mean cost of a step over the runs, ns ([`ns_per_step`]).
    pub ns_per_step: f64,
    /// Analysis window, s.
    pub window_s: f64,
    /// Spectra are kept up to this frequency, Hz.
    pub spectrum_max_hz: f64,
    /// Low-pass of the spectral channel, Hz (its rate is 8-16× this).
    pub lowpass_hz: f64,
    pub threads: usize,
}

impl Estimate {
    pub fn of(s: Shape) -> Self {
        let runs_f = s.runs as f64;
        let steps = (s.runs as f64 * s.steps_per_run).min(u128::MAX as f64) as u128;
        let cpu_s = runs_f * s.steps_per_run * s.ns_per_step * 1e-9;
        // no more threads work than there are runs
        let threads = (s.threads.max(1) as u128).min(s.runs.max(1)) as usize;
        // kept spectra of every result, three axes of f64
        let spectrum_bytes = 3.0 * 8.0 * (s.spectrum_max_hz * s.window_s + 2.0);
        // a working run: the spectral channel of the window (three axes at up
        // to 16× the low-pass) and its FFT buffers (complex, about 3× more)
        let working = 4.0 * 3.0 * 8.0 * 16.0 * s.lowpass_hz * s.window_s;
        let memory_bytes = BASE_BYTES + runs_f * (BYTES_PER_RUN + 2.0 * spectrum_bytes) + threads as f64 * working;
        Self {
            runs: s.runs,
            steps,
            cpu_s,
            wall_s: cpu_s / threads as f64,
            threads,
            memory_bytes,
            window_s: s.window_s,
            spectrum_max_hz: s.spectrum_max_hz,
        }
    }

    /// The same estimate for `runs` of the counted runs (a study with
    /// `forms` counts every variant in every form before it knows which are
    /// not defined): time and steps in proportion, memory kept as the bound.
    pub fn for_runs(&self, runs: u128) -> Self {
        let f = runs as f64 / self.runs.max(1) as f64;
        Self {
            runs,
            steps: (self.steps as f64 * f) as u128,
            cpu_s: self.cpu_s * f,
            wall_s: self.cpu_s * f / (self.threads.min(runs.max(1) as usize).max(1)) as f64,
            ..*self
        }
    }

    /// The estimate in words.
    pub fn describe(&self) -> String {
        let lanes = crate::model::lane_width();
        format!(
            "{} runs, {:.2e} Euler steps, about {} of computing ({} on {} thread{}{}), about {} of memory",
            self.runs,
            self.steps as f64,
            duration(self.cpu_s),
            duration(self.wall_s),
            self.threads,
            if self.threads == 1 { "" } else { "s" },
            if lanes > 1 {
                format!(" of {lanes} SIMD lanes")
            } else {
                String::new()
            },
            bytes(self.memory_bytes)
        )
    }

    /// Refuses a study that cannot fit in memory, whatever the confirmation.
    pub fn check_fits(&self, memory_bytes: f64) -> Result<(), StudyError> {
        if self.memory_bytes > 0.8 * memory_bytes {
            return Err(StudyError::TooLarge(format!(
                "the study needs {}, more than 80 % of this machine's {} of memory; \
                 reduce the runs (sweep points, samples, hands), window_s (now {} s) or \
                 metrics.spectrum_max_hz (now {} Hz)",
                self.describe(),
                bytes(memory_bytes),
                self.window_s,
                self.spectrum_max_hz
            )));
        }
        Ok(())
    }

    /// Why the study needs confirmation, if it does.
    pub fn needs_confirmation(&self) -> Option<String> {
        let mut why = vec![];
        if self.runs > CONFIRM_RUNS {
            why.push(format!("more than {CONFIRM_RUNS} runs"));
        }
        if self.wall_s > CONFIRM_WALL_S {
            why.push(format!("longer than {}", duration(CONFIRM_WALL_S)));
        }
        (!why.is_empty()).then(|| why.join(" and "))
    }

    /// Refuses a study beyond the confirmation limits unless confirmed.
    pub fn check_confirmed(&self, confirmed: bool) -> Result<(), StudyError> {
        match self.needs_confirmation() {
            Some(why) if !confirmed => Err(StudyError::TooLarge(format!(
                "the study would need {} ({why}); nothing was run. Rerun with --yes \
                 (or set `confirm_large: true` in the study) if that is intended",
                self.describe()
            ))),
            _ => Ok(()),
        }
    }
}

fn duration(s: f64) -> String {
    if !s.is_finite() {
        return "forever".into();
    }
    match s {
        s if s < 120.0 => format!("{s:.1} s"),
        s if s < 7200.0 => format!("{:.0} min", s / 60.0),
        s if s < 2.0 * 86400.0 => format!("{:.1} h", s / 3600.0),
        s if s < 2.0 * 365.0 * 86400.0 => format!("{:.0} days", s / 86400.0),
        s if s < 1000.0 * 365.25 * 86400.0 => format!("{:.1} years", s / (365.25 * 86400.0)),
        s => format!("{:.1e} years", s / (365.25 * 86400.0)),
    }
}

fn bytes(b: f64) -> String {
    match b {
        b if b < 1e6 => format!("{:.0} kB", b / 1e3),
        b if b < 1e9 => format!("{:.0} MB", b / 1e6),
        b if b < 1e12 => format!("{:.1} GB", b / 1e9),
        b => format!("{:.1e} GB", b / 1e9),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cost_of_a_step_follows_form_and_scheme() {
        let mut p = crate::presets::preset("fixed-anvil").unwrap();
        let lanes = |p: &Params| scalar_ns_per_step(p) / ns_per_step(p);
        assert_eq!(scalar_ns_per_step(&p), NS_PER_STEP);
        let published = lanes(&p);
        p.integration.scheme = IntegrationScheme::Converged;
        assert_eq!(scalar_ns_per_step(&p), NS_PER_STEP_CONVERGED);
        assert_eq!(lanes(&p), published);
        p.mechanism.form = crate::params::MechanismForm::Consistent;
        assert_eq!(scalar_ns_per_step(&p), NS_PER_STEP_CONVERGED_EXTENDED);
        let extended = lanes(&p);
        p.integration.scheme = IntegrationScheme::PublishedEuler;
        assert_eq!(scalar_ns_per_step(&p), NS_PER_STEP_EXTENDED);
        // the lanes' gain on this CPU: none without a vector unit, the measured one with it
        match crate::model::lane_width() {
            1 => assert_eq!((published, extended), (1.0, 1.0)),
            w => {
                let (_, pu, ex) = LANE_SPEEDUP.iter().find(|l| l.0 == w).copied().unwrap();
                assert_eq!((published, extended), (pu, ex));
                assert!(pu > 1.0 && ex > 1.0);
            }
        }
        assert_eq!(error_estimate_factor(false, 3), 1.0);
        assert_eq!(error_estimate_factor(true, 2), 3.0);
        assert_eq!(error_estimate_factor(true, 3), 7.0);
    }

    fn shape(runs: u128, steps: f64) -> Shape {
        Shape {
            runs,
            steps_per_run: steps,
            ns_per_step: NS_PER_STEP,
            window_s: 5.0,
            spectrum_max_hz: 250.0,
            lowpass_hz: 1000.0,
            threads: 2,
        }
    }

    #[test]
    fn counts_points_without_expanding() {
        let v = |n: usize| Sweep::Linear {
            path: crate::params::ParamPath::new("grip.z_hz").unwrap(),
            from: 0.0,
            to: 1.0,
            steps: n,
        };
        assert_eq!(sweep_points(&Sweep::Grid(vec![v(10), v(1000), v(1000)])), 10_000_000);
        assert_eq!(
            sweep_points(&Sweep::Grid(vec![v(usize::MAX), v(usize::MAX), v(usize::MAX)])),
            u128::MAX
        );
        assert_eq!(sweep_points(&Sweep::Grid(vec![])), 0);
    }

    #[test]
    fn limits_refuse_with_numbers() {
        let small = Estimate::of(shape(35, 5.5e6));
        assert!(small.check_confirmed(false).is_ok());
        assert!((small.cpu_s - 35.0 * 5.5e6 * NS_PER_STEP * 1e-9).abs() < 1e-9);
        let many = Estimate::of(shape(200_000, 5.5e6));
        let e = many.check_confirmed(false).unwrap_err().to_string();
        assert!(e.contains("200000 runs") && e.contains("--yes"), "{e}");
        assert!(many.check_confirmed(true).is_ok());
        let huge = Estimate::of(shape(1_000_000_000, 5.5e6));
        let e = huge.check_fits(24e9).unwrap_err().to_string();
        assert!(e.contains("memory") && e.contains("window_s (now 5 s)"), "{e}");
        let long = Estimate::of(Shape {
            window_s: 1e9,
            ..shape(1, 1e15)
        });
        assert!(long.check_fits(24e9).is_err());
        assert!(long.needs_confirmation().is_some());
    }
}
