//! The faithful presets against an independent, literal translation of the
//! Appendix A code (arrays of scalars, the code's own divisions and order of
//! operations, its parameters typed in from the article, not from
//! `mitigate::params`).

// The translation is literal on purpose: it keeps the code's `1*`, `0*`,
// duplicated branches and casts, so clippy's style advice does not apply.
#![allow(
    clippy::unnecessary_cast,
    clippy::if_same_then_else,
    clippy::neg_multiply,
    clippy::identity_op,
    clippy::erasing_op,
    clippy::needless_range_loop
)]

use mitigate::model::{simulate, Model, StepRecord};
use mitigate::presets::{hand, preset};
use std::f64::consts::PI;

/// Configuration knobs of the literal translation (what the presets change).
struct Cfg {
    rpm: f64,
    j_anv: f64,
    tip_hz: f64,
    grip_hz: [f64; 3], // x (tran), y (vert), z (long)
}

/// Channels of the trajectory: accel x, y, z, y_ham, F_p1, F_p2, phi_ham, phi_anv, Fp_ham_spring, w_mot.
type Row = [f64; 10];

#[allow(non_snake_case)]
fn appendix_a(cfg: &Cfg, n_steps: usize, mut emit: impl FnMut(&Row)) {
    let m_tot = 2.0;
    let J_mot = 15.0e-6;
    let w_mot_0 = cfg.rpm * 2.0 * PI / 60.0;
    let bttau_fric = 0.0 * J_mot / 1000000.0;
    let g_p = 1.0 / 10.29;
    let m_ham = 0.18;
    let r_ham = 27.0 / 1000.0;
    let J_ham = 70.0e-6;
    let J_anv = cfg.j_anv;
    let bttau_load = 1.0 * J_anv / 0.005;
    let m_theta = 0.0133 / 2.359;
    let y_ham_max = 4.0 / 1000.0;
    let m_bat = 1.5;
    let l_cg = 74.3 / 1000.0;
    let J_cg = 0.026;
    let m_cg = m_tot + m_bat;
    let wttau_grip = 2.0 * PI * 60.0;
    let kttau_grip = J_cg * wttau_grip * wttau_grip;
    let bttau_grip = 2.0 * 0.5 * wttau_grip * J_cg;
    let w_xyz_long = 2.0 * PI * cfg.grip_hz[2];
    let w_xyz_tran = 2.0 * PI * cfg.grip_hz[0];
    let w_xyz_vert = 2.0 * PI * cfg.grip_hz[1];
    let k_xyz_long = m_cg * w_xyz_long * w_xyz_long;
    let b_xyz_long = 2.0 * 0.7 * w_xyz_long * m_cg;
    let k_xyz_tran = m_cg * w_xyz_tran * w_xyz_tran;
    let b_xyz_tran = 2.0 * 0.7 * w_xyz_tran * m_cg;
    let k_xyz_vert = m_cg * w_xyz_vert * w_xyz_vert;
    let b_xyz_vert = 2.0 * 0.7 * w_xyz_vert * m_cg;
    let kttau_xyz = J_cg * w_xyz_long * w_xyz_long;
    let bttau_xyz = 2.0 * 0.01 * w_xyz_long * J_cg;
    let J_y = 0.032;
    let J_z = 0.076;
    let lg_v = 0.0 / 1000.0;
    let lg_h = 54.0 / 1000.0;
    let lag_h = 101.0 / 1000.0;
    let ls_h = 54.0 / 1000.0;
    let ls_v = 19.3 / 1000.0;
    let w_xyz_T = 2.0 * PI * cfg.tip_hz;
    let k_xyz_T = m_cg * w_xyz_T * w_xyz_T;
    let b_xyz_T = 2.0 * 0.005 * w_xyz_T * m_cg;
    let k_ham_spring = 70.0 * 1000.0;
    let zeta = 4.0;
    let b_ham_spring = 2.0 * zeta * (k_ham_spring * m_ham as f64).sqrt();
    let ham_spring_preload = 1.0 * 200.0;
    let kp_ham_spring = ham_spring_preload / (0.001 / 1000.0);
    let bp_ham_spring = 2.0 * 0.5 * (kp_ham_spring * m_ham as f64).sqrt();
    let q_ham_0 = ham_spring_preload / k_ham_spring;
    let qp_ham_0 = ham_spring_preload / kp_ham_spring;
    let w_ham_imp = 2.0 * PI * 1200.0;
    let kp_hi = J_ham * w_ham_imp * w_ham_imp / (r_ham * r_ham);
    let bp_hi = 2.0 * 0.03 * w_ham_imp * J_ham / (r_ham * r_ham);
    let a_11 = 1.0 + g_p * g_p * m_theta * m_theta * m_ham / J_mot;
    let a_12 = g_p * m_theta * m_theta * m_ham / J_ham;
    let a_21 = -m_ham * m_theta * m_theta * g_p / J_mot;
    let a_22 = 1.0 + m_ham * m_theta * m_theta / J_ham;
    let det = a_11 * a_22 - a_12 * a_21;
    let inv = [[a_22 / det, -a_12 / det], [-a_21 / det, a_11 / det]];

    let (mut qtau_grip, mut q_long, mut q_tran, mut q_vert) = (0.0, 0.0, 0.0, 0.0);
    let (mut qtau_long, mut qtau_tran, mut qtau_vert) = (0.0, 0.0, 0.0);
    let (mut q_long_T, mut q_tran_T, mut q_vert_T) = (0.0, 0.0, 0.0);
    let (mut pm_cg, mut pcg_v, mut pcg_y, mut pJ_cg, mut pJ_y, mut pJ_z) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut pJ_mot = J_mot * w_mot_0;
    let mut pJ_ham = J_ham * g_p * w_mot_0;
    let mut pJ_anv = 0.0;
    let mut q_ham = q_ham_0;
    let mut qp_ham = qp_ham_0;
    let mut y_ham = 0.0;
    let (mut q_p1, mut q_p2) = (0.0, 0.0);
    let mut phi_ham = 1.0 * PI / 180.0;
    let mut phi_anv = 20.0 * PI / 180.0;
    let (mut imp_event1, mut imp_event2) = (0, 0);
    let (mut n_ham, mut n_anv, mut n_anv2) = (1.0, 1.0, 1.0);
    for i in 1..=n_steps {
        let v_cg = pm_cg / m_cg;
        let w_cg = pJ_cg / J_cg;
        let w_y = pJ_y / J_y;
        let vtran_cg = pcg_y / m_cg;
        let vvert_cg = pcg_v / m_cg;
        let w_vert = pJ_z / J_z;
        let w_mot = pJ_mot / J_mot;
        let w_shaft = g_p * w_mot;
        let w_ham = pJ_ham / J_ham;
        let w_anv = pJ_anv / J_anv;
        let phiham_2pi = phi_ham - (n_ham - 1.0) * 2.0 * PI;
        let phianv_2pi = phi_anv - (n_anv - 1.0) * 2.0 * PI;
        let phi_anv2 = phi_anv + PI;
        let phianv2_2pi = phi_anv2 - (n_anv2 - 1.0) * 2.0 * PI;
        if phi_ham >= n_ham * 2.0 * PI {
            n_ham += 1.0;
        }
        if phi_anv >= n_anv * 2.0 * PI {
            n_anv += 1.0;
        }
        if phi_anv2 >= n_anv2 * 2.0 * PI {
            n_anv2 += 1.0;
        }
        let (mut F_p1, mut F_p2, mut dq_p1, mut dq_p2) = (0.0, 0.0, 0.0, 0.0);
        let phi_rel = phiham_2pi - phianv_2pi;
        let phi_rel2 = phiham_2pi - phianv2_2pi;
        if i > 1 {
            if phi_rel.abs() <= 2.0 * PI / 180.0 && y_ham / y_ham_max <= 1.0 {
                imp_event1 = 1;
            } else if imp_event1 == 1 && y_ham / y_ham_max <= 1.0 {
                imp_event1 = 1;
            } else {
                imp_event1 = 0;
            }
        }
        if imp_event1 == 1 {
            dq_p1 = r_ham * (w_ham - w_anv + w_cg);
            F_p1 = kp_hi * q_p1 + bp_hi * dq_p1;
            if q_p1 <= 0.0 {
                F_p1 = 0.0;
            }
        }
        if imp_event1 == 0 {
            q_p1 = 0.0;
            dq_p1 = 0.0;
            F_p1 = 0.0;
        }
        if i > 1 {
            if phi_rel2.abs() <= 2.0 * PI / 180.0 && y_ham / y_ham_max <= 1.0 {
                imp_event2 = 1;
            } else if imp_event2 == 1 && y_ham / y_ham_max <= 1.0 {
                imp_event2 = 1;
            } else {
                imp_event2 = 0;
            }
        }
        if imp_event2 == 1 {
            dq_p2 = r_ham * (w_ham - w_anv + w_cg);
            F_p2 = kp_hi * q_p2 + bp_hi * dq_p2;
            if q_p2 <= 0.0 {
                F_p2 = 0.0;
            }
        }
        if imp_event2 == 0 {
            q_p2 = 0.0;
            dq_p2 = 0.0;
            F_p2 = 0.0;
        }
        let Fp_hor = 1.0 * (F_p1 * phi_anv.cos() + F_p2 * phi_anv2.cos());
        let Fp_ver = 1.0 * (F_p1 * phi_anv.sin() + F_p2 * phi_anv2.sin());
        let Kp_wshaft = 2.0;
        let er_wmot = w_mot_0 - w_mot;
        let tau_mot = Kp_wshaft * er_wmot;
        let tau_fric = bttau_fric * w_mot;
        let tau_grip = kttau_grip * qtau_grip + bttau_grip * w_cg;
        let dq_long = v_cg + lg_v * w_y;
        let dq_tran = -lg_v * w_cg - lg_h * w_vert + vtran_cg;
        let dq_vert = lg_h * w_y + vvert_cg;
        let F_long = k_xyz_long * q_long + b_xyz_long * dq_long;
        let F_tran = k_xyz_tran * q_tran + b_xyz_tran * dq_tran;
        let F_vert = k_xyz_vert * q_vert + b_xyz_vert * dq_vert;
        let tau_long = kttau_xyz * qtau_long + bttau_xyz * w_cg;
        let tau_tran = kttau_xyz * qtau_tran + bttau_xyz * w_y;
        let tau_vert = kttau_xyz * qtau_vert + bttau_xyz * w_vert;
        let dq_long_T = v_cg + l_cg * w_y;
        let dq_tran_T = vtran_cg + lag_h * w_vert - l_cg * w_cg;
        let dq_vert_T = vvert_cg - lag_h * w_y;
        let F_long_T = k_xyz_T * q_long_T + b_xyz_T * dq_long_T;
        let F_tran_T = k_xyz_T * q_tran_T + b_xyz_T * dq_tran_T;
        let F_vert_T = k_xyz_T * q_vert_T + b_xyz_T * dq_vert_T;
        let dq_ham = m_theta * (w_shaft - w_ham + w_cg) - (v_cg + l_cg * w_y);
        let dqp_ham = -dq_ham;
        let F_fric = 0.0 * (F_p1 + F_p2);
        let F_ham_spring = k_ham_spring * q_ham + b_ham_spring * dq_ham;
        let mut Fp_ham_spring = kp_ham_spring * qp_ham + bp_ham_spring * dqp_ham;
        if qp_ham <= 0.0 {
            Fp_ham_spring = 0.0;
        }
        let dpm_cg = F_ham_spring - Fp_ham_spring + F_fric - F_long - F_long_T;
        let dpJ_cg = -1.0 * m_theta * (F_ham_spring - Fp_ham_spring)
            - l_cg * Fp_hor
            - tau_mot
            - tau_grip
            - lg_v * F_tran
            - tau_long
            + l_cg * F_tran_T;
        let dpJ_y = -lg_h * F_vert - lg_v * F_long + l_cg * (F_ham_spring - Fp_ham_spring + F_fric) + lag_h * Fp_ver
            - tau_tran
            + lag_h * F_vert_T
            - l_cg * F_long_T;
        let rhs_11 = tau_mot - g_p * m_theta * (F_ham_spring - Fp_ham_spring + F_fric) - tau_fric;
        let rhs_21 = m_theta * (F_ham_spring - Fp_ham_spring + F_fric) - r_ham * (F_p1 + F_p2);
        let dpJ_mot = inv[0][0] * rhs_11 + inv[0][1] * rhs_21;
        let dpJ_ham = inv[1][0] * rhs_11 + inv[1][1] * rhs_21;
        let dpJ_anv = -bttau_load * w_anv + r_ham * (F_p1 + F_p2);
        let dpcg_y = Fp_hor - F_tran - F_tran_T;
        let dpcg_v = -Fp_ver - F_vert - F_vert_T;
        let dpJ_z = lag_h * Fp_hor - tau_vert - lag_h * F_tran_T;
        let accel_long = dpm_cg / m_cg + ls_v * dpJ_y / J_y;
        let accel_tran = dpcg_y / m_cg - ls_v * dpJ_cg / J_cg - ls_h * dpJ_z / J_z;
        let accel_vert = -dpcg_v / m_cg - ls_h * dpJ_y / J_y;
        emit(&[
            accel_tran,
            accel_vert,
            accel_long,
            y_ham,
            F_p1,
            F_p2,
            phi_ham,
            phi_anv,
            Fp_ham_spring,
            w_mot,
        ]);
        let dt = 1.0e-6;
        phi_ham += w_ham * dt;
        phi_anv += w_anv * dt;
        q_ham += dq_ham * dt;
        qp_ham += dqp_ham * dt;
        y_ham += dq_ham * dt;
        q_p1 += dq_p1 * dt;
        q_p2 += dq_p2 * dt;
        pm_cg += dpm_cg * dt;
        pJ_cg += dpJ_cg * dt;
        pJ_mot += dpJ_mot * dt;
        pJ_ham += dpJ_ham * dt;
        pJ_anv += dpJ_anv * dt;
        qtau_grip += w_cg * dt;
        q_long += dq_long * dt;
        q_tran += dq_tran * dt;
        q_vert += dq_vert * dt;
        q_long_T += dq_long_T * dt;
        q_tran_T += dq_tran_T * dt;
        q_vert_T += dq_vert_T * dt;
        pJ_y += dpJ_y * dt;
        pJ_z += dpJ_z * dt;
        pcg_v += dpcg_v * dt;
        pcg_y += dpcg_y * dt;
        qtau_long += w_cg * dt;
        qtau_tran += w_y * dt;
        qtau_vert += w_vert * dt;
    }
}

fn reference_rows(cfg: &Cfg, n: usize) -> Vec<Row> {
    let mut out = Vec::with_capacity(n);
    appendix_a(cfg, n, |r| out.push(*r));
    out
}

fn row(r: &StepRecord) -> Row {
    [
        r.accel[0],
        r.accel[1],
        r.accel[2],
        r.y_ham,
        r.f_impact[0],
        r.f_impact[1],
        r.phi_ham,
        r.phi_anv,
        r.f_floor,
        r.w_mot,
    ]
}

fn library_rows(p: &mitigate::params::Params, n: usize) -> Vec<Row> {
    let model = Model::new(p).unwrap();
    let mut s = model.initial_state();
    (0..n).map(|_| row(&model.advance(&mut s))).collect()
}

/// Largest deviation per channel relative to the channel's peak.
fn worst_relative_error(a: &[Row], b: &[Row]) -> f64 {
    (0..10)
        .map(|c| {
            let peak = a.iter().map(|r| r[c].abs()).fold(0.0, f64::max).max(1e-300);
            a.iter().zip(b).map(|(x, y)| (x[c] - y[c]).abs()).fold(0.0, f64::max) / peak
        })
        .fold(0.0, f64::max)
}

const STEPS_100_MS: usize = 100_000;

const APPENDIX: Cfg = Cfg {
    rpm: 18000.0,
    j_anv: 1.5 * 10.5e-6,
    tip_hz: 0.0,
    grip_hz: [70.0, 55.0, 120.0],
};

const FIXED_SAMPLE_1: Cfg = Cfg {
    rpm: 13500.0,
    j_anv: 1.0e20,
    tip_hz: 100.0,
    grip_hz: [17.0, 30.0, 60.0],
};

/// Streams the library and the reference side by side over the whole
/// 5.5 s (5 500 001 steps) and returns the worst channel deviation relative
/// to the channel's peak.
fn whole_run_deviation(cfg: &Cfg, p: &mitigate::params::Params) -> f64 {
    let model = Model::new(p).unwrap();
    let n = model.steps as usize;
    assert_eq!(n, 5_500_001);
    let mut s = model.initial_state();
    let mut peak = [0.0f64; 10];
    let mut dev = [0.0f64; 10];
    appendix_a(cfg, n, |r| {
        let mine = row(&model.step(&mut s));
        for c in 0..10 {
            peak[c] = peak[c].max(r[c].abs());
            dev[c] = dev[c].max((r[c] - mine[c]).abs());
        }
    });
    (0..10).map(|c| dev[c] / peak[c].max(1e-300)).fold(0.0, f64::max)
}

#[test]
fn faithful_presets_agree_with_the_published_code_over_the_whole_run() {
    let err = whole_run_deviation(&APPENDIX, &preset("appendix").unwrap());
    eprintln!("appendix, 5.5 s: worst channel deviation {err:e} of its peak");
    assert!(
        err < 1e-6,
        "appendix: worst channel deviation {err:e} of its peak over 5.5 s"
    );
    let mut p = preset("fixed-anvil").unwrap();
    hand("sample-1").unwrap().apply(&mut p);
    let err = whole_run_deviation(&FIXED_SAMPLE_1, &p);
    eprintln!("fixed-anvil sample-1, 5.5 s: worst channel deviation {err:e} of its peak");
    assert!(
        err < 1e-6,
        "fixed-anvil sample-1: worst channel deviation {err:e} of its peak over 5.5 s"
    );
}

#[test]
fn appendix_preset_follows_the_published_code_step_for_step() {
    let reference = reference_rows(&APPENDIX, STEPS_100_MS);
    let mine = library_rows(&preset("appendix").unwrap(), STEPS_100_MS);
    let err = worst_relative_error(&reference, &mine);
    eprintln!("appendix, 0.1 s: worst channel deviation {err:e} of its peak");
    assert!(err < 1e-9, "worst channel deviation {err:e} of its peak");
    // the strikes really happened in this span
    assert!(reference.iter().any(|r| r[4] > 100.0));
}

#[test]
fn fixed_anvil_sample_1_follows_the_published_code_step_for_step() {
    let reference = reference_rows(&FIXED_SAMPLE_1, STEPS_100_MS);
    let mut p = preset("fixed-anvil").unwrap();
    hand("sample-1").unwrap().apply(&mut p);
    let mine = library_rows(&p, STEPS_100_MS);
    let err = worst_relative_error(&reference, &mine);
    assert!(err < 1e-9, "worst channel deviation {err:e} of its peak");
    assert!(reference.iter().any(|r| r[4] > 100.0 || r[5] > 100.0));
}

#[test]
fn first_step_is_the_preloaded_equilibrium() {
    // At t = 0 the hammer spring preload (200 N) sits on the floor spring
    // (200 N at 1 µm), the body is at rest and the motor runs at its set
    // point: no net force, no acceleration, no strike.
    let p = preset("appendix").unwrap();
    let model = Model::new(&p).unwrap();
    let mut s = model.initial_state();
    let r = model.step(&mut s);
    assert!((r.f_floor - 200.0).abs() < 1e-6, "{}", r.f_floor);
    assert!((r.f_spring - 200.0).abs() < 1e-6);
    assert!(r.accel.iter().all(|a| a.abs() < 1e-6), "{:?}", r.accel);
    assert_eq!(r.f_impact, [0.0, 0.0]);
    assert!((r.w_mot - 18000.0 * 2.0 * PI / 60.0).abs() < 1e-9);
    // Euler update: the hammer advances by w_ham·dt = g_p·w_mot_0·dt
    let expected_phi = PI / 180.0 + 18000.0 * 2.0 * PI / 60.0 / 10.29 * 1e-6;
    assert!((s.phi_ham - expected_phi).abs() < 1e-15);
}

#[test]
fn fixed_anvil_invariants_over_half_a_second() {
    let mut p = preset("fixed-anvil").unwrap();
    hand("sample-1").unwrap().apply(&mut p);
    p.integration.duration_s = 0.6;
    p.integration.window_s = 0.5;
    let model = Model::new(&p).unwrap();
    let summary = simulate(&model, &mut ()).unwrap();
    // two strikes per shaft revolution: 13 500 / 10.29 / 60 · 2 ≈ 43.7 Hz
    let expected = 13500.0 / 10.29 / 60.0 * 2.0;
    assert!(
        (summary.tightening.blow_rate_hz - expected).abs() / expected < 0.05,
        "blow rate {} vs {expected}",
        summary.tightening.blow_rate_hz
    );
    // the hammer overshoots the 4 mm anvil height (Fig. 14)
    assert!(summary.max_hammer_lift_m > 4.0e-3, "{}", summary.max_hammer_lift_m);
    // contact springs stay stiff: penetrations a fraction of a millimetre
    assert!(
        summary.max_floor_penetration_m < 0.1e-3,
        "{}",
        summary.max_floor_penetration_m
    );
    // (the impact spring engages 2° early, r_ham·2° = 0.94 mm before the tooth)
    assert!(
        summary.max_impact_penetration_m < 1.0e-3,
        "{}",
        summary.max_impact_penetration_m
    );
    assert!(summary.tightening.mean_reaction_torque_nm > 0.0);
    // run to run identical
    let again = simulate(&model, &mut ()).unwrap();
    assert_eq!(summary, again);
}

#[test]
fn each_hook_changes_the_run_and_its_default_restores_it_bit_for_bit() {
    let p = preset("fixed-anvil").unwrap();
    let published = library_rows(&p, 30_000);
    let hooks: [(&str, f64, f64); 6] = [
        ("mitigation.axial_transmission", 0.0, 1.0),
        ("mitigation.absorber_inertia_kgm2", 0.002, 0.0),
        ("mitigation.handle_mass_kg", 0.2, 0.0),
        ("control.kp_wcg", 100.0, 0.0),
        ("control.kp_dwcg", 0.01, 0.0),
        ("control.torque_limit_nm", 0.5, f64::NAN),
    ];
    for (path, on, default) in hooks {
        let mut q = p.clone();
        q.set(path, on).unwrap();
        assert_ne!(library_rows(&q, 30_000), published, "{path} = {on} has no effect");
        if default.is_nan() {
            q.control.torque_limit_nm = None;
        } else {
            q.set(path, default).unwrap();
        }
        assert_eq!(q, p);
        assert_eq!(
            library_rows(&q, 30_000),
            published,
            "{path} back at {default} is not the published run"
        );
    }
}
