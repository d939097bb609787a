//! Does it still tighten: the per-blow quantities checked against a
//! trajectory, the joint loads with ISO 5393 joint rates (hard before soft, never turning
//! back) and the book-keeping identity of the old proxy.

use mitigate::model::{simulate, Model, Observer, StepRecord};
use mitigate::params::Params;
use mitigate::presets::{hand, preset};

fn setup(name: &str, duration_s: f64, window_s: f64) -> Params {
    let mut p = preset(name).unwrap();
    hand("sample-1").unwrap().apply(&mut p);
    p.integration.duration_s = duration_s;
    p.integration.window_s = window_s;
    p
}

/// Every step's record and the hammer and anvil angles after it.
struct Trajectory {
    recs: Vec<StepRecord>,
}

impl Observer for Trajectory {
    fn observe(&mut self, _: u64, rec: &StepRecord) {
        self.recs.push(*rec);
    }
}

/// Energy per blow from the trajectory alone: the angular velocities are the
/// angles' increments over the step (explicit Euler moves each angle by ω·dt),
/// the onset is the first step of a strike event that carries force, and
/// the energy is ½·J_ham·(ω_ham − ω_anv)² there.
fn energies_from_trajectory(p: &Params, recs: &[StepRecord]) -> Vec<f64> {
    let dt = p.integration.dt_s;
    let start = (p.steps() - p.window_steps()) as usize;
    let mut out = vec![];
    for k in 0..2 {
        let mut i = 1;
        while i + 1 < recs.len() {
            if recs[i].impact_event[k] && !recs[i - 1].impact_event[k] {
                let onset = i;
                let mut j = i;
                let mut first_force = None;
                while j < recs.len() && recs[j].impact_event[k] {
                    if first_force.is_none() && recs[j].f_impact[k] > 0.0 {
                        first_force = Some(j);
                    }
                    j += 1;
                }
                if let Some(f) = first_force {
                    if f >= start && onset + 1 < recs.len() {
                        let w_ham = (recs[onset + 1].phi_ham - recs[onset].phi_ham) / dt;
                        let w_anv = (recs[onset + 1].phi_anv - recs[onset].phi_anv) / dt;
                        out.push(0.5 * p.hammer.inertia_kgm2 * (w_ham - w_anv).powi(2));
                    }
                }
                i = j;
            } else {
                i += 1;
            }
        }
    }
    out
}

fn check_energy(name: &str) {
    let p = setup(name, 0.4, 0.3);
    let model = Model::new(&p).unwrap();
    let mut t = Trajectory { recs: vec![] };
    let s = simulate(&model, &mut t).unwrap();
    let e = energies_from_trajectory(&p, &t.recs);
    assert_eq!(e.len() as u64, s.blows_in_window, "{name}: blows");
    assert!(e.len() >= 10, "{name}: only {} blows", e.len());
    let t = s.tightening;
    let (got, got_min) = (t.energy_per_blow_j.unwrap(), t.energy_per_blow_min_j.unwrap());
    let mean = e.iter().sum::<f64>() / e.len() as f64;
    let min = e.iter().cloned().fold(f64::INFINITY, f64::min);
    // the angles' increments reproduce ω to rounding of φ (≈ 1e-16·φ/dt)
    assert!((got - mean).abs() <= 1e-6 * mean, "{name}: {got} vs {mean}");
    assert!((got_min - min).abs() <= 1e-6 * min, "{name}: {got_min} vs {min}");
    assert!(got_min <= got && got > 0.1, "{name}: {t:?}");
}

#[test]
fn energy_per_blow_is_the_relative_kinetic_energy_at_onset() {
    // the published loop on the held anvil, and the extended loop with a turning anvil
    check_energy("fixed-anvil");
    check_energy("hard-joint");
}

#[test]
fn peak_torque_and_impulse_follow_the_contact_force() {
    let p = setup("fixed-anvil", 0.4, 0.3);
    let model = Model::new(&p).unwrap();
    let mut t = Trajectory { recs: vec![] };
    let s = simulate(&model, &mut t).unwrap();
    let start = (p.steps() - p.window_steps()) as usize;
    let r = p.hammer.radius_m;
    let b = s.tightening;
    // all blows lie inside the run, so the sum of blow impulses is the window's
    // impulse up to the blows cut by the window's edges
    let total: f64 = t.recs[start..]
        .iter()
        .map(|x| x.f_impact[0] + x.f_impact[1])
        .sum::<f64>()
        * p.integration.dt_s
        * r;
    let per_blow = b.impulse_per_blow_nms.unwrap() * s.blows_in_window as f64;
    assert!((per_blow - total).abs() <= 0.1 * total, "{per_blow} vs {total}");
    let peak = t.recs[start..]
        .iter()
        .map(|x| x.f_impact[0].max(x.f_impact[1]))
        .fold(0.0, f64::max)
        * r;
    let mean_peak = b.peak_torque_nm.unwrap();
    assert!(mean_peak <= peak && mean_peak > 0.8 * peak, "{b:?} vs {peak}");
    assert!(b.peak_torque_min_nm.unwrap() <= mean_peak);
    assert!(b.impulse_per_blow_min_nms.unwrap() <= b.impulse_per_blow_nms.unwrap());
}

#[test]
fn hard_joint_reaches_its_target_in_fewer_blows_than_a_soft_one() {
    let hard = simulate(&Model::new(&setup("hard-joint", 6.0, 1.0)).unwrap(), &mut ()).unwrap();
    let soft = simulate(&Model::new(&setup("soft-joint", 6.0, 1.0)).unwrap(), &mut ()).unwrap();
    let (hard, soft) = (hard.tightening, soft.tightening);
    let (nh, ns) = (hard.blows_to_target.unwrap(), soft.blows_to_target.unwrap());
    assert!(nh < ns, "hard {nh} blows, soft {ns}");
    assert!(hard.time_to_target_s.unwrap() < soft.time_to_target_s.unwrap());
    // the rate's definition: 90 % of the target over 27° against 324°
    assert!(ns > 5 * nh, "hard {nh}, soft {ns}");
    assert!(hard.joint_torque_nm.unwrap() >= 50.0 && soft.joint_torque_nm.unwrap() >= 50.0);
}

#[test]
fn the_joint_never_turns_back() {
    let p = setup("hard-joint", 0.6, 0.5);
    let model = Model::new(&p).unwrap();
    let mut s = model.initial_state();
    let (mut prev_angle, mut prev_torque) = (s.joint_angle, 0.0f64);
    let mut socket_pulled_back = false;
    for _ in 0..p.steps() {
        let rec = model.advance(&mut s);
        assert!(s.joint_angle >= prev_angle, "turned back at {} s", rec.t);
        assert!(rec.joint_torque >= prev_torque, "torque fell at {} s", rec.t);
        assert!(s.joint_h >= 0.0);
        // the anvil springs back elastically: the socket unwinds below what the joint holds
        socket_pulled_back |= s.socket_twist * p.joint.socket_stiffness_nm_per_rad < 0.5 * rec.joint_torque;
        prev_angle = s.joint_angle;
        prev_torque = rec.joint_torque;
    }
    assert!(prev_angle > 0.05, "the joint turned only {prev_angle} rad");
    assert!(socket_pulled_back, "the socket never unloaded");
}

/// Sums over the window of what the identity needs.
#[derive(Default)]
struct Means {
    n: f64,
    contact: f64,
    axial: f64,
    motor: f64,
}

struct Window(u64, Means);

impl Observer for Window {
    fn observe(&mut self, i: u64, rec: &StepRecord) {
        if i >= self.0 {
            self.1.n += 1.0;
            self.1.contact += rec.f_impact[0] + rec.f_impact[1];
            self.1.axial += rec.f_spring - rec.f_floor;
            self.1.motor += rec.tau_mot;
        }
    }
}

#[test]
fn the_old_proxy_is_the_mean_reaction_torque() {
    // periodic striking on the held anvil: the hammer's and the motor's mean
    // momentum changes vanish, so r·mean(F_p) = m_θ·mean(F_spring − F_floor)
    // = mean(τ_mot)·reduction (no friction, as published)
    let p = setup("fixed-anvil", 3.0, 2.5);
    assert_eq!((p.hammer.friction_coefficient, p.motor.friction_nms), (0.0, 0.0));
    let model = Model::new(&p).unwrap();
    let mut w = Window(p.steps() - p.window_steps(), Means::default());
    let s = simulate(&model, &mut w).unwrap();
    let m = &w.1;
    let r = p.hammer.radius_m * m.contact / m.n;
    let cam = p.hammer.cam_lead_m_per_rad * m.axial / m.n;
    let motor = m.motor / m.n * p.gear.reduction;
    let proxy = s.tightening.mean_reaction_torque_nm;
    assert!((proxy - r).abs() <= 1e-9 * r, "{proxy} vs {r}");
    for (what, v) in [("cam", cam), ("motor", motor)] {
        assert!((v - r).abs() <= 5e-3 * r, "{what}: {v} vs {r}");
    }
}

/// What a blow is: the contacts of each strike event counted from the
/// trajectory alone (a contact starts where a tooth's force turns positive
/// inside an event that began in the window) give the summary's contacts per
/// blow; the held anvil has more than one contact per blow (the rebound is
/// driven back onto the anvil), and never fewer than one.
#[test]
fn contacts_per_blow_match_the_trajectory() {
    let p = setup("fixed-anvil", 0.3, 0.25);
    let mut t = Trajectory { recs: vec![] };
    let s = simulate(&Model::new(&p).unwrap(), &mut t).unwrap();
    let start = (p.steps() - p.window_steps()) as usize;
    let (mut blows, mut contacts) = (0u64, 0u64);
    for k in 0..2 {
        let mut i = 1;
        while i < t.recs.len() {
            let r = &t.recs;
            if r[i].impact_event[k] && !r[i - 1].impact_event[k] {
                // the event's contacts; a blow counts when its first contact lies in the window
                let mut j = i;
                let mut first: Option<usize> = None;
                let mut n = 0;
                while j < r.len() && r[j].impact_event[k] {
                    if r[j].f_impact[k] > 0.0 && (j == i || r[j - 1].f_impact[k] <= 0.0) {
                        first.get_or_insert(j);
                        n += 1;
                    }
                    j += 1;
                }
                if first.is_some_and(|f| f >= start) {
                    blows += 1;
                    contacts += n;
                }
                i = j;
            } else {
                i += 1;
            }
        }
    }
    assert_eq!(blows, s.blows_in_window);
    let c = s.tightening.contacts_per_blow.unwrap();
    assert!(
        (c - contacts as f64 / blows as f64).abs() < 1e-12,
        "{c} vs {contacts}/{blows}"
    );
    assert!(c > 1.5, "the held anvil's blows have a second contact: {c}");
    assert!(s.tightening.later_contact_energy_j.unwrap() > 0.0);
}
