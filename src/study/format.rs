//! How numbers read in every human-facing output (CLI summary, Markdown,
//! HTML, figures): one place for the sign convention of changes.
//!
//! A change against the baseline is written as a signed percentage with
//! its ratio, `−50.2 % (×0.50)` for less vibration and `+192.8 % (×2.93)`
//! for more, so the sign never needs a header to be read. The CSV columns
//! `*_reduction_pct` keep the reduction (positive = less), as their names say.

/// A number with `digits` decimals; `–` when absent; `inf`/`NaN` spelt out.
pub fn num(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.digits$}"),
        Some(x) if x.is_nan() => "NaN".into(),
        Some(x) if x > 0.0 => "inf".into(),
        Some(_) => "-inf".into(),
        None => "–".into(),
    }
}

/// Shortest text that reads back as exactly `x` (Rust's round-trip
/// formatting; exponent notation for very small or large magnitudes).
pub fn round_trip(x: f64) -> String {
    let a = x.abs();
    if x != 0.0 && !(1e-4..1e15).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// A parameter value as an engineer writes it: the shortest text of at most
/// 12 significant digits that reads back within that precision (`0.0743`
/// for the code's `74.3/1000`, whose exact double prints as
/// 0.07429999999999999); `round_trip` gives the exact one.
pub fn shortest(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return round_trip(x);
    }
    let text = format!("{x:.11e}");
    let v: f64 = text.parse().unwrap_or(x);
    round_trip(v)
}

/// A value with at most `digits` decimals, trailing zeros dropped (`12.5`, `0.7`).
pub fn trimmed(v: f64, digits: usize) -> String {
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A signed percentage with a real minus sign, `−50.2 %`, `+3.1 %`.
pub fn signed_pct(change_pct: f64) -> String {
    if !change_pct.is_finite() {
        return num(Some(change_pct), 1);
    }
    let r = format!("{:.1}", change_pct.abs());
    if r.trim_start_matches(['0', '.']).is_empty() {
        "±0.0 %".into()
    } else if change_pct < 0.0 {
        format!("−{r} %")
    } else {
        format!("+{r} %")
    }
}

/// The change of a reduction `reduction_pct` (positive = less), as
/// `−50.2 % (×0.50)`.
pub fn change_of_reduction(reduction_pct: Option<f64>) -> String {
    match reduction_pct {
        Some(r) if r.is_finite() => format!("{} (×{:.2})", signed_pct(-r), 1.0 - r / 100.0),
        other => num(other, 1),
    }
}

/// An error bar in percentage points, `±1.2 pp`.
pub fn error_bar(pp: Option<f64>) -> String {
    match pp {
        Some(e) if e.is_finite() => format!("±{e:.1} pp"),
        _ => String::new(),
    }
}

/// A duration given in hours, as `28 min`, `2 h 05 min`, `more than 24 h`.
pub fn hours(h: f64) -> String {
    if !h.is_finite() || h > 24.0 {
        return "more than 24 h".into();
    }
    let min = (h * 60.0).round() as u64;
    if min < 60 {
        format!("{min} min")
    } else {
        format!("{} h {:02} min", min / 60, min % 60)
    }
}

/// A path quoted for a POSIX shell when it needs it.
pub fn shell_quote(s: &str) -> String {
    if !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "_./-=:,+@%".contains(c)) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// A swept value: plain from 1e-3 up to 1e5 ([`shortest`]), else in powers
/// of ten (`2e7`).
pub fn value(x: f64) -> String {
    if x != 0.0 && !(1e-3..1e5).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        shortest(x)
    }
}

/// The swept values of a sweep point (each field's path and value) by
/// their fields' last names, `isolator_hz = 40` (empty without sweep).
pub fn point<'a>(p: impl IntoIterator<Item = (&'a str, f64)>) -> String {
    p.into_iter()
        .map(|(path, x)| {
            let leaf = path.rsplit('.').next().unwrap_or(path);
            format!("{leaf} = {}", value(x))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {

    #[test]
    fn parameter_values_print_as_written() {
        assert_eq!(shortest(74.3 / 1000.0), "0.0743");
        for v in [0.0133 / 2.359, 1.0 / 3.0, 13_500.0 * std::f64::consts::PI / 30.0] {
            let back: f64 = shortest(v).parse().unwrap();
            assert!((back - v).abs() <= 1e-11 * v.abs(), "{v} → {}", shortest(v));
            // significant digits: the mantissa's, without leading zeros
            let text = shortest(v);
            let mantissa: String = text
                .split('e')
                .next()
                .unwrap()
                .chars()
                .filter(|c| c.is_ascii_digit())
                .collect();
            assert!(mantissa.trim_start_matches('0').len() <= 12, "{text}");
        }
        assert_eq!(shortest(2e8), "200000000");
        assert_eq!(shortest(1.5 * 10.5e-6), "1.575e-5");
        assert_eq!(shortest(0.0), "0");
        assert_eq!(shortest(-0.2), "-0.2");
    }

    use super::*;

    #[test]
    fn changes_read_the_same_way_everywhere() {
        assert_eq!(change_of_reduction(Some(50.2)), "−50.2 % (×0.50)");
        assert_eq!(change_of_reduction(Some(-192.8)), "+192.8 % (×2.93)");
        assert_eq!(change_of_reduction(None), "–");
        assert_eq!(signed_pct(0.01), "±0.0 %");
        assert_eq!(num(Some(f64::INFINITY), 2), "inf");
        assert_eq!(hours(28.0 / 60.0), "28 min");
        assert_eq!(hours(2.0), "2 h 00 min");
        assert_eq!(shell_quote("studies/a b.ron"), "'studies/a b.ron'");
        assert_eq!(shell_quote("studies/z.ron"), "studies/z.ron");
        assert_eq!(shell_quote("it's"), "'it'\\''s'");
    }
}
