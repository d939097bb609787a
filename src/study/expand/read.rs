//! The study file: read (a regular file of at most [`MAX_STUDY_BYTES`],
//! UTF-8), parsed with positions, and the errors located in it
//! ([`StudyFile::error_at`]); a hands file's operators parsed
//! ([`parse_hands_file`]).

use crate::presets::{self, Hand, HandModel};
use crate::study::digest::sha256_hex;
use crate::study::expand::spec::Study;
#[cfg(test)]
use crate::study::expand::spec::RETIRED;
use crate::study::StudyError;
use std::path::{Path, PathBuf};

/// Largest study file accepted, bytes.
pub const MAX_STUDY_BYTES: u64 = 1 << 20;

/// A study file as read.
#[derive(Debug, Clone)]
pub struct StudyFile {
    pub path: PathBuf,
    pub source: String,
    /// SHA-256 of the file's bytes, hex.
    pub hash: String,
    pub study: Study,
}

/// Reads and parses a study file.
pub fn read_study(path: &Path) -> Result<StudyFile, StudyError> {
    let source = read_text_file(path, "study file").map_err(|message| StudyError::Io {
        path: path.display().to_string(),
        message,
    })?;
    parse_study(path, source)
}

/// The text of a regular file of at most [`MAX_STUDY_BYTES`] (a study, a
/// hands file): a device, a pipe or a directory is refused before it is
/// opened, and no more than the limit is read.
pub fn read_text_file(path: &Path, what: &str) -> Result<String, String> {
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err(format!(
            "the {what} is not a regular file (a directory, device or pipe); give the path of a file"
        ));
    }
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(
        &mut std::io::Read::take(
            std::fs::File::open(path).map_err(|e| e.to_string())?,
            MAX_STUDY_BYTES + 1,
        ),
        &mut bytes,
    )
    .map_err(|e| e.to_string())?;
    if bytes.len() as u64 > MAX_STUDY_BYTES {
        return Err(format!(
            "the {what} has more than the {MAX_STUDY_BYTES} bytes it may have; keep long notes in a separate document"
        ));
    }
    String::from_utf8(bytes).map_err(|_| format!("the {what} is not UTF-8 text"))
}

/// Parses a study from its text (`path` is used in messages and for relative files).
pub fn parse_study(path: &Path, source: String) -> Result<StudyFile, StudyError> {
    let study: Study = ron::Options::default().from_str(&source).map_err(|e| StudyError::At {
        file: path.display().to_string(),
        line: e.span.start.line,
        col: e.span.start.col,
        message: match e.code {
            ron::Error::ExceededRecursionLimit => {
                "the study nests too deeply (more than 128 levels, e.g. grids within grids); flatten it".into()
            }
            ron::Error::NoSuchStructField {
                expected,
                ref found,
                ref outer,
            } => unknown_name("field", found, expected, outer.as_deref()),
            ron::Error::NoSuchEnumVariant {
                expected,
                ref found,
                ref outer,
            } => unknown_name("variant", found, expected, outer.as_deref()),
            code => code.to_string(),
        },
    })?;
    let hash = sha256_hex(source.as_bytes());
    Ok(StudyFile {
        path: path.to_path_buf(),
        source,
        hash,
        study,
    })
}

/// A misspelt field or variant: the nearest name that can be used (the
/// retired transformations are never offered), else the list of them.
fn unknown_name(what: &str, found: &str, expected: &[&str], outer: Option<&str>) -> String {
    let usable: Vec<&str> = expected
        .iter()
        .copied()
        .filter(|n| !crate::study::expand::spec::RETIRED.contains(n))
        .collect();
    let within = outer.map(|o| format!(" in `{o}`")).unwrap_or_default();
    match crate::error::closest(found, usable.iter().copied()) {
        Some(near) => format!("unknown {what} `{found}`{within}: did you mean `{near}`?"),
        None if usable.is_empty() => format!("unknown {what} `{found}`{within}: none is expected here"),
        None => format!(
            "unknown {what} `{found}`{within}; the {what}s that can be used here: {}",
            usable.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
        ),
    }
}

impl StudyFile {
    /// An error located at the `nth` occurrence of `needle` in the file.
    pub fn error_at(&self, needle: &str, nth: usize, message: String) -> StudyError {
        let (line, col) = locate(&self.source, needle, nth).unwrap_or((1, 1));
        StudyError::At {
            file: self.path.display().to_string(),
            line,
            col,
            message,
        }
    }

    pub(super) fn dir(&self) -> PathBuf {
        self.path.parent().map(Path::to_path_buf).unwrap_or_default()
    }
}

/// Line and column (1-based) of the `nth` (0-based) occurrence of `needle`.
pub(super) fn locate(source: &str, needle: &str, nth: usize) -> Option<(usize, usize)> {
    let quoted = format!("\"{needle}\"");
    let pos = source
        .match_indices(&quoted)
        .nth(nth)
        .map(|(p, _)| p)
        .or_else(|| source.match_indices(needle).nth(nth).map(|(p, _)| p))?;
    let before = &source[..pos];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map(|l| l.chars().count()).unwrap_or(0) + 1;
    Some((line, col))
}

/// The operators of a hands file: a list of people (`Person(name: …,
/// grip_force_n: …, …)`) or of spring hands (`(name: …, x_hz: …, …)`); the
/// error of the reading that matches what the file holds.
pub fn parse_hands_file(text: &str) -> Result<Vec<Hand>, ron::error::SpannedError> {
    match ron::from_str::<Vec<presets::Person>>(text) {
        Ok(people) => Ok(people.into_iter().map(Hand::Person).collect()),
        Err(person_error) => match ron::from_str::<Vec<HandModel>>(text) {
            Ok(hands) => Ok(hands.into_iter().map(Hand::Springs).collect()),
            Err(_) if (text.contains("grip_force_n") || text.contains("Person")) && text.contains("_hz") => {
                Err(ron::error::SpannedError {
                    code: ron::Error::Message(
                        "a hands file holds spring hands (`HandModel`) or people (`Person`), not both: split it into two files"
                            .into(),
                    ),
                    span: person_error.span,
                })
            }
            Err(_) if text.contains("grip_force_n") || text.contains("Person") => Err(person_error),
            Err(spring_error) => Err(spring_error),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(src: &str) -> String {
        parse_study(Path::new("s.ron"), src.to_string())
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn a_misspelt_name_gets_the_nearest_usable_one() {
        let m = message(r#"Study(title: "t", baseline: Baseline(preset: "fixed-anvil"), duraton_s: 1.0)"#);
        assert!(
            m.contains("unknown field `duraton_s`") && m.contains("did you mean `duration_s`?"),
            "{m}"
        );
        assert!(!m.contains("window_s"), "only the nearest is named: {m}");
        let m = message(
            r#"Study(title: "t", baseline: Baseline(preset: "fixed-anvil"), variants: [Variant(name: "a", transforms: [AxialIsolatr(hz: 40, zeta: 0.2)])])"#,
        );
        assert!(m.contains("did you mean `AxialIsolator`?"), "{m}");
        // nothing near: the usable names, never a retired one
        let m = message(
            r#"Study(title: "t", baseline: Baseline(preset: "fixed-anvil"), variants: [Variant(name: "a", transforms: [Zzzzzzzz(x: 1)])])"#,
        );
        assert!(m.contains("`AxialIsolator`") && m.contains("`Set`"), "{m}");
        for retired in RETIRED {
            assert!(!m.contains(retired), "{m}");
        }
        let m = message(
            r#"Study(title: "t", baseline: Baseline(preset: "fixed-anvil"), variants: [Variant(name: "a", transforms: [RotationalDampin(x: 1)])])"#,
        );
        assert!(!m.contains("RotationalDamping"), "{m}");
    }
}
