//! Self-contained HTML reports: a run folder's markdown report (its tables, its text) as one
//! `report.html` a browser opens alone, the SVG plots it shows inlined, links to the folder's other
//! files (recordings of the worst runs, CSV) kept relative.
//!
//! The markdown is the lab's own (pipe tables, headings, lists, code, images), rendered by
//! pulldown-cmark; the page has a small stylesheet and no scripts.

use std::path::Path;

use pulldown_cmark::{CowStr, Event, Options, Parser, Tag, TagEnd, html};
use sim_core::SimError;

/// The page's stylesheet: readable tables, plots at most the page's width.
const STYLE: &str = "body{font-family:system-ui,sans-serif;max-width:72rem;margin:2rem auto;\
padding:0 1rem;line-height:1.45;color:#222}table{border-collapse:collapse;margin:1rem 0}\
th,td{border:1px solid #bbb;padding:.25rem .5rem;text-align:left}th{background:#eee}\
tr:nth-child(even) td{background:#f8f8f8}svg{max-width:100%;height:auto}\
code,pre{background:#f3f3f3;padding:.1rem .3rem}pre{padding:.5rem;overflow-x:auto}";

/// `markdown` as a page titled `title`; an image `![..](x.svg)` of a file in `dir` is inlined.
pub fn render(title: &str, markdown: &str, dir: &Path) -> String {
    let mut events = Vec::new();
    let mut in_image = false;
    for event in Parser::new_ext(markdown, Options::ENABLE_TABLES) {
        match event {
            Event::Start(Tag::Image { ref dest_url, .. }) => match inline_svg(dir, dest_url) {
                Some(svg) => {
                    events.push(Event::Html(CowStr::from(svg)));
                    in_image = true;
                }
                None => events.push(event),
            },
            Event::End(TagEnd::Image) if in_image => in_image = false,
            _ if in_image => {}
            _ => events.push(event),
        }
    }
    let mut body = String::new();
    html::push_html(&mut body, events.into_iter());
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n\
         <style>{STYLE}</style>\n</head>\n<body>\n{body}</body>\n</html>\n",
        escape(title)
    )
}

/// Writes `dir/report.html` from `markdown`.
pub fn write_report(dir: &Path, title: &str, markdown: &str) -> Result<(), SimError> {
    sim_core::error::write_file(&dir.join("report.html"), render(title, markdown, dir))
}

/// The SVG file `dest` of `dir` as inline markup (its XML declaration dropped), if it is one.
fn inline_svg(dir: &Path, dest: &str) -> Option<String> {
    if !dest.ends_with(".svg") || dest.contains("..") || dest.contains("://") {
        return None;
    }
    let text = std::fs::read_to_string(dir.join(dest)).ok()?;
    let start = text.find("<svg")?;
    Some(format!("<figure>{}</figure>\n", &text[start..]))
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_become_html_tables_and_svgs_are_inlined() {
        let dir = std::env::temp_dir().join(format!("tqw-html-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("plot.svg"),
            "<?xml version=\"1.0\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\"><rect/></svg>",
        )
        .unwrap();
        let md = "# Title\n\n| a | b |\n|---|---|\n| 1 | 2 |\n\n![plot](plot.svg)\n\n[seed 3](worst/seed3.rrd)\n";
        let page = render("A <report>", md, &dir);
        assert!(page.contains("<title>A &lt;report&gt;</title>"));
        assert!(page.contains("<table>") && page.contains("<td>1</td>"));
        assert!(page.contains("<figure><svg") && !page.contains("<?xml"));
        assert!(!page.contains("<img"), "the plot is inlined, not linked");
        assert!(page.contains("href=\"worst/seed3.rrd\""));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_image_that_is_not_a_local_svg_stays_an_image() {
        let page = render(
            "t",
            "![x](https://example.com/x.svg) ![y](y.png)",
            Path::new("."),
        );
        assert_eq!(page.matches("<img").count(), 2);
    }
}
