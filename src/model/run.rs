//! Running a model: [`simulate`] runs one configuration from the code's
//! initial state to the end and `simulate_lanes` a batch's lanes, one
//! monomorphised loop per form through the `Step` trait (the method's
//! contract, implemented by the published equations and the extended ones,
//! each explicit or converged). The loop streams every step to the
//! observer, counts each lane's strikes and blows, keeps the sums and
//! extremes for the summary and checks the lanes for divergence.

use super::summary::{BlowTally, SimSummary, Tightening};
use super::{transfer, LaneObserver, Model, Observer, PerLane, State, StepRecord};
use crate::error::SimError;
use crate::lanes::{Mask, Real};
use std::f64::consts::PI;

/// How often the state is checked for divergence, in steps.
const DIVERGENCE_CHECK_EVERY: u64 = 1000;
/// A body velocity beyond this (m/s or rad/s) is taken as divergence.
const DIVERGENCE_LIMIT: f64 = 1.0e6;

/// Runs one configuration from the code's initial state to the end, streaming
/// every step to `obs`.
pub fn simulate<O: Observer>(model: &Model, obs: &mut O) -> Result<SimSummary, SimError> {
    simulate_one(model, &mut PerLane(std::slice::from_mut(obs)))
}

/// One run, its steps to `obs` (a loop of its own, not inlined into its
/// caller: the compiler gives the loop its registers).
#[inline(never)]
pub(crate) fn simulate_one<O: LaneObserver<f64>>(model: &Model, obs: &mut O) -> Result<SimSummary, SimError> {
    let [out] = simulate_lanes(model, obs, 1);
    out
}

/// Runs `model`'s lanes (one run per lane, see [`super::batch`]) from the code's
/// initial state to the end, streaming each step to `obs`; the first `n`
/// lanes are runs, the others padding (computed, not reported). A lane
/// that diverges is reported at the check that finds it, exactly as its
/// scalar run, and is no longer live from then on.
#[inline(always)]
pub(crate) fn simulate_lanes<T: Real, O: LaneObserver<T>, const L: usize>(
    model: &Model<T>,
    obs: &mut O,
    n: usize,
) -> [Result<SimSummary, SimError>; L] {
    // one monomorphised loop per form, so the published loop has no branch
    match (&model.ext, model.converged) {
        (None, false) => simulate_with(model, obs, n, Published::<false>),
        (None, true) => simulate_with(model, obs, n, Published::<true>),
        (Some(_), false) => simulate_with(model, obs, n, Extended::<false>),
        (Some(_), true) => simulate_with(model, obs, n, Extended::<true>),
    }
}

/// One step of a form's equations (a type, not a closure, so that the
/// step inlines into the lane batches' target-feature entry points).
trait Step<T: Real> {
    fn step(&self, model: &Model<T>, s: &mut State<T>) -> StepRecord<T>;
}

/// The published equations, explicit (`false`) or converged (`true`).
struct Published<const SEMI: bool>;
/// The extended equations, explicit or converged.
struct Extended<const SEMI: bool>;

impl<T: Real, const SEMI: bool> Step<T> for Published<SEMI> {
    #[inline(always)]
    fn step(&self, model: &Model<T>, s: &mut State<T>) -> StepRecord<T> {
        model.step_with::<SEMI>(s)
    }
}

impl<T: Real, const SEMI: bool> Step<T> for Extended<SEMI> {
    #[inline(always)]
    fn step(&self, model: &Model<T>, s: &mut State<T>) -> StepRecord<T> {
        let x = model.ext.as_deref().expect("the extended equations' coefficients");
        model.step_extended::<SEMI>(x, s)
    }
}

/// One lane's strike counting and per-blow book-keeping.
struct LaneTally {
    blows: u64,
    all_blows: u64,
    counted: [bool; 2],
    was_event: [bool; 2],
    tally: BlowTally,
    to_target: Option<(u64, f64)>,
    /// The lane diverged (its error); nothing more is recorded for it.
    failed: Option<SimError>,
}

impl LaneTally {
    fn new() -> Self {
        Self {
            blows: 0,
            all_blows: 0,
            counted: [false; 2],
            was_event: [false; 2],
            tally: BlowTally::new(),
            to_target: None,
            failed: None,
        }
    }

    /// Counts the strikes and blows of lane `l`'s step (`in_window`: the
    /// step lies in the metrics window; `j_ham`, `r_ham`: the lane's hammer).
    #[inline(always)]
    fn record<T: Real>(&mut self, rec: &StepRecord<T>, l: usize, in_window: bool, model: &Model<T>) {
        for k in 0..2 {
            let event = rec.impact_event[k].lane(l);
            // outside strike events (and after the step that ended one, which
            // closed its blow) a step changes nothing here
            if !event && !self.was_event[k] {
                continue;
            }
            let (j_ham, r_ham) = (model.j_ham.lane(l), model.r_ham.lane(l));
            let (f_impact, w_rel) = (rec.f_impact[k].lane(l), rec.w_ham.lane(l) - rec.w_anv.lane(l));
            let tally = &mut self.tally;
            if event && !self.was_event[k] {
                tally.onset_w_rel[k] = w_rel;
            }
            self.was_event[k] = event;
            if !event {
                self.counted[k] = false;
                tally.close(k, r_ham, model.dt);
            } else if f_impact > 0.0 && !self.counted[k] {
                self.counted[k] = true;
                self.all_blows += 1;
                if in_window {
                    self.blows += 1;
                    let w = tally.onset_w_rel[k];
                    tally.open[k] = true;
                    tally.onset_energy[k] = 0.5 * j_ham * w * w;
                    tally.peak[k] = 0.0;
                    tally.impulse[k] = 0.0;
                }
            }
            if tally.open[k] {
                tally.peak[k] = tally.peak[k].max(f_impact);
                tally.impulse[k] += f_impact;
                tally.contact(k, f_impact > 0.0, w_rel, j_ham);
            }
        }
    }
}

/// Sums and extremes over the steps, one lane each.
struct LaneSums<T: Real> {
    impulse: T,
    speed: T,
    max_floor: T,
    max_impact: T,
    max_lift: T,
    mech_force: T,
    iso_range: [T; 2],
    handle_travel: T,
    absorber_range: [T; 2],
    axial: [T; 3],
    anvil_range: [T; 2],
    output_angle_0: T,
}

impl<T: Real> LaneSums<T> {
    /// Nothing summed yet: zero sums, empty ranges.
    fn new() -> Self {
        let z = T::zero();
        let empty = [T::splat(f64::INFINITY), T::splat(f64::NEG_INFINITY)];
        Self {
            impulse: z,
            speed: z,
            max_floor: z,
            max_impact: z,
            max_lift: z,
            mech_force: z,
            iso_range: empty,
            handle_travel: z,
            absorber_range: empty,
            axial: [z; 3],
            anvil_range: empty,
            output_angle_0: z,
        }
    }

    /// Adds a step to the sums and extremes: its record `rec` and the state
    /// `s` after it (`in_window`: the step lies in the metrics window;
    /// `floating`, `extended`: the model has a floating anvil, integrates
    /// the extended equations).
    #[inline(always)]
    fn add(&mut self, rec: &StepRecord<T>, s: &State<T>, in_window: bool, floating: bool, extended: bool) {
        self.max_lift = self.max_lift.max(rec.y_ham);
        self.max_floor = self.max_floor.max(s.q_floor);
        self.max_impact = self.max_impact.max(s.q_impact[0].max(s.q_impact[1]));
        if in_window {
            self.impulse += rec.f_impact[0] + rec.f_impact[1];
            self.speed += rec.w_mot;
            self.mech_force += rec.f_mech_axial;
        }
        if floating && in_window {
            self.axial[0] += rec.f_work_axial;
            self.axial[1] += rec.f_hand_axial;
            self.axial[2] += rec.f_tip_axial;
            self.anvil_range = [
                self.anvil_range[0].min(rec.anvil_z),
                self.anvil_range[1].max(rec.anvil_z),
            ];
        }
        if extended {
            if in_window {
                self.iso_range = [self.iso_range[0].min(s.q_iso), self.iso_range[1].max(s.q_iso)];
                self.absorber_range = [
                    self.absorber_range[0].min(s.axial_absorber_q),
                    self.absorber_range[1].max(s.axial_absorber_q),
                ];
            }
            let [a, b, c] = s.handle_q;
            self.handle_travel = self.handle_travel.max((a * a + b * b + c * c).sqrt());
        }
    }
}

/// The loop of [`simulate_lanes`] for one form's step `step`.
#[inline(always)]
fn simulate_with<T: Real, O: LaneObserver<T>, S: Step<T>, const L: usize>(
    model: &Model<T>,
    obs: &mut O,
    n: usize,
    step: S,
) -> [Result<SimSummary, SimError>; L] {
    assert!(n <= T::LANES && L == T::LANES, "{n} runs on {} lanes", T::LANES);
    let mut s = model.initial_state();
    let mut lanes: [LaneTally; L] = std::array::from_fn(|_| LaneTally::new());
    let joint = model.ext.as_ref().and_then(|x| x.joint);
    let mut sums = LaneSums::new();
    let extended = model.is_extended();
    let floating = model.has_floating_anvil();
    // the lanes still running as a mask (padding lanes too, unreported)
    // and the runs still running as bits (for the loops over lanes; none
    // left ends the loop), the lanes whose joint has not yet reached its
    // target, and the live lanes in a strike event at the last step
    let mut live = T::Mask::splat(true);
    let mut live_bits = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
    let mut short_of_target = T::Mask::splat(true);
    let mut was_event = 0u64;
    // a receiver per transfer path, when the model records them
    let mut receivers = model.paths.then(|| transfer::Receivers::new(model));
    for i in 0..model.steps {
        if i == model.window_start {
            sums.output_angle_0 = s.joint_angle;
        }
        let rec = step.step(model, &mut s);
        let in_window = i >= model.window_start;
        obs.observe_lanes(i, &rec, live);
        if let Some(r) = &mut receivers {
            obs.observe_paths(i, &r.step(model, &s), live);
            obs.observe_mounts(i, &s.mount_rec, live);
        }
        // outside strike events (and after the step that ended one, which
        // closed its blow) a step changes no lane's tally: only the live
        // lanes in an event now or at the last step are looked at
        let event = (rec.impact_event[0] | rec.impact_event[1]).bits() & live_bits;
        let mut todo = (event | was_event) & live_bits;
        while todo != 0 {
            let l = todo.trailing_zeros() as usize;
            todo &= todo - 1;
            lanes[l].record(&rec, l, in_window, model);
        }
        was_event = event;
        if let Some(j) = joint {
            let reached = rec.joint_torque.ge(j.target) & short_of_target & live;
            if reached.any() {
                for (l, lane) in lanes[..n].iter_mut().enumerate() {
                    if reached.lane(l) {
                        lane.to_target = Some((lane.all_blows, rec.t));
                    }
                }
                short_of_target = short_of_target & !reached;
            }
        }
        sums.add(&rec, &s, in_window, floating, extended);
        if i % DIVERGENCE_CHECK_EVERY == 0 && check_lanes(&s, rec.t, &mut lanes[..n], &mut live, &mut live_bits) {
            break;
        }
    }
    check_lanes(
        &s,
        model.steps as f64 * model.dt,
        &mut lanes[..n],
        &mut live,
        &mut live_bits,
    );
    let mut lane = 0;
    lanes.map(|t| {
        let l = lane;
        lane += 1;
        match t.failed {
            Some(e) => Err(e),
            None => Ok(summary(model, l, t, &sums, &s)),
        }
    })
}

/// Checks every live lane for divergence, marks the lanes that diverged
/// (and takes them out of `live` and `live_bits`); true when no run is left.
#[inline(always)]
fn check_lanes<T: Real>(
    s: &State<T>,
    t_s: f64,
    lanes: &mut [LaneTally],
    live: &mut T::Mask,
    live_bits: &mut u64,
) -> bool {
    let ok = [s.p_z, s.h_roll, s.h_mot, s.h_ham, s.y_ham, s.p_x, s.p_y]
        .into_iter()
        .fold(T::Mask::splat(true), |m, v| m & v.within(DIVERGENCE_LIMIT));
    if (!ok).any() {
        for (l, lane) in lanes.iter_mut().enumerate() {
            if lane.failed.is_none() && !ok.lane(l) {
                lane.failed = check_finite(s, l, t_s).err();
            }
        }
        *live = *live & ok;
        *live_bits &= ok.bits();
    }
    *live_bits == 0
}

/// Lane `l`'s summary at the end of its run.
fn summary<T: Real>(model: &Model<T>, l: usize, t: LaneTally, sums: &LaneSums<T>, s: &State<T>) -> SimSummary {
    // the blows still open at the end closed
    let mut tally = t.tally;
    for k in 0..2 {
        tally.close(k, model.r_ham.lane(l), model.dt);
    }
    let joint = model.ext.as_ref().and_then(|x| x.joint);
    let joint_angle = s.joint_angle.lane(l);
    let n_win = (model.steps - model.window_start) as f64;
    let t_win = n_win * model.dt;
    let ((e, e_min), (pk, pk_min), (imp, imp_min)) = (tally.mean_min(0), tally.mean_min(1), tally.mean_min(2));
    let (contacts_per_blow, later_contact_energy_j) = tally.contacts_summary();
    let floating = model.has_floating_anvil();
    let r_ham = model.r_ham.lane(l);
    SimSummary {
        steps: model.steps,
        blows_in_window: t.blows,
        tightening: Tightening {
            blow_rate_hz: t.blows as f64 / t_win,
            mean_reaction_torque_nm: r_ham * sums.impulse.lane(l) * model.dt / t_win,
            energy_per_blow_j: e,
            energy_per_blow_min_j: e_min,
            peak_torque_nm: pk,
            peak_torque_min_nm: pk_min,
            impulse_per_blow_nms: imp,
            impulse_per_blow_min_nms: imp_min,
            contacts_per_blow,
            later_contact_energy_j,
            joint_torque_nm: joint.map(|j| j.torque(s.joint_angle).lane(l)),
            blows_to_target: t.to_target.map(|t| t.0),
            time_to_target_s: t.to_target.map(|t| t.1),
            output_rpm: joint.map(|_| (joint_angle - sums.output_angle_0.lane(l)) / t_win * 60.0 / (2.0 * PI)),
        },
        max_floor_penetration_m: sums.max_floor.lane(l),
        max_impact_penetration_m: sums.max_impact.lane(l),
        max_hammer_lift_m: sums.max_lift.lane(l),
        mean_motor_rpm: sums.speed.lane(l) / n_win * 60.0 / (2.0 * PI),
        housing_axial_force_mean_n: sums.mech_force.lane(l) / n_win,
        isolator_travel_mm: model
            .has_isolator()
            .then(|| (sums.iso_range[1].lane(l) - sums.iso_range[0].lane(l)) * 1e3),
        handle_travel_mm: model.has_handle().then_some(sums.handle_travel.lane(l) * 1e3),
        axial_absorber_travel_mm: model
            .has_axial_absorber()
            .then(|| (sums.absorber_range[1].lane(l) - sums.absorber_range[0].lane(l)) * 1e3),
        work_axial_force_mean_n: floating.then(|| sums.axial[0].lane(l) / n_win),
        hand_axial_force_mean_n: floating.then(|| sums.axial[1].lane(l) / n_win),
        tip_axial_force_mean_n: floating.then(|| sums.axial[2].lane(l) / n_win),
        anvil_travel_mm: floating.then(|| sums.anvil_range.map(|z| z.lane(l) * 1e3)),
    }
}

/// Lane `l`'s divergence check: the first of its momenta (and the hammer's
/// lift) that is not finite or beyond [`DIVERGENCE_LIMIT`].
fn check_finite<T: Real>(s: &State<T>, l: usize, t_s: f64) -> Result<(), SimError> {
    let checks: [(&'static str, T); 7] = [
        ("longitudinal momentum", s.p_z),
        ("roll momentum", s.h_roll),
        ("motor momentum", s.h_mot),
        ("hammer momentum", s.h_ham),
        ("hammer lift", s.y_ham),
        ("transverse momentum", s.p_x),
        ("vertical momentum", s.p_y),
    ];
    for (what, value) in checks {
        let value = value.lane(l);
        if !value.is_finite() || value.abs() > DIVERGENCE_LIMIT {
            return Err(SimError::Diverged { t_s, what, value });
        }
    }
    Ok(())
}
