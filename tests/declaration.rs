//! The virtual type test: the brake's held limit is the held anvil, and a
//! study with `type_test` declares a_hd ± K from its runs as the statistics
//! say, beside the declaration of its measured operators; bad type tests
//! are refused before anything runs.

mod common;

use common::{read, run_fresh, stderr_of, study};
use mitigate::metrics::MetricsConfig;
use mitigate::params::{IntegrationScheme, Params};
use mitigate::presets::{hand, preset};
use mitigate::simulation::run;
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

/// Wh RMS x, y, z and a_hv of 66 ms (three blows) at dt = 0.125 µs.
fn short(mut p: Params, scheme: IntegrationScheme) -> [f64; 4] {
    hand("sample-1").unwrap().apply(&mut p);
    p.integration.scheme = scheme;
    p.integration.dt_s = 0.125e-6;
    p.integration.duration_s = 0.066;
    p.integration.window_s = 0.06;
    let m = run(&p, &MetricsConfig::default(), 1.0).unwrap().metrics;
    let w = m.wh_rms.to_array();
    [w[0], w[1], w[2], m.a_hv]
}

fn held_brake(socket_stiffness: f64) -> Params {
    let mut p = preset("brake").unwrap();
    p.joint.brake_torque_nm = Some(1e9);
    p.joint.socket_stiffness_nm_per_rad = socket_stiffness;
    p.joint.socket_damping_ratio = 0.5;
    p
}

#[test]
fn a_brake_that_never_slips_on_a_stiff_socket_is_the_held_anvil() {
    for scheme in [IntegrationScheme::PublishedEuler, IntegrationScheme::Converged] {
        let held = short(preset("fixed-anvil").unwrap(), scheme);
        let dev = |k: f64| -> Vec<f64> {
            short(held_brake(k), scheme)
                .iter()
                .zip(held)
                .map(|(b, h)| (b / h - 1.0).abs())
                .collect()
        };
        let (soft, stiff) = (dev(1e6), dev(1e7));
        // measured: x 0.07-0.13 %, y, z, a_hv ≤ 0.03 % at 1e7 N m/rad
        assert!(stiff.iter().all(|d| *d < 0.005), "{scheme:?}: {stiff:?}");
        // and the limit is approached: the stiffer socket is the closer (x: 0.7-0.9 % at 1e6)
        assert!(stiff[0] < soft[0], "{scheme:?}: {stiff:?} vs {soft:?}");
    }
}

#[test]
fn the_brake_lets_the_output_turn_slowly_and_a_bolt_and_a_brake_exclude_each_other() {
    let mut p = preset("brake").unwrap();
    hand("sample-1").unwrap().apply(&mut p);
    p.integration.duration_s = 0.55;
    p.integration.window_s = 0.5;
    let t = run(&p, &MetricsConfig::default(), 1.0).unwrap().tightening();
    let rpm = t.output_rpm.unwrap();
    assert!(rpm > 0.5 && rpm < 10.0, "output at {rpm} min⁻¹");
    assert!(t.time_to_target_s.is_none());
    p.joint.target_torque_nm = Some(50.0);
    let e = mitigate::model::Model::new(&p).err().unwrap().to_string();
    assert!(e.contains("joint.brake_torque_nm") && e.contains("not both"), "{e}");
}

fn csv(p: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let text = read(p);
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(str::to_string).collect();
    lines
        .map(|l| head.iter().cloned().zip(l.split(',').map(str::to_string)).collect())
        .collect()
}

fn sd(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

#[test]
fn a_type_test_declares_each_variant_from_its_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let a = run_fresh(data("type-test.ron"), &out).success();
    // sample-3 is in the population, but the test has two operators
    assert!(
        stderr_of(&a).contains("runs the first 2 hands of each population"),
        "{}",
        stderr_of(&a)
    );
    let runs = csv(&out.join("runs.csv"));
    // 2 forms × 2 variants × 2 operators × 3 runs
    assert_eq!(runs.len(), 24);
    assert!(runs.iter().any(|r| r["hand"] == "sample-2 run 3"));
    assert!(!runs.iter().any(|r| r["hand"].starts_with("sample-3")));
    let decl = csv(&out.join("declaration.csv"));
    assert_eq!(decl.len(), 4);
    for d in &decl {
        // a_hd and K by hand from runs.csv: the operators' means, their mean and 1.65·sd
        let means: Vec<f64> = ["sample-1", "sample-2"]
            .iter()
            .map(|op| {
                let v: Vec<f64> = runs
                    .iter()
                    .filter(|r| r["form"] == d["form"] && r["variant"] == d["variant"] && r["hand"].starts_with(op))
                    .map(|r| r["a_hv"].parse().unwrap())
                    .collect();
                assert_eq!(v.len(), 3);
                v.iter().sum::<f64>() / 3.0
            })
            .collect();
        let a_hd: f64 = d["a_hd_ms2"].parse().unwrap();
        let k: f64 = d["k_ms2"].parse().unwrap();
        assert!((a_hd - (means[0] + means[1]) / 2.0).abs() < 1e-9 * a_hd, "{d:?}");
        assert!((k - 1.65 * sd(&means)).abs() < 1e-9 * a_hd.max(1.0), "{d:?}");
        let eav: f64 = d["eav_hours"].parse().unwrap();
        assert!((eav - 8.0 * (2.5 / a_hd).powi(2)).abs() < 1e-9);
        // a test that fails the validity rule is not judged against the target
        let expected = match (d["valid"].as_str(), a_hd <= 12.0) {
            ("false", _) => "",
            (_, true) => "true",
            _ => "false",
        };
        assert_eq!(d["meets_target"], expected, "{d:?}");
    }
    let handle = decl
        .iter()
        .find(|d| d["form"] == "published" && d["variant"] == "isolated-handle")
        .unwrap();
    let base = decl
        .iter()
        .find(|d| d["form"] == "published" && d["variant"] == "baseline")
        .unwrap();
    let change: f64 = handle["change_ms2"].parse().unwrap();
    let judged = handle["valid"] != "false" && base["valid"] != "false";
    assert_eq!(handle["change_beyond_k"].is_empty(), !judged, "{handle:?}");
    let (a, a0): (f64, f64) = (handle["a_hd_ms2"].parse().unwrap(), base["a_hd_ms2"].parse().unwrap());
    assert!((change - (a - a0)).abs() < 1e-9);
    let report = read(&out.join("report.md"));
    assert!(report.contains("## Declaration"), "{report}");
    // Table 2's first three operators by hand: a_hv = √(x² + y² + z²) = 1.17085, 0.96468,
    // 1.00309 g → mean 1.04621 g = 10.263 m/s² (g = 9.81); s_R = 0.10964 g = 1.0756 m/s²,
    // K = 1.65·s_R = 1.775 m/s²
    assert!(
        report.contains("declare a_hd = 10.26 ± 1.77 m/s² (s_R = 1.08 m/s²)"),
        "{report}"
    );
    assert!(report.contains("ISO 28927-2") && report.contains("ISO 28927-13"));
}

#[test]
fn bad_type_tests_are_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let head = "Study(title: \"t\", baseline: Baseline(preset: \"brake\"), duration_s: 0.02, window_s: 0.01, hands: [Preset(\"sample-1\"), Preset(\"sample-2\")],\n";
    for (body, needle) in [
        ("type_test: Some(TypeTest(operators: 1)))", "type_test.operators = 1"),
        ("type_test: Some(TypeTest(operators: 3)))", "holds 2 hands"),
        ("type_test: Some(TypeTest(runs: 1)))", "type_test.runs = 1"),
        ("type_test: Some(TypeTest(runs: 1000000)))", "give 2 to 100"),
        ("type_test: Some(TypeTest(motor_speed_pct: 120)))", "type_test.motor_speed_pct = 120"),
        ("type_test: Some(TypeTest(declare_at_most_ms2: Some(-1))))", "declare_at_most_ms2"),
        (
            "type_test: Some(TypeTest(operators: 2)), measurements: [Measurement(name: \"sample-1\", x_g: Some(0.5), y_g: Some(0.5), z_g: Some(0.5))])",
            "type_test.measured",
        ),
        (
            "type_test: Some(TypeTest(operators: 2, measured: [Measurement(name: \"a\", x_g: Some(0.5))])))",
            "give x_g, y_g and z_g",
        ),
        ("type_test: Some(TypeTest(coverage: 0)))", "type_test.coverage = 0"),
        (
            "type_test: Some(TypeTest(operators: 2, measured: [Measurement(name: \"a\", x_g: Some(0.5), y_g: Some(0.5), z_g: Some(0.5)), Measurement(name: \"a\", x_g: Some(0.6), y_g: Some(0.5), z_g: Some(0.5))])))",
            "names `a` twice",
        ),
    ] {
        let p = study(dir.path(), "bad.ron", &format!("{head}{body}"));
        let out = dir.path().join("out");
        let a = run_fresh(&p, &out).code(2);
        let e = stderr_of(&a);
        assert!(e.contains(needle), "{body}: {e}");
        assert!(!out.exists(), "{body}: a report was written");
    }
}

#[test]
fn an_operator_draws_the_same_runs_in_every_form_whatever_its_place() {
    // the study's own population is smaller than the test, but every form brings its hands
    let dir = tempfile::tempdir().unwrap();
    let p = study(
        dir.path(),
        "perm.ron",
        "Study(title: \"t\", baseline: Baseline(preset: \"brake\"), duration_s: 0.03, window_s: 0.02, hands: [Preset(\"sample-1\")],\n\
         type_test: Some(TypeTest(operators: 2, runs: 2)),\n\
         forms: [Form(name: \"a\", description: \"\", overrides: [Mechanism(Published)], hands: Some([Preset(\"sample-1\"), Preset(\"sample-2\")])),\n\
                 Form(name: \"b\", description: \"\", overrides: [Mechanism(Published)], hands: Some([Preset(\"sample-2\"), Preset(\"sample-1\")]))])",
    );
    let out = dir.path().join("r");
    run_fresh(&p, &out).success();
    let runs = csv(&out.join("runs.csv"));
    assert_eq!(runs.len(), 8);
    for r in runs.iter().filter(|r| r["form"] == "a") {
        let twin = runs
            .iter()
            .find(|o| o["form"] == "b" && o["hand"] == r["hand"])
            .unwrap();
        assert_eq!(r["a_hv"], twin["a_hv"], "{}", r["hand"]);
    }
}
