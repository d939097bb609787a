use mitigate::metrics::MetricsConfig;
use mitigate::presets::{hand, preset};
use mitigate::simulation;
use std::time::Instant;
fn main() {
    let params: Vec<_> = (0..8)
        .map(|k| {
            let mut p = preset("fixed-anvil").unwrap();
            hand("sample-1").unwrap().apply(&mut p);
            p.grip.z_hz = 60.0 + 8.0 * k as f64;
            p.integration.duration_s = 1.1;
            p.integration.window_s = 1.0;
            p
        })
        .collect();
    let refs: Vec<_> = params.iter().collect();
    let cfg = MetricsConfig::default();
    let widths: Vec<usize> = std::env::args().skip(1).map(|a| a.parse().unwrap()).collect();
    for w in widths {
        if std::env::var("PROBE_METRICS").is_ok() {
            let t = Instant::now();
            let r = simulation::run_batch(&refs, &cfg, 1.0, w);
            let dt = t.elapsed().as_secs_f64();
            println!("width {w}: {:.1} ms per run ({})", dt / 8.0 * 1e3, r.len());
        }
        let models: Vec<_> = params.iter().map(|p| mitigate::model::Model::new(p).unwrap()).collect();
        let mrefs: Vec<_> = models.iter().collect();
        let mut obs = vec![(); 8];
        let t = Instant::now();
        let r = mitigate::model::simulate_batch(&mrefs, &mut obs, w);
        println!(
            "   model only: {:.1} ms per run ({})",
            t.elapsed().as_secs_f64() / 8.0 * 1e3,
            r.len()
        );
    }
}
#[allow(dead_code)]
fn model_only() {}
