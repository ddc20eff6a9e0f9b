//! report.html: a run's tables, a chart of each method × category's rates with their 95% Wilson
//! intervals, the method matrix, and a row per episode with its picture, filtered in the page by
//! plain JavaScript. One file beside the run's images; opened from disk, no server, no network.

use super::episode::EpisodeRecord;
use super::images::image_name;
use super::report::{Tally, categories_and_all as cells, methods_of};
use crate::metrics::wilson_interval_percent;
use std::fmt::Write;
use std::path::Path;

/// Text made safe inside HTML elements and attribute values.
pub fn escape(s: &str) -> String {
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

fn tally(episodes: &[EpisodeRecord], method: &str, c: Option<crate::objects::Category>) -> Tally {
    Tally::of(episodes, |e| {
        e.method == method && c.is_none_or(|c| e.category == c)
    })
}

fn rate_cell(hits: usize, n: usize) -> String {
    match wilson_interval_percent(hits, n) {
        Some((lo, hi)) => format!(
            "<td>{:.2}<span class=ci> [{lo:.1}, {hi:.1}]</span></td>",
            100.0 * hits as f64 / n as f64
        ),
        None => "<td></td>".into(),
    }
}

fn summary_table(episodes: &[EpisodeRecord]) -> String {
    let mut out = String::from(
        "<table id=summary><thead><tr><th>method</th><th>category</th><th>episodes</th><th>L_Auc %</th><th>G_Suc %</th></tr></thead><tbody>\n",
    );
    for m in &methods_of(episodes) {
        for c in cells() {
            let t = tally(episodes, m, c);
            let _ = writeln!(
                out,
                "<tr{}><td>{}</td><td>{}</td><td>{}</td>{}{}</tr>",
                if c.is_none() { " class=all" } else { "" },
                escape(m),
                c.map_or("all", |c| c.name()),
                t.episodes,
                rate_cell(t.localized, t.episodes),
                rate_cell(t.grasped, t.episodes)
            );
        }
    }
    out.push_str("</tbody></table>\n");
    out
}

/// Fill colours of the chart's categories, then `all`.
const BAR_COLOURS: [&str; 4] = ["#4e79a7", "#59a14f", "#e15759", "#555555"];

/// Two panels, L_Auc and G_Suc: per method a bar per category and `all`, with the 95% Wilson
/// interval as a whisker.
fn chart(episodes: &[EpisodeRecord]) -> String {
    let methods = methods_of(episodes);
    let (label_w, panel_w, bar_h, gap) = (150.0, 320.0, 9.0, 10.0);
    let group_h = 4.0 * bar_h + gap;
    let top = 40.0;
    let height = top + group_h * methods.len() as f64 + 30.0;
    let width = label_w + 2.0 * (panel_w + 40.0);
    let mut svg = format!(
        "<svg id=chart xmlns='http://www.w3.org/2000/svg' width='{width}' height='{height}' viewBox='0 0 {width} {height}' role='img' aria-label='L_Auc and G_Suc per method and category with 95% Wilson intervals'>\n"
    );
    for (p, title) in ["L_Auc %", "G_Suc %"].iter().enumerate() {
        let x0 = label_w + p as f64 * (panel_w + 40.0);
        let _ = writeln!(
            svg,
            "<text x='{}' y='14' class=panel>{title}</text>",
            x0 + panel_w / 2.0 - 25.0
        );
        for tick in [0, 25, 50, 75, 100] {
            let x = x0 + panel_w * f64::from(tick) / 100.0;
            let _ = writeln!(
                svg,
                "<line x1='{x}' y1='{}' x2='{x}' y2='{}' class=grid /><text x='{}' y='{}' class=tick>{tick}</text>",
                top - 6.0,
                height - 24.0,
                x - 8.0,
                height - 10.0
            );
        }
        for (g, m) in methods.iter().enumerate() {
            let y0 = top + g as f64 * group_h;
            if p == 0 {
                let _ = writeln!(
                    svg,
                    "<text x='{}' y='{}' class=method>{}</text>",
                    label_w - 8.0,
                    y0 + 2.0 * bar_h + 4.0,
                    escape(m)
                );
            }
            for (k, c) in cells().enumerate() {
                let t = tally(episodes, m, c);
                let hits = if p == 0 { t.localized } else { t.grasped };
                let Some((lo, hi)) = wilson_interval_percent(hits, t.episodes) else {
                    continue;
                };
                let rate = 100.0 * hits as f64 / t.episodes as f64;
                let y = y0 + k as f64 * bar_h;
                let name = c.map_or("all", |c| c.name());
                let _ = writeln!(
                    svg,
                    "<rect x='{x0}' y='{y}' width='{:.1}' height='{}' fill='{}'><title>{} {name}: {rate:.2}% [{lo:.1}, {hi:.1}] of {}</title></rect><line x1='{:.1}' y1='{:.1}' x2='{:.1}' y2='{:.1}' class=ci />",
                    panel_w * rate / 100.0,
                    bar_h - 1.5,
                    BAR_COLOURS[k],
                    escape(m),
                    t.episodes,
                    x0 + panel_w * lo / 100.0,
                    y + bar_h / 2.0 - 0.75,
                    x0 + panel_w * hi / 100.0,
                    y + bar_h / 2.0 - 0.75
                );
            }
        }
    }
    let mut x = label_w;
    for (k, c) in cells().enumerate() {
        let name = c.map_or("all", |c| c.name());
        let _ = write!(
            svg,
            "<rect x='{x}' y='22' width='10' height='10' fill='{}' /><text x='{}' y='31' class=tick>{name}</text>",
            BAR_COLOURS[k],
            x + 14.0
        );
        x += 70.0;
    }
    svg.push_str("\n</svg>\n");
    svg
}

/// The stages of each method, one column per composition key.
fn method_matrix(methods: &[(String, String)]) -> String {
    let mut keys: Vec<String> = Vec::new();
    for (_, composition) in methods {
        for part in composition.split(',') {
            if let Some((k, _)) = part.split_once('=')
                && !keys.iter().any(|x| x == k)
            {
                keys.push(k.to_string());
            }
        }
    }
    let mut out = String::from("<table id=methods><thead><tr><th>method</th>");
    for k in &keys {
        let _ = write!(out, "<th>{}</th>", escape(k));
    }
    out.push_str("</tr></thead><tbody>\n");
    for (name, composition) in methods {
        let _ = write!(out, "<tr><td>{}</td>", escape(name));
        for k in &keys {
            let v = composition
                .split(',')
                .find_map(|p| {
                    p.split_once('=')
                        .filter(|(key, _)| key == k)
                        .map(|(_, v)| v)
                })
                .unwrap_or("—");
            let _ = write!(out, "<td>{}</td>", escape(v));
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</tbody></table>\n");
    out
}

fn options(id: &str, label: &str, values: &[String]) -> String {
    let mut out = format!("<label>{label} <select id=f-{id}><option value=''>all</option>");
    for v in values {
        let _ = write!(out, "<option>{}</option>", escape(v));
    }
    out.push_str("</select></label>\n");
    out
}

fn distinct(episodes: &[EpisodeRecord], f: impl Fn(&EpisodeRecord) -> String) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for e in episodes {
        let v = f(e);
        if !out.contains(&v) {
            out.push(v);
        }
    }
    out
}

fn failure_of(e: &EpisodeRecord) -> String {
    e.failure.map_or("none".into(), |f| f.name().to_string())
}

fn episode_rows(episodes: &[EpisodeRecord], out_dir: &Path) -> String {
    let mut out = String::new();
    for e in episodes {
        let image = image_name(&e.scene, &e.instruction, &e.method);
        let picture = if out_dir.join("images").join(&image).is_file() {
            format!(
                "<a href='images/{0}'><img src='images/{0}' loading=lazy width=320 alt='{1} {2} {3}'></a>",
                escape(&image),
                escape(&e.scene),
                escape(&e.instruction),
                escape(&e.method)
            )
        } else {
            String::new()
        };
        let result = if e.grasped {
            "grasped".to_string()
        } else {
            format!(
                "{}{}",
                if e.localized { "localized; " } else { "" },
                failure_of(e)
            )
        };
        let _ = writeln!(
            out,
            "<tr data-method='{m}' data-category='{c}' data-type='{t}' data-failure='{f}' class={cls}><td>{scene} {id}</td><td>{t}</td><td>{text}</td><td>{m}</td><td>{target}</td><td>{chosen}</td><td>{result}</td><td>{detail}</td><td>{picture}</td></tr>",
            m = escape(&e.method),
            c = e.category.name(),
            t = e.kind.letter(),
            f = escape(&failure_of(e)),
            cls = if e.grasped { "ok" } else { "failed" },
            scene = escape(&e.scene),
            id = escape(&e.instruction),
            text = escape(&e.text),
            target = escape(&e.target),
            chosen = escape(e.chosen.as_deref().unwrap_or("none")),
            detail = escape(&e.detail),
        );
    }
    out
}

const STYLE: &str = "body{font:14px/1.4 system-ui,sans-serif;margin:1.5em;color:#222}table{border-collapse:collapse;margin:.5em 0 1.5em}td,th{border:1px solid #ccc;padding:2px 6px;text-align:left;vertical-align:top}tr.all td{font-weight:600;background:#f4f4f4}.ci{color:#777;font-size:90%}tr.failed td:nth-child(7){color:#b00}tr.ok td:nth-child(7){color:#070}svg text{font:11px sans-serif}svg .panel{font-weight:600}svg .method{text-anchor:end}svg line.grid{stroke:#ddd}svg line.ci{stroke:#000;stroke-width:1.5}#filters label{margin-right:1em}#errors{color:#b00}.meta{color:#555}";

const SCRIPT: &str = r#"
window.addEventListener('error', e => {
  document.getElementById('errors').textContent += 'script error: ' + e.message + '\n';
});
const keys = ['method', 'category', 'type', 'failure'];
const selects = keys.map(k => document.getElementById('f-' + k));
const rows = Array.from(document.querySelectorAll('#episodes tbody tr'));
function apply() {
  let shown = 0;
  for (const row of rows) {
    const keep = keys.every((k, i) => !selects[i].value || row.dataset[k] === selects[i].value);
    row.hidden = !keep;
    if (keep) shown += 1;
  }
  document.getElementById('shown').textContent = shown + ' of ' + rows.length + ' episodes shown';
}
// A link may choose filters: report.html#method=ingress&failure=wrong_object
for (const part of location.hash.slice(1).split('&')) {
  const [k, v] = part.split('=');
  const i = keys.indexOf(k);
  if (i >= 0) selects[i].value = decodeURIComponent(v || '');
}
selects.forEach(s => s.addEventListener('change', apply));
apply();
document.body.dataset.ready = 'yes';
"#;

/// The whole page of a run: `record` is its run.json, `out_dir` its folder (for its images).
pub fn report_html(
    episodes: &[EpisodeRecord],
    record: &serde_json::Value,
    out_dir: &Path,
) -> String {
    let methods: Vec<(String, String)> = record["methods"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|m| {
                    (
                        m["name"].as_str().unwrap_or_default().to_string(),
                        m["composition"].as_str().unwrap_or_default().to_string(),
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    let commit = record["git"]["commit"].as_str().unwrap_or("unknown");
    let mut page = format!(
        "<!doctype html>\n<html lang=en><head><meta charset=utf-8><title>langgrasp benchmark report</title><style>{STYLE}</style></head><body>\n<h1>langgrasp benchmark report</h1>\n<p class=meta>{} episodes · command <code>{}</code> · commit {}{} · MuJoCo {} · ONNX Runtime {}</p>\n<pre id=errors></pre>\n",
        episodes.len(),
        escape(record["command"].as_str().unwrap_or_default()),
        escape(commit),
        if record["git"]["dirty"] == true {
            " (uncommitted changes)"
        } else {
            ""
        },
        escape(record["mujoco"].as_str().unwrap_or_default()),
        escape(record["onnxruntime"].as_str().unwrap_or_default()),
    );
    page += "<h2>L_Auc and G_Suc per method and category (95% Wilson intervals)</h2>\n";
    page += &summary_table(episodes);
    page += &chart(episodes);
    page += "<h2>Method matrix</h2>\n";
    page += &method_matrix(&methods);
    page += "<h2>Episodes</h2>\n<div id=filters>\n";
    page += &options(
        "method",
        "method",
        &distinct(episodes, |e| e.method.clone()),
    );
    page += &options(
        "category",
        "category",
        &distinct(episodes, |e| e.category.name().to_string()),
    );
    let mut types = distinct(episodes, |e| e.kind.letter().to_string());
    types.sort();
    page += &options("type", "type", &types);
    let mut failures = distinct(episodes, failure_of);
    failures.sort();
    page += &options("failure", "failure", &failures);
    page += "</div>\n<p id=shown></p>\n<table id=episodes><thead><tr><th>episode</th><th>type</th><th>instruction</th><th>method</th><th>target</th><th>chosen</th><th>result</th><th>detail</th><th>picture</th></tr></thead><tbody>\n";
    page += &episode_rows(episodes, out_dir);
    page += "</tbody></table>\n<script>";
    page += SCRIPT;
    page += "</script>\n</body></html>\n";
    page
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_covers_markup_and_quotes() {
        assert_eq!(
            escape("<a href='x'>&\"</a>"),
            "&lt;a href=&#39;x&#39;&gt;&amp;&quot;&lt;/a&gt;"
        );
    }

    #[test]
    fn the_matrix_has_a_column_per_key_and_a_dash_where_a_method_has_none() {
        let m = method_matrix(&[
            ("a".into(), "grounding=oracle,crop=mask".into()),
            ("b".into(), "proposals=learned,grounding=learned".into()),
        ]);
        assert!(
            m.contains("<th>grounding</th><th>crop</th><th>proposals</th>"),
            "{m}"
        );
        assert!(
            m.contains("<tr><td>a</td><td>oracle</td><td>mask</td><td>—</td></tr>"),
            "{m}"
        );
    }
}
