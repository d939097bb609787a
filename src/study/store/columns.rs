//! The columns of the study's tables, defined once: `runs.csv` /
//! `runs.parquet` (one row per run) and `ranking.csv` (one row per
//! variant). The tables module writes them, the report and the CLI read
//! them; both use these names. Units: SI (m/s², Hz, N m s), `_g` in g,
//! `_pct` in percent, ratios dimensionless.

/// A column: its name, unit and meaning.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ColumnDoc {
    pub name: &'static str,
    pub unit: &'static str,
    pub meaning: &'static str,
}

/// Columns of `runs.csv` that other tables read.
pub mod runs {
    pub const RUN: &str = "run";
    pub const VARIANT: &str = "variant";
    pub const CONCEPT: &str = "concept";
    pub const HAND: &str = "hand";
    /// The model form (a study with `forms` only).
    pub const FORM: &str = "form";
    pub const STATUS: &str = "status";
    pub const REASON: &str = "reason";
    /// Wh-weighted RMS per axis, m/s² (`wh_rms_x`, …).
    pub const WH_RMS: [&str; 3] = ["wh_rms_x", "wh_rms_y", "wh_rms_z"];
    pub const A_HV: &str = "a_hv";
    /// Estimated discretization error of the Wh RMS per axis and of a_hv, %
    /// of the value (empty without `error_estimate`), and how it was estimated.
    pub const WH_RMS_ERR_PCT: [&str; 3] = ["wh_rms_x_err_pct", "wh_rms_y_err_pct", "wh_rms_z_err_pct"];
    pub const A_HV_ERR_PCT: &str = "a_hv_err_pct";
    pub const ERR_METHOD: &str = "err_method";
    /// Statistical error of the window per axis and of a_hv, % of the value,
    /// one standard error (batch means over blocks of whole blows; empty for
    /// a window of fewer than 8 blocks of 1/16 s).
    pub const WH_RMS_STAT_PCT: [&str; 3] = ["wh_rms_x_stat_pct", "wh_rms_y_stat_pct", "wh_rms_z_stat_pct"];
    pub const A_HV_STAT_PCT: &str = "a_hv_stat_pct";
    /// The uncertainty the error bars and the ties use, % of the value: with
    /// `replicas`, the 95 % half-width over the replicas (the step bias
    /// counted where checked); with `error_estimate`, √(err² + (2·stat)²),
    /// both read at about 95 %; else empty.
    pub const WH_RMS_UNC_PCT: [&str; 3] = ["wh_rms_x_unc_pct", "wh_rms_y_unc_pct", "wh_rms_z_unc_pct"];
    pub const A_HV_UNC_PCT: &str = "a_hv_unc_pct";
    /// Replicas of the run's configuration (empty without `replicas`).
    pub const REPLICAS: &str = "replicas";
    /// Standard deviation of a_hv over the replicas, % of their mean.
    pub const A_HV_REPLICA_SD_PCT: &str = "a_hv_replica_sd_pct";
    /// a_hv's step bias where checked: replica mean at dt − at dt/2, % of
    /// the mean, and whether it exceeds its own 95 % uncertainty.
    pub const A_HV_STEP_BIAS_PCT: &str = "a_hv_step_bias_pct";
    pub const A_HV_STEP_BIAS_FOUND: &str = "a_hv_step_bias_found";
    /// Estimated discretization error of the per-blow quantities and the
    /// time to target, % of the value (empty without `error_estimate`).
    pub const ENERGY_PER_BLOW_ERR_PCT: &str = "energy_per_blow_err_pct";
    pub const PEAK_TORQUE_ERR_PCT: &str = "peak_torque_err_pct";
    pub const IMPULSE_PER_BLOW_ERR_PCT: &str = "impulse_per_blow_err_pct";
    pub const TIME_TO_TARGET_ERR_PCT: &str = "time_to_target_err_pct";
    /// The tightening ratio's error bar with the same hand, -: with
    /// `replicas`, the 95 % half-width of the ratio taken replica by
    /// replica; with `error_estimate`, its metric's error and the
    /// reference's, summed; else empty.
    pub const TIGHTENING_RATIO_ERR: &str = "tightening_ratio_err";
    pub const A8: &str = "a8";
    pub const POINTS: &str = "points";
    pub const BLOW_RATE_HZ: &str = "blow_rate_hz";
    /// The old proxy: mean angular impulse on the anvil per second, N m.
    pub const MEAN_REACTION_TORQUE_NM: &str = "mean_reaction_torque_nm";
    /// Per blow in the window, mean and smallest: energy (J), peak torque
    /// (N m), angular impulse (N m s).
    pub const ENERGY_PER_BLOW_J: &str = "energy_per_blow_j";
    pub const ENERGY_PER_BLOW_MIN_J: &str = "energy_per_blow_min_j";
    pub const PEAK_TORQUE_NM: &str = "peak_torque_nm";
    pub const PEAK_TORQUE_MIN_NM: &str = "peak_torque_min_nm";
    pub const IMPULSE_PER_BLOW_NMS: &str = "impulse_per_blow_nms";
    pub const IMPULSE_PER_BLOW_MIN_NMS: &str = "impulse_per_blow_min_nms";
    /// What a blow is: separate hammer/anvil contacts per blow (mean) and the
    /// energy at the onsets of the later contacts, J per blow.
    pub const CONTACTS_PER_BLOW: &str = "contacts_per_blow";
    pub const LATER_CONTACT_ENERGY_J: &str = "later_contact_energy_j";
    /// Joint load: torque at the end (N m), blows and time to target (s); empty without joint or target.
    pub const JOINT_TORQUE_NM: &str = "joint_torque_nm";
    pub const BLOWS_TO_TARGET: &str = "blows_to_target";
    pub const TIME_TO_TARGET_S: &str = "time_to_target_s";
    /// The variant the run is measured against, and its tightening ratio
    /// with the same hand (the study's metric against the reference's).
    pub const REFERENCE: &str = "reference";
    pub const TIGHTENING_RATIO: &str = "tightening_ratio";

    /// The uncertainty column of a metric column (`a_hv`, `wh_rms_x`, …).
    pub fn unc_column(metric: &str) -> Option<&'static str> {
        if metric == A_HV {
            return Some(A_HV_UNC_PCT);
        }
        WH_RMS.iter().position(|c| *c == metric).map(|k| WH_RMS_UNC_PCT[k])
    }

    /// The column of a tightening metric.
    pub fn metric_column(m: crate::simulation::TighteningMetric) -> &'static str {
        use crate::simulation::TighteningMetric as T;
        match m {
            T::EnergyPerBlow => ENERGY_PER_BLOW_J,
            T::PeakTorque => PEAK_TORQUE_NM,
            T::TimeToTarget => TIME_TO_TARGET_S,
        }
    }
    /// Form of the striking mechanism (`Published`, `Consistent`).
    pub const MECHANISM: &str = "mechanism";
    /// Mean net axial force of the mechanism on the housing over the window, N.
    pub const HOUSING_AXIAL_FORCE_MEAN_N: &str = "housing_axial_force_mean_n";
    /// Carrier isolator travel (largest |deflection|), mm; empty without isolator.
    pub const ISOLATOR_TRAVEL_MM: &str = "isolator_travel_mm";
    /// Isolated handle travel (largest mount deflection), mm; empty without handle.
    pub const HANDLE_TRAVEL_MM: &str = "handle_travel_mm";
    /// Axial absorber travel (largest |displacement| relative to the housing), mm; empty without one.
    pub const AXIAL_ABSORBER_TRAVEL_MM: &str = "axial_absorber_travel_mm";
    /// Floating anvil: the span of its axial travel in the housing over the
    /// window (largest less smallest position, the faces' penetration
    /// included), mm; empty in the other forms.
    pub const ANVIL_TRAVEL_MM: &str = "anvil_travel_mm";
    /// The axial stroke the tool has (`mitigation.axial_stroke_m`), mm.
    pub const AXIAL_STROKE_MM: &str = "axial_stroke_mm";
    /// Whether an axial element (carrier mount, axial absorber, the anvil on
    /// its faces) travels further than the axial stroke.
    pub const STROKE_FLAG: &str = "stroke_flag";
    pub const HASH: &str = "hash";
}

/// Columns of `ranking.csv`, in file order (the rank metric's column,
/// `<metric>_mean_rank`, follows `n_failed`).
pub mod ranking {
    use crate::study::store::columns::ColumnDoc;

    pub const RANK: &str = "rank";
    pub const VARIANT: &str = "variant";
    pub const CONCEPT: &str = "concept";
    pub const REFERENCE: &str = "reference";
    pub const N_HANDS: &str = "n_hands";
    pub const N_FAILED: &str = "n_failed";
    pub const A_HV_MEAN: &str = "a_hv_mean";
    pub const A_HV_RATIO: &str = "a_hv_ratio";
    pub const A_HV_REDUCTION_PCT: &str = "a_hv_reduction_pct";
    pub const A_HV_REDUCTION_MIN_PCT: &str = "a_hv_reduction_min_pct";
    pub const A_HV_REDUCTION_MAX_PCT: &str = "a_hv_reduction_max_pct";
    pub const REDUCTION_PCT: [&str; 3] = ["reduction_x_pct", "reduction_y_pct", "reduction_z_pct"];
    pub const WH_RMS_MEAN: [&str; 3] = ["wh_rms_x_mean", "wh_rms_y_mean", "wh_rms_z_mean"];
    pub const A8_MEAN: &str = "a8_mean";
    pub const POINTS_MEAN: &str = "points_mean";
    pub const BLOW_RATE_HZ_MEAN: &str = "blow_rate_hz_mean";
    pub const MEAN_REACTION_TORQUE_NM_MEAN: &str = "mean_reaction_torque_nm_mean";
    pub const ENERGY_PER_BLOW_J_MEAN: &str = "energy_per_blow_j_mean";
    pub const PEAK_TORQUE_NM_MEAN: &str = "peak_torque_nm_mean";
    pub const TIME_TO_TARGET_S_MEAN: &str = "time_to_target_s_mean";
    pub const TIGHTENING_METRIC: &str = "tightening_metric";
    pub const TIGHTENING_RATIO: &str = "tightening_ratio";
    pub const TIGHTENING_RATIO_MIN: &str = "tightening_ratio_min";
    pub const BLOW_RATE_RATIO: &str = "blow_rate_ratio";
    pub const TIGHTENING_FLAG: &str = "tightening_flag";
    pub const TIGHTENING_CRITERION: &str = "tightening_criterion";
    pub const PARETO: &str = "pareto";
    pub const A_HV_REDUCTION_ERR_PCT: &str = "a_hv_reduction_err_pct";
    pub const REDUCTION_ERR_PCT: [&str; 3] = ["reduction_x_err_pct", "reduction_y_err_pct", "reduction_z_err_pct"];
    pub const RANK_METRIC_ERR_PCT: &str = "rank_metric_err_pct";
    /// What the a_hv change says (with `replicas`): `removes`, `adds`,
    /// `no-effect` or `unresolved`.
    pub const VERDICT: &str = "verdict";
    /// The replicas an unresolved change needs, about.
    pub const REPLICAS_NEEDED: &str = "replicas_needed";
    pub const WITHIN_ERROR: &str = "within_error";
    pub const WITHIN_ERROR_OF: &str = "within_error_of";

    /// Name of the rank metric's column for a metric column of `runs.csv`.
    pub fn rank_metric(metric: &str) -> String {
        format!("{metric}_mean_rank")
    }

    const fn doc(name: &'static str, unit: &'static str, meaning: &'static str) -> ColumnDoc {
        ColumnDoc { name, unit, meaning }
    }

    /// Every column but the rank metric's, in file order, documented.
    pub const ALL: [ColumnDoc; 40] = [
        doc(
            RANK,
            "",
            "1 = lowest rank metric; empty when no run of the variant finished",
        ),
        doc(VARIANT, "", "variant name (sweep points carry their values)"),
        doc(CONCEPT, "", "variant name in the study file"),
        doc(REFERENCE, "", "the variant the changes are measured against"),
        doc(N_HANDS, "", "hands with a finished run"),
        doc(N_FAILED, "", "runs that failed"),
        doc(A_HV_MEAN, "m/s²", "vibration total value, mean over hands"),
        doc(
            A_HV_RATIO,
            "",
            "a_hv against the reference with the same hand, mean over hands",
        ),
        doc(
            A_HV_REDUCTION_PCT,
            "%",
            "a_hv reduction against the reference (positive = less), mean",
        ),
        doc(A_HV_REDUCTION_MIN_PCT, "%", "smallest a_hv reduction over hands"),
        doc(A_HV_REDUCTION_MAX_PCT, "%", "largest a_hv reduction over hands"),
        doc(REDUCTION_PCT[0], "%", "Wh RMS reduction, x axis, mean over hands"),
        doc(REDUCTION_PCT[1], "%", "Wh RMS reduction, y axis, mean over hands"),
        doc(REDUCTION_PCT[2], "%", "Wh RMS reduction, z axis, mean over hands"),
        doc(WH_RMS_MEAN[0], "m/s²", "Wh RMS, x axis, mean over hands"),
        doc(WH_RMS_MEAN[1], "m/s²", "Wh RMS, y axis, mean over hands"),
        doc(WH_RMS_MEAN[2], "m/s²", "Wh RMS, z axis, mean over hands"),
        doc(A8_MEAN, "m/s²", "daily exposure A(8), mean over hands"),
        doc(POINTS_MEAN, "", "HSE exposure points, mean over hands"),
        doc(BLOW_RATE_HZ_MEAN, "Hz", "strikes per second, mean over hands"),
        doc(
            MEAN_REACTION_TORQUE_NM_MEAN,
            "N m",
            "mean angular impulse on the anvil per second (the old proxy: what the motor draws)",
        ),
        doc(
            ENERGY_PER_BLOW_J_MEAN,
            "J",
            "hammer kinetic energy relative to the anvil at impact onset, mean over blows and hands",
        ),
        doc(PEAK_TORQUE_NM_MEAN, "N m", "peak impact torque per blow, mean over blows and hands"),
        doc(
            TIME_TO_TARGET_S_MEAN,
            "s",
            "time until the joint holds its target torque, mean over the hands that reached it",
        ),
        doc(TIGHTENING_METRIC, "", "the study's tightening guard"),
        doc(
            TIGHTENING_RATIO,
            "",
            "tightening metric against the reference's with the same hand (1 = as good; times inverted; 0 = target not reached), mean over hands",
        ),
        doc(TIGHTENING_RATIO_MIN, "", "smallest tightening ratio over the hands"),
        doc(
            BLOW_RATE_RATIO,
            "",
            "blow rate against the reference's, mean over hands",
        ),
        doc(
            TIGHTENING_FLAG,
            "",
            "true when, for some hand, a tightening criterion fell below tolerance",
        ),
        doc(TIGHTENING_CRITERION, "", "which criterion fired"),
        doc(
            A_HV_REDUCTION_ERR_PCT,
            "%",
            "error bar of the a_hv reduction (percentage points): with replicas, the 95 % half-width of the mean over operators of each operator's paired change (taken replica by replica; a step bias counted where checked and found); with error_estimate, (a/a_ref)·(unc_a + unc_ref) with unc = √(err² + (2·stat)²), mean over hands; else empty",
        ),
        doc(REDUCTION_ERR_PCT[0], "%", "error bar of the x reduction, percentage points"),
        doc(REDUCTION_ERR_PCT[1], "%", "error bar of the y reduction, percentage points"),
        doc(REDUCTION_ERR_PCT[2], "%", "error bar of the z reduction, percentage points"),
        doc(
            RANK_METRIC_ERR_PCT,
            "%",
            "uncertainty of the rank metric, % of it: with replicas, the 95 % half-width of its mean over operators; with error_estimate, discretization and twice the window's statistical error in quadrature, mean over hands",
        ),
        doc(
            VERDICT,
            "",
            "with replicas, what the a_hv change says: removes or adds (the 95 % interval excludes zero), no-effect (the whole interval inside ±5 %), unresolved",
        ),
        doc(
            REPLICAS_NEEDED,
            "",
            "for an unresolved change, about how many replicas per configuration would decide it (from the observed scatter)",
        ),
        doc(
            PARETO,
            "",
            "true when no other variant reduces a_hv more without tightening worse, or tightens better without less reduction",
        ),
        doc(
            WITHIN_ERROR,
            "",
            "true when the difference from the reference, or from the next better variant, lies inside the combined error: not distinguishable at this step",
        ),
        doc(WITHIN_ERROR_OF, "", "the variant it cannot be told from"),
    ];
}
