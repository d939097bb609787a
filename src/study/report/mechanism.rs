//! The report's section "Why the concepts work", per form: for each
//! decomposed configuration against its form's baseline, the sensor's
//! a_hv by order of the blow rate with the paths that carry it, and for a
//! concept with a mount its forces, its transmissibility against the
//! single-degree-of-freedom estimate and its fitted resonance, with a
//! paragraph that states what the numbers show, and a figure of the paths
//! by order per concept (drawn by the writer). Rendered from
//! `crate::study::analysis::mechanism`'s means; it decides no number.

use crate::model::mounts::MOUNT_INFO;
use crate::model::transfer;
use crate::study::analysis::mechanism::{configurations, mount_means, order_means, MountMeans, OrderMeans};
use crate::study::expand::BASELINE;
use crate::study::format;
use crate::study::report::document::{Align, Block, Section, Table, Text};
use crate::study::run::result::RunResult;
use crate::study::store::names;

/// Orders shown: the fewest that hold this share of the baseline's and
/// the concept's a_hv² over the orders, at most [`MAX_ORDERS`].
const SHOWN_SHARE: f64 = 0.9;
const MAX_ORDERS: usize = 10;
/// Paths shown beside the sensor, the largest contributions first.
const SHOWN_PATHS: usize = 3;

fn n(v: f64, digits: usize) -> String {
    format::num(Some(v), digits)
}

fn order_text(o: f64) -> String {
    format!("{}×", format::trimmed(o, 1))
}

/// The orders that hold [`SHOWN_SHARE`] of either's a_hv², in order.
fn shown_orders(base: &OrderMeans, concept: &OrderMeans) -> Vec<f64> {
    let mut keep: Vec<f64> = vec![];
    for m in [base, concept] {
        let total: f64 = m.a_hv.iter().map(|a| a * a).sum();
        let mut idx: Vec<usize> = (0..m.orders.len()).collect();
        idx.sort_by(|a, b| m.a_hv[*b].total_cmp(&m.a_hv[*a]));
        let mut acc = 0.0;
        for i in idx {
            if acc >= SHOWN_SHARE * total || keep.len() >= MAX_ORDERS {
                break;
            }
            acc += m.a_hv[i] * m.a_hv[i];
            if !keep.contains(&m.orders[i]) {
                keep.push(m.orders[i]);
            }
        }
    }
    keep.retain(|o| base.orders.contains(o) && concept.orders.contains(o));
    keep.sort_by(f64::total_cmp);
    keep
}

/// A path's contribution to a_hv at the order, m/s² (its share × the order's a_hv).
fn contribution(m: &OrderMeans, path: &str, order: f64) -> f64 {
    let Some(j) = m.orders.iter().position(|o| *o == order) else {
        return 0.0;
    };
    m.path_shares
        .iter()
        .find(|(p, _)| p == path)
        .map_or(0.0, |(_, s)| s[j] * m.a_hv[j])
}

fn at(m: &OrderMeans, order: f64) -> f64 {
    m.orders.iter().position(|o| *o == order).map_or(0.0, |j| m.a_hv[j])
}

/// The paths with the largest contributions at the shown orders.
fn main_paths(base: &OrderMeans, concept: &OrderMeans, orders: &[f64]) -> Vec<String> {
    let mut size: Vec<(String, f64)> = base
        .path_shares
        .iter()
        .map(|(p, _)| {
            let s = orders
                .iter()
                .map(|o| contribution(base, p, *o).abs().max(contribution(concept, p, *o).abs()))
                .fold(0.0, f64::max);
            (p.clone(), s)
        })
        .filter(|(_, s)| *s > 0.0)
        .collect();
    size.sort_by(|a, b| b.1.total_cmp(&a.1));
    size.into_iter().take(SHOWN_PATHS).map(|(p, _)| p).collect()
}

/// The sensor's a_hv by order, baseline against concept, with the main paths.
fn orders_table(base: &OrderMeans, concept: &OrderMeans, orders: &[f64], paths: &[String]) -> Table {
    let mut header: Vec<String> = vec![
        "order".into(),
        "Hz".into(),
        "a_hv baseline, m/s²".into(),
        "concept".into(),
        "change".into(),
    ];
    header.extend(paths.iter().map(|p| format!("{p}: baseline → concept")));
    let h: Vec<&str> = header.iter().map(|s| s.as_str()).collect();
    let align = format!("lrrrr{}", "r".repeat(paths.len()));
    let mut t = Table::new(&h, &Align::columns(&align));
    for o in orders {
        let (b, c) = (at(base, *o), at(concept, *o));
        let mut row = vec![
            order_text(*o),
            n(o * concept.blow_rate_hz, 1),
            n(b, 3),
            n(c, 3),
            if b > 0.0 {
                format::signed_pct(100.0 * (c / b - 1.0))
            } else {
                "–".into()
            },
        ];
        row.extend(paths.iter().map(|p| {
            format!(
                "{} → {}",
                n(contribution(base, p, *o), 3),
                n(contribution(concept, p, *o), 3)
            )
        }));
        t.row(row);
    }
    t
}

/// A figure of the section, decided here and drawn by the report's writer:
/// the paths' contributions to the sensor's a_hv at each shown order, the
/// baseline's bar beside the concept's.
pub struct OrdersFigure {
    /// File stem (`orders.<n>`).
    pub stem: String,
    pub title: String,
    pub caption: String,
    /// The y axis's description.
    pub y_desc: String,
    /// The orders, as ("1×", "44 Hz").
    pub groups: Vec<(String, String)>,
    /// "B" (the baseline), "C" (the concept).
    pub bars: Vec<String>,
    /// The main paths and "other paths".
    pub parts: Vec<String>,
    /// Each part's colour slot: the path's index in
    /// [`crate::model::transfer::PATHS`] (the same colour for a path in
    /// every figure), `None` for the other paths together.
    pub slots: Vec<Option<usize>>,
    /// m/s², `[order][bar][part]`: each part's contribution (signed).
    pub values: Vec<Vec<Vec<f64>>>,
    /// m/s², `[order][bar]`: the sensor's a_hv at the order.
    pub totals: Vec<Vec<f64>>,
}

/// Most figures of the paths by order per form: the concepts whose a_hv
/// over the orders changes most (the others have their tables only).
pub const ORDERS_FIGURES_PER_FORM: usize = 8;

/// Which concepts get a figure of the paths by order: per form (each
/// concept given as its form and the size of its change) the
/// [`ORDERS_FIGURES_PER_FORM`] largest changes; a NaN change counts as none.
fn figure_choice(concepts: &[(&str, f64)]) -> Vec<bool> {
    let mut drawn = vec![false; concepts.len()];
    let mut forms: Vec<&str> = vec![];
    for (f, _) in concepts {
        if !forms.contains(f) {
            forms.push(f);
        }
    }
    let size = |i: usize| if concepts[i].1.is_nan() { 0.0 } else { concepts[i].1 };
    for form in forms {
        let mut idx: Vec<usize> = (0..concepts.len()).filter(|i| concepts[*i].0 == form).collect();
        idx.sort_by(|i, j| size(*j).total_cmp(&size(*i)).then(i.cmp(j)));
        for i in idx.into_iter().take(ORDERS_FIGURES_PER_FORM) {
            drawn[i] = true;
        }
    }
    drawn
}

/// A concept's name in the section's prose (a swept point's variant name
/// holds its values).
fn concept_label(variant: &str, form: &str) -> String {
    if form.is_empty() {
        format!("`{variant}`")
    } else {
        format!("`{variant}`, form `{form}`")
    }
}

/// Longest title of a figure, characters (a 900 px figure's width).
const TITLE_CHARS: usize = 72;

/// `v` shortened to `max` characters by an ellipsis in its middle.
fn middle_cut(v: &str, max: usize) -> String {
    let n = v.chars().count();
    if n <= max {
        return v.to_string();
    }
    let head = (max.max(3) - 1) / 2;
    let tail = max.max(3) - 1 - head;
    let c: Vec<char> = v.chars().collect();
    c[..head]
        .iter()
        .chain(std::iter::once(&'…'))
        .chain(&c[n - tail..])
        .collect()
}

/// The figure of the paths by order for one concept against its baseline:
/// the main paths' contributions and the other paths' together, each as
/// the runs stored it, so that a bar's parts sum to the sensor's a_hv at
/// the order only as closely as the decomposition closes (the tick shows
/// any miss).
fn orders_figure(
    stem: String,
    variant: &str,
    form: &str,
    base: &OrderMeans,
    concept: &OrderMeans,
    orders: &[f64],
    paths: &[String],
) -> OrdersFigure {
    let parts_of = |m: &OrderMeans, o: f64| {
        let mut v: Vec<f64> = paths.iter().map(|p| contribution(m, p, o)).collect();
        let others: f64 = m
            .path_shares
            .iter()
            .filter(|(p, _)| !paths.contains(p))
            .map(|(p, _)| contribution(m, p, o))
            .sum();
        v.push(others);
        v
    };
    let mut parts = paths.to_vec();
    parts.push("other paths".into());
    let mut slots: Vec<Option<usize>> = paths.iter().map(|p| transfer::path_index(p)).collect();
    slots.push(None);
    let label = concept_label(variant, form);
    // the title keeps the form whole and cuts the variant in its middle
    let tail = if form.is_empty() {
        String::new()
    } else {
        format!(", {form}")
    };
    let (lead, key) = ("Paths by order: ", " (B base, C concept)");
    let fixed = lead.chars().count() + tail.chars().count() + key.chars().count();
    let title = format!(
        "{lead}{}{tail}{key}",
        middle_cut(variant, TITLE_CHARS.saturating_sub(fixed).max(12))
    );
    // an order's frequency: the concept's, and the baseline's where it differs
    let hz = |o: f64| {
        let (b, c) = (n(o * base.blow_rate_hz, 0), n(o * concept.blow_rate_hz, 0));
        if b == c {
            format!("{c} Hz")
        } else {
            format!("{b} | {c} Hz")
        }
    };
    OrdersFigure {
        stem,
        title,
        caption: format!(
            "{label}: the sensor's a_hv at each order of the blow rate (under it its frequency, the baseline's | the \
             concept's where their blow rates differ), the baseline's bar (B) beside the concept's (C), \
             stacked from the contributions of the main paths and of the other paths together (each the \
             projection of the path's Wh spectrum on the sensor's: a part below zero cancels part of the others); \
             the black tick is the sensor's own a_hv at the order, which the parts sum to"
        ),
        y_desc: "a_hv at the order (m/s²)".into(),
        groups: orders.iter().map(|o| (order_text(*o), hz(*o))).collect(),
        bars: vec!["B".into(), "C".into()],
        parts,
        slots,
        values: orders
            .iter()
            .map(|o| vec![parts_of(base, *o), parts_of(concept, *o)])
            .collect(),
        totals: orders.iter().map(|o| vec![at(base, *o), at(concept, *o)]).collect(),
    }
}

/// A mount's forces and transmissibility by order.
fn mount_table(m: &MountMeans, orders: &[f64]) -> Table {
    let unit = MOUNT_INFO
        .iter()
        .find(|i| i.name == m.mount.mount)
        .map_or("N", |i| i.force_unit);
    let h = [
        "order".to_string(),
        "Hz".into(),
        format!("drive, {unit}"),
        format!("into the housing, {unit}"),
        "transmissibility".into(),
        "SDOF".into(),
        format!("blocked force, {unit}"),
        "in operation".into(),
    ];
    let h: Vec<&str> = h.iter().map(|s| s.as_str()).collect();
    let mut t = Table::new(&h, &Align::columns("lrrrrrrr"));
    for o in m.mount.orders.iter().filter(|x| orders.contains(&x.order)) {
        t.row(vec![
            order_text(o.order),
            n(o.hz, 1),
            n(o.drive_rms, 2),
            n(o.mount_rms, 2),
            n(o.transmissibility, 3),
            n(o.sdof, 3),
            o.operating.map_or("–".into(), |_| n(o.blocked_rms, 2)),
            o.operating.map_or("–".into(), |v| n(v, 3)),
        ]);
    }
    t
}

/// What a mount's numbers show, in a paragraph: what it is, its law read
/// back from the runs, what it passes at the orders, and where the sensor's
/// a_hv² sits against the orders it amplifies and those it isolates.
fn mount_paragraph(m: &MountMeans, base: &OrderMeans, concept: &OrderMeans) -> String {
    let x = &m.mount;
    let info = MOUNT_INFO.iter().find(|i| i.name == x.mount);
    let (body, k_unit, m_unit) = info.map_or(("its body", "N/m", "kg"), |i| {
        (i.body, i.stiffness_unit, i.inertia_unit)
    });
    let by = |o: f64| x.orders.iter().find(|v| v.order == o);
    let (lo_sdof, hi_sdof) = m.sdof_hz;
    let sdof_text = if n(hi_sdof, 2) == n(lo_sdof, 2) {
        format!("{} Hz", n(hi_sdof, 2))
    } else {
        format!("{}–{} Hz over the operators", n(lo_sdof, 2), n(hi_sdof, 2))
    };
    let mut s = format!(
        "The {} (`{}` = {} Hz, damping ratio {}): stiffness {} {k_unit} carrying {} {m_unit} ({body}); the \
         single-degree-of-freedom estimate √(k/m)/2π = {sdof_text}",
        x.mount,
        x.field,
        format::shortest(x.named_hz),
        format::shortest(x.zeta),
        n(x.stiffness, 0),
        n(x.carried, 4),
    );
    if (x.carried / x.inertia - 1.0).abs() > 1e-9 {
        s.push_str(&format!(
            " — the named frequency is that of {} {m_unit}, the body without what rides on it, and its damping \
             ratio on what it carries is {}",
            format::shortest(x.inertia),
            n(x.zeta_carried, 3)
        ));
    }
    s.push('.');
    match (x.fitted, m.resonance_hz) {
        (Some(f), Some((lo, hi))) => {
            let range = if n(lo, 2) == n(hi, 2) {
                n(hi, 2)
            } else {
                format!("{}–{}", n(lo, 2), n(hi, 2))
            };
            let off = 100.0 * ((lo / hi_sdof - 1.0).abs().max((hi / lo_sdof - 1.0).abs()));
            s.push_str(&format!(
                " Read back from the runs (the drive over the deflection at the lines from {} to {} × the named \
                 frequency, k − ω²m + jωb fitted): {} {k_unit}, {} {m_unit}, resonance {range} Hz over {} operators, \
                 within {} % of the estimate: the element carries the stiffness and the inertia above.",
                format::trimmed(crate::mechanism::FIT_BAND.0, 2),
                format::trimmed(crate::mechanism::FIT_BAND.1, 2),
                n(f.stiffness, 0),
                n(f.inertia, 4),
                m.operators,
                n(off, 2),
            ));
        }
        _ => s.push_str(" The runs gave no fit of its law (fewer than three lines in the fitting band, or a fit without a resonance)."),
    }
    let cross = hi_sdof * std::f64::consts::SQRT_2;
    let mut parts = vec![];
    for o in [0.5, 1.0, 1.5, 2.0, 3.0] {
        if let Some(v) = by(o) {
            parts.push(format!(
                "×{} at {} ({} Hz; SDOF ×{})",
                n(v.transmissibility, 2),
                order_text(o),
                n(v.hz, 1),
                n(v.sdof, 2)
            ));
        }
    }
    if !parts.is_empty() {
        s.push_str(&format!(
            " Like every mount it passes more force than drives it below √2 × its resonance ({} Hz) and less above: \
             the housing receives {}.",
            n(cross, 1),
            parts.join(", ")
        ));
    }
    let ops: Vec<String> = [1.0, 2.0, 3.0]
        .iter()
        .filter_map(|o| by(*o).and_then(|v| v.operating.map(|t| format!("×{} at {}", n(t, 2), order_text(*o)))))
        .collect();
    if !ops.is_empty() {
        s.push_str(&format!(
            " Against its blocked force (what the mechanism pushes the carrier with) the housing receives {} in \
             operation, where the housing moves too.",
            ops.join(", ")
        ));
    }
    // the sensor at the orders the mount amplifies and at those it isolates
    let (mut below, mut above) = ([0.0, 0.0], [0.0, 0.0]);
    for (j, o) in base.orders.iter().enumerate() {
        let Some(k) = concept.orders.iter().position(|c| c == o) else {
            continue;
        };
        let side = if o * concept.blow_rate_hz < cross {
            &mut below
        } else {
            &mut above
        };
        side[0] += base.a_hv[j].powi(2);
        side[1] += concept.a_hv[k].powi(2);
    }
    let total = below[0] + above[0];
    if total > 0.0 {
        let change = |v: [f64; 2]| {
            if v[0] > 0.0 {
                format::signed_pct(100.0 * ((v[1] / v[0]).sqrt() - 1.0))
            } else {
                "–".into()
            }
        };
        s.push_str(&format!(
            " At the sensor, the orders below {} Hz, where it amplifies, hold {} % of the baseline's a_hv² over the \
             orders and change by {}; those above, where it isolates, hold {} % and change by {} (the change of \
             their root-sum-square).",
            n(cross, 1),
            n(100.0 * below[0] / total, 0),
            change(below),
            n(100.0 * above[0] / total, 0),
            change(above),
        ));
    }
    s
}

/// The sensor's a_hv over all the orders, m/s².
fn over_orders(m: &OrderMeans) -> f64 {
    m.a_hv.iter().map(|a| a * a).sum::<f64>().sqrt()
}

/// What the sensor's orders show, in a paragraph.
fn sensor_paragraph(label: &str, base: &OrderMeans, concept: &OrderMeans, orders: &[f64], paths: &[String]) -> String {
    let half = |m: &OrderMeans| {
        let all: f64 = m.a_hv.iter().map(|a| a * a).sum();
        let h: f64 = m
            .orders
            .iter()
            .zip(&m.a_hv)
            .filter(|(o, _)| o.fract() != 0.0)
            .map(|(_, a)| a * a)
            .sum();
        if all > 0.0 {
            h / all
        } else {
            0.0
        }
    };
    let (tb, tc) = (over_orders(base), over_orders(concept));
    let mut s = format!(
        "{label}: over the orders from 0.5× to {} Hz the sensor's a_hv is {} m/s² in the baseline and {} m/s² with the \
         concept ({}); {} % and {} % of a_hv² lie at the half orders (where every second blow differs).",
        n(crate::mechanism::MAX_ORDER_HZ, 0),
        n(tb, 2),
        n(tc, 2),
        if tb > 0.0 {
            format::signed_pct(100.0 * (tc / tb - 1.0))
        } else {
            "–".into()
        },
        n(100.0 * half(base), 0),
        n(100.0 * half(concept), 0),
    );
    // the order whose a_hv² changes most, and the path that changes most there
    if let Some(o) = orders
        .iter()
        .max_by(|a, b| {
            let d = |o: f64| (at(base, o).powi(2) - at(concept, o).powi(2)).abs();
            d(**a).total_cmp(&d(**b))
        })
        .copied()
    {
        s.push_str(&format!(
            " The largest change is at {} ({} Hz): {} → {} m/s²",
            order_text(o),
            n(o * concept.blow_rate_hz, 1),
            n(at(base, o), 3),
            n(at(concept, o), 3)
        ));
        if let Some(p) = paths.iter().max_by(|a, b| {
            let d = |p: &str| (contribution(base, p, o) - contribution(concept, p, o)).abs();
            d(a).total_cmp(&d(b))
        }) {
            s.push_str(&format!(
                ", most of it through `{p}` ({} → {} m/s²)",
                n(contribution(base, p, o), 3),
                n(contribution(concept, p, o), 3)
            ));
        }
        s.push('.');
    }
    s
}

/// The report's section "Why the concepts work", for the forms `shown`
/// keeps, when their runs have their orders, with the figures it shows.
pub fn section(results: &[RunResult], shown: &dyn Fn(&str) -> bool) -> Option<(Section, Vec<OrdersFigure>)> {
    let configs: Vec<_> = configurations(results).into_iter().filter(|c| shown(c.form)).collect();
    let mut sec = Section::new("Why the concepts work");
    let closure = configs
        .iter()
        .flat_map(|c| c.runs.iter().map(|(_, o)| o.closure))
        .fold(0.0, f64::max);
    let closure = format!("{closure:.1e}");
    sec.push(Block::Paragraph(Text::from(format!(
        "Where a concept changes the vibration, by order of the blow rate: each decomposed run's sensor signal and \
         its transfer paths' contributions (section \"Where the vibration comes from\") in bands half an order wide \
         centred on the orders 0.5×, 1×, 1.5×, … of the run's blow rate (lines at the whole orders; at the half \
         orders too where every second blow differs). A path's contribution at an order is the projection of its \
         Wh-weighted spectrum on the sensor's there, so that at every order the paths sum to the sensor's own \
         (here within {} of it at worst, over every run, band and axis). Means over each configuration's operators \
         (a_hv at an order: the root mean square over the operators). A mount — the carrier isolator, an axial or \
         a roll absorber, an isolated handle per axis, each a body on a spring-damper in the housing — is read from \
         four signals each step: the force it puts into the housing (k·q + b·q̇), its drive (the force that moves \
         its body relative to the housing: that force plus the body's inertia times its relative acceleration), \
         its blocked force (what the rest of the tool pushes the body with) and its deflection. Its \
         transmissibility at an order is the force into the housing over the drive at the drive's line (within \
         {} Hz of its strongest bin), beside the single-degree-of-freedom value √(1 + (2ζr)²)/√((1 − r²)² + \
         (2ζr)²) at r = f/f_n (Den Hartog, Mechanical Vibrations, 1956, §2.8). The drive holds the body's \
         inertia, so this ratio and the stiffness, inertia and resonance fitted to drive over deflection read the \
         element's own law back from the runs: they show that the element carries the mass its tuning assumes; \
         what it does in the tool is the carrier's force over its blocked force (in operation) and the sensor's \
         orders. Every run's numbers are in `orders.csv` and `mounts.csv`.",
        closure,
        format::trimmed(crate::mechanism::LINE_HALF_WIDTH_HZ, 2),
    ))));
    // every concept with its baseline's and its own orders, in the study's order
    let mut concepts = vec![];
    for c in &configs {
        if c.variant == BASELINE {
            continue;
        }
        let Some(base) = configs
            .iter()
            .find(|b| b.form == c.form && b.variant == BASELINE)
            .and_then(|b| order_means(&b.runs))
        else {
            continue;
        };
        let Some(concept) = order_means(&c.runs) else {
            continue;
        };
        concepts.push((c, base, concept));
    }
    // the figures: per form the concepts whose a_hv over the orders changes most
    let change = |base: &OrderMeans, concept: &OrderMeans| (over_orders(concept) / over_orders(base)).ln().abs();
    let drawn = figure_choice(
        &concepts
            .iter()
            .map(|(c, base, concept)| (c.form, change(base, concept)))
            .collect::<Vec<_>>(),
    );
    let mut figures: Vec<OrdersFigure> = vec![];
    let mut undrawn = 0usize;
    for ((c, base, concept), draw) in concepts.iter().zip(drawn) {
        let label = concept_label(c.variant, c.form);
        let orders = shown_orders(base, concept);
        let paths = main_paths(base, concept, &orders);
        sec.push(Block::Paragraph(Text::from(sensor_paragraph(
            &label, base, concept, &orders, &paths,
        ))));
        sec.push(Block::Table(orders_table(base, concept, &orders, &paths)));
        if !orders.is_empty() {
            if draw && figures.len() < names::MAX_ORDERS_FIGURES {
                let stem = names::orders_figure(figures.len() + 1);
                let f = orders_figure(stem, c.variant, c.form, base, concept, &orders, &paths);
                sec.push(Block::Figure {
                    stem: f.stem.clone(),
                    caption: f.caption.clone(),
                });
                figures.push(f);
            } else {
                undrawn += 1;
            }
        }
        for m in mount_means(&c.runs) {
            sec.push(Block::Paragraph(Text::from(mount_paragraph(&m, base, concept))));
            sec.push(Block::Table(mount_table(&m, &orders)));
        }
    }
    if undrawn > 0 {
        sec.push(Block::Paragraph(Text::from(format!(
            "The figures of the paths by order are drawn, in each form, for the {ORDERS_FIGURES_PER_FORM} \
             concepts whose a_hv over the orders changes most ({} figures); the other {undrawn} have their \
             tables in this section, and every run's orders are in `{}`.",
            figures.len(),
            names::ORDERS_CSV
        ))));
    }
    let any = sec.blocks.len() > 1;
    any.then_some((sec, figures))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn means(a_hv: Vec<f64>, shares: [(&str, [f64; 3]); 3]) -> OrderMeans {
        OrderMeans {
            orders: vec![0.5, 1.0, 2.0],
            blow_rate_hz: 40.0,
            a_hv,
            path_shares: shares.into_iter().map(|(p, s)| (p.to_string(), s.to_vec())).collect(),
        }
    }

    #[test]
    fn each_form_draws_its_largest_changes_and_no_more() {
        let mut concepts: Vec<(&str, f64)> = (0..12).map(|i| ("a", i as f64 * 0.01)).collect();
        concepts.push(("b", 0.5));
        concepts.push(("b", f64::NAN));
        let d = figure_choice(&concepts);
        let a: Vec<usize> = (0..12).filter(|i| d[*i]).collect();
        assert_eq!(a, (12 - ORDERS_FIGURES_PER_FORM..12).collect::<Vec<_>>());
        // a form with fewer concepts than the cap draws them all
        assert!(d[12] && d[13]);
        assert!(figure_choice(&[]).is_empty());
    }

    #[test]
    fn the_figure_s_parts_sum_to_the_sensor_at_every_order_and_bar() {
        let base = means(
            vec![1.0, 4.0, 2.0],
            [
                ("a", [0.5, 0.7, 0.2]),
                ("b", [0.6, 0.5, 0.9]),
                ("c", [-0.1, -0.2, -0.1]),
            ],
        );
        let concept = means(
            vec![0.5, 2.0, 1.0],
            [("a", [0.2, 0.3, 0.4]), ("b", [0.9, 0.6, 0.5]), ("c", [-0.1, 0.1, 0.1])],
        );
        let orders = [1.0, 2.0];
        let paths = vec!["a".to_string(), "b".to_string()];
        let f = orders_figure("orders.1".into(), "v", "", &base, &concept, &orders, &paths);
        assert_eq!(f.groups.len(), 2);
        assert_eq!((f.groups[0].0.as_str(), f.groups[1].0.as_str()), ("1×", "2×"));
        assert!(
            f.groups[0].1.starts_with("40") && f.groups[1].1.starts_with("80"),
            "{:?}",
            f.groups
        );
        assert_eq!(f.parts, ["a", "b", "other paths"]);
        assert_eq!(f.slots, [None, None, None]);
        assert_eq!(f.bars, ["B", "C"]);
        for (g, o) in orders.iter().enumerate() {
            for (b, m) in [&base, &concept].into_iter().enumerate() {
                let sum: f64 = f.values[g][b].iter().sum();
                assert!((sum - at(m, *o)).abs() < 1e-12, "{g} {b}: {sum}");
                assert_eq!(f.totals[g][b], at(m, *o));
            }
        }
        // the concept's path a at 1×: its share × a_hv; the rest is path c's
        assert!((f.values[0][1][0] - 0.3 * 2.0).abs() < 1e-12);
        assert!((f.values[0][1][2] - 0.1 * 2.0).abs() < 1e-12);
        // the baseline's other paths at 2×: path c's negative share
        assert!((f.values[1][0][2] + 0.1 * 2.0).abs() < 1e-12);
        assert!(!f.title.contains('`') && f.caption.starts_with("`v`") && f.groups[0].1 == "40 Hz");
        // a decomposition that does not close shows its miss: the parts are the stored paths'
        let mut open = concept.clone();
        open.path_shares[2].1[1] = 0.5;
        let g = orders_figure("orders.2".into(), "v", "", &base, &open, &orders, &paths);
        let sum: f64 = g.values[0][1].iter().sum();
        assert!((sum - 1.4 * 2.0).abs() < 1e-12 && g.totals[0][1] == 2.0, "{sum}");
        // the paths keep their colour slots; a long label is cut in the title only
        let named = vec!["bearings".to_string(), "cam".to_string()];
        let long = "k".repeat(100);
        let h = orders_figure(
            "orders.3".into(),
            &long,
            "floating-anvil",
            &base,
            &concept,
            &orders,
            &named,
        );
        assert_eq!(h.slots, [Some(0), Some(2), None]);
        assert!(h.title.chars().count() <= TITLE_CHARS, "{}", h.title);
        assert!(h.title.contains('…') && h.title.contains(", floating-anvil (") && h.caption.contains(&long));
        // the baseline's frequency beside the concept's where the blow rates differ
        let mut slower = concept.clone();
        slower.blow_rate_hz = 30.0;
        let k = orders_figure("orders.4".into(), "v", "", &base, &slower, &orders, &paths);
        assert_eq!(k.groups[0].1, "40 | 30 Hz");
    }
}
