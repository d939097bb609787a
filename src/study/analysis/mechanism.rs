//! Why a concept works, for a study's runs: each decomposed run's vibration,
//! paths and mounts by order of its blow rate (`crate::mechanism`, computed
//! by `crate::simulation::run_paths`) as tables (`orders.csv`: per run (its
//! swept point in `point`), band and axis, `wh_ms2`: the sensor's Wh RMS
//! (`source` = sensor) and each path's signed contribution, its projection
//! on the sensor's signal (they sum to it); `mounts.csv`:
//! per run, mount and band its forces, its transmissibility against the
//! single-degree-of-freedom estimate, its fitted stiffness, inertia and
//! resonance), and the means over a configuration's operators the report's
//! section reads (`crate::study::report::mechanism`).

use crate::mechanism::{MountOrders, RunOrders};
use crate::metrics::AXES;
use crate::study::expand::Point;
use crate::study::run::result::RunResult;
use crate::study::StudyError;
use polars::prelude::*;

/// A configuration (form, variant, swept point) and its decomposed runs.
pub struct Configuration<'a> {
    pub form: &'a str,
    pub variant: &'a str,
    pub swept: &'a Point,
    pub runs: Vec<(&'a RunResult, &'a RunOrders)>,
}

/// The decomposed configurations in the order of the runs.
pub fn configurations(results: &[RunResult]) -> Vec<Configuration<'_>> {
    let mut out: Vec<Configuration> = vec![];
    for r in results {
        let Some(o) = r.computed().and_then(|c| c.orders.as_ref()) else {
            continue;
        };
        match out
            .iter_mut()
            .find(|c| c.form == r.form && c.variant == r.variant && *c.swept == r.swept)
        {
            Some(c) => c.runs.push((r, o)),
            None => out.push(Configuration {
                form: &r.form,
                variant: &r.variant,
                swept: &r.swept,
                runs: vec![(r, o)],
            }),
        }
    }
    out
}

/// A configuration's vibration by order over its operators (bands matched
/// by order: the operators' blow rates differ).
#[derive(Debug, Clone, PartialEq)]
pub struct OrderMeans {
    /// The orders (0.5, 1, 1.5, …) the operators all have.
    pub orders: Vec<f64>,
    /// Mean blow rate, Hz.
    pub blow_rate_hz: f64,
    /// Per order: the root-mean-square over the operators of the sensor's
    /// a_hv at the order (√ of the mean of Σ_axes RMS²), m/s².
    pub a_hv: Vec<f64>,
    /// Per path and order: its share of the mean a_hv² at the order
    /// (Σ over operators and axes of projection × RMS over Σ of RMS²);
    /// the paths' shares sum to 1.
    pub path_shares: Vec<(String, Vec<f64>)>,
}

/// The orders' means of `runs` (none without runs).
pub fn order_means(runs: &[(&RunResult, &RunOrders)]) -> Option<OrderMeans> {
    let first = runs.first()?.1;
    let orders: Vec<f64> = first
        .bands
        .iter()
        .map(|b| b.order)
        .filter(|o| runs.iter().all(|(_, r)| r.band(*o).is_some()))
        .collect();
    if orders.is_empty() {
        // an operator without blows in the window has no orders
        return None;
    }
    let n = runs.len() as f64;
    let mut sq = vec![0.0; orders.len()];
    let mut path_dot = vec![vec![0.0; orders.len()]; first.paths.len()];
    for (_, r) in runs {
        for (j, o) in orders.iter().enumerate() {
            let b = r.band(*o).expect("every run has the order");
            let s = r.sensor[b].to_array();
            sq[j] += s.iter().map(|v| v * v).sum::<f64>();
            for (p, path) in r.paths.iter().enumerate() {
                let c = path.wh_rms[b].to_array();
                path_dot[p][j] += (0..3).map(|k| c[k] * s[k]).sum::<f64>();
            }
        }
    }
    Some(OrderMeans {
        blow_rate_hz: runs.iter().map(|(_, r)| r.blow_rate_hz).sum::<f64>() / n,
        a_hv: sq.iter().map(|v| (v / n).sqrt()).collect(),
        path_shares: first
            .paths
            .iter()
            .zip(path_dot)
            .map(|(p, d)| {
                (
                    p.path.clone(),
                    d.iter()
                        .zip(&sq)
                        .map(|(d, s)| if *s > 0.0 { d / s } else { 0.0 })
                        .collect(),
                )
            })
            .collect(),
        orders,
    })
}

/// A mount's numbers over a configuration's operators: the first
/// operator's named values, the ranges of the estimate and of the fitted
/// resonance, and per order (those every operator has) the mean forces and
/// transmissibilities.
#[derive(Debug, Clone, PartialEq)]
pub struct MountMeans {
    pub mount: MountOrders,
    /// Lowest and highest single-degree-of-freedom estimate over the
    /// operators, Hz (a person's skin rides on an isolated handle).
    pub sdof_hz: (f64, f64),
    /// Lowest and highest fitted resonance over the operators, Hz (`None`
    /// unless every operator's fit has one).
    pub resonance_hz: Option<(f64, f64)>,
    /// How many operators the means are over (`mount.orders` holds the means).
    pub operators: usize,
}

fn range(v: &[f64]) -> (f64, f64) {
    (
        v.iter().cloned().fold(f64::INFINITY, f64::min),
        v.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
    )
}

/// The mounts of `runs`, their values averaged over the operators.
pub fn mount_means(runs: &[(&RunResult, &RunOrders)]) -> Vec<MountMeans> {
    let Some((_, first)) = runs.first() else {
        return vec![];
    };
    first
        .mounts
        .iter()
        .map(|m0| {
            let same: Vec<&MountOrders> = runs
                .iter()
                .filter_map(|(_, r)| r.mounts.iter().find(|m| m.mount == m0.mount))
                .collect();
            let mut mean = m0.clone();
            // the orders every operator has, each averaged over the operators
            mean.orders
                .retain(|o| same.iter().all(|m| m.orders.iter().any(|x| x.order == o.order)));
            for o in mean.orders.iter_mut() {
                let order = o.order;
                let at: Vec<&crate::mechanism::MountOrder> = same
                    .iter()
                    .filter_map(|m| m.orders.iter().find(|x| x.order == order))
                    .collect();
                let n = at.len() as f64;
                let avg = |f: &dyn Fn(&crate::mechanism::MountOrder) -> f64| at.iter().map(|x| f(x)).sum::<f64>() / n;
                o.hz = avg(&|x| x.hz);
                o.drive_rms = avg(&|x| x.drive_rms);
                o.mount_rms = avg(&|x| x.mount_rms);
                o.blocked_rms = avg(&|x| x.blocked_rms);
                o.transmissibility = avg(&|x| x.transmissibility);
                o.sdof = avg(&|x| x.sdof);
                o.operating = at
                    .iter()
                    .all(|x| x.operating.is_some())
                    .then(|| avg(&|x| x.operating.unwrap_or(0.0)));
            }
            let res: Vec<f64> = same.iter().filter_map(|m| m.resonance_hz).collect();
            let sdof: Vec<f64> = same.iter().map(|m| m.sdof_hz).collect();
            MountMeans {
                resonance_hz: (res.len() == same.len()).then(|| range(&res)),
                sdof_hz: range(&sdof),
                operators: same.len(),
                mount: mean,
            }
        })
        .collect()
}

/// `orders.csv` and `mounts.csv` (long form), when any run has its orders.
pub fn frames(results: &[RunResult]) -> Result<Option<(DataFrame, DataFrame)>, StudyError> {
    let with: Vec<(&RunResult, &RunOrders)> = results
        .iter()
        .filter_map(|r| r.computed().and_then(|c| c.orders.as_ref()).map(|o| (r, o)))
        .collect();
    if with.is_empty() {
        return Ok(None);
    }
    let mut o = Columns::default();
    let mut m = Columns::default();
    for (r, orders) in &with {
        for (b, band) in orders.bands.iter().enumerate() {
            let sources = std::iter::once(("sensor", orders.sensor[b]))
                .chain(orders.paths.iter().map(|p| (p.path.as_str(), p.wh_rms[b])));
            for (source, v) in sources {
                for (k, axis) in AXES.iter().enumerate() {
                    o.key(r, &[source, axis]);
                    o.num(&[band.order, band.hz, orders.blow_rate_hz, v.to_array()[k]]);
                }
            }
        }
        for mount in &orders.mounts {
            let fit = mount.fitted;
            let info = crate::model::mounts::MOUNT_INFO.iter().find(|i| i.name == mount.mount);
            let (force_unit, inertia_unit) = info.map_or(("", ""), |i| (i.force_unit, i.inertia_unit));
            for x in &mount.orders {
                m.key(r, &[&mount.mount, force_unit, inertia_unit]);
                m.num(&[
                    x.order,
                    x.hz,
                    x.drive_rms,
                    x.mount_rms,
                    x.blocked_rms,
                    x.transmissibility,
                    x.sdof,
                    x.operating.unwrap_or(f64::NAN),
                    mount.named_hz,
                    mount.zeta,
                    mount.zeta_carried,
                    mount.stiffness,
                    mount.inertia,
                    mount.carried,
                    mount.sdof_hz,
                    fit.map_or(f64::NAN, |f| f.stiffness),
                    fit.map_or(f64::NAN, |f| f.inertia),
                    mount.resonance_hz.unwrap_or(f64::NAN),
                ]);
            }
        }
    }
    Ok(Some((
        o.frame(&["source", "axis"], &["order", "line_hz", "blow_rate_hz", "wh_ms2"])?,
        m.frame(
            &["mount", "force_unit", "inertia_unit"],
            &[
                "order",
                "line_hz",
                "drive_rms",
                "mount_force_rms",
                "blocked_force_rms",
                "transmissibility",
                "sdof_transmissibility",
                "operating_transmissibility",
                "named_hz",
                "zeta",
                "zeta_carried",
                "stiffness",
                "tuned_inertia",
                "carried_inertia",
                "sdof_hz",
                "fitted_stiffness",
                "fitted_inertia",
                "fitted_resonance_hz",
            ],
        )?,
    )))
}

/// A long table being filled: the run's keys, text keys and numbers.
#[derive(Default)]
struct Columns {
    form: Vec<String>,
    variant: Vec<String>,
    hand: Vec<String>,
    point: Vec<String>,
    keys: Vec<Vec<String>>,
    nums: Vec<Vec<f64>>,
}

impl Columns {
    fn key(&mut self, r: &RunResult, keys: &[&str]) {
        self.form.push(r.form.clone());
        self.variant.push(r.variant.clone());
        self.hand.push(r.hand.clone());
        self.point.push(crate::study::format::point(
            r.swept.iter().map(|(p, x)| (p.as_str(), *x)),
        ));
        self.keys.resize(keys.len(), vec![]);
        for (c, k) in self.keys.iter_mut().zip(keys) {
            c.push(k.to_string());
        }
    }

    fn num(&mut self, values: &[f64]) {
        self.nums.resize(values.len(), vec![]);
        for (c, v) in self.nums.iter_mut().zip(values) {
            c.push(*v);
        }
    }

    fn frame(self, key_names: &[&str], num_names: &[&str]) -> Result<DataFrame, StudyError> {
        let n = self.form.len();
        let mut cols = vec![
            Column::new("form".into(), self.form),
            Column::new("variant".into(), self.variant),
            Column::new("hand".into(), self.hand),
            Column::new("point".into(), self.point),
        ];
        for (name, c) in key_names.iter().zip(self.keys) {
            cols.push(Column::new((*name).into(), c));
        }
        for (name, c) in num_names.iter().zip(self.nums) {
            cols.push(Column::new((*name).into(), c));
        }
        Ok(DataFrame::new(n, cols)?)
    }
}
