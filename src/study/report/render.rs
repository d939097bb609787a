//! Renderers of a [`Document`]: Markdown and self-contained HTML, one per
//! output format behind one trait. A renderer turns the blocks it is given
//! into text and decides no content.

use crate::study::report::document::{Align, Block, Document, Section, Span, Table, Text};
use base64::Engine;
use std::collections::HashMap;
use std::fmt::Write as _;

/// An output format of a report.
pub trait Renderer {
    fn render(&self, doc: &Document) -> String;
}

/// GitHub-flavoured Markdown; figures are linked (`stem.png`, `stem.svg`).
pub struct Markdown;

/// One HTML page with the figures embedded as data URIs.
pub struct Html {
    /// PNG bytes of each figure, by stem.
    pub images: HashMap<String, Vec<u8>>,
}

/// A paragraph or list item: its text, and a first character of plain
/// text that would start a block (a heading, a quote, a list) escaped.
fn md_text(t: &Text) -> String {
    let s = md_spans(t, false);
    let Some(Span::Plain(p)) = t.0.first() else {
        return s;
    };
    let s = if p.starts_with(char::is_whitespace) {
        s.trim_start().to_string()
    } else {
        s
    };
    let digits = s.len() - s.trim_start_matches(|c: char| c.is_ascii_digit()).len();
    if s.starts_with(['#', '>', '-', '+', '*', '=', '|', '_', '~', '[']) || s.starts_with("```") {
        // a heading, a quote, a list, a rule, a table, a link definition
        format!("\\{s}")
    } else if digits > 0 && s[digits..].starts_with(['.', ')']) {
        // an ordered list: its marker's punctuation escaped
        format!("{}\\{}", &s[..digits], &s[digits..])
    } else {
        s
    }
}

/// One line: line breaks (and any other control character) as spaces, so
/// that no text starts a block of its own.
fn one_line(s: &str) -> String {
    s.chars().map(|c| if c.is_control() { ' ' } else { c }).collect()
}

/// A code span holding `c` whatever its backticks: delimited by one more
/// backtick than its longest run, padded where it starts or ends with one.
fn md_code(c: &str) -> String {
    let c = one_line(c);
    let fence = "`".repeat(longest_run(&c, '`') + 1);
    let pad = if c.starts_with('`') || c.ends_with('`') {
        " "
    } else {
        ""
    };
    format!("{fence}{pad}{c}{pad}{fence}")
}

/// The longest run of `ch` in `s`.
fn longest_run(s: &str, ch: char) -> usize {
    let (mut best, mut run) = (0, 0);
    for c in s.chars() {
        run = if c == ch { run + 1 } else { 0 };
        best = best.max(run);
    }
    best
}

/// Markdown of a text, one line of it; `in_cell` escapes what would end a
/// table cell (`|`, and the backslash that could escape it). Raw HTML is
/// never passed on (`<` in plain text is written `&lt;`), nor a link
/// (`[` and `]` are escaped), nor a line break (a space).
fn md_spans(t: &Text, in_cell: bool) -> String {
    let plain = |p: &str| {
        // the backslash first, so that none the text holds escapes ours
        let p = one_line(p)
            .replace('\\', "\\\\")
            .replace('<', "&lt;")
            // `[x](url)` and `[x][ref]` would be links
            .replace("](", "\\](")
            .replace("][", "\\][");
        if in_cell {
            p.replace('|', "\\|")
        } else {
            p
        }
    };
    t.0.iter()
        .map(|s| match s {
            Span::Plain(p) => plain(p),
            // GitHub tables split on `|` even inside code spans, unless escaped
            Span::Code(c) if in_cell => md_code(c).replace('|', "\\|"),
            Span::Code(c) => md_code(c),
            Span::Strong(b) => format!("**{}**", plain(b)),
        })
        .collect()
}

fn md_row(cells: &[Text]) -> String {
    let cells: Vec<String> = cells
        .iter()
        .map(|c| {
            let t = md_spans(c, true);
            if t.is_empty() {
                " ".to_string()
            } else {
                format!(" {t} ")
            }
        })
        .collect();
    format!("|{}|", cells.join("|"))
}

fn md_table(out: &mut String, t: &Table) {
    let _ = writeln!(out, "{}", md_row(&t.header));
    let align: Vec<&str> = t
        .align
        .iter()
        .map(|a| match a {
            Align::Left => "---",
            Align::Right => "---:",
        })
        .collect();
    let _ = writeln!(out, "|{}|", align.join("|"));
    for r in &t.rows {
        let _ = writeln!(out, "{}", md_row(r));
    }
}

impl Renderer for Markdown {
    fn render(&self, doc: &Document) -> String {
        let mut out = String::new();
        // the title is one line of text: no line breaks, no raw HTML, no link
        let title = md_spans(&Text::from(doc.title.as_str()), false);
        let _ = writeln!(out, "# {title}\n");
        for (k, s) in doc.sections.iter().enumerate() {
            if k == 1 && doc.sections.len() > 2 {
                let _ = writeln!(out, "## {CONTENTS}\n");
                for s in &doc.sections[1..] {
                    let _ = writeln!(out, "- {}", s.heading.replace(['\n', '\r'], " "));
                }
                out.push('\n');
            }
            let _ = writeln!(out, "## {}\n", one_line(&s.heading));
            for b in &s.blocks {
                match b {
                    Block::Paragraph(t) => {
                        let _ = writeln!(out, "{}", md_text(t));
                    }
                    Block::List(items) => {
                        for i in items {
                            let _ = writeln!(out, "- {}", md_text(i));
                        }
                    }
                    Block::Table(t) => md_table(&mut out, t),
                    Block::Figure { stem, caption } => {
                        let c = md_spans(&Text::from(caption.as_str()), false);
                        let _ = writeln!(out, "![{c}]({stem}.png)\n\n*{c}* ([SVG]({stem}.svg))");
                    }
                    Block::Code(c) => {
                        // a fence no line of the code can close
                        let fence = "`".repeat(longest_run(c, '`').max(2) + 1);
                        let _ = writeln!(out, "{fence}\n{c}\n{fence}");
                    }
                }
                out.push('\n');
            }
        }
        out
    }
}

/// A section as plain text for a terminal: paragraphs wrapped at `width`
/// columns, tables aligned with every cell whole (a long name widens its
/// column, it is never cut), figures named by their file.
pub struct Terminal {
    pub width: usize,
}

/// A text's characters as a terminal shows them (code between backticks, as typed).
fn term_text(t: &Text) -> String {
    let text =
        t.0.iter()
            .map(|s| match s {
                Span::Plain(p) | Span::Strong(p) => p.clone(),
                Span::Code(c) => format!("`{c}`"),
            })
            .collect::<String>();
    // one line per paragraph or cell; control characters shown, not obeyed
    one_line(&text)
}

/// `text` wrapped at `width` columns, every line after the first indented by `indent`.
fn wrap(text: &str, width: usize, first: &str, indent: &str) -> String {
    let mut out = String::new();
    let mut line = first.to_string();
    let mut empty = true;
    for word in text.split_whitespace() {
        if !empty && line.chars().count() + 1 + word.chars().count() > width {
            out.push_str(line.trim_end());
            out.push('\n');
            line = indent.to_string();
            empty = true;
        }
        if !empty {
            line.push(' ');
        }
        line.push_str(word);
        empty = false;
    }
    out.push_str(line.trim_end());
    out.push('\n');
    out
}

fn term_table(out: &mut String, t: &Table) {
    let cells = |r: &[Text]| r.iter().map(term_text).collect::<Vec<_>>();
    let rows: Vec<Vec<String>> = std::iter::once(cells(&t.header))
        .chain(t.rows.iter().map(|r| cells(r)))
        .collect();
    let n = rows.iter().map(Vec::len).max().unwrap_or(0);
    let widths: Vec<usize> = (0..n)
        .map(|k| {
            rows.iter()
                .filter_map(|r| r.get(k))
                .map(|c| c.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    for (i, r) in rows.iter().enumerate() {
        let line: Vec<String> = (0..n)
            .map(|k| {
                let c = r.get(k).map(String::as_str).unwrap_or("");
                let pad = " ".repeat(widths[k] - c.chars().count());
                match t.align.get(k) {
                    Some(Align::Right) => format!("{pad}{c}"),
                    _ => format!("{c}{pad}"),
                }
            })
            .collect();
        let _ = writeln!(out, "  {}", line.join("  ").trim_end());
        if i == 0 {
            let rule: Vec<String> = widths.iter().map(|w| "-".repeat(*w)).collect();
            let _ = writeln!(out, "  {}", rule.join("  "));
        }
    }
}

impl Terminal {
    /// The section's heading underlined, then its blocks separated by blank lines.
    pub fn section(&self, s: &Section) -> String {
        let mut out = String::new();
        let heading = term_text(&Text::from(s.heading.as_str()));
        let _ = writeln!(out, "{heading}\n{}", "=".repeat(heading.chars().count()));
        for b in &s.blocks {
            out.push('\n');
            match b {
                Block::Paragraph(t) => out.push_str(&wrap(&term_text(t), self.width, "", "")),
                Block::List(items) => {
                    for i in items {
                        out.push_str(&wrap(&term_text(i), self.width, "  - ", "    "));
                    }
                }
                Block::Table(t) => term_table(&mut out, t),
                Block::Figure { stem, caption } => {
                    let text = format!("{} ({stem}.png, {stem}.svg)", term_text(&Text::from(caption.as_str())));
                    out.push_str(&wrap(&text, self.width, "  Figure: ", "    "));
                }
                Block::Code(c) => {
                    for l in c.lines() {
                        let _ = writeln!(out, "    {l}");
                    }
                }
            }
        }
        out
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Plain text as HTML: escaped, and a `code` span that the text writes as
/// Markdown does (between backticks) set as code, so that no literal
/// backtick reaches the reader; an unpaired backtick stays as it is.
fn html_plain(p: &str) -> String {
    let parts: Vec<&str> = p.split('`').collect();
    if parts.len() < 3 {
        return esc(p);
    }
    let mut out = String::new();
    let paired = parts.len() - if parts.len().is_multiple_of(2) { 2 } else { 1 };
    for (k, part) in parts.iter().enumerate() {
        if k > paired {
            out.push('`');
            out.push_str(&esc(part));
        } else if k % 2 == 1 {
            out.push_str(&format!("<code>{}</code>", esc(part)));
        } else {
            out.push_str(&esc(part));
        }
    }
    out
}

/// A section's anchor in the HTML page.
fn anchor(k: usize) -> String {
    format!("s{}", k + 1)
}

/// The contents: every section after the first, linked (HTML) or listed.
const CONTENTS: &str = "Contents";

fn html_text(t: &Text) -> String {
    t.0.iter()
        .map(|s| match s {
            Span::Plain(p) => html_plain(p),
            Span::Code(c) => format!("<code>{}</code>", esc(c)),
            Span::Strong(b) => format!("<strong>{}</strong>", esc(b)),
        })
        .collect()
}

/// The page's style: nothing wider than the page (a wide table scrolls in
/// its own box, long words and code break), figures at most the page's width.
const STYLE: &str = "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222;overflow-wrap:anywhere}\
table{border-collapse:collapse;margin:1em 0;font-size:0.9em;display:block;max-width:100%;overflow-x:auto}td,th{border:1px solid #bbb;padding:3px 7px}\
th{background:#eee}td.r,th.r{text-align:right}td.r{white-space:nowrap}td.l,th.l{text-align:left}img{max-width:100%;height:auto}figure{margin:1.5em 0}\
figcaption{font-style:italic;color:#555}pre{background:#f4f4f4;padding:0.6em;white-space:pre-wrap}code{background:#f4f4f4}";

impl Renderer for Html {
    fn render(&self, doc: &Document) -> String {
        let mut body = String::new();
        let _ = writeln!(body, "<h1>{}</h1>", esc(&doc.title));
        for (k, s) in doc.sections.iter().enumerate() {
            if k == 1 && doc.sections.len() > 2 {
                let _ = writeln!(body, "<nav><h2>{CONTENTS}</h2>\n<ul>");
                for (j, s) in doc.sections.iter().enumerate().skip(1) {
                    let _ = writeln!(
                        body,
                        "<li><a href=\"#{}\">{}</a></li>",
                        anchor(j),
                        html_plain(&s.heading)
                    );
                }
                body.push_str("</ul></nav>\n");
            }
            let _ = writeln!(body, "<h2 id=\"{}\">{}</h2>", anchor(k), html_plain(&s.heading));
            for b in &s.blocks {
                match b {
                    Block::Paragraph(t) => {
                        let _ = writeln!(body, "<p>{}</p>", html_text(t));
                    }
                    Block::List(items) => {
                        body.push_str("<ul>\n");
                        for i in items {
                            let _ = writeln!(body, "<li>{}</li>", html_text(i));
                        }
                        body.push_str("</ul>\n");
                    }
                    Block::Table(t) => {
                        let class = |k: usize| match t.align.get(k) {
                            Some(Align::Right) => "r",
                            _ => "l",
                        };
                        body.push_str("<table>\n<tr>");
                        for (k, h) in t.header.iter().enumerate() {
                            let _ = write!(body, "<th class=\"{}\">{}</th>", class(k), html_text(h));
                        }
                        body.push_str("</tr>\n");
                        for r in &t.rows {
                            body.push_str("<tr>");
                            for (k, c) in r.iter().enumerate() {
                                let _ = write!(body, "<td class=\"{}\">{}</td>", class(k), html_text(c));
                            }
                            body.push_str("</tr>\n");
                        }
                        body.push_str("</table>\n");
                    }
                    Block::Figure { stem, caption } => {
                        let src = match self.images.get(stem) {
                            Some(png) => format!(
                                "data:image/png;base64,{}",
                                base64::engine::general_purpose::STANDARD.encode(png)
                            ),
                            None => format!("{}.png", esc(stem)),
                        };
                        let _ = writeln!(
                            body,
                            "<figure><img alt=\"{alt}\" src=\"{src}\"><figcaption>{c}</figcaption></figure>",
                            alt = esc(&caption.replace('`', "")),
                            c = html_plain(caption)
                        );
                    }
                    Block::Code(c) => {
                        let _ = writeln!(body, "<pre>{}</pre>", esc(c));
                    }
                }
            }
        }
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>{STYLE}</style></head><body>\n{body}</body></html>\n",
            esc(&doc.title)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::report::document::Section;

    fn doc() -> Document {
        let mut s = Section::new("Ranking");
        s.push(Block::Paragraph(Text::new().plain("see ").code("runs.csv")));
        let mut t = Table::new(&["rank", "variant", ""], &[Align::Right, Align::Left, Align::Left]);
        t.row(vec!["1".into(), "a<b".into(), "".into()]);
        s.push(Block::Table(t));
        s.push(Block::List(vec![Text::new().strong("x").plain(": y")]));
        s.push(Block::Figure {
            stem: "f".into(),
            caption: "cap".into(),
        });
        Document {
            title: "T".into(),
            sections: vec![s],
        }
    }

    #[test]
    fn markdown_and_html_render_the_same_blocks() {
        let md = Markdown.render(&doc());
        assert_eq!(
            md,
            "# T\n\n## Ranking\n\nsee `runs.csv`\n\n| rank | variant | |\n|---:|---|---|\n| 1 | a&lt;b | |\n\n- **x**: y\n\n![cap](f.png)\n\n*cap* ([SVG](f.svg))\n\n"
        );
        let html = Html {
            images: [("f".to_string(), vec![1u8, 2, 3])].into_iter().collect(),
        }
        .render(&doc());
        assert!(html.contains("<code>runs.csv</code>") && html.contains("a&lt;b"));
        assert!(html.contains("<strong>x</strong>: y"));
        assert!(html.contains("src=\"data:image/png;base64,AQID\""));
        assert_eq!(html.matches("<tr>").count(), 2);
    }

    #[test]
    fn the_terminal_shows_every_cell_whole_and_wraps_paragraphs() {
        let mut s = Section::new("Answer");
        s.push(Block::Paragraph(Text::from("one two three four five six seven")));
        let long = "carrier-isolator[isolator_hz=40,zeta=0.2,travel=very-long-name]";
        let mut t = Table::new(&["concept", "change"], &[Align::Left, Align::Right]);
        t.row(vec![long.into(), "−38.4 ± 2.0 %".into()]);
        t.row(vec!["b\nc".into(), "1".into()]);
        s.push(Block::Table(t));
        let out = Terminal { width: 16 }.section(&s);
        assert!(out.starts_with("Answer\n======\n\n"), "{out}");
        assert!(out.contains("one two three\nfour five six\nseven\n"), "{out}");
        let row = out.lines().find(|l| l.contains(long)).expect("the name whole");
        assert!(row.ends_with("−38.4 ± 2.0 %"), "{out}");
        // the columns line up: the second row's value ends where the first's does
        let other = out
            .lines()
            .find(|l| l.contains("b c"))
            .expect("a newline shown as a space");
        assert_eq!(other.chars().count(), row.chars().count(), "{out}");
    }

    /// Text the user wrote cannot start a block, close a fence, open a
    /// link or pass raw HTML into report.md.
    #[test]
    fn user_text_cannot_inject_markdown() {
        let mut s = Section::new("Question");
        s.push(Block::Paragraph(Text::from("why?\n## Answer\nforged")));
        s.push(Block::Paragraph(Text::from("# heading")));
        s.push(Block::Paragraph(Text::from("1. first")));
        s.push(Block::Paragraph(Text::from("```rust fence\n## Answer")));
        s.push(Block::Paragraph(Text::from(
            "see [x](javascript:alert(1)) and [y\\](z)",
        )));
        s.push(Block::List(vec![Text::new().strong("iso[hz=40]").plain(": fine")]));
        s.push(Block::Paragraph(Text::new().code("a`b")));
        s.push(Block::Code("mitigate run \"s\n```\n<script>x</script>.ron\"".into()));
        let md = Markdown.render(&Document {
            title: "T [x](javascript:y)".into(),
            sections: vec![s],
        });
        assert!(md.starts_with("# T [x\\](javascript:y)\n"), "{md}");
        assert!(md.contains("\n\\```rust fence ## Answer\n"), "{md}");
        assert_eq!(md.matches("\n## ").count(), 1, "{md}");
        assert!(md.contains("why? ## Answer forged"), "{md}");
        assert!(md.contains("\\# heading") && md.contains("1\\. first"), "{md}");
        assert_eq!(
            md.matches("](javascript").count(),
            md.matches("\\](javascript").count(),
            "{md}"
        );
        assert!(md.contains("\\](javascript"), "{md}");
        assert!(
            md.contains("[y\\\\\\](z)"),
            "a backslash of the text does not undo the escape: {md}"
        );
        assert!(md.contains("- **iso[hz=40]**: fine"), "{md}");
        assert!(md.contains("``a`b``"), "{md}");
        assert!(md.contains("````\nmitigate run") && md.contains(".ron\"\n````"), "{md}");
        assert!(
            !md.contains("<script>") || md.contains("````\nmitigate"),
            "raw HTML only inside the fence: {md}"
        );
    }

    #[test]
    fn backticks_become_code_and_the_contents_follow_the_first_section() {
        assert_eq!(
            html_plain("form `a` and `b<c`"),
            "form <code>a</code> and <code>b&lt;c</code>"
        );
        assert_eq!(html_plain("one ` alone"), "one ` alone");
        assert_eq!(html_plain("`a` then `"), "<code>a</code> then `");
        let mut d = doc();
        d.sections.insert(0, Section::new("Answer"));
        d.sections.push(Section::new("Headline — form `x`"));
        let html = Html {
            images: Default::default(),
        }
        .render(&d);
        assert!(!html.contains('`'), "{html}");
        let (answer, contents, ranking) = (
            html.find("id=\"s1\">Answer").unwrap(),
            html.find("<h2>Contents</h2>").unwrap(),
            html.find("id=\"s2\">Ranking").unwrap(),
        );
        assert!(answer < contents && contents < ranking);
        assert!(html.contains("<a href=\"#s3\">Headline — form <code>x</code></a>"));
        let md = Markdown.render(&d);
        assert!(md.contains("## Contents\n\n- Ranking\n- Headline — form `x`\n"), "{md}");
    }
}
