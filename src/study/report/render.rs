//! Renderers of a [`Document`]: Markdown and self-contained HTML, one per
//! output format behind one trait. A renderer turns the blocks it is given
//! into text and decides no content.

use crate::study::report::document::{Align, Block, Document, Span, Table, Text};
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

fn md_text(t: &Text) -> String {
    md_spans(t, false)
}

/// Markdown of a text; `in_cell` escapes what would end a table cell (`|`,
/// and the backslash that could escape it). Raw HTML is never passed on:
/// `<` in plain text is written `&lt;`.
fn md_spans(t: &Text, in_cell: bool) -> String {
    let plain = |p: &str| {
        let p = p.replace('<', "&lt;");
        if in_cell {
            p.replace('\\', "\\\\").replace('|', "\\|")
        } else {
            p
        }
    };
    t.0.iter()
        .map(|s| match s {
            Span::Plain(p) => plain(p),
            // GitHub tables split on `|` even inside code spans, unless escaped
            Span::Code(c) if in_cell => format!("`{}`", c.replace('|', "\\|")),
            Span::Code(c) => format!("`{c}`"),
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
        // the title is one line of text: no line breaks, no raw HTML
        let title = doc.title.replace(['\n', '\r'], " ").replace('<', "&lt;");
        let _ = writeln!(out, "# {title}\n");
        for (k, s) in doc.sections.iter().enumerate() {
            if k == 1 && doc.sections.len() > 2 {
                let _ = writeln!(out, "## {CONTENTS}\n");
                for s in &doc.sections[1..] {
                    let _ = writeln!(out, "- {}", s.heading.replace(['\n', '\r'], " "));
                }
                out.push('\n');
            }
            let _ = writeln!(out, "## {}\n", s.heading);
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
                        let _ = writeln!(out, "![{caption}]({stem}.png)\n\n*{caption}* ([SVG]({stem}.svg))");
                    }
                    Block::Code(c) => {
                        let _ = writeln!(out, "```\n{c}\n```");
                    }
                }
                out.push('\n');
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

const STYLE: &str = "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}\
table{border-collapse:collapse;margin:1em 0;font-size:0.9em}td,th{border:1px solid #bbb;padding:3px 7px}\
th{background:#eee}td.r,th.r{text-align:right}td.r,td:first-child{white-space:nowrap}td.l,th.l{text-align:left}img{max-width:100%}figure{margin:1.5em 0}\
figcaption{font-style:italic;color:#555}pre{background:#f4f4f4;padding:0.6em}code{background:#f4f4f4}";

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
