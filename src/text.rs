//! What a name or a text the user gives may hold: a name (of a variant, a
//! person, a hand, a measurement) is one line of at most [`MAX_NAME_CHARS`]
//! characters without control characters or backticks; a title one line of at most
//! [`MAX_TITLE_CHARS`]; a description or a purpose at most
//! [`MAX_TEXT_CHARS`], line breaks allowed (the reports show them as
//! spaces), no other control character. Every label a report or a figure
//! draws comes from these, so they bound what drawing a label costs, and no
//! control character reaches a Markdown, SVG, CSV or HTML file.
//!
//! Pure: no I/O.

/// Longest name, characters.
pub const MAX_NAME_CHARS: usize = 100;
/// Longest title, characters.
pub const MAX_TITLE_CHARS: usize = 200;
/// Longest description or purpose, characters.
pub const MAX_TEXT_CHARS: usize = 4000;

/// Why `s` cannot be a name, if it cannot.
pub fn name_problem(s: &str) -> Option<String> {
    line_problem(s, MAX_NAME_CHARS, "name")
}

/// Why `s` cannot be a title, if it cannot (empty is allowed).
pub fn title_problem(s: &str) -> Option<String> {
    if s.is_empty() {
        return None;
    }
    line_problem(s, MAX_TITLE_CHARS, "title")
}

fn line_problem(s: &str, max: usize, what: &str) -> Option<String> {
    let n = s.chars().count();
    if s.trim().is_empty() {
        Some(format!("is empty; give the {what} as text"))
    } else if n > max {
        Some(format!("has {n} characters; a {what} has at most {max}"))
    } else if let Some(c) = s.chars().find(|c| c.is_control()) {
        Some(format!(
            "holds the control character U+{:04X} (a line break, tab …); a {what} is one line of text",
            c as u32
        ))
    } else if s.contains('`') {
        Some(format!(
            "holds a backtick (`), which the reports use to set code apart; leave it out of the {what}"
        ))
    } else {
        None
    }
}

/// Why `s` cannot be a description or a purpose, if it cannot.
pub fn text_problem(s: &str) -> Option<String> {
    let n = s.chars().count();
    if n > MAX_TEXT_CHARS {
        return Some(format!(
            "has {n} characters; a description has at most {MAX_TEXT_CHARS} (keep long notes in a separate document)"
        ));
    }
    s.chars().find(|c| c.is_control() && *c != '\n').map(|c| {
        format!(
            "holds the control character U+{:04X}; a description may break lines, nothing else",
            c as u32
        )
    })
}

/// Serde readers (`deserialize_with`) of the study's names and texts, each
/// naming its field in the error: `` `Person.name` = "": is empty; … ``.
macro_rules! readers {
    ($($(#[$doc:meta])* $f:ident: $field:literal, $problem:ident;)*) => {$(
        $(#[$doc])*
        pub fn $f<'de, D: serde::Deserializer<'de>>(d: D) -> Result<String, D::Error> {
            checked(d, $problem, $field)
        }
    )*};
}

readers! {
    /// A person's name.
    person_name: "Person.name", name_problem;
    /// A spring hand's name.
    hand_name: "HandModel.name", name_problem;
    /// A measured operator's name.
    measurement_name: "Measurement.name", name_problem;
    /// The prefix of drawn people's names.
    people_prefix: "People.prefix", name_problem;
    /// The study's title.
    study_title: "Study.title", title_problem;
    /// The study's purpose.
    study_purpose: "Study.purpose", text_problem;
    /// A variant's description.
    variant_description: "Variant.description", text_problem;
    /// A form's description.
    form_description: "Form.description", text_problem;
}

fn checked<'de, D: serde::Deserializer<'de>>(
    d: D,
    problem: fn(&str) -> Option<String>,
    field: &str,
) -> Result<String, D::Error> {
    let s = <String as serde::Deserialize>::deserialize(d)?;
    match problem(&s) {
        None => Ok(s),
        Some(why) => Err(serde::de::Error::custom(format!("`{field}` = {}: {why}", shown(&s)))),
    }
}

/// `s` as an error message quotes it: escaped, at most 40 characters.
pub fn shown(s: &str) -> String {
    if s.chars().count() <= 40 {
        format!("{s:?}")
    } else {
        let head: String = s.chars().take(40).collect();
        format!("{head:?}…")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_one_bounded_line() {
        assert!(name_problem("carrier-isolator[isolator_hz=40]").is_none());
        assert!(name_problem("ann").is_none());
        assert!(name_problem("").unwrap().contains("empty"));
        assert!(name_problem("a\u{1}b").unwrap().contains("U+0001"));
        assert!(name_problem("a\nb").unwrap().contains("U+000A"));
        assert!(name_problem("a`b").unwrap().contains("backtick"));
        let long = "x".repeat(MAX_NAME_CHARS + 1);
        assert!(name_problem(&long)
            .unwrap()
            .contains(&format!("at most {MAX_NAME_CHARS}")));
        assert!(
            name_problem(&"é".repeat(MAX_NAME_CHARS)).is_none(),
            "characters, not bytes"
        );
        assert!(text_problem("two\nlines").is_none());
        assert!(text_problem("a\tb").unwrap().contains("U+0009"));
        assert!(text_problem(&"y".repeat(MAX_TEXT_CHARS + 1)).is_some());
        assert!(title_problem("").is_none() && title_problem("t\n").is_some());
        assert_eq!(shown(&"z".repeat(50)), format!("{:?}…", "z".repeat(40)));
    }
}
