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
// figures are those of docs/speed.md (December 2026): published 66, `--mechanism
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

/// What a person (the hand-arm with mass of `crate::arm`) costs more than
/// the article's spring hand, one run at a time: `cargo bench --bench step
/// -- operators` (eight 0.5 s fixed-anvil runs with their metrics, 19
/// December 2026, the 2-core machine class) measured 1.31× in the published
/// loop and 1.14–1.39× in the extended equations alone, 1.11–1.14× on 8
/// lanes; the larger, rounded up.
pub const PERSON_COST: f64 = 1.4;

/// What a run that decomposes its vibration into its transfer paths costs
/// against the same run alone: seven receivers and eight metrics streams
/// beside the model (`mitigate simulate --paths`, 1.1 s of the test
/// condition with a person, 19 December 2026: 0.55–0.88 s against 0.10–0.12
/// s alone, 5–8×), rounded up.
pub const PATH_COST: f64 = 9.0;

/// The cost of one step of a run with these parameters, ns: by the form
/// of its equations and its scheme, one run at a time.
pub fn scalar_ns_per_step(p: &Params) -> f64 {
    let form = match (p.integration.scheme, p.uses_extended_model()) {
        (IntegrationScheme::PublishedEuler, false) => NS_PER_STEP,
        (IntegrationScheme::PublishedEuler, true) => NS_PER_STEP_EXTENDED,
        (IntegrationScheme::Converged, false) => NS_PER_STEP_CONVERGED,
        (IntegrationScheme::Converged, true) => NS_PER_STEP_CONVERGED_EXTENDED,
    };
    if p.operator.is_person() {
        form * PERSON_COST
    } else {
        form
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

/// The cost of one step of a run with these parameters, ns, in a full
/// batch on this CPU's widest lanes: [`scalar_ns_per_step`] over the
/// speed-up of its lanes ([`LANE_SPEEDUP`], at [`crate::model::lane_width`]).
/// A batch the study cannot fill (fewer runs of one structure than lanes)
/// costs more per run than this; the estimate counts the batches the
/// executor forms ([`Work`]).
pub fn ns_per_step(p: &Params) -> f64 {
    scalar_ns_per_step(p) / lane_speedup(crate::model::lane_width(), p.uses_extended_model())
}

/// What a run costs less in a batch of `lanes` lanes than alone
/// ([`LANE_SPEEDUP`]; 1 for one lane, or a width not measured).
pub fn lane_speedup(lanes: usize, extended: bool) -> f64 {
    LANE_SPEEDUP.iter().find(|(w, _, _)| *w == lanes).map_or(
        1.0,
        |(_, published, extended_gain)| {
            if extended {
                *extended_gain
            } else {
                *published
            }
        },
    )
}

/// The lanes a batch of `len` runs steps on when batches are at most
/// `width` wide: the narrowest width this CPU runs that holds it.
pub fn lanes_for(len: usize, width: usize) -> usize {
    crate::model::batch::supported_widths()
        .find(|w| *w >= len && *w <= width)
        .unwrap_or(width)
}

/// The batches the executor forms of `runs` runs of one structure with
/// batches at most `width` wide (`run::exec::batches`): as few as hold
/// them, of even size (10 on 8 lanes: 5 + 5), each on [`lanes_for`] its
/// size. At most two sizes: (batches, runs in each, lanes) each.
pub fn batch_shape(runs: u128, width: usize) -> [(u128, u128, usize); 2] {
    let width = width.max(1) as u128;
    if runs == 0 {
        return [(0, 0, 1), (0, 0, 1)];
    }
    let n = runs.div_ceil(width);
    let (size, extra) = (runs / n, runs % n);
    let lanes = |len: u128| lanes_for(len as usize, width as usize);
    [(extra, size + 1, lanes(size + 1)), (n - extra, size, lanes(size))]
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
/// Steps of a replicated configuration of `p` per step of one run of it,
/// at the cost of a published step: its `count` replicas and, where the
/// variant's step bias is checked, its `bias_replicas` check runs at theirs
/// (the converged scheme's steps cost more, dt/2 has twice the steps).
pub fn replica_factor(r: &crate::study::expand::spec::Replicas, p: &Params, variant: &str) -> f64 {
    let check = if r.checks_step_bias(variant) {
        let c = crate::simulation::BiasCheck::of(p.integration.scheme).params(p);
        let relative = (c.steps() as f64 * ns_per_step(&c)) / (p.steps() as f64 * ns_per_step(p));
        r.bias_replicas as f64 * relative
    } else {
        0.0
    };
    r.count as f64 + check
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
/// Memory per run and swept dimension of a swept variant, bytes: its
/// point, the `Set` transform that makes it, a design's unit-cube row.
pub const BYTES_PER_RUN_DIM: f64 = 128.0;
/// The outputs a sensitivity design is analysed for, per hand (a_hv, the
/// three Wh RMS, the tightening metric: `study::analysis::sensitivity`,
/// which tests that it analyses this many).
pub const SENSITIVITY_OUTPUTS: u128 = 5;
/// The cost of one draw of a bootstrap resample (a seeded random index),
/// and of one term of its sums, ns: measured on the 2-core CI machine class
/// (December 2026) from the wall time a study's analysis adds — a Morris
/// design of 10⁷ resamples (10⁸ draws, each with its term) 0.88 s, a Sobol'
/// design of 10⁴ resamples, N = 256, two dimensions with second order
/// (1.3·10⁷ draws, eight terms each) 0.20 s — rounded up.
pub const NS_PER_BOOTSTRAP_DRAW: f64 = 10.0;
pub const NS_PER_BOOTSTRAP_TERM: f64 = 1.5;
/// Memory of one index row of `sensitivity.csv` as the report holds it, bytes.
const BYTES_PER_INDEX_ROW: f64 = 256.0;

/// A count of the study that sizes its memory or time beyond its runs
/// (bootstrap resamples, a calibration's starting grid): named by the
/// refusal when it is what does not fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Driver {
    /// The study file's field, as it reads there.
    pub field: &'static str,
    pub value: u128,
    /// What it alone needs: memory, bytes, and single-core time, s.
    pub bytes: f64,
    pub cpu_s: f64,
    /// What to give instead.
    pub fix: &'static str,
}

/// The estimated cost of a study.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub runs: u128,
    pub steps: u128,
    /// Single-core computing time, s (the runs as the executor batches
    /// them, then the analysis after them).
    pub cpu_s: f64,
    /// Wall time at `threads`, s.
    pub wall_s: f64,
    pub threads: usize,
    /// The widest SIMD batch of the runs (1: every run alone).
    pub lanes: usize,
    /// Peak memory, bytes.
    pub memory_bytes: f64,
    /// The settings that size each run's memory (for the refusal's words).
    pub window_s: f64,
    pub spectrum_max_hz: f64,
    /// The largest count beyond the runs that sizes memory or time, if any.
    pub driver: Option<Driver>,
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
        // r·(D + 1) and N·(D + 2) or N·(2D + 2), counted without wrapping
        Sweep::Morris { dims, trajectories, .. } => (*trajectories as u128).saturating_mul(dims.len() as u128 + 1),
        Sweep::Sobol {
            dims, n, second_order, ..
        } => {
            let d = dims.len() as u128;
            (*n as u128).saturating_mul(if *second_order { 2 * d + 2 } else { d + 2 })
        }
    }
}

/// Threads a run would use: the request clamped to the machine's cores.
pub fn machine_threads() -> usize {
    std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
}

/// Address space a process of mitigate takes beside what its runs hold,
/// bytes: the mapped binary (about 95 MB), the threads' stacks and the
/// allocator's per-thread arenas (up to 64 MB of address space each on
/// glibc). Measured: `VmPeak` 420 MB for `mitigate run tests/data/small.ron
/// --threads 2` (24 December 2026, the 2-core CI machine), its runs' few MB
/// included (the estimate counts those): 384 MiB beside them. More threads
/// take more (an arena each).
pub const ADDRESS_SPACE_OVERHEAD_BYTES: f64 = 384.0 * 1024.0 * 1024.0;

/// Memory this process may use, bytes: the machine's (`/proc/meminfo`;
/// 24 GiB when unknown), or the control group's limit when lower (a
/// container's `memory.max`, or `memory.limit_in_bytes` of cgroup v1), or
/// the process's address-space limit (`ulimit -v`, `RLIMIT_AS`) less
/// [`ADDRESS_SPACE_OVERHEAD_BYTES`] when lower still.
pub fn machine_memory_bytes() -> f64 {
    let rlimit = address_space_limit().map(|l| (l - ADDRESS_SPACE_OVERHEAD_BYTES).max(0.0));
    machine_or_cgroup_bytes().min(rlimit.unwrap_or(f64::INFINITY))
}

/// The soft `RLIMIT_AS` of this process, bytes (`None`: unlimited).
fn address_space_limit() -> Option<f64> {
    let mut r = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit writes the limit into the struct it is given.
    let ok = unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut r) } == 0;
    (ok && r.rlim_cur != libc::RLIM_INFINITY).then_some(r.rlim_cur as f64)
}

fn machine_or_cgroup_bytes() -> f64 {
    let total = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("MemTotal:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<f64>().ok())
        })
        .map(|kb| kb * 1024.0)
        .unwrap_or(24.0 * 1024.0 * 1024.0 * 1024.0);
    [
        "/sys/fs/cgroup/memory.max",
        "/sys/fs/cgroup/memory/memory.limit_in_bytes",
    ]
    .iter()
    .filter_map(|f| std::fs::read_to_string(f).ok()?.trim().parse::<f64>().ok())
    .fold(total, f64::min)
}

/// The runs of a study as the executor batches them
/// (`run::exec::batches`): runs of one [`crate::model::Structure`] share
/// batches of at most `width` lanes; a run whose structure is its own (a
/// sweep of the step, the run length, …) goes alone. What they cost is
/// counted batch by batch ([`batch_shape`], [`lane_speedup`]), so a study
/// that cannot fill the lanes is not credited with their gain.
#[derive(Debug, Clone)]
pub struct Work {
    width: usize,
    /// Runs sharing a structure: (structure, runs, steps per run, ns per scalar step, extended).
    shared: Vec<(crate::model::Structure, u128, f64, f64, bool)>,
    /// Groups of runs each of a structure of its own: (groups, runs each, steps, ns, extended).
    apart: Vec<(u128, u128, f64, f64, bool)>,
}

/// What the runs of a [`Work`] cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Totals {
    pub runs: u128,
    /// Euler steps of every run.
    pub steps: f64,
    /// Single-core time of every batch, s.
    pub cpu_s: f64,
    pub batches: u128,
    /// The costliest batch, s (no thread count shortens it).
    pub longest_s: f64,
    /// The widest batch's lanes.
    pub lanes: usize,
}

impl Totals {
    /// `runs` runs of `steps_per_run` steps at `ns_per_step`, each alone.
    pub fn alone(runs: u128, steps_per_run: f64, ns_per_step: f64) -> Self {
        let run_s = steps_per_run * ns_per_step * 1e-9;
        Totals {
            runs,
            steps: runs as f64 * steps_per_run,
            cpu_s: runs as f64 * run_s,
            batches: runs,
            longest_s: if runs > 0 { run_s } else { 0.0 },
            lanes: 1,
        }
    }
}

/// The structure of a run with these parameters, or `None` when the model
/// refuses them (such a run goes alone).
pub fn structure_of(p: &Params) -> Option<crate::model::Structure> {
    crate::model::Model::new(p).ok().map(|m| m.structure())
}

impl Work {
    /// No runs yet, batches at most `width` wide.
    pub fn new(width: usize) -> Self {
        Work {
            width: width.max(1),
            shared: vec![],
            apart: vec![],
        }
    }

    /// `runs` runs of the structure of `p`, `steps` Euler steps each (an
    /// error estimate's reruns included).
    pub fn add(&mut self, p: &Params, steps: f64, runs: u128) {
        let (ns, extended) = (scalar_ns_per_step(p), p.uses_extended_model());
        match structure_of(p) {
            Some(key) => match self.shared.iter_mut().find(|g| g.0 == key) {
                Some(g) => g.1 = g.1.saturating_add(runs),
                None => self.shared.push((key, runs, steps, ns, extended)),
            },
            None => self.apart.push((runs, 1, steps, ns, extended)),
        }
    }

    /// `groups` groups of `runs_each` runs like `p`, each group of a
    /// structure of its own.
    pub fn add_apart(&mut self, p: &Params, steps: f64, groups: u128, runs_each: u128) {
        self.apart
            .push((groups, runs_each, steps, scalar_ns_per_step(p), p.uses_extended_model()));
    }

    /// What the runs cost, batch by batch.
    pub fn totals(&self) -> Totals {
        let mut t = Totals {
            runs: 0,
            steps: 0.0,
            cpu_s: 0.0,
            batches: 0,
            longest_s: 0.0,
            lanes: 1,
        };
        let groups = self
            .shared
            .iter()
            .map(|&(_, runs, steps, ns, ext)| (1u128, runs, steps, ns, ext))
            .chain(self.apart.iter().copied());
        for (groups, runs, steps, ns, extended) in groups {
            if groups == 0 || runs == 0 {
                continue;
            }
            t.runs = t.runs.saturating_add(groups.saturating_mul(runs));
            t.steps += groups as f64 * runs as f64 * steps;
            for (count, _, lanes) in batch_shape(runs, self.width) {
                if count == 0 {
                    continue;
                }
                let batch_s = lanes as f64 / lane_speedup(lanes, extended) * steps * ns * 1e-9;
                let n = groups.saturating_mul(count);
                t.cpu_s += n as f64 * batch_s;
                t.batches = t.batches.saturating_add(n);
                t.longest_s = t.longest_s.max(batch_s);
                t.lanes = t.lanes.max(lanes);
            }
        }
        t
    }
}

/// What a study costs after its runs (its analysis) and beyond them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Extra {
    /// Single-core time, s (the analysis runs on one thread after the runs).
    pub cpu_s: f64,
    /// Memory held beside the runs' results, bytes.
    pub bytes: f64,
    pub driver: Option<Driver>,
}

impl Extra {
    /// Both costs, the larger driver kept.
    pub fn and(self, other: Extra) -> Extra {
        let driver = match (self.driver, other.driver) {
            (Some(a), Some(b)) => Some(if b.bytes + b.cpu_s * 1e9 > a.bytes + a.cpu_s * 1e9 {
                b
            } else {
                a
            }),
            (a, b) => a.or(b),
        };
        Extra {
            cpu_s: self.cpu_s + other.cpu_s,
            bytes: self.bytes + other.bytes,
            driver,
        }
    }
}

/// The sensitivity analysis of a Morris or Sobol design for `hands` hands
/// (nothing for other sweeps): its bootstrap's time and peak memory and its
/// index rows, with `resamples` as the driver. The estimators
/// (`crate::sensitivity`) draw, per hand and output, for Morris D × B
/// resamples of r effects (holding B values at a time), for Sobol B
/// resamples of N base points over 3 + 2D + P sums (P pairs with second
/// order; holding B × (2D + P) values).
pub fn analysis_cost(sw: &Sweep, hands: u128) -> Extra {
    let per = (hands as f64) * SENSITIVITY_OUTPUTS as f64;
    // (draws, terms of sums per draw, memory held, index rows, resamples)
    let (draws, terms, peak, rows, b) = match sw {
        Sweep::Morris {
            dims,
            trajectories,
            resamples,
            ..
        } => {
            let (d, r, b) = (dims.len() as f64, *trajectories as f64, *resamples as f64);
            (per * d * b * r, 1.0, 8.0 * b + 8.0 * d * r, per * 3.0 * d, *resamples)
        }
        Sweep::Sobol {
            dims,
            n,
            second_order,
            resamples,
            ..
        } => {
            let (d, n, b) = (dims.len() as f64, *n as f64, *resamples as f64);
            let pairs = if *second_order { d * (d - 1.0) / 2.0 } else { 0.0 };
            let held = b * (3.0 * 40.0 + 8.0 * (2.0 * d + pairs)) + 8.0 * b + 8.0 * n;
            (
                per * b * n,
                3.0 + 2.0 * d + pairs,
                held,
                per * (2.0 * d + pairs),
                *resamples,
            )
        }
        _ => return Extra::default(),
    };
    let cpu_s = draws * (NS_PER_BOOTSTRAP_DRAW + terms * NS_PER_BOOTSTRAP_TERM) * 1e-9;
    Extra {
        cpu_s,
        bytes: peak + rows * BYTES_PER_INDEX_ROW,
        driver: Some(Driver {
            field: "resamples",
            value: b as u128,
            bytes: peak,
            cpu_s,
            fix: "give `resamples` of 100 (the default, as SALib's) to 1000",
        }),
    }
}

/// The inputs of an estimate.
#[derive(Debug, Clone, Copy)]
pub struct Shape {
    /// The runs as the executor batches them.
    pub work: Totals,
    /// Analysis window, s.
    pub window_s: f64,
    /// Spectra are kept up to this frequency, Hz.
    pub spectrum_max_hz: f64,
    /// Low-pass of the spectral channel, Hz (its rate is 8-16× this).
    pub lowpass_hz: f64,
    pub threads: usize,
    /// After and beyond the runs.
    pub extra: Extra,
}

impl Estimate {
    pub fn of(s: Shape) -> Self {
        let w = s.work;
        let runs_f = w.runs as f64;
        let steps = w.steps.min(u128::MAX as f64) as u128;
        // no more threads work than there are batches
        let threads = (s.threads.max(1) as u128).min(w.batches.max(1)) as usize;
        // kept spectra of every result, three axes of f64
        let spectrum_bytes = 3.0 * 8.0 * (s.spectrum_max_hz * s.window_s + 2.0);
        // a working run: the spectral channel of the window (three axes at up
        // to 16× the low-pass) and its FFT buffers (complex, about 3× more);
        // a thread holds a batch's runs at once
        let working = 4.0 * 3.0 * 8.0 * 16.0 * s.lowpass_hz * s.window_s;
        let memory_bytes = BASE_BYTES
            + runs_f * (BYTES_PER_RUN + 2.0 * spectrum_bytes)
            + (threads * w.lanes) as f64 * working
            + s.extra.bytes;
        Self {
            runs: w.runs,
            steps,
            cpu_s: w.cpu_s + s.extra.cpu_s,
            wall_s: (w.cpu_s / threads as f64).max(w.longest_s) + s.extra.cpu_s,
            threads,
            lanes: w.lanes,
            memory_bytes,
            window_s: s.window_s,
            spectrum_max_hz: s.spectrum_max_hz,
            driver: s.extra.driver,
        }
    }

    /// The cost of one run of `p` alone (`simulate`): its steps (times the
    /// error estimate's `factor`), one thread, the memory of one run.
    pub fn of_run(p: &Params, metrics: &crate::metrics::MetricsConfig, factor: f64) -> Self {
        let steps = p.steps() as f64 * factor;
        Self::of(Shape {
            work: Totals::alone(1, steps, scalar_ns_per_step(p)),
            window_s: p.integration.window_s,
            spectrum_max_hz: metrics.spectrum_max_hz.max(metrics.peak_max_hz),
            lowpass_hz: metrics.lowpass_hz,
            threads: 1,
            extra: Extra::default(),
        })
    }

    /// The same estimate for `runs` of the counted runs (a study with
    /// `forms` counts every variant in every form before it knows which are
    /// not defined): time and steps in proportion, memory kept as the bound.
    pub fn for_runs(&self, runs: u128) -> Self {
        let f = runs as f64 / self.runs.max(1) as f64;
        let extra = self.driver.map_or(0.0, |d| d.cpu_s);
        let run_cpu = (self.cpu_s - extra).max(0.0);
        let run_wall = (self.wall_s - extra).max(0.0);
        Self {
            runs,
            steps: (self.steps as f64 * f) as u128,
            cpu_s: run_cpu * f + extra,
            wall_s: run_wall * f + extra,
            ..*self
        }
    }

    /// The estimate in words.
    pub fn describe(&self) -> String {
        format!(
            "{} run{}, {:.2e} Euler steps, about {} of computing ({} on {} thread{}{}), about {} of memory",
            self.runs,
            if self.runs == 1 { "" } else { "s" },
            self.steps as f64,
            duration(self.cpu_s),
            duration(self.wall_s),
            self.threads,
            if self.threads == 1 { "" } else { "s" },
            if self.lanes > 1 {
                format!(" in batches of up to {} SIMD lanes", self.lanes)
            } else {
                String::new()
            },
            bytes(self.memory_bytes)
        )
    }

    /// What the driver alone needs, when it is most of the memory (or time).
    fn driver_words(&self, memory: bool) -> Option<String> {
        let d = self.driver?;
        let (part, total) = if memory {
            (d.bytes, self.memory_bytes)
        } else {
            (d.cpu_s, self.wall_s)
        };
        (part > 0.5 * total).then(|| {
            format!(
                "`{}` = {} alone needs about {}; {}",
                d.field,
                d.value,
                if memory { bytes(part) } else { duration(part) },
                d.fix
            )
        })
    }

    /// What does not fit in `memory_bytes` (the estimate against 80 % of
    /// it, and what alone needs most when one count does), or `None`.
    pub fn why_not_fits(&self, memory_bytes: f64) -> Option<String> {
        (self.memory_bytes.is_nan() || self.memory_bytes > 0.8 * memory_bytes).then(|| {
            let whose = match address_space_limit() {
                Some(l) if l - ADDRESS_SPACE_OVERHEAD_BYTES <= memory_bytes => format!(
                    "the {} of memory this process may use (its address-space limit, `ulimit -v`, of {} less the {} \
                     the program itself maps; raise the limit)",
                    bytes(memory_bytes),
                    bytes(l),
                    bytes(ADDRESS_SPACE_OVERHEAD_BYTES)
                ),
                _ => format!("this machine's {} of memory", bytes(memory_bytes)),
            };
            let mut why = format!("{}, more than 80 % of {whose}", self.describe());
            if let Some(d) = self.driver_words(true) {
                why.push_str(&format!("; {d}"));
            }
            why
        })
    }

    /// Refuses a study that cannot fit in memory, whatever the confirmation.
    pub fn check_fits(&self, memory_bytes: f64) -> Result<(), StudyError> {
        match self.why_not_fits(memory_bytes) {
            None => Ok(()),
            Some(needs) => {
                let fix = if self.driver_words(true).is_some() {
                    String::new()
                } else {
                    format!(
                        "; reduce the runs (sweep points, samples, hands), window_s (now {} s) or \
                         metrics.spectrum_max_hz (now {} Hz)",
                        self.window_s, self.spectrum_max_hz
                    )
                };
                Err(StudyError::TooLarge { needs, fix })
            }
        }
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
        if why.is_empty() {
            return None;
        }
        let mut why = why.join(" and ");
        if let Some(d) = self.driver_words(false).filter(|_| self.wall_s > CONFIRM_WALL_S) {
            why.push_str(&format!(": {d}"));
        }
        Some(why)
    }

    /// Refuses a study beyond the confirmation limits unless confirmed.
    pub fn check_confirmed(&self, confirmed: bool) -> Result<(), StudyError> {
        match self.needs_confirmation() {
            Some(why) if !confirmed => Err(StudyError::Unconfirmed {
                estimate: self.describe(),
                why,
            }),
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

    /// A replicated configuration costs its replicas and, where checked, its
    /// check at the converged step's cost (published study) or at twice the
    /// steps (converged study).
    #[test]
    fn replicas_cost_their_runs_and_their_check() {
        let r: crate::study::expand::spec::Replicas =
            ron::from_str("Replicas(count: 3, step_bias: Baselines, bias_replicas: 2)").unwrap();
        let mut p = crate::presets::preset("fixed-anvil").unwrap();
        let mut c = p.clone();
        c.integration.scheme = IntegrationScheme::Converged;
        let conv = ns_per_step(&c) / ns_per_step(&p);
        assert!(conv > 1.0, "a converged step costs more: {conv}");
        assert!((replica_factor(&r, &p, "baseline") - (3.0 + 2.0 * conv)).abs() < 1e-12);
        assert_eq!(replica_factor(&r, &p, "iso"), 3.0);
        p.integration.scheme = IntegrationScheme::Converged;
        assert!((replica_factor(&r, &p, "baseline") - (3.0 + 2.0 * 2.0)).abs() < 1e-3);
    }

    fn shape(runs: u128, steps: f64) -> Shape {
        Shape {
            work: Totals::alone(runs, steps, NS_PER_STEP),
            window_s: 5.0,
            spectrum_max_hz: 250.0,
            lowpass_hz: 1000.0,
            threads: 2,
            extra: Extra::default(),
        }
    }

    #[test]
    fn batches_follow_the_executor_s_rule_and_a_lone_run_gets_no_lane_gain() {
        let lanes = |runs: u128, width: usize| -> Vec<(u128, u128, usize)> {
            batch_shape(runs, width).into_iter().filter(|b| b.0 > 0).collect()
        };
        let width = crate::model::lane_width();
        assert_eq!(lanes(1, width), vec![(1, 1, 1)]);
        assert_eq!(lanes(0, width), vec![]);
        if width == 8 {
            // 10 runs: 5 + 5 on two batches of 8 lanes; 3 runs on 4 lanes
            assert_eq!(lanes(10, 8), vec![(2, 5, 8)]);
            assert_eq!(lanes(3, 8), vec![(1, 3, 4)]);
            assert_eq!(lanes(17, 8), vec![(2, 6, 8), (1, 5, 8)]);
        }
        let huge = batch_shape(u128::MAX, width);
        assert_eq!(
            huge.iter().map(|b| b.0 * b.1).fold(0u128, u128::wrapping_add),
            u128::MAX
        );
        let p = crate::presets::preset("fixed-anvil").unwrap();
        let steps = p.steps() as f64;
        let mut one = Work::new(width);
        one.add(&p, steps, 1);
        let t = one.totals();
        // one run alone: its scalar cost, whatever the lanes
        assert!((t.cpu_s - steps * NS_PER_STEP * 1e-9).abs() < 1e-12 * t.cpu_s, "{t:?}");
        assert_eq!((t.batches, t.lanes), (1, 1));
        let mut full = Work::new(width);
        full.add(&p, steps, width as u128 * 4);
        let t = full.totals();
        let per_run = t.cpu_s / t.runs as f64;
        assert!(
            (per_run - steps * ns_per_step(&p) * 1e-9).abs() < 1e-9 * per_run,
            "{t:?}"
        );
        // a sweep whose every point is a structure of its own runs alone
        let mut apart = Work::new(width);
        apart.add_apart(&p, steps, 100, 1);
        assert_eq!(apart.totals().batches, 100);
        assert!((apart.totals().cpu_s - 100.0 * steps * NS_PER_STEP * 1e-9).abs() < 1e-6);
        // the estimate of one run is its scalar time, on one thread
        let e = Estimate::of(Shape {
            work: one.totals(),
            ..shape(1, 1.0)
        });
        assert_eq!(e.threads, 1);
        assert!((e.wall_s - e.cpu_s).abs() < 1e-12 && !e.describe().contains("SIMD"));
    }

    #[test]
    fn bootstrap_resamples_size_memory_and_time_without_overflow() {
        let dims = vec![crate::study::expand::spec::LhsDim {
            path: crate::params::ParamPath::new("tip.hz").unwrap(),
            low: 50.0,
            high: 150.0,
            log: false,
        }];
        let morris = |resamples: usize, trajectories: usize| Sweep::Morris {
            dims: dims.clone(),
            trajectories,
            levels: 4,
            seed: 1,
            resamples,
        };
        let small = analysis_cost(&morris(100, 10), 1);
        assert!(small.bytes < 1e6 && small.cpu_s < 1.0, "{small:?}");
        let big = analysis_cost(&morris(1_000_000_000, 2), 1);
        assert!(big.bytes >= 8e9, "{big:?}");
        let e = Estimate::of(Shape {
            extra: big,
            ..shape(4, 2e4)
        });
        let why = e.check_fits(4e9).unwrap_err().to_string();
        assert!(
            why.contains("`resamples` = 1000000000") && why.contains("8.0 GB") && why.contains("give `resamples`"),
            "{why}"
        );
        for sw in [
            morris(usize::MAX, usize::MAX),
            Sweep::Sobol {
                dims: dims.clone(),
                n: 1 << 16,
                second_order: true,
                seed: 1,
                resamples: usize::MAX,
            },
        ] {
            let x = analysis_cost(&sw, u64::MAX as u128);
            assert!(x.bytes.is_finite() && x.bytes > 1e18 && x.cpu_s > 1e9, "{x:?}");
            let e = Estimate::of(Shape {
                extra: x,
                ..shape(sweep_points(&sw), 2e4)
            });
            assert!(e.check_fits(1e12).is_err() && e.needs_confirmation().is_some());
        }
        assert_eq!(sweep_points(&morris(1, usize::MAX)), usize::MAX as u128 * 2);
        let sobol = Sweep::Sobol {
            dims,
            n: 1 << 10,
            second_order: false,
            seed: 1,
            resamples: 10_000_000_000,
        };
        let x = analysis_cost(&sobol, 1);
        assert!(
            x.bytes > 1e12,
            "a Sobol bootstrap of 1e10 resamples holds terabytes: {x:?}"
        );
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
