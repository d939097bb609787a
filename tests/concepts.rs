//! The mitigation concepts as hardware: limit cases (element infinitely
//! stiff, or removed → the baseline it replaces) and balances (axial
//! momentum, mean forces, contact forces), on short spans of the validated
//! test condition (`fixed-anvil`, hand `sample-1`).

use mitigate::metrics::MetricsConfig;
use mitigate::model::{simulate, Model, Observer, StepRecord};
use mitigate::params::{ContactLaw, IntegrationScheme, MechanismForm, Params};
use mitigate::presets::{hand, preset};
use mitigate::simulation::run;

/// The validated test condition with sample-1's hand, `duration_s` long,
/// analysed over its second half.
fn condition(duration_s: f64) -> Params {
    let mut p = preset("fixed-anvil").unwrap();
    hand("sample-1").unwrap().apply(&mut p);
    p.integration.duration_s = duration_s;
    p.integration.window_s = duration_s / 2.0;
    p
}

fn consistent(duration_s: f64) -> Params {
    let mut p = condition(duration_s);
    p.mechanism.form = MechanismForm::Consistent;
    p
}

/// Wh-weighted RMS per axis, m/s².
fn wh(p: &Params) -> [f64; 3] {
    run(p, &MetricsConfig::default(), 1.0)
        .unwrap()
        .metrics
        .wh_rms
        .to_array()
}

fn assert_close_per_axis(a: [f64; 3], b: [f64; 3], tol: f64, what: &str) {
    for k in 0..3 {
        let rel = (a[k] - b[k]).abs() / b[k];
        assert!(
            rel <= tol,
            "{what}: axis {k}: {} vs {} ({:.3} %)",
            a[k],
            b[k],
            100.0 * rel
        );
    }
}

const SPAN_S: f64 = 0.3;

#[test]
fn consistent_mechanism_balances_axial_momentum_at_every_step() {
    let p = consistent(0.1);
    let model = Model::new(&p).unwrap();
    let mut s = model.initial_state();
    let dt = p.integration.dt_s;
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    for _ in 0..100_000 {
        let before = model.axial_momentum(&s);
        let rec = model.advance(&mut s);
        let change = model.axial_momentum(&s) - before;
        worst = worst.max((change - dt * rec.f_ext_axial).abs());
        scale = scale
            .max(model.axial_momentum(&s).abs())
            .max((dt * rec.f_ext_axial).abs());
    }
    assert!(scale > 0.0);
    assert!(
        worst <= 1e-9 * scale,
        "momentum book-keeping off by {worst:e} (scale {scale:e})"
    );
}

/// Mean of the mechanism's axial force on the housing over the window.
fn mean_mechanism_force(p: &Params) -> f64 {
    simulate(&Model::new(p).unwrap(), &mut ())
        .unwrap()
        .housing_axial_force_mean_n
}

#[test]
fn consistent_preload_is_self_equilibrated_the_published_one_loads_the_hand() {
    // at rest under the preload, nothing moves and nothing pushes the housing
    for form in [MechanismForm::Published, MechanismForm::Consistent] {
        let mut p = condition(0.01);
        p.mechanism.form = form;
        p.motor.speed_rpm = 1e-9;
        p.hammer.initial_angle_deg = 0.0;
        let model = Model::new(&p).unwrap();
        let mut s = model.initial_state();
        s.h_mot = 0.0;
        s.h_ham = 0.0;
        for _ in 0..1000 {
            let rec = model.advance(&mut s);
            assert!(rec.f_mech_axial.abs() < 1e-6, "{form:?}: {}", rec.f_mech_axial);
        }
    }
    // while striking, the published mechanism pushes the housing on average
    // (the hand spring carries it); the consistent one does not
    let published = mean_mechanism_force(&condition(SPAN_S));
    let consistent = mean_mechanism_force(&consistent(SPAN_S));
    assert!(published > 100.0, "published mean axial force {published} N");
    assert!(
        consistent.abs() < 0.02 * published,
        "consistent mean {consistent} N vs {published} N"
    );
}

#[test]
fn stiff_carrier_mount_is_the_rigid_consistent_mechanism() {
    let rigid = consistent(SPAN_S);
    let mut stiff = rigid.clone();
    stiff.mitigation.isolator_hz = 5000.0;
    stiff.mitigation.isolator_zeta = 0.2;
    assert_close_per_axis(wh(&stiff), wh(&rigid), 0.005, "5 kHz carrier mount");
}

#[test]
fn carrier_isolator_carries_no_mean_force_and_travels_a_bounded_stroke() {
    let mut p = consistent(0.6);
    p.mitigation.isolator_hz = 30.0;
    p.mitigation.isolator_zeta = 0.2;
    let s = simulate(&Model::new(&p).unwrap(), &mut ()).unwrap();
    let travel = s.isolator_travel_mm.expect("an isolator reports its travel");
    assert!(travel > 0.0 && travel < 5.0, "carrier travel {travel} mm");
    // the mount carries the mechanism's momentum exchange only: a mean
    // force of a few newtons at most, against ≈ 300 N of the published path
    assert!(
        s.housing_axial_force_mean_n.abs() < 5.0,
        "{}",
        s.housing_axial_force_mean_n
    );
    assert!(s.blows_in_window > 0);
}

#[test]
fn carrier_isolator_needs_the_consistent_mechanism() {
    let mut p = condition(0.01);
    p.mitigation.isolator_hz = 30.0;
    let e = Model::new(&p).unwrap_err().to_string();
    assert!(
        e.contains("mitigation.isolator_hz") && e.contains("Mechanism(Consistent)"),
        "{e}"
    );
}

#[test]
fn roll_absorber_limits_are_the_baseline() {
    let base = condition(SPAN_S);
    // a tiny inertia does nothing
    let mut tiny = base.clone();
    tiny.mitigation.absorber_inertia_kgm2 = 1e-9;
    tiny.mitigation.absorber_hz = 40.0;
    assert_close_per_axis(wh(&tiny), wh(&base), 0.005, "absorber of 1e-9 kg m²");
    // a very stiff one is that inertia bolted to the housing
    let mut stiff = base.clone();
    stiff.mitigation.absorber_inertia_kgm2 = 0.002;
    stiff.mitigation.absorber_hz = 10_000.0;
    stiff.mitigation.absorber_zeta = 0.3;
    // (the hand's torsional restraints are given as frequencies on J_cg:
    // keep their stiffness and damping while the inertia grows)
    let mut bolted = base.clone();
    let (j, j_bolted) = (base.body.roll_inertia_kgm2, base.body.roll_inertia_kgm2 + 0.002);
    let r = (j / j_bolted).sqrt();
    let g = &mut bolted.grip;
    g.torsional_hz = Some(g.z_hz * r);
    g.torsional_damping_ratio *= r;
    g.roll_hz *= r;
    g.roll_damping_ratio *= r;
    bolted.body.roll_inertia_kgm2 = j_bolted;
    assert_close_per_axis(wh(&stiff), wh(&bolted), 0.005, "absorber at 10 kHz");
}

#[test]
fn stiff_isolated_handle_is_the_baseline() {
    let base = condition(SPAN_S);
    let mut stiff = base.clone();
    stiff.mitigation.handle_mass_kg = 0.2;
    for hz in [
        &mut stiff.mitigation.handle_x_hz,
        &mut stiff.mitigation.handle_y_hz,
        &mut stiff.mitigation.handle_z_hz,
    ] {
        *hz = 5000.0;
    }
    assert_close_per_axis(wh(&stiff), wh(&base), 0.005, "handle on 5 kHz mounts");
    let s = simulate(&Model::new(&stiff).unwrap(), &mut ()).unwrap();
    assert!(s.handle_travel_mm.unwrap() < 0.05, "{:?}", s.handle_travel_mm);
}

#[test]
fn extended_equations_without_elements_are_the_published_ones() {
    // an absorber of negligible inertia forces the extended equations while
    // leaving the published tool
    let base = condition(0.05);
    let mut p = base.clone();
    p.mitigation.absorber_inertia_kgm2 = 1e-15;
    let (a, b) = (Model::new(&base).unwrap(), Model::new(&p).unwrap());
    assert!(!a.is_extended() && b.is_extended());
    let (mut sa, mut sb) = (a.initial_state(), b.initial_state());
    let (mut worst, mut peak) = (0.0f64, 0.0f64);
    for _ in 0..20_000 {
        let (ra, rb) = (a.advance(&mut sa), b.advance(&mut sb));
        for k in 0..3 {
            worst = worst.max((ra.accel[k] - rb.accel[k]).abs());
            peak = peak.max(ra.accel[k].abs());
        }
    }
    assert!(worst <= 1e-6 * peak, "{worst} of {peak}");
}

struct ContactForces {
    min: f64,
    touches: usize,
}

impl Observer for ContactForces {
    fn observe(&mut self, _: u64, rec: &StepRecord) {
        for f in rec.f_impact {
            self.min = self.min.min(f);
            if f > 0.0 {
                self.touches += 1;
            }
        }
    }
}

#[test]
fn compressive_laws_never_pull_the_published_one_does() {
    let mut mins = vec![];
    for law in [
        ContactLaw::Published,
        ContactLaw::ClampedLinear,
        ContactLaw::HuntCrossley,
    ] {
        let mut p = condition(0.2);
        p.impact.law = law;
        p.impact.damping_ratio = 0.3;
        let mut obs = ContactForces { min: 0.0, touches: 0 };
        simulate(&Model::new(&p).unwrap(), &mut obs).unwrap();
        assert!(obs.touches > 100, "{law:?} never struck");
        mins.push(obs.min);
    }
    assert!(mins[0] < 0.0, "the published law pulls at ζ = 0.3: {}", mins[0]);
    assert_eq!(mins[1], 0.0);
    assert_eq!(mins[2], 0.0);
}

#[test]
fn roll_acceleration_feedback_is_well_posed() {
    // beyond J_cg the published one-step-delayed loop diverged; solved within
    // the step it is added inertia
    for kp in [0.05, 0.1, 1.0] {
        let mut p = condition(0.1);
        p.control.kp_dwcg = kp;
        simulate(&Model::new(&p).unwrap(), &mut ()).unwrap();
    }
    let mut p = condition(0.1);
    p.control.kp_dwcg = -0.03;
    let e = p.validate().unwrap_err().to_string();
    assert!(e.contains("control.kp_dwcg") && e.contains("-0.026"), "{e}");
    // the torque limit holds
    let mut p = condition(0.05);
    p.control.kp_wcg = 100.0;
    p.control.torque_limit_nm = Some(0.3);
    for form in [MechanismForm::Published, MechanismForm::Consistent] {
        p.mechanism.form = form;
        let model = Model::new(&p).unwrap();
        let mut s = model.initial_state();
        let mut largest = 0.0f64;
        for _ in 0..50_000 {
            largest = largest.max(model.advance(&mut s).tau_mot.abs());
        }
        assert!(
            largest <= 0.3 && largest > 0.29,
            "{form:?}: |τ_mot| reached {largest} N m"
        );
    }
}

fn floating(duration_s: f64) -> Params {
    let mut p = condition(duration_s);
    p.mechanism.form = MechanismForm::FloatingAnvil;
    p
}

/// Largest per-step error of the axial momentum balance against the
/// external forces (hand, tip, work), and its scale.
fn axial_momentum_error(p: &Params, steps: usize) -> (f64, f64, f64) {
    let model = Model::new(p).unwrap();
    let mut s = model.initial_state();
    let dt = p.integration.dt_s;
    let (mut worst, mut scale, mut work_peak) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..steps {
        let before = model.axial_momentum(&s);
        let rec = model.advance(&mut s);
        assert_eq!(rec.p_axial, before);
        let sum = rec.f_hand_axial + rec.f_tip_axial + rec.f_work_axial;
        assert!((rec.f_ext_axial - sum).abs() <= 1e-9 * rec.f_ext_axial.abs().max(1.0));
        let change = model.axial_momentum(&s) - before;
        worst = worst.max((change - dt * rec.f_ext_axial).abs());
        scale = scale
            .max(model.axial_momentum(&s).abs())
            .max((dt * rec.f_ext_axial).abs());
        work_peak = work_peak.max(rec.f_work_axial);
    }
    (worst, scale, work_peak)
}

#[test]
fn floating_anvil_balances_axial_momentum_with_the_work_as_external_force() {
    for scheme in [IntegrationScheme::PublishedEuler, IntegrationScheme::Converged] {
        let mut p = floating(0.1);
        p.integration.scheme = scheme;
        let (worst, scale, work_peak) = axial_momentum_error(&p, 100_000);
        assert!(scale > 0.0);
        assert!(
            worst <= 1e-9 * scale,
            "{scheme:?}: momentum book-keeping off by {worst:e} (scale {scale:e})"
        );
        // the floor blows leave through the anvil into the work
        assert!(
            work_peak > 10.0 * p.grip.feed_force_n,
            "{scheme:?}: work force peak {work_peak} N"
        );
    }
}

/// The motor stopped, the hammer on the anvil under its preload.
fn at_rest(p: &mut Params) -> (Model, mitigate::model::State) {
    p.motor.speed_rpm = 1e-9;
    p.hammer.initial_angle_deg = 0.0;
    let model = Model::new(p).unwrap();
    let mut s = model.initial_state();
    s.h_mot = 0.0;
    s.h_ham = 0.0;
    (model, s)
}

#[test]
fn floating_anvil_at_rest_carries_the_feed_and_not_the_preload() {
    // feed below the preload: the anvil rests on the front thrust face; feed
    // above it: on the rear one. Either way nothing moves, the work carries
    // the feed, the hand pushes with it, and the preload stays inside the
    // tool: the mechanism's net force on the housing is the work's push
    // passed through the anvil, nothing more.
    for feed in [0.0, 50.0, 300.0] {
        let mut p = floating(0.01);
        p.grip.feed_force_n = feed;
        let play = p.anvil.axial_play_m;
        let (model, mut s) = at_rest(&mut p);
        let z0 = s.anvil_z;
        assert!(
            if feed < 200.0 { z0 <= 0.0 } else { z0 > play },
            "feed {feed}: anvil at {z0}"
        );
        for _ in 0..1000 {
            let rec = model.advance(&mut s);
            assert!(
                (rec.f_work_axial - feed).abs() < 1e-6,
                "feed {feed}: work {}",
                rec.f_work_axial
            );
            assert!(
                (rec.f_hand_axial + feed).abs() < 1e-6,
                "feed {feed}: hand {}",
                rec.f_hand_axial
            );
            assert!(
                (rec.f_mech_axial - feed).abs() < 1e-6,
                "feed {feed}: mechanism {}",
                rec.f_mech_axial
            );
            assert!(rec.f_ext_axial.abs() < 1e-6, "feed {feed}: net {}", rec.f_ext_axial);
            assert!((rec.f_floor - 200.0).abs() < 1e-6, "feed {feed}: floor {}", rec.f_floor);
        }
        assert!((s.anvil_z - z0).abs() < 1e-12, "feed {feed}: the anvil moved");
    }
}

#[test]
fn anvil_held_stiffly_without_work_is_the_consistent_form() {
    // no play, stiff faces, no work, no feed: the anvil rides with the
    // housing and the floor blow reaches it through the front face, as in the
    // consistent form (where the floor sits in the housing). The faces sit in
    // series with the floor, so "stiffly" means far stiffer than the floor's
    // 2e8 N/m (here 150×), which explicit Euler resolves at a quarter step.
    let mut rigid = consistent(SPAN_S);
    rigid.integration.dt_s = 0.25e-6;
    let mut held = rigid.clone();
    held.mechanism.form = MechanismForm::FloatingAnvil;
    held.anvil.axial_play_m = 0.0;
    held.anvil.thrust_stiffness_n_per_m = 3e10;
    held.work.stiffness_n_per_m = 0.0;
    held.grip.feed_force_n = 0.0;
    assert_close_per_axis(wh(&held), wh(&rigid), 0.005, "anvil held stiffly");
}

#[test]
fn floating_anvil_work_carries_the_feed_and_what_the_restraints_add() {
    // statics of steady operation: the mean external forces cancel — the
    // work's mean reaction is the feed plus the mean of the hand's and the
    // tip's restraint forces — and the housing, pushed by the mechanism with
    // that reaction, carries no mean force from the preload (the published
    // form's ≈ 300 N)
    let p = floating(0.6);
    let s = simulate(&Model::new(&p).unwrap(), &mut ()).unwrap();
    let work = s.work_axial_force_mean_n.unwrap();
    let hand = s.hand_axial_force_mean_n.unwrap();
    let tip = s.tip_axial_force_mean_n.unwrap();
    let feed = p.grip.feed_force_n;
    let restraints = -hand - feed - tip;
    assert!(
        (work - (feed + restraints)).abs() <= 0.02 * feed,
        "work {work} N, feed {feed} N, restraints {restraints} N (hand {hand}, tip {tip})"
    );
    assert!(tip == 0.0, "the work replaces the tip's axial restraint: {tip}");
    assert!(
        (s.housing_axial_force_mean_n - work).abs() <= 0.02 * feed,
        "mechanism on the housing {} N vs work {work} N",
        s.housing_axial_force_mean_n
    );
    assert!(s.blows_in_window > 0);
    let [lo, hi] = s.anvil_travel_mm.unwrap();
    assert!(
        lo < hi && hi <= 1e3 * p.anvil.axial_play_m + 0.05,
        "anvil travel {lo}..{hi} mm"
    );
}

#[test]
fn floating_anvil_rejects_what_is_defined_on_the_other_forms() {
    let mut p = floating(0.01);
    p.mitigation.axial_transmission = 0.0;
    let e = Model::new(&p).unwrap_err().to_string();
    assert!(
        e.contains("mitigation.axial_transmission") && e.contains("path contribution"),
        "{e}"
    );
    // the thrust faces exist with a floating anvil only
    for form in [MechanismForm::Published, MechanismForm::Consistent] {
        let mut p = condition(0.01);
        p.mechanism.form = form;
        p.anvil.thrust_stiffness_n_per_m = 2e6;
        let e = Model::new(&p).unwrap_err().to_string();
        assert!(
            e.contains("anvil.thrust_stiffness_n_per_m") && e.contains("Mechanism(FloatingAnvil)"),
            "{form:?}: {e}"
        );
    }
    for (field, value) in [
        ("mitigation.axial_absorber_mass_kg", 2.0),
        ("mitigation.axial_absorber_mass_kg", f64::NAN),
        ("mitigation.axial_absorber_hz", 0.0),
        ("mitigation.isolator_hz", f64::NAN),
        ("mitigation.axial_stroke_m", 0.0),
    ] {
        let mut p = floating(0.01);
        p.mitigation.axial_absorber_mass_kg = 0.1;
        // refused where it is set, or where the model is built
        let e = match p.set(field, value) {
            Err(e) => e.to_string(),
            Ok(()) => Model::new(&p).unwrap_err().to_string(),
        };
        assert!(e.contains(field), "{field} = {value}: {e}");
    }
    let mut p = floating(0.01);
    p.anvil.thrust_stiffness_n_per_m = 0.0;
    let e = Model::new(&p).unwrap_err().to_string();
    assert!(e.contains("anvil.thrust_stiffness_n_per_m") && e.contains("2e8"), "{e}");
    let mut p = floating(0.01);
    p.anvil.thrust_stiffness_n_per_m = 1e11;
    let e = Model::new(&p).unwrap_err().to_string();
    assert!(e.contains("integration.dt_s") && e.contains("floating anvil"), "{e}");
}

/// The floating anvil on an isolated carrier (`hz` on its mount).
fn floating_on_carrier(duration_s: f64, hz: f64) -> Params {
    let mut p = floating(duration_s);
    p.mitigation.isolator_hz = hz;
    p.mitigation.isolator_zeta = 0.2;
    p
}

#[test]
fn floating_anvil_on_an_isolated_carrier_runs_centred_and_rests_on_its_statics() {
    // the mount is preloaded with the push, the mean load it carries in
    // operation: running, the carrier's mean deflection is a small part of
    // its travel; at rest (motor stopped) it settles where the mount's
    // preload and stiffness balance the spring's, (P − F)/(k + k_spring) behind,
    // unless the hammer reaches its cam stop first (the carrier then rests
    // with the stop's clearance)
    let p = floating_on_carrier(0.8, 40.0);
    let model = Model::new(&p).unwrap();
    let mut s = model.initial_state();
    let (mut sum, mut n, mut lo, mut hi) = (0.0, 0.0, f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..p.steps() {
        model.advance(&mut s);
        if i >= p.steps() / 2 {
            sum += s.q_iso;
            n += 1.0;
            lo = lo.min(s.q_iso);
            hi = hi.max(s.q_iso);
        }
    }
    let mean = sum / n;
    assert!(
        hi > lo && mean.abs() < 0.25 * (hi - lo),
        "mean {mean} m in {lo}..{hi} m"
    );
    // (P − F)/k, or where the hammer reaches its cam stop, whichever is nearer
    for (hz, feed) in [(400.0, 20.0), (400.0, 150.0), (40.0, 50.0)] {
        let mut p = floating_on_carrier(0.01, hz);
        p.grip.feed_force_n = feed;
        let (model, mut s) = at_rest(&mut p);
        for _ in 0..600_000 {
            model.advance(&mut s);
        }
        let k = (p.mitigation.carrier_mass_kg + p.hammer.mass_kg) * (2.0 * std::f64::consts::PI * hz).powi(2);
        // the carrier takes the spring's seat back with it: the spring eases
        let want = ((p.hammer.spring_preload_n - feed) / (k + p.hammer.spring_stiffness_n_per_m))
            .min(p.hammer.cam_clearance_m);
        assert!(
            // (to the contacts' penetrations, a few floor penetrations)
            (s.q_iso - want).abs() < (0.01 * want.abs()).max(5.0 * p.hammer.floor_penetration_m),
            "{hz} Hz, feed {feed}: carrier at {} m, statics {want} m",
            s.q_iso
        );
    }
}

#[test]
fn the_axial_hardware_keeps_the_tools_axial_momentum() {
    // an isolated carrier under a floating anvil, an axial absorber in each
    // momentum-consistent form: the hand, the tip and the work remain the
    // only external axial forces
    let mut cases = vec![("carrier", floating_on_carrier(0.1, 40.0))];
    let mut absorber = floating(0.1);
    absorber.mitigation.axial_absorber_mass_kg = 0.15;
    cases.push(("axial absorber", absorber.clone()));
    absorber.mitigation.isolator_hz = 60.0;
    cases.push(("axial absorber and carrier", absorber));
    let mut consistent_absorber = consistent(0.1);
    consistent_absorber.mitigation.axial_absorber_mass_kg = 0.15;
    cases.push(("axial absorber, consistent", consistent_absorber));
    for (name, p) in cases {
        for scheme in [IntegrationScheme::PublishedEuler, IntegrationScheme::Converged] {
            let mut p = p.clone();
            p.integration.scheme = scheme;
            let (worst, scale, _) = axial_momentum_error(&p, 100_000);
            assert!(scale > 0.0);
            assert!(
                worst <= 1e-9 * scale,
                "{name}, {scheme:?}: momentum book-keeping off by {worst:e} (scale {scale:e})"
            );
        }
    }
}

/// Wh RMS per axis and its numerical error bar (two step levels), m/s².
fn wh_with_error(p: &Params) -> ([f64; 3], [f64; 3]) {
    let (o, e) = mitigate::simulation::run_estimated(p, &MetricsConfig::default(), 1.0, 2).unwrap();
    let wh = o.metrics.wh_rms.to_array();
    let err = std::array::from_fn(|k| e.wh_rms[k].map_or(0.0, |x| x.err_pct / 100.0 * wh[k]));
    (wh, err)
}

/// `a` within the error bars of `a` and `b` (added) of `b`, per axis, or
/// within `floor` of it (a bar smaller than the sampling's own spread).
fn assert_within_error_bars(a: ([f64; 3], [f64; 3]), b: ([f64; 3], [f64; 3]), floor: f64, what: &str) {
    for k in 0..3 {
        let bar = (a.1[k] + b.1[k]).max(floor * b.0[k]);
        assert!(
            (a.0[k] - b.0[k]).abs() <= bar,
            "{what}: axis {k}: {} vs {} (bar {bar})",
            a.0[k],
            b.0[k]
        );
    }
}

#[test]
fn the_axial_hardwares_stiff_and_light_limits_are_the_floating_anvil_baseline() {
    // a stiff carrier mount, thrust faces five times stiffer than built (the
    // built ones are already in their stiff limit), an absorber of a gram:
    // each gives the floating anvil's baseline within the error bars
    let base = floating(SPAN_S);
    let reference = wh_with_error(&base);
    let stiff_mount = floating_on_carrier(SPAN_S, 3000.0);
    let mut stiff_faces = base.clone();
    stiff_faces.anvil.thrust_stiffness_n_per_m = 1e9;
    let mut light = base.clone();
    light.mitigation.axial_absorber_mass_kg = 1e-3;
    for (what, p) in [
        ("3 kHz carrier mount", stiff_mount),
        ("thrust faces at 1e9 N/m", stiff_faces),
        ("1 g axial absorber", light),
    ] {
        assert_within_error_bars(wh_with_error(&p), reference, 0.01, what);
    }
}

#[test]
fn soft_axial_hardware_moves_and_reports_its_travel() {
    // a soft carrier mount and an axial absorber travel; the summary says
    // how far, and the anvil on soft faces travels further than on stiff ones
    let p = floating_on_carrier(0.6, 30.0);
    let s = simulate(&Model::new(&p).unwrap(), &mut ()).unwrap();
    let carrier = s.isolator_travel_mm.unwrap();
    assert!(carrier > 0.01, "carrier travel {carrier} mm");
    assert!(s.blows_in_window > 0);
    let mut p = floating(0.6);
    p.mitigation.axial_absorber_mass_kg = 0.2;
    let s = simulate(&Model::new(&p).unwrap(), &mut ()).unwrap();
    let absorber = s.axial_absorber_travel_mm.unwrap();
    assert!(absorber > 0.0 && absorber < 50.0, "absorber travel {absorber} mm");
    let span = |p: &Params| {
        let [lo, hi] = simulate(&Model::new(p).unwrap(), &mut ())
            .unwrap()
            .anvil_travel_mm
            .unwrap();
        hi - lo
    };
    let mut soft = floating(0.3);
    soft.anvil.thrust_stiffness_n_per_m = 2e6;
    // at least by the front face's static deflection under preload less push
    let rest_mm = 1e3 * (soft.hammer.spring_preload_n - soft.grip.feed_force_n) / soft.anvil.thrust_stiffness_n_per_m;
    let (soft, built) = (span(&soft), span(&floating(0.3)));
    assert!(
        soft > built + rest_mm,
        "anvil travel {soft} mm on soft faces, {built} mm as built, static deflection {rest_mm} mm"
    );
}

#[test]
fn the_cam_stop_holds_a_giving_carrier_and_leaves_the_floating_baseline_alone() {
    // the floating anvil's baseline never runs the hammer down to its cam
    // stop: the same numbers with the stop out of reach; an isolated carrier
    // does reach it, and without it the hammer runs on down its cam
    let far = |mut p: Params| {
        p.hammer.cam_clearance_m = 1.0;
        p
    };
    let base = floating(SPAN_S);
    assert_eq!(wh(&base), wh(&far(base.clone())));
    let lowest = |p: &Params| {
        let model = Model::new(p).unwrap();
        let mut s = model.initial_state();
        let mut low = f64::INFINITY;
        for _ in 0..p.steps() {
            low = low.min(model.advance(&mut s).y_ham);
        }
        low
    };
    let carrier = floating_on_carrier(SPAN_S, 40.0);
    let clearance = carrier.hammer.cam_clearance_m;
    let (held, free) = (lowest(&carrier), lowest(&far(carrier)));
    // (the stop is as stiff as the floor: a blow presses it some 10 µm)
    assert!(held > -1.25 * clearance, "held at {held} m (clearance {clearance} m)");
    assert!(free < -1.25 * clearance, "without the stop {free} m");
}
