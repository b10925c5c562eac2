//! A small document model rendered twice, to self-contained HTML (SVG
//! inline) and to Markdown (SVG files beside it), so both always say the
//! same thing.

/// One block of the report.
#[derive(Debug, Clone)]
pub enum Block {
    Heading {
        level: u8,
        text: String,
        id: String,
    },
    Paragraph(String),
    List(Vec<String>),
    Table {
        id: String,
        caption: String,
        header: Vec<String>,
        rows: Vec<Vec<String>>,
    },
    /// Items that each link to a section (text, anchor id).
    Links(Vec<(String, String)>),
    /// A collapsible part: closed unless `open` (a failure inside).
    Details {
        summary: String,
        open: bool,
        blocks: Vec<Block>,
    },
    /// SVG panels shown side by side under one caption.
    Figure {
        id: String,
        caption: String,
        panels: Vec<(String, String)>,
    },
}

pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

const STYLE: &str = "body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;line-height:1.45;color:#222}\
h1{border-bottom:2px solid #444}h2{margin-top:2em;border-bottom:1px solid #bbb}\
table{border-collapse:collapse;margin:0.6em 0 1.2em;font-size:0.9em}\
th,td{border:1px solid #ccc;padding:3px 7px;text-align:right}th{background:#eee}\
td:first-child,th:first-child{text-align:left}caption{caption-side:top;text-align:left;font-weight:bold;padding:4px 0}\
figure{margin:1em 0}.panels{display:flex;flex-wrap:wrap;gap:8px}.panels>svg{flex:1 1 520px;max-width:100%;height:auto}figcaption{font-style:italic;margin-top:4px}\
.fail{color:#b00;font-weight:bold}td.t{text-align:left}.pass{color:#070}\
details{margin:0.4em 0;border:1px solid #ddd;padding:0.2em 0.6em}details.failed{border-color:#b00;background:#fff4f4}\
summary{cursor:pointer;font-weight:bold}tr.failed td{background:#fde0e0}";

fn cell_html(c: &str) -> String {
    match c {
        "pass" => "<td class=\"pass\">pass</td>".into(),
        "FAIL" => "<td class=\"fail\">FAIL</td>".into(),
        // Numbers right-aligned, words left-aligned.
        _ if c
            .trim_start_matches(['+', '-'])
            .starts_with(|ch: char| ch.is_ascii_digit()) =>
        {
            format!("<td>{}</td>", escape(c))
        }
        _ => format!("<td class=\"t\">{}</td>", escape(c)),
    }
}

/// The whole report as one HTML file (XHTML-compatible markup, so that it
/// also parses as XML).
pub fn html(title: &str, blocks: &[Block]) -> String {
    let mut out = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n<title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n",
        escape(title)
    );
    out += &format!("<h1>{}</h1>\n", escape(title));
    html_blocks(&mut out, blocks);
    out += "</body>\n</html>\n";
    out
}

fn html_blocks(out: &mut String, blocks: &[Block]) {
    for b in blocks {
        match b {
            Block::Heading { level, text, id } => {
                *out += &format!(
                    "<h{level} id=\"{}\">{}</h{level}>\n",
                    escape(id),
                    escape(text)
                )
            }
            Block::Paragraph(t) => *out += &format!("<p>{}</p>\n", escape(t)),
            Block::List(items) => {
                *out += "<ul>\n";
                for i in items {
                    *out += &format!("<li>{}</li>\n", escape(i));
                }
                *out += "</ul>\n";
            }
            Block::Table {
                id,
                caption,
                header,
                rows,
            } => {
                *out += &format!(
                    "<table id=\"{}\">\n<caption>{}</caption>\n<thead><tr>",
                    escape(id),
                    escape(caption)
                );
                for h in header {
                    *out += &format!("<th>{}</th>", escape(h));
                }
                *out += "</tr></thead>\n<tbody>\n";
                for r in rows {
                    // A failed check's row is highlighted wherever it is.
                    *out += if r.iter().any(|c| c == "FAIL") {
                        "<tr class=\"failed\">"
                    } else {
                        "<tr>"
                    };
                    for c in r {
                        *out += &cell_html(c);
                    }
                    *out += "</tr>\n";
                }
                *out += "</tbody>\n</table>\n";
            }
            Block::Figure {
                id,
                caption,
                panels,
            } => {
                *out += &format!("<figure id=\"{}\">\n<div class=\"panels\">\n", escape(id));
                for (_, svg) in panels {
                    *out += svg;
                    *out += "\n";
                }
                *out += &format!(
                    "</div>\n<figcaption>{}</figcaption>\n</figure>\n",
                    escape(caption)
                );
            }
            Block::Links(items) => {
                *out += "<ul>\n";
                for (text, id) in items {
                    *out += &format!(
                        "<li>{} <a href=\"#{}\">(details)</a></li>\n",
                        escape(text),
                        escape(id)
                    );
                }
                *out += "</ul>\n";
            }
            Block::Details {
                summary,
                open,
                blocks,
            } => {
                *out += if *open {
                    "<details class=\"failed\" open=\"open\">"
                } else {
                    "<details>"
                };
                *out += &format!("<summary>{}</summary>\n", escape(summary));
                html_blocks(out, blocks);
                *out += "</details>\n";
            }
        }
    }
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// The same report as Markdown; figures refer to `<panel name>.svg`.
pub fn markdown(title: &str, blocks: &[Block]) -> String {
    let mut out = format!("# {title}\n\n");
    markdown_blocks(&mut out, blocks);
    out
}

fn markdown_blocks(out: &mut String, blocks: &[Block]) {
    for b in blocks {
        match b {
            Block::Heading { level, text, .. } => {
                *out += &format!("{} {text}\n\n", "#".repeat(*level as usize))
            }
            Block::Paragraph(t) => *out += &format!("{t}\n\n"),
            Block::List(items) => {
                for i in items {
                    *out += &format!("- {i}\n");
                }
                *out += "\n";
            }
            Block::Table {
                caption,
                header,
                rows,
                ..
            } => {
                *out += &format!("**{caption}**\n\n| ");
                *out += &header
                    .iter()
                    .map(|h| md_cell(h))
                    .collect::<Vec<_>>()
                    .join(" | ");
                *out += " |\n|";
                *out += &"---|".repeat(header.len());
                *out += "\n";
                for r in rows {
                    *out += "| ";
                    *out += &r.iter().map(|c| md_cell(c)).collect::<Vec<_>>().join(" | ");
                    *out += " |\n";
                }
                *out += "\n";
            }
            Block::Figure {
                caption, panels, ..
            } => {
                for (name, _) in panels {
                    *out += &format!("![{name}]({name}.svg) ");
                }
                *out += &format!("\n\n*{caption}*\n\n");
            }
            Block::Links(items) => {
                for (text, id) in items {
                    *out += &format!("- {text} ([details](#{id}))\n");
                }
                *out += "\n";
            }
            // Markdown has no folding: the part's title, then its content.
            Block::Details {
                summary, blocks, ..
            } => {
                *out += &format!("**{summary}**\n\n");
                markdown_blocks(out, blocks);
            }
        }
    }
}
