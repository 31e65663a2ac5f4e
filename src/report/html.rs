//! `index.html` of a report or comparison: one self-contained page (inline CSS,
//! no scripts, images by relative file name), readable offline.

use std::fmt::Write as _;
use std::path::Path;

use super::run_data::Run;
use super::table::{self, Align, CompareRow, Table, Tone};
use super::FigureFile;
use crate::run::checks::CheckResult;

const STYLE: &str = "
body { font-family: 'DejaVu Sans', Verdana, sans-serif; margin: 1.5em auto; max-width: 1250px; padding: 0 1em; color: #222; }
h1 { font-size: 1.5em; margin-bottom: 0.2em; }
h2 { font-size: 1.2em; margin-top: 1.6em; border-bottom: 1px solid #ccc; }
p.desc { color: #444; margin-top: 0; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.92em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: right; }
th { background: #f0f0f0; }
td.l, th.l { text-align: left; }
td.pass { color: #006b3c; font-weight: bold; text-align: left; }
td.fail { color: #b00020; font-weight: bold; text-align: left; }
dl.meta { display: grid; grid-template-columns: max-content auto; gap: 0.1em 1em; font-size: 0.92em; }
dl.meta dt { font-weight: bold; }
dl.meta dd { margin: 0; font-family: monospace; }
.warn { background: #fff4e0; border: 1px solid #e69f00; padding: 0.5em 0.8em; }
figure { margin: 1em 0 2em 0; }
figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #444; }
footer { margin-top: 2em; font-size: 0.8em; color: #777; }
";

/// Escapes text for HTML element content and double-quoted attributes.
pub(crate) fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

fn head(title: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n",
        escape(title)
    )
}

fn foot(out: &mut String) {
    let _ = writeln!(
        out,
        "<footer>Written by nsbsim {} from the run logs alone.</footer>\n</body>\n</html>",
        env!("CARGO_PKG_VERSION"),
    );
}

/// A relative link to a file in the report's directory (its file name).
fn rel(path: &Path) -> String {
    path.file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
}

/// Escapes a file name for an attribute: `%`-encodes what would break a URL.
fn href(path: &Path) -> String {
    let name = rel(path);
    let mut out = String::new();
    for b in name.bytes() {
        if b.is_ascii_alphanumeric() || b"-_.~".contains(&b) {
            out.push(b as char);
        } else {
            let _ = write!(out, "%{b:02X}");
        }
    }
    out
}

fn warnings(out: &mut String, warnings: &[String]) {
    for w in warnings {
        let _ = writeln!(out, "<p class=\"warn\">⚠ {}</p>", escape(w));
    }
}

fn figures(out: &mut String, figs: &[FigureFile]) {
    for f in figs {
        let _ = writeln!(
            out,
            "<figure id=\"{id}\">\n<a href=\"{svg}\"><img src=\"{png}\" width=\"{w}\" height=\"{h}\" alt=\"{title}\"></a>\n\
             <figcaption>{title} — <a href=\"{svg}\">SVG</a></figcaption>\n</figure>",
            id = escape(&f.name),
            svg = href(&f.svg),
            png = href(&f.png),
            w = f.size.0,
            h = f.size.1,
            title = escape(&f.title),
        );
    }
}

fn meta_list(out: &mut String, items: &[(&str, String)]) {
    out.push_str("<dl class=\"meta\">\n");
    for (k, v) in items {
        let _ = writeln!(out, "<dt>{}</dt><dd>{}</dd>", escape(k), escape(v));
    }
    out.push_str("</dl>\n");
}

/// A [`Table`] as an HTML table: left-aligned cells get class `l`, results
/// `pass` or `fail`, hints become `title` attributes.
fn table(out: &mut String, t: &Table) {
    out.push_str("<table>\n<tr>");
    for c in &t.header {
        let class = if c.align == Align::Left {
            " class=\"l\""
        } else {
            ""
        };
        let _ = write!(out, "<th{class}>{}</th>", escape(&c.text));
    }
    out.push_str("</tr>\n");
    for row in &t.rows {
        out.push_str("<tr>");
        for c in row {
            let class = match (c.tone, c.align) {
                (Tone::Pass, _) => " class=\"pass\"",
                (Tone::Fail, _) => " class=\"fail\"",
                (Tone::Plain, Align::Left) => " class=\"l\"",
                (Tone::Plain, Align::Right) => "",
            };
            let title = c
                .hint
                .as_ref()
                .map_or_else(String::new, |h| format!(" title=\"{}\"", escape(h)));
            let _ = write!(out, "<td{class}{title}>{}</td>", escape(&c.text));
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</table>\n");
}

fn checks_table(out: &mut String, results: &[CheckResult]) {
    if results.is_empty() {
        out.push_str("<p>The world states no checks.</p>\n");
        return;
    }
    table(out, &table::checks_table(results));
}

fn run_meta(run: &Run) -> Vec<(&'static str, String)> {
    let s = &run.summary;
    let md = |k: &str| run.data.metadata.get(k).cloned().unwrap_or_default();
    let mut items = vec![
        ("log", run.path.display().to_string()),
        ("controller", run.controller.clone()),
        ("seed", run.world.simulation.seed.to_string()),
        ("dt", format!("{} s", run.world.simulation.dt)),
        (
            "ran",
            format!(
                "{} ticks, t = {:.3} s of {} s{}",
                s.ticks,
                s.t_end,
                run.world.simulation.duration,
                if s.completed { "" } else { " (incomplete)" }
            ),
        ),
        (
            "logged",
            format!("{} ticks of {} agents", run.ticks.count, run.agent_count()),
        ),
    ];
    if let Some(n) = &run.world_note {
        items.push(("world", n.clone()));
    }
    if let Some(r) = &s.stop_reason {
        items.push(("stopped", r.clone()));
    }
    if !s.collisions.is_empty() {
        items.push(("collisions", s.collisions.len().to_string()));
    }
    let cmd = md("command_line");
    if !cmd.is_empty() {
        items.push(("command", cmd));
    }
    let v = md("version");
    if !v.is_empty() {
        items.push(("nsbsim", v));
    }
    items
}

/// The page of `nsbsim report`.
pub(crate) fn report_page(
    run: &Run,
    figs: &[FigureFile],
    results: &[CheckResult],
    warns: &[String],
) -> String {
    let w = &run.world;
    let mut out = head(&format!("{} ({}) — nsbsim report", w.name, run.controller));
    let _ = writeln!(
        out,
        "<h1>{} <small>({})</small></h1>",
        escape(&w.name),
        escape(&run.controller)
    );
    if !w.description.is_empty() {
        let _ = writeln!(out, "<p class=\"desc\">{}</p>", escape(&w.description));
    }
    warnings(&mut out, warns);
    meta_list(&mut out, &run_meta(run));
    let passed = results.iter().filter(|r| r.pass).count();
    let _ = writeln!(
        out,
        "<h2>Checks: {} ({passed} of {} passed)</h2>",
        if passed == results.len() {
            "pass"
        } else {
            "FAIL"
        },
        results.len()
    );
    checks_table(&mut out, results);
    out.push_str("<h2>Summary per agent</h2>\n");
    table(
        &mut out,
        &table::summary_table(&run.summary, Some(&run.world)),
    );
    out.push_str("<h2>Figures</h2>\n<p>");
    let links: Vec<String> = figs
        .iter()
        .map(|f| format!("<a href=\"#{}\">{}</a>", escape(&f.name), escape(&f.title)))
        .collect();
    out.push_str(&links.join(" · "));
    out.push_str("</p>\n");
    if w.obstacles.is_empty() {
        out.push_str("<p>The world has no obstacles: there is no clearance figure.</p>\n");
    }
    figures(&mut out, figs);
    foot(&mut out);
    out
}

/// The page of `nsbsim compare`.
pub(crate) fn compare_page(
    runs: &[Run],
    rows: &[CompareRow],
    figs: &[FigureFile],
    warns: &[String],
) -> String {
    let mut worlds: Vec<&str> = runs.iter().map(|r| r.world.name.as_str()).collect();
    worlds.dedup();
    let title = format!("{} — nsbsim compare", worlds.join(", "));
    let mut out = head(&title);
    let _ = writeln!(
        out,
        "<h1>{} <small>(comparison of {} runs)</small></h1>",
        escape(&worlds.join(", ")),
        runs.len()
    );
    if let Some(r) = runs.first() {
        if !r.world.description.is_empty() {
            let _ = writeln!(
                out,
                "<p class=\"desc\">{}</p>",
                escape(&r.world.description)
            );
        }
    }
    warnings(&mut out, warns);
    out.push_str("<h2>Settling and steady state</h2>\n");
    table(&mut out, &table::compare_table(rows));
    out.push_str("<p>Settling times are the latest over the agents (from each log's summary, every simulated tick); the errors are computed from the logged ticks.</p>\n");
    out.push_str("<h2>Figures</h2>\n");
    figures(&mut out, figs);
    out.push_str("<h2>Runs</h2>\n");
    for (run, row) in runs.iter().zip(rows) {
        let _ = writeln!(out, "<h3>{}</h3>", escape(&row.label));
        meta_list(&mut out, &run_meta(run));
    }
    foot(&mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup_and_quotes() {
        assert_eq!(
            escape("<a href=\"x\">&'</a>"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;&lt;/a&gt;"
        );
    }

    #[test]
    fn hrefs_are_relative_and_encoded() {
        assert_eq!(href(Path::new("/tmp/out/force_x.png")), "force_x.png");
        assert_eq!(href(Path::new("a b\".png")), "a%20b%22.png");
    }
}
