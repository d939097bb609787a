//! Typed errors of the library. Every message names the field or file, the
//! offending value and what to do about it.

use thiserror::Error;

/// A parameter that does not exist or has an impossible value.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ParamError {
    #[error("unknown parameter path `{path}`{suggestion}; `mitigate presets --paths` lists them all")]
    UnknownPath { path: String, suggestion: String },
    #[error("parameter `{field}` = {value}: {fix}")]
    Invalid { field: String, value: f64, fix: String },
    #[error("parameter `{path}` is a choice, not a number: {fix}")]
    NotNumeric { path: String, fix: String },
    #[error("unknown preset `{name}`; known presets: {known}")]
    UnknownPreset { name: String, known: String },
    #[error("unknown hand model `{name}`; known hand models: {known}")]
    UnknownHand { name: String, known: String },
}

/// A simulation that could not finish.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    #[error("parameters rejected: {0}")]
    Params(#[from] ParamError),
    #[error("simulation diverged at t = {t_s:.6} s: {what} is {value} (lower integration.dt_s or check the gains)")]
    Diverged { t_s: f64, what: &'static str, value: f64 },
}

/// A signal that cannot be analysed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MetricsError {
    #[error("{field} = {value}: {fix}")]
    Invalid { field: String, value: f64, fix: String },
    #[error("the record has {have} samples but the window needs {need}; shorten --window or give a longer record")]
    TooShort { have: usize, need: usize },
}

/// The closest candidate to `word` by edit distance (the `strsim` crate's
/// Levenshtein), if reasonably close: at most a third of the longer name's
/// characters, at least two, differ.
pub fn closest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    candidates
        .into_iter()
        .map(|c| (strsim::levenshtein(word, c), c))
        .filter(|(d, c)| *d <= (c.chars().count().max(word.chars().count()) / 3).max(2))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn suggests_close_names() {
        assert_eq!(
            closest("grip.zhz", ["grip.z_hz", "grip.x_hz", "tip.hz"]),
            Some("grip.z_hz")
        );
        assert_eq!(closest("completely-else", ["grip.z_hz"]), None);
    }
}
