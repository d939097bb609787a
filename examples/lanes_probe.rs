use mitigate::model::{simulate_batch, Model};
use mitigate::params::MechanismForm;
use mitigate::presets::{hand, preset};
use std::time::Instant;
fn main() {
    for form in [MechanismForm::Published, MechanismForm::Consistent] {
        let models: Vec<Model> = (0..8)
            .map(|k| {
                let mut p = preset("fixed-anvil").unwrap();
                hand(["sample-1", "sample-2", "sample-3", "sample-4", "sample-5"][k % 5])
                    .unwrap()
                    .apply(&mut p);
                p.mechanism.form = form;
                p.integration.duration_s = 0.5;
                p.integration.window_s = 0.4;
                Model::new(&p).unwrap()
            })
            .collect();
        let refs: Vec<&Model> = models.iter().collect();
        for w in [1, 4, 8] {
            let mut obs = vec![(); 8];
            let t = Instant::now();
            let r = simulate_batch(&refs, &mut obs, w);
            let dt = t.elapsed().as_secs_f64();
            println!(
                "{form:?} width {w}: {:.1} ns per lane-step ({})",
                dt / (8.0 * 500_000.0) * 1e9,
                r.len()
            );
        }
    }
}
