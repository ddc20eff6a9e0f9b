//! The source's layers (docs/layers.md) kept true: no file of `src/` imports another in a loop,
//! no module imports one of a higher layer, and only `src/sim/` names mujoco-rs.
//!
//! Imports are read from the text: every `crate::…` and `super::…` path outside comments,
//! resolved to the file that defines it. A name a folder's `mod.rs` re-exports
//! (`pub use child::Name`) resolves to the child's file, and those re-exports are the folder's
//! contents page, not imports of its own.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers, lowest first; a module may import its own layer's and lower ones.
const LAYERS: [&[&str]; 11] = [
    &[
        "files", "parallel", "stats", "timing", "native", "geometry", "imaging",
    ],
    &["sim"],
    &["robot"],
    &["objects"],
    &["metrics"],
    &["scene"],
    &["perception"],
    &["grasp"],
    &["method"],
    &["dataset"],
    &["bench"],
];
/// Above every layer: the command line.
const TOP: [&str; 3] = ["cli", "main", "lib"];

type Module = Vec<String>;

struct Source {
    /// Module path of each file (`perception::pose::net`), and the file.
    files: BTreeMap<Module, PathBuf>,
    /// Per folder module, the names its mod.rs re-exports and the child that defines each.
    reexports: BTreeMap<Module, BTreeMap<String, String>>,
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn module_of(file: &Path) -> Module {
    let rel = file.strip_prefix(src()).unwrap().with_extension("");
    let mut parts: Module = rel
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    if parts.last().is_some_and(|l| l == "mod") {
        parts.pop();
    }
    parts
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The text without comments (line, block and doc comments).
fn code(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find("//").into_iter().chain(rest.find("/*")).min() {
        out.push_str(&rest[..i]);
        rest = if rest[i..].starts_with("//") {
            &rest[i + rest[i..].find('\n').unwrap_or(rest.len() - i)..]
        } else {
            &rest[i + rest[i..].find("*/").map_or(rest.len() - i, |e| e + 2)..]
        };
    }
    out.push_str(rest);
    out
}

/// The statements `pub use child::…;` of a mod.rs, as (child, the names it re-exports).
fn contents_page(code: &str) -> Vec<(String, Vec<String>)> {
    let mut out = Vec::new();
    for statement in code.split(';') {
        let s = statement.trim();
        let Some(path) = s.strip_prefix("pub use ") else {
            continue;
        };
        let path = path.trim_start_matches("self::");
        let Some((child, names)) = path.split_once("::") else {
            continue;
        };
        let names = names.trim().trim_start_matches('{').trim_end_matches('}');
        let names = names
            .split(',')
            .map(|n| n.split(" as ").last().unwrap().trim().to_string())
            .filter(|n| !n.is_empty())
            .collect();
        out.push((child.trim().to_string(), names));
    }
    out
}

fn read_source() -> Source {
    let mut paths = Vec::new();
    rust_files(&src(), &mut paths);
    let files: BTreeMap<Module, PathBuf> = paths.into_iter().map(|p| (module_of(&p), p)).collect();
    let mut reexports = BTreeMap::new();
    for (module, path) in &files {
        if path.ends_with("mod.rs") {
            let page = contents_page(&code(&std::fs::read_to_string(path).unwrap()));
            let names = page
                .into_iter()
                .flat_map(|(child, names)| names.into_iter().map(move |n| (n, child.clone())))
                .collect();
            reexports.insert(module.clone(), names);
        }
    }
    Source { files, reexports }
}

/// Every path written in `code` from the crate root (`crate::a::b`, `super::c`), with the
/// groups of `use a::{b, c::{d}}` spelled out.
fn paths_in(code: &str, me: &Module) -> Vec<Module> {
    let mut out = Vec::new();
    let bytes = code.as_bytes();
    let mut i = 0;
    while i < code.len() {
        let rest = &code[i..];
        let starts_word = i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_');
        let root = if !starts_word {
            None
        } else if rest.starts_with("crate::") {
            Some((Vec::new(), "crate::".len()))
        } else if rest.starts_with("super::") {
            // `super` is the module above this one, whether a file or a folder's mod.rs.
            let mut base = me.clone();
            let mut len = 0;
            let mut r = rest;
            while let Some(more) = r.strip_prefix("super::") {
                base.pop();
                len += "super::".len();
                r = more;
            }
            Some((base, len))
        } else {
            None
        };
        match root {
            Some((base, len)) => {
                let (tree, used) = path_tree(&code[i + len..]);
                for path in tree {
                    let mut full = base.clone();
                    full.extend(path);
                    out.push(full);
                }
                i += len + used.max(1);
            }
            None => i += rest.chars().next().map_or(1, char::len_utf8),
        }
    }
    out
}

/// The paths of a use tree at the start of `text` (`a::b`, `a::{b, c::d}`), and its length.
fn path_tree(text: &str) -> (Vec<Module>, usize) {
    let mut segment = Vec::new();
    let mut at = 0;
    let chars: Vec<char> = text.chars().collect();
    let mut word = String::new();
    while at < chars.len() {
        let c = chars[at];
        if c.is_alphanumeric() || c == '_' {
            word.push(c);
            at += 1;
        } else if chars[at..].starts_with(&[':', ':']) {
            segment.push(std::mem::take(&mut word));
            at += 2;
            if chars.get(at) == Some(&'{') {
                let mut depth = 0;
                let start = at + 1;
                let mut end = start;
                for (k, ch) in chars.iter().enumerate().skip(at) {
                    match ch {
                        '{' => depth += 1,
                        '}' => {
                            depth -= 1;
                            if depth == 0 {
                                end = k;
                                break;
                            }
                        }
                        _ => {}
                    }
                }
                let inner: String = chars[start..end].iter().collect();
                let mut paths = Vec::new();
                for part in split_top_level(&inner) {
                    let (sub, _) = path_tree(part.trim());
                    for p in sub {
                        let mut full = segment.clone();
                        full.extend(p);
                        paths.push(full);
                    }
                }
                let used: usize = chars[..=end].iter().map(|c| c.len_utf8()).sum();
                return (paths, used);
            }
        } else {
            break;
        }
    }
    if !word.is_empty() && word != "self" && word != "*" {
        segment.push(word);
    }
    let used: usize = chars[..at].iter().map(|c| c.len_utf8()).sum();
    (vec![segment], used)
}

fn split_top_level(inner: &str) -> Vec<&str> {
    let (mut parts, mut depth, mut start) = (Vec::new(), 0, 0);
    for (k, c) in inner.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&inner[start..k]);
                start = k + 1;
            }
            _ => {}
        }
    }
    parts.push(&inner[start..]);
    parts
}

impl Source {
    /// The file a path names: its longest module prefix, through a folder's re-exports.
    fn file_of(&self, path: &[String]) -> Option<Module> {
        let mut module = (0..=path.len())
            .rev()
            .map(|k| path[..k].to_vec())
            .find(|m| self.files.contains_key(m))?;
        while let Some(name) = path.get(module.len()) {
            let Some(child) = self.reexports.get(&module).and_then(|r| r.get(name)) else {
                break;
            };
            let mut next = module.clone();
            next.push(child.clone());
            if !self.files.contains_key(&next) {
                break;
            }
            module = next;
        }
        Some(module)
    }

    /// Each file's imports of other files.
    fn imports(&self) -> BTreeMap<Module, BTreeSet<Module>> {
        let mut graph = BTreeMap::new();
        for (me, path) in &self.files {
            let mut text = code(&std::fs::read_to_string(path).unwrap());
            if path.ends_with("mod.rs") {
                // The contents page's re-exports are the folder's table, not its imports.
                text = text
                    .split(';')
                    .filter(|s| !s.trim_start().starts_with("pub use "))
                    .collect::<Vec<_>>()
                    .join(";");
            }
            let targets: BTreeSet<Module> = paths_in(&text, me)
                .iter()
                .filter_map(|p| self.file_of(p))
                .filter(|t| t != me && !t.is_empty())
                .collect();
            graph.insert(me.clone(), targets);
        }
        graph
    }
}

/// The strongly connected groups of more than one file (Tarjan).
fn cycles(graph: &BTreeMap<Module, BTreeSet<Module>>) -> Vec<Vec<Module>> {
    struct Walk<'a> {
        graph: &'a BTreeMap<Module, BTreeSet<Module>>,
        index: BTreeMap<&'a Module, usize>,
        low: BTreeMap<&'a Module, usize>,
        stack: Vec<&'a Module>,
        found: Vec<Vec<Module>>,
    }
    fn visit<'a>(w: &mut Walk<'a>, v: &'a Module) {
        let n = w.index.len();
        w.index.insert(v, n);
        w.low.insert(v, n);
        w.stack.push(v);
        for u in w.graph.get(v).into_iter().flatten() {
            if !w.index.contains_key(u) {
                visit(w, u);
                let l = w.low[u].min(w.low[v]);
                w.low.insert(v, l);
            } else if w.stack.contains(&u) {
                let l = w.index[u].min(w.low[v]);
                w.low.insert(v, l);
            }
        }
        if w.low[v] == w.index[v] {
            let mut group = Vec::new();
            while let Some(u) = w.stack.pop() {
                group.push(u.clone());
                if u == v {
                    break;
                }
            }
            if group.len() > 1 {
                w.found.push(group);
            }
        }
    }
    let mut w = Walk {
        graph,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        found: Vec::new(),
    };
    for v in graph.keys() {
        if !w.index.contains_key(v) {
            visit(&mut w, v);
        }
    }
    w.found
}

fn layer_of(module: &Module) -> usize {
    let top = module.first().map_or("lib", String::as_str);
    LAYERS
        .iter()
        .position(|l| l.contains(&top))
        .or_else(|| TOP.contains(&top).then_some(LAYERS.len()))
        .unwrap_or_else(|| panic!("src/{top} is in no layer: add it to LAYERS and docs/layers.md"))
}

fn name(m: &Module) -> String {
    m.join("::")
}

#[test]
fn no_file_of_src_imports_another_in_a_loop() {
    let graph = read_source().imports();
    let found: Vec<String> = cycles(&graph)
        .iter()
        .map(|g| g.iter().map(name).collect::<Vec<_>>().join(" ↔ "))
        .collect();
    assert!(found.is_empty(), "import cycles between files: {found:#?}");
}

#[test]
fn no_module_imports_a_higher_layer() {
    let graph = read_source().imports();
    let mut upward = Vec::new();
    for (from, targets) in &graph {
        for to in targets {
            if layer_of(to) > layer_of(from) {
                upward.push(format!("{} → {}", name(from), name(to)));
            }
        }
    }
    assert!(upward.is_empty(), "imports of a higher layer: {upward:#?}");
}

#[test]
fn only_the_simulator_names_mujoco_rs() {
    let mut paths = Vec::new();
    rust_files(&src(), &mut paths);
    let outside: Vec<String> = paths
        .iter()
        .filter(|p| !p.starts_with(src().join("sim")))
        .filter(|p| code(&std::fs::read_to_string(p).unwrap()).contains("mujoco_rs"))
        .map(|p| p.display().to_string())
        .collect();
    assert!(
        outside.is_empty(),
        "mujoco_rs outside src/sim/: {outside:?}"
    );
}

/// The robustness suite is a test set: what makes training data (`dataset/`, whose renders and
/// instructions `make train` learns from) and the training crate reach none of its shifts.
#[test]
fn training_data_reaches_none_of_the_robustness_suite() {
    let graph = read_source().imports();
    let suite: [Module; 4] = [
        vec!["scene".into(), "perturb".into()],
        vec!["scene".into(), "reword".into()],
        vec!["scene".into(), "distract".into()],
        vec!["bench".into(), "suite".into()],
    ];
    let mut reached: BTreeSet<&Module> = graph.keys().filter(|m| m[0] == "dataset").collect();
    assert!(!reached.is_empty(), "src/dataset/ has files");
    let mut todo: Vec<&Module> = reached.iter().copied().collect();
    while let Some(m) = todo.pop() {
        for next in graph.get(m).into_iter().flatten() {
            if reached.insert(next) {
                todo.push(next);
            }
        }
    }
    for s in &suite {
        assert!(graph.contains_key(s), "{} exists", name(s));
        assert!(
            !reached.contains(s),
            "training data reaches {}: the suite's shifts must not be trained on",
            name(s)
        );
    }
    let mut train_files = Vec::new();
    rust_files(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("train/src"),
        &mut train_files,
    );
    assert!(!train_files.is_empty());
    for f in train_files {
        let text = code(&std::fs::read_to_string(&f).unwrap());
        assert!(
            ![
                "perturb",
                "suite",
                "reword",
                "wording-lexicon",
                "wording_lexicon"
            ]
            .iter()
            .any(|w| text.contains(w)),
            "{} names the robustness suite",
            f.display()
        );
    }
}

#[test]
fn the_reader_sees_groups_re_exports_and_cycles() {
    let me: Module = vec!["a".into(), "b".into()];
    let paths = paths_in("use crate::x::{y::{Z, W}, v};\nlet _ = super::c::d();", &me);
    let spelled: Vec<String> = paths.iter().map(name).collect();
    assert_eq!(spelled, ["x::y::Z", "x::y::W", "x::v", "a::c::d"]);
    assert_eq!(code("a // crate::x\nb /* crate::y */ c"), "a \nb  c");
    let page = contents_page("pub use net::{Net, load as open};\npub use self::head::Head;");
    assert_eq!(
        page,
        [
            (
                "net".to_string(),
                vec!["Net".to_string(), "open".to_string()]
            ),
            ("head".to_string(), vec!["Head".to_string()])
        ]
    );
    let m = |s: &str| -> Module { s.split("::").map(String::from).collect() };
    let graph = BTreeMap::from([
        (m("a"), BTreeSet::from([m("b")])),
        (m("b"), BTreeSet::from([m("a")])),
        (m("c"), BTreeSet::from([m("a")])),
    ]);
    assert_eq!(cycles(&graph).len(), 1);
}
