//! The observers' contracts: an [`Observer`] receives every step of one
//! run, a [`LaneObserver`] every step of a batch's lanes at once,
//! [`Observers`] hands a batch its runs' observers lanes at a time, and
//! [`PerLane`] makes single-run observers one lane observer. Observers watch
//! the steps; they do not change how the model steps.

use super::{mounts, transfer, StepRecord};

/// Every mount's signals at a step ([`mounts`]).
pub type MountSignals<T = f64> = [[T; mounts::SIGNALS]; mounts::MOUNTS];
use crate::lanes::{Mask, Real};

/// Receives every step of a simulation.
pub trait Observer {
    fn observe(&mut self, i: u64, rec: &StepRecord);

    /// Lane `l`'s step in a batch ([`super::batch`]): by default its whole record
    /// to [`Observer::observe`]; an observer that reads a few fields may
    /// take just those.
    #[inline(always)]
    fn observe_lane<T: Real>(&mut self, i: u64, rec: &StepRecord<T>, l: usize) {
        self.observe(i, &rec.lane(l));
    }

    /// Each transfer path's contribution to the sensor's acceleration at
    /// step `i` (see [`LaneObserver::observe_paths`]); by default ignored.
    #[inline(always)]
    fn observe_paths(&mut self, _i: u64, _contributions: &[[f64; 3]; transfer::NPATHS]) {}

    /// The mounts' signals at step `i` (see [`LaneObserver::observe_mounts`]);
    /// by default ignored.
    #[inline(always)]
    fn observe_mounts(&mut self, _i: u64, _signals: &MountSignals) {}
}

impl Observer for () {
    #[inline(always)]
    fn observe(&mut self, _: u64, _: &StepRecord) {}
    #[inline(always)]
    fn observe_lane<T: Real>(&mut self, _: u64, _: &StepRecord<T>, _: usize) {}
}

impl<A: Observer, B: Observer> Observer for (A, B) {
    #[inline(always)]
    fn observe(&mut self, i: u64, rec: &StepRecord) {
        self.0.observe(i, rec);
        self.1.observe(i, rec);
    }
    #[inline(always)]
    fn observe_lane<T: Real>(&mut self, i: u64, rec: &StepRecord<T>, l: usize) {
        self.0.observe_lane(i, rec, l);
        self.1.observe_lane(i, rec, l);
    }
    #[inline(always)]
    fn observe_paths(&mut self, i: u64, c: &[[f64; 3]; transfer::NPATHS]) {
        self.0.observe_paths(i, c);
        self.1.observe_paths(i, c);
    }
    #[inline(always)]
    fn observe_mounts(&mut self, i: u64, m: &MountSignals) {
        self.0.observe_mounts(i, m);
        self.1.observe_mounts(i, m);
    }
}

impl<O: Observer> Observer for &mut O {
    #[inline(always)]
    fn observe(&mut self, i: u64, rec: &StepRecord) {
        (**self).observe(i, rec);
    }
    #[inline(always)]
    fn observe_lane<T: Real>(&mut self, i: u64, rec: &StepRecord<T>, l: usize) {
        (**self).observe_lane(i, rec, l);
    }
    #[inline(always)]
    fn observe_paths(&mut self, i: u64, c: &[[f64; 3]; transfer::NPATHS]) {
        (**self).observe_paths(i, c);
    }
    #[inline(always)]
    fn observe_mounts(&mut self, i: u64, m: &MountSignals) {
        (**self).observe_mounts(i, m);
    }
}

/// Receives every step of a batch's lanes at once ([`super::batch`]): an observer
/// that keeps its state in lane vectors too (the metrics stream) processes
/// all lanes with the same vector operations. `live` says which lanes are
/// still running: a lane that diverged is not (its run's error is
/// reported), padding lanes are (they repeat a run and are not reported).
pub trait LaneObserver<T: Real> {
    fn observe_lanes(&mut self, i: u64, rec: &StepRecord<T>, live: T::Mask);

    /// Each transfer path's contribution to the sensor's acceleration at
    /// step `i` (x, y, z, m/s², per path of [`transfer::PATHS`]), right after
    /// [`LaneObserver::observe_lanes`] of the same step, when the model
    /// records the paths ([`Model::with_paths`](super::Model::with_paths)).
    #[inline(always)]
    fn observe_paths(&mut self, _i: u64, _contributions: &[[T; 3]; transfer::NPATHS], _live: T::Mask) {}

    /// The mounts' signals at step `i` ([`mounts`]), right after
    /// [`LaneObserver::observe_paths`], when the model records the paths.
    #[inline(always)]
    fn observe_mounts(&mut self, _i: u64, _signals: &MountSignals<T>, _live: T::Mask) {}

    /// The lanes' runs have ended (an observer that holds lane state hands
    /// each run its own here).
    fn close(self)
    where
        Self: Sized,
    {
    }
}

/// The observers of a batch's runs, taken lanes at a time.
pub trait Observers {
    /// The observer of some runs on the lanes of `T`.
    type Lanes<'a, T: Real>: LaneObserver<T>
    where
        Self: 'a;
    /// The runs observed.
    fn runs(&self) -> usize;
    /// The observer of runs `range`, run `range.start + l` on lane `l`
    /// (lanes past the range are padding).
    fn lanes<T: Real>(&mut self, range: std::ops::Range<usize>) -> Self::Lanes<'_, T>;
}

impl<O: Observer> Observers for [O] {
    type Lanes<'a, T: Real>
        = PerLane<'a, O>
    where
        O: 'a;
    fn runs(&self) -> usize {
        self.len()
    }
    fn lanes<T: Real>(&mut self, range: std::ops::Range<usize>) -> PerLane<'_, O> {
        PerLane(&mut self[range])
    }
}

/// Observers of single runs as one [`LaneObserver`]: lane `l`'s steps go to
/// `self.0[l]` while it is live (lanes past the slice are padding).
pub struct PerLane<'a, O>(pub &'a mut [O]);

impl<T: Real, O: Observer> LaneObserver<T> for PerLane<'_, O> {
    #[inline(always)]
    fn observe_lanes(&mut self, i: u64, rec: &StepRecord<T>, live: T::Mask) {
        for (l, o) in self.0.iter_mut().enumerate() {
            if live.lane(l) {
                o.observe_lane(i, rec, l);
            }
        }
    }
    #[inline(always)]
    fn observe_paths(&mut self, i: u64, c: &[[T; 3]; transfer::NPATHS], live: T::Mask) {
        for (l, o) in self.0.iter_mut().enumerate() {
            if live.lane(l) {
                o.observe_paths(i, &c.map(|p| p.map(|v| v.lane(l))));
            }
        }
    }
    #[inline(always)]
    fn observe_mounts(&mut self, i: u64, m: &MountSignals<T>, live: T::Mask) {
        for (l, o) in self.0.iter_mut().enumerate() {
            if live.lane(l) {
                o.observe_mounts(i, &m.map(|e| e.map(|v| v.lane(l))));
            }
        }
    }
}
