//! The discretization error estimate: on a damped oscillator with an exact
//! solution it brackets the true error of both schemes; on the model, the
//! published step's estimate covers its distance to a converged run.

use mitigate::convergence::estimate;
use mitigate::metrics::MetricsConfig;
use mitigate::params::IntegrationScheme;
use mitigate::presets::{hand, preset};
use mitigate::simulation::{run, run_estimated};

/// x'' + 2ζω x' + ω² x = 0, x(0) = 1, x'(0) = 0.
const OMEGA: f64 = 2.0 * std::f64::consts::PI * 50.0;
const ZETA: f64 = 0.05;
const T_END: f64 = 1.0;
const T_WIN: f64 = 0.5;

fn exact(t: f64) -> f64 {
    let wd = OMEGA * (1.0 - ZETA * ZETA).sqrt();
    (-ZETA * OMEGA * t).exp() * ((wd * t).cos() + ZETA * OMEGA / wd * (wd * t).sin())
}

/// RMS of x over the window [T_END − T_WIN, T_END].
fn exact_rms() -> f64 {
    let n = 2_000_000;
    let h = T_WIN / n as f64;
    // Simpson's rule of x² on a fine grid
    let f = |i: usize| exact(T_END - T_WIN + i as f64 * h).powi(2);
    let mut sum = f(0) + f(n);
    for i in 1..n {
        sum += if i % 2 == 1 { 4.0 } else { 2.0 } * f(i);
    }
    (sum * h / 3.0 / T_WIN).sqrt()
}

/// The oscillator stepped as the model is: the momentum from the step's
/// start (`semi = false`: explicit Euler, the displacement with the old
/// velocity) or the displacement with the new one (`semi = true`).
fn rms(dt: f64, semi: bool) -> f64 {
    let steps = (T_END / dt).round() as usize;
    let start = steps - (T_WIN / dt).round() as usize;
    let (mut x, mut v) = (1.0f64, 0.0f64);
    let mut sum = 0.0;
    for i in 0..steps {
        if i >= start {
            sum += x * x;
        }
        let a = -2.0 * ZETA * OMEGA * v - OMEGA * OMEGA * x;
        let v_old = v;
        v += a * dt;
        x += if semi { v } else { v_old } * dt;
    }
    (sum / (steps - start) as f64).sqrt()
}

#[test]
fn the_estimate_brackets_the_true_error_of_both_schemes_on_an_oscillator() {
    let truth = exact_rms();
    for semi in [false, true] {
        for dt in [2e-4, 1e-4, 5e-5] {
            let values = [rms(dt, semi), rms(dt / 2.0, semi), rms(dt / 4.0, semi)];
            let true_pct = 100.0 * (values[0] - truth).abs() / values[0];
            for levels in [2, 3] {
                let e = estimate(&values[..levels]).unwrap();
                assert!(
                    e.err_pct >= true_pct && e.err_pct <= 10.0 * true_pct,
                    "semi {semi}, dt {dt}, {levels} levels: estimate {:.4} % vs true {true_pct:.4} % ({e:?})",
                    e.err_pct
                );
            }
        }
    }
}

#[test]
fn the_published_estimate_covers_the_distance_to_a_converged_run() {
    let mut p = preset("fixed-anvil").unwrap();
    hand("sample-1").unwrap().apply(&mut p);
    let cfg = MetricsConfig::default();
    let (published, bars) = run_estimated(&p, &cfg, 1.0, 3).unwrap();
    let mut c = p.clone();
    c.integration.scheme = IntegrationScheme::Converged;
    c.integration.dt_s /= 4.0;
    let converged = run(&c, &cfg, 1.0).unwrap();
    let (x_pub, x_conv) = (published.metrics.wh_rms.x, converged.metrics.wh_rms.x);
    let distance_pct = 100.0 * (x_pub - x_conv).abs() / x_pub;
    let err = bars.wh_rms[0].unwrap().err_pct;
    // the published step reads x several per cent low (the issue: ≈ 6 %)
    assert!(distance_pct > 2.0, "x {x_pub} vs converged {x_conv}");
    assert!(
        err >= distance_pct,
        "estimate {err:.2} % < distance {distance_pct:.2} %"
    );
    // and the estimate is of the value the run reports: the run at dt itself
    assert_eq!(published.metrics, run(&p, &cfg, 1.0).unwrap().metrics);
}
