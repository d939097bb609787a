//! The converged scheme's targets, measured: on every preset and
//! all five Table 3 hands, the per-axis Wh RMS of a full 5.5 s run changes
//! by less than 0.5 % from dt = 1 µs to dt/2 with `Converged` (and by how
//! much with the published Euler), and a `Converged` run costs at most 1.5×
//! a `PublishedEuler` run at the same dt (wall time of whole runs, one
//! thread, best of three). `cargo bench --bench convergence` prints the
//! table and exits non-zero when a target is missed.
//!
//! `cargo bench --bench convergence -- limit [DIR]` measures where the two
//! schemes head on the held anvil (fixed-anvil, Table 3 samples 1-3): the
//! x, y, z Wh RMS of full 5.5 s runs of the published Euler at dt = 2 µs …
//! 1/256 µs and of the converged scheme at 4 µs … 1/32 µs, and of both with
//! the return spring's preload moved by 1e-9 … 6e-9 of itself (the published
//! Euler at 62.5 ns by 1e-9 … 1e-6) (what the
//! window's statistics alone do: the dynamics are chaotic, so a nudge gives
//! another sample of the same statistics; the initial hammer angle would not
//! do for the published Euler, which sees it only through the step in which
//! the first contact is found). It writes `limit.csv` and one figure of x against
//! dt per hand (`limit-x-sample-N.png/.svg`) to DIR (default
//! `target/convergence`), prints the table, and exits non-zero when the
//! published Euler's three finest steps do not lie within the converged
//! scheme's mean ± 2.5 statistical errors (about 4 minutes on 2 cores).

use mitigate::metrics::MetricsConfig;
use mitigate::params::{IntegrationScheme, Params};
use mitigate::presets::{hand, preset, PRESETS, TABLE3};
use mitigate::simulation::run;
use mitigate::study::report::plots::{step_convergence, StepSeries};
use rayon::prelude::*;
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

const TARGET_PCT: f64 = 0.5;
const TARGET_COST: f64 = 1.5;

fn setup(preset_name: &str, hand_name: &str, scheme: IntegrationScheme) -> Params {
    let mut p = preset(preset_name).unwrap();
    hand(hand_name).unwrap().apply(&mut p);
    p.integration.scheme = scheme;
    p
}

fn wh(p: &Params) -> [f64; 3] {
    run(p, &MetricsConfig::default(), 1.0)
        .unwrap()
        .metrics
        .wh_rms
        .to_array()
}

fn best_of_three(p: &Params) -> f64 {
    (0..3)
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(run(p, &MetricsConfig::default(), 1.0).unwrap());
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// One run of the limit study.
struct Point {
    hand: &'static str,
    scheme: IntegrationScheme,
    dt_s: f64,
    /// Return spring preload moved by this share of itself.
    nudge: f64,
    wh: [f64; 3],
    stat_pct: [f64; 3],
    energy_j: f64,
    contacts_per_blow: f64,
}

const LIMIT_HANDS: [&str; 3] = ["sample-1", "sample-2", "sample-3"];
/// Statistical errors a step's value may lie from the converged mean.
const LIMIT_SIGMAS: f64 = 2.5;

fn limit_point(hand: &'static str, scheme: IntegrationScheme, dt_s: f64, nudge: f64) -> Point {
    let mut p = setup("fixed-anvil", hand, scheme);
    p.integration.dt_s = dt_s;
    p.hammer.spring_preload_n *= 1.0 + nudge;
    let out = run(&p, &MetricsConfig::default(), 1.0).unwrap();
    let t = out.tightening();
    let stat = out.metrics.wh_rms_stat_pct.map_or([f64::NAN; 3], |s| s.to_array());
    Point {
        hand,
        scheme,
        dt_s,
        nudge,
        wh: out.metrics.wh_rms.to_array(),
        stat_pct: stat,
        energy_j: t.energy_per_blow_j.unwrap_or(f64::NAN),
        contacts_per_blow: t.contacts_per_blow.unwrap_or(f64::NAN),
    }
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (m, (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt())
}

fn limit(dir: PathBuf) {
    use IntegrationScheme::{Converged, PublishedEuler};
    let mut jobs = vec![];
    for hand in LIMIT_HANDS {
        jobs.extend((-1..=8).map(|k| (hand, PublishedEuler, k, 0.0)));
        jobs.extend((-2..=5).map(|k| (hand, Converged, k, 0.0)));
        jobs.extend((1..=6).map(|j| (hand, Converged, 0, j as f64 * 1e-9)));
        jobs.extend((6..=9).map(|j| (hand, PublishedEuler, 4, 10f64.powi(-j))));
    }
    // the finest steps first, so that the two cores finish together
    jobs.sort_by_key(|j| std::cmp::Reverse(j.2));
    let t0 = Instant::now();
    let points: Vec<Point> = jobs
        .into_par_iter()
        .map(|(hand, scheme, k, nudge)| limit_point(hand, scheme, 1e-6 / 2f64.powi(k), nudge))
        .collect();
    std::fs::create_dir_all(&dir).unwrap();
    let mut csv = std::fs::File::create(dir.join("limit.csv")).unwrap();
    writeln!(csv, "hand,scheme,dt_s,preload_nudge,wh_x,wh_y,wh_z,stat_x_pct,stat_y_pct,stat_z_pct,energy_per_blow_j,contacts_per_blow").unwrap();
    for p in &points {
        writeln!(
            csv,
            "{},{:?},{:e},{:e},{},{},{},{},{},{},{},{}",
            p.hand,
            p.scheme,
            p.dt_s,
            p.nudge,
            p.wh[0],
            p.wh[1],
            p.wh[2],
            p.stat_pct[0],
            p.stat_pct[1],
            p.stat_pct[2],
            p.energy_j,
            p.contacts_per_blow
        )
        .unwrap();
    }
    let mut missed = false;
    for hand in LIMIT_HANDS {
        let of = |scheme: IntegrationScheme, nudged: bool| -> Vec<&Point> {
            let mut v: Vec<&Point> = points
                .iter()
                .filter(|p| p.hand == hand && p.scheme == scheme && (p.nudge != 0.0) == nudged)
                .collect();
            v.sort_by(|a, b| b.dt_s.total_cmp(&a.dt_s));
            v
        };
        println!("\n{hand}, held anvil: Wh RMS x / y / z (m/s²), energy per blow (J), contacts per blow");
        for scheme in [PublishedEuler, Converged] {
            for p in of(scheme, false) {
                println!(
                    "  {:<15} dt = {:>9.3} ns   x {:.4}  y {:.4}  z {:.4}   E {:.4}   {:.3}",
                    format!("{scheme:?}"),
                    p.dt_s * 1e9,
                    p.wh[0],
                    p.wh[1],
                    p.wh[2],
                    p.energy_j,
                    p.contacts_per_blow
                );
            }
        }
        for (scheme, at) in [
            (Converged, "1 µs, preload moved by 1e-9 … 6e-9"),
            (PublishedEuler, "62.5 ns, preload moved by 1e-9 … 1e-6"),
        ] {
            let x: Vec<f64> = of(scheme, true).iter().map(|p| p.wh[0]).collect();
            let (m, sd) = mean_sd(&x);
            println!("  {scheme:?} at {at}: x {m:.4} ± {sd:.4} (sd of {})", x.len());
        }
        // the converged scheme's limit: the mean over its steps and nudges;
        // its band: ± LIMIT_SIGMAS window statistical errors (the estimate
        // of the 1 µs run)
        // (its steps up to the published one: the coarser ones are no part of the limit)
        let conv: Vec<&Point> = points
            .iter()
            .filter(|p| p.hand == hand && p.scheme == Converged && p.dt_s <= 1e-6)
            .collect();
        let (m, sd) = mean_sd(&conv.iter().map(|p| p.wh[0]).collect::<Vec<_>>());
        let stat = conv.iter().find(|p| p.dt_s == 1e-6 && p.nudge == 0.0).unwrap().stat_pct[0] / 100.0 * m;
        let (lo, hi) = (m - LIMIT_SIGMAS * stat, m + LIMIT_SIGMAS * stat);
        let published = of(PublishedEuler, false);
        let finest = &published[published.len().saturating_sub(3)..];
        let inside = finest.iter().all(|p| (lo..=hi).contains(&p.wh[0]));
        missed |= !inside;
        println!(
            "  converged x over {} runs: {m:.4} ± {sd:.4} (sd), window statistical error {stat:.4}; published Euler at its three finest steps {}: {}",
            conv.len(),
            finest.iter().map(|p| format!("{:.4}", p.wh[0])).collect::<Vec<_>>().join(", "),
            if inside { "inside the band" } else { "OUTSIDE the band" }
        );
        let line = |scheme: IntegrationScheme, label: &str| StepSeries {
            label: label.to_string(),
            points: of(scheme, false).iter().map(|p| (p.dt_s, p.wh[0])).collect(),
        };
        step_convergence(
            &dir.join(format!("limit-x-{hand}")),
            &format!("Held anvil, {hand}: x Wh RMS against the step"),
            "x Wh RMS over the 5 s window (m/s²)",
            &[
                line(PublishedEuler, "published Euler"),
                line(Converged, "converged scheme"),
            ],
            Some((lo, hi, format!("converged mean ± {LIMIT_SIGMAS} statistical errors"))),
        )
        .unwrap();
    }
    println!(
        "\n{} runs in {:.0} s; table and figures in {}",
        points.len(),
        t0.elapsed().as_secs_f64(),
        dir.display()
    );
    if missed {
        eprintln!("the published Euler's finest steps do not reach the converged scheme's band");
        std::process::exit(1);
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "limit") {
        let dir = args
            .get(i + 1)
            .filter(|a| !a.starts_with('-'))
            .map_or_else(|| PathBuf::from("target/convergence"), PathBuf::from);
        return limit(dir);
    }
    // `cargo bench` passes --bench; `-- cost` measures the cost alone
    let cost_only = std::env::args().any(|a| a == "cost");
    let mut worst = [0.0f64; 2];
    println!("preset           hand      scheme      Δx %    Δy %    Δz %   (dt = 1 µs → 0.5 µs)");
    for pr in PRESETS.iter().filter(|_| !cost_only) {
        for (h, ..) in TABLE3 {
            for (k, scheme) in [IntegrationScheme::PublishedEuler, IntegrationScheme::Converged]
                .into_iter()
                .enumerate()
            {
                let p = setup(pr.name, h, scheme);
                let mut half = p.clone();
                half.integration.dt_s /= 2.0;
                let (a, b) = (wh(&p), wh(&half));
                let change: Vec<f64> = (0..3).map(|i| 100.0 * (b[i] - a[i]) / a[i]).collect();
                worst[k] = change.iter().fold(worst[k], |m, c| m.max(c.abs()));
                println!(
                    "{:<16} {h:<9} {:<11} {:+6.2}  {:+6.2}  {:+6.2}",
                    pr.name,
                    format!("{scheme:?}").chars().take(11).collect::<String>(),
                    change[0],
                    change[1],
                    change[2]
                );
            }
        }
    }
    println!(
        "largest per-axis change: PublishedEuler {:.2} %, Converged {:.2} % (target < {TARGET_PCT} %)",
        worst[0], worst[1]
    );
    let mut ratios = vec![];
    for name in ["fixed-anvil", "appendix", "hard-joint"] {
        let t_pub = best_of_three(&setup(name, "sample-1", IntegrationScheme::PublishedEuler));
        let t_conv = best_of_three(&setup(name, "sample-1", IntegrationScheme::Converged));
        println!(
            "cost {name}: PublishedEuler {t_pub:.3} s, Converged {t_conv:.3} s, ×{:.2}",
            t_conv / t_pub
        );
        ratios.push(t_conv / t_pub);
    }
    let worst_cost = ratios.iter().cloned().fold(0.0, f64::max);
    println!("largest cost ratio ×{worst_cost:.2} (target ≤ ×{TARGET_COST})");
    if worst[1] >= TARGET_PCT || worst_cost > TARGET_COST {
        eprintln!("a target of the converged scheme is missed");
        std::process::exit(1);
    }
}
