//! Study throughput on SIMD lanes against the scalar executor, on this
//! machine, in one run: `studies/z-decoupling.ron` (60 runs in three forms,
//! each with its error estimate at dt, dt/2, dt/4) and
//! `studies/sensitivity-sobol.ron` (2 049 runs), every run computed (no
//! cache), on all cores. Prints the wall times, the lane width and the
//! speed-up, and checks that both executors give the same numbers.
//!
//! `cargo bench --bench lanes` (about 3 minutes on 2 cores); `-- sobol` or
//! `-- z-decoupling` runs one study.

use mitigate::model::lane_width;
use mitigate::study::expand::{plan, read_study};
use mitigate::study::run::exec::{execute, ExecOptions, RunSettings};
use std::path::Path;
use std::time::Instant;

fn main() {
    let filter: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with('-')).collect();
    let width = lane_width();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!("lane width {width} (detected), {threads} threads");
    println!("| study | runs | scalar (s) | {width} lanes (s) | speed-up |");
    println!("|---|---|---|---|---|");
    for study in ["studies/z-decoupling.ron", "studies/sensitivity-sobol.ron"] {
        if !filter.is_empty() && !filter.iter().any(|f| study.contains(f.as_str())) {
            continue;
        }
        let plan = plan(read_study(Path::new(study)).expect("study")).expect("plan");
        let s = &plan.file.study;
        let settings = RunSettings {
            metrics: s.metrics.clone(),
            daily_hours: s.daily_hours,
            error_levels: s.error_estimate.then_some(s.error_levels),
            replicas: s.replicas.as_ref().map(|r| r.plan()),
        };
        let run = |lanes: usize| {
            let opts = ExecOptions {
                threads: Some(threads),
                lane_width: Some(lanes),
                ..ExecOptions::default()
            };
            let t0 = Instant::now();
            let (results, _) = execute(&plan.runs, &settings, &opts);
            (t0.elapsed().as_secs_f64(), results)
        };
        let (t_lanes, on_lanes) = run(width);
        let (t_scalar, alone) = run(1);
        let same = on_lanes
            .iter()
            .zip(&alone)
            .all(|(a, b)| format!("{:?}", a.outcome) == format!("{:?}", b.outcome));
        println!(
            "| {study} | {} | {t_scalar:.1} | {t_lanes:.1} | {:.2}× |",
            plan.runs.len(),
            t_scalar / t_lanes
        );
        assert!(same, "{study}: the lanes' numbers differ from the scalar runs'");
    }
}
