//! The report's HTML: one self-contained page (inline CSS and SVG, PNGs as data: URIs, no
//! script, nothing fetched), readable on a laptop and printable.

use base64::Engine;

/// The page's style: system fonts, a readable measure, figures kept whole when printed.
const STYLE: &str = "
body { font-family: 'DejaVu Sans', Helvetica, Arial, sans-serif; margin: 2em auto; max-width: 1100px; padding: 0 1em; color: #222; line-height: 1.45; }
h1 { font-size: 1.8em; margin-bottom: 0.2em; }
h2 { font-size: 1.35em; border-bottom: 1px solid #bbb; padding-bottom: 0.2em; margin-top: 2em; }
h3 { font-size: 1.1em; margin-top: 1.5em; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: left; vertical-align: top; }
th { background: #eee; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
figure { margin: 1.2em 0; page-break-inside: avoid; break-inside: avoid; }
figure svg, figure img { max-width: 100%; height: auto; display: block; border: 1px solid #ddd; }
figcaption { font-size: 0.88em; color: #444; margin-top: 0.4em; }
code { background: #f3f3f3; padding: 0 0.25em; }
.grid { display: grid; grid-template-columns: repeat(auto-fill, minmax(480px, 1fr)); gap: 0 1.2em; }
.note { color: #555; font-size: 0.9em; }
.warning { background: #fff3cd; border-left: 4px solid #d39e00; padding: 0.5em 0.8em; }
@media print { body { margin: 0; max-width: none; } h2 { page-break-after: avoid; break-after: avoid; } .grid { display: block; } }
";

/// Text made safe inside HTML.
pub(crate) fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The page being written, section by section.
pub struct Page {
    title: String,
    body: String,
}

impl Page {
    pub fn new(title: &str) -> Page {
        Page {
            title: title.to_string(),
            body: String::new(),
        }
    }

    pub(crate) fn heading(&mut self, level: u8, text: &str) {
        self.body
            .push_str(&format!("<h{level}>{}</h{level}>\n", escape(text)));
    }

    /// A paragraph of plain text.
    pub(crate) fn paragraph(&mut self, text: &str) {
        self.body.push_str(&format!("<p>{}</p>\n", escape(text)));
    }

    /// A paragraph whose `html` the caller has escaped.
    pub fn raw(&mut self, html: &str) {
        self.body.push_str(html);
        self.body.push('\n');
    }

    /// A table; cells that parse as numbers are right-aligned.
    pub fn table(&mut self, header: &[String], rows: &[Vec<String>]) {
        let mut t = String::from("<table><thead><tr>");
        for h in header {
            t.push_str(&format!("<th>{}</th>", escape(h)));
        }
        t.push_str("</tr></thead><tbody>\n");
        for row in rows {
            t.push_str("<tr>");
            for cell in row {
                let class = if cell.parse::<f64>().is_ok() {
                    " class=\"num\""
                } else {
                    ""
                };
                t.push_str(&format!("<td{class}>{}</td>", escape(cell)));
            }
            t.push_str("</tr>\n");
        }
        t.push_str("</tbody></table>\n");
        self.body.push_str(&t);
    }

    /// Opens and closes a two-column grid of figures (one column when printed).
    pub(crate) fn grid_start(&mut self) {
        self.body.push_str("<div class=\"grid\">\n");
    }

    pub(crate) fn grid_end(&mut self) {
        self.body.push_str("</div>\n");
    }

    /// An inline SVG figure with its caption.
    pub(crate) fn svg_figure(&mut self, svg: &str, caption: &str) {
        // plotters writes an XML declaration-free <svg>; give it a role and a title.
        let svg = svg.replacen("<svg ", "<svg role=\"img\" ", 1);
        self.body.push_str(&format!(
            "<figure>{svg}<figcaption>{}</figcaption></figure>\n",
            escape(caption)
        ));
    }

    /// A PNG figure, embedded as a data: URI.
    pub(crate) fn png_figure(&mut self, png: &[u8], alt: &str, caption: &str) {
        let data = base64::engine::general_purpose::STANDARD.encode(png);
        self.body.push_str(&format!(
            "<figure><img alt=\"{}\" src=\"data:image/png;base64,{data}\"><figcaption>{}</figcaption></figure>\n",
            escape(alt),
            escape(caption)
        ));
    }

    /// The whole document.
    pub fn finish(self) -> String {
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>{}</title><style>{STYLE}</style></head><body>\n{}</body></html>\n",
            escape(&self.title),
            self.body
        )
    }
}
