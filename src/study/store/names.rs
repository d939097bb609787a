//! The names of the files a report writes itself, in one place: the writer,
//! the output target and the study checks (a calibration's hands file must
//! not collide with one of them) use these.

/// Every run's numbers but the spectra.
pub const RESULTS: &str = "results.json";
/// Every run's amplitude spectra, long form.
pub const SPECTRA: &str = "spectra.parquet";
/// One row per run.
pub const RUNS_CSV: &str = "runs.csv";
pub const RUNS_PARQUET: &str = "runs.parquet";
/// The ranked variants.
pub const RANKING: &str = "ranking.csv";
/// Model against measurements (validation studies).
pub const VALIDATION: &str = "validation.csv";
/// The calibration table (calibration studies).
pub const CALIBRATION: &str = "calibration.csv";
/// The declared emission a_hd ± K (studies with a type test).
pub const DECLARATION: &str = "declaration.csv";
/// Where the vibration comes from (studies with `paths: true`): per run,
/// path and axis, and the paths' one-third-octave bands.
pub const PATHS_CSV: &str = "paths.csv";
pub const PATH_BANDS_CSV: &str = "path_bands.csv";
/// Why a concept works (the same runs): per run, band and axis the sensor
/// and each path by order of the blow rate; per run, mount and band its
/// forces and transmissibility.
pub const ORDERS_CSV: &str = "orders.csv";
pub const MOUNTS_CSV: &str = "mounts.csv";
/// Every evaluated design of an optimisation.
pub const OPTIMIZATION: &str = "optimization.csv";
/// An optimisation's design map: the surrogates' predictions on a grid of its first two variables.
pub const DESIGN_MAP: &str = "design_map.csv";
/// Sensitivity indices and the design's samples (sensitivity studies).
pub const SENSITIVITY: &str = "sensitivity.csv";
pub const SAMPLES: &str = "samples.csv";
/// The report document.
pub const REPORT_MD: &str = "report.md";
pub const REPORT_HTML: &str = "report.html";
/// What the report holds and how it was made.
pub const MANIFEST: &str = "manifest.json";
/// Default name of a calibration's hand-model file (the study may choose another).
pub const CALIBRATED_HANDS: &str = "calibrated-hands.ron";

/// The fixed data and document files of a report.
pub const FILES: [&str; 19] = [
    RESULTS,
    OPTIMIZATION,
    DESIGN_MAP,
    SPECTRA,
    RUNS_CSV,
    RUNS_PARQUET,
    RANKING,
    VALIDATION,
    CALIBRATION,
    DECLARATION,
    SENSITIVITY,
    SAMPLES,
    PATHS_CSV,
    PATH_BANDS_CSV,
    ORDERS_CSV,
    MOUNTS_CSV,
    REPORT_MD,
    REPORT_HTML,
    MANIFEST,
];

/// The figure of every variant's change in every form (a study with `forms`).
pub const FORMS_FIGURE: &str = "forms";
/// The figure of E ± 2·u_val per form, operator and axis.
pub const VALIDATION_FIGURE: &str = "validation_errors";

/// An optimisation's best objective against the runs spent.
pub const CONVERGENCE_FIGURE: &str = "convergence";
/// An optimisation's objective against one constraint (`objective_vs.<margin column>`).
pub const TRADE_FIGURE: &str = "objective_vs";
/// An optimisation's design map: the objective (`design_map`) and each
/// constraint (`design_map.<constraint column>`) over two variables.
pub const MAP_FIGURE: &str = "design_map";

/// The Wh-weighted spectra, one per axis (x, y, z).
pub const SPECTRA_FIGURES: [&str; 3] = ["spectra_x", "spectra_y", "spectra_z"];
/// Every variant's a_hv and per-axis change.
pub const REDUCTIONS_FIGURE: &str = "reductions";
/// The one-third-octave Wh bands.
pub const BANDS_FIGURE: &str = "bands";
/// Vibration against tightening, the Pareto front marked.
pub const PARETO_FIGURE: &str = "pareto";
/// A design's sensitivity indices.
pub const SENSITIVITY_FIGURE: &str = "sensitivity";
/// The transfer paths' contributions by order of the blow rate, baseline
/// against one concept (`orders.<n>`, n counting the report's concepts
/// from 1, at most [`MAX_ORDERS_FIGURES`]).
pub const ORDERS_FIGURE: &str = "orders";
/// Most figures of the paths by order in a report (the writer draws no more;
/// `study::report::mechanism` chooses which, per form): a report embeds
/// every figure.
pub const MAX_ORDERS_FIGURES: usize = 48;

/// The stem of the `n`-th figure of the paths by order (n from 1).
pub fn orders_figure(n: usize) -> String {
    format!("{ORDERS_FIGURE}.{n}")
}

/// The stems of the figures; each is written as `<stem>.png` and `<stem>.svg`.
pub const FIGURE_STEMS: [&str; 13] = [
    CONVERGENCE_FIGURE,
    TRADE_FIGURE,
    MAP_FIGURE,
    FORMS_FIGURE,
    VALIDATION_FIGURE,
    SPECTRA_FIGURES[0],
    SPECTRA_FIGURES[1],
    SPECTRA_FIGURES[2],
    REDUCTIONS_FIGURE,
    BANDS_FIGURE,
    PARETO_FIGURE,
    SENSITIVITY_FIGURE,
    ORDERS_FIGURE,
];

/// The extensions of a figure's files.
pub const FIGURE_EXTENSIONS: [&str; 2] = ["png", "svg"];

/// The stem of a figure drawn for one model form: `<stem>.<form>` (a form
/// name has no dot, so the two parts stay apart).
pub fn form_figure(stem: &str, form: &str) -> String {
    format!("{stem}.{form}")
}

/// The figures drawn once per form (a study with forms) or per constraint
/// (an optimisation's `objective_vs`): the stems that take a suffix.
const SUFFIXED_STEMS: [&str; 8] = [
    MAP_FIGURE,
    SPECTRA_FIGURES[0],
    SPECTRA_FIGURES[1],
    SPECTRA_FIGURES[2],
    REDUCTIONS_FIGURE,
    BANDS_FIGURE,
    PARETO_FIGURE,
    TRADE_FIGURE,
];

/// Longest suffix of a figure's stem, bytes (a form's name: 40 at most).
const MAX_SUFFIX: usize = 40;

/// Whether `s` is a figure stem, alone or with its form's (or constraint's)
/// suffix (`<stem>.<suffix>`, of letters, digits, `-` and `_`).
fn is_figure_stem(s: &str) -> bool {
    match s.split_once('.') {
        None => FIGURE_STEMS.contains(&s) && s != TRADE_FIGURE && s != ORDERS_FIGURE,
        // the figures of the paths by order are numbered: `orders.<n>`
        Some((ORDERS_FIGURE, n)) => n
            .parse::<usize>()
            .is_ok_and(|k| (1..=MAX_ORDERS_FIGURES).contains(&k) && orders_figure(k) == s),
        Some((stem, suffix)) => {
            SUFFIXED_STEMS.contains(&stem)
                && !suffix.is_empty()
                && suffix.len() <= MAX_SUFFIX
                && suffix
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        }
    }
}

/// Whether `name` is one of the files a report writes itself (a fixed file
/// or a figure); the calibration's hands file, which the study names, is not.
pub fn is_report_file(name: &str) -> bool {
    FILES.contains(&name)
        || name
            .rsplit_once('.')
            .is_some_and(|(stem, ext)| is_figure_stem(stem) && FIGURE_EXTENSIONS.contains(&ext))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn knows_the_fixed_files_and_the_figures() {
        for f in FILES {
            assert!(is_report_file(f), "{f}");
        }
        assert!(is_report_file("spectra_y.svg") && is_report_file("pareto.png"));
        assert!(!is_report_file("pareto.pdf") && !is_report_file("spectra_w.png"));
        assert!(!is_report_file(CALIBRATED_HANDS) && !is_report_file("hands.ron"));
        // a form's figures, and nothing that only looks like one
        assert!(is_report_file(&format!(
            "{}.png",
            form_figure("bands", "floating-anvil")
        )));
        assert!(is_report_file("spectra_z.published.svg"));
        assert!(!is_report_file("spectra_z..svg") && !is_report_file("spectra_z.a b.svg"));
        assert!(!is_report_file("notes.published.svg") && !is_report_file("bands.x.y.png"));
        // only the figures drawn per form or constraint take a suffix, of a form name's length
        assert!(!is_report_file("convergence.x.png") && !is_report_file("forms.x.svg"));
        assert!(!is_report_file("objective_vs.png") && is_report_file("objective_vs.margin_blow_rate_hz.svg"));
        assert!(!is_report_file(&format!("bands.{}.png", "a".repeat(41))));
        // the paths-by-order figures are numbered, and only numbered
        assert!(is_report_file("orders.1.png") && is_report_file("orders.12.svg"));
        assert!(!is_report_file("orders.png") && !is_report_file("orders.x.svg") && !is_report_file("orders..png"));
        // exactly the names the writer writes: from 1, no sign, no leading zero, at most the cap
        assert!(
            !is_report_file("orders.0.png") && !is_report_file("orders.01.png") && !is_report_file("orders.+1.png")
        );
        assert!(is_report_file(&format!("{}.png", orders_figure(MAX_ORDERS_FIGURES))));
        assert!(!is_report_file(&format!(
            "{}.png",
            orders_figure(MAX_ORDERS_FIGURES + 1)
        )));
        assert!(is_report_file(ORDERS_CSV));
    }
}
