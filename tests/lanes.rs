//! Every shipped study's first batch, run on SIMD lanes and one run at a
//! time: the same numbers, bit for bit (the runs shortened to 60 ms so that
//! the test stays short; the structure of each batch is the study's).

use mitigate::model::lane_width;
use mitigate::study::expand::{plan, read_study};
use mitigate::study::run::exec::{batches, execute, ExecOptions, Outcome, RunSettings};
use std::path::Path;

#[test]
fn every_shipped_study_s_first_batch_is_the_same_on_lanes() {
    let width = lane_width();
    let mut studies: Vec<_> = std::fs::read_dir("studies")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    studies.sort();
    assert!(studies.len() >= 10, "the shipped studies: {studies:?}");
    let mut lanes_used = 0;
    for path in &studies {
        let plan = plan(read_study(Path::new(path)).unwrap()).unwrap();
        let mut specs = plan.runs.clone();
        for s in &mut specs {
            s.params.integration.duration_s = 0.06;
            s.params.integration.window_s = 0.05;
        }
        let all: Vec<usize> = (0..specs.len()).collect();
        let Some((first, lanes)) = batches(&specs, &all, width).into_iter().next() else {
            panic!("{}: no run", path.display());
        };
        lanes_used = lanes_used.max(lanes);
        let batch: Vec<_> = first.iter().map(|k| specs[*k].clone()).collect();
        let study = &plan.file.study;
        let settings = RunSettings {
            metrics: study.metrics.clone(),
            daily_hours: study.daily_hours,
            error_levels: study.error_estimate.then_some(study.error_levels),
            replicas: study.replicas.as_ref().map(|r| r.plan()),
        };
        let run = |lane_width| {
            let opts = ExecOptions {
                threads: Some(1),
                lane_width: Some(lane_width),
                ..ExecOptions::default()
            };
            execute(&batch, &settings, &opts).0
        };
        let (on_lanes, alone) = (run(lanes), run(1));
        assert_eq!(on_lanes.len(), batch.len());
        for (a, b) in on_lanes.iter().zip(&alone) {
            assert_eq!((a.index, &a.hand, &a.variant), (b.index, &b.hand, &b.variant));
            assert!(
                matches!(a.outcome, Outcome::Computed(_)),
                "{}: run {} failed: {:?}",
                path.display(),
                a.index,
                a.outcome
            );
            // every number as Rust prints it (shortest round trip): unlike
            // `==`, tells −0 from 0 and compares NaNs
            assert!(
                format!("{:?}", a.outcome) == format!("{:?}", b.outcome),
                "{}: run {} ({} lanes) differs from its run alone",
                path.display(),
                a.index,
                lanes
            );
        }
        eprintln!("{}: {} runs on {lanes} lanes, equal", path.display(), batch.len());
    }
    // on a CPU with a vector unit some batch ran on more than one lane
    assert!(width == 1 || lanes_used > 1, "no batch used the lanes");
}
