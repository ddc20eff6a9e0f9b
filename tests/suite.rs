//! The robustness suite from the command line: the first scene of every committed set
//! regenerates byte for byte (the slice `make regress` runs), its shifted scenes are ordinary
//! scene files that `scenes show` draws, a bad perturbation is refused naming its field, the
//! slice's run split into shards merges into the committed reference's tables, and the merged
//! run's report.html opens in headless Chromium with a chart per factor and the contact sheet.

mod browser;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_langgrasp");

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("langgrasp-suite-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn langgrasp(args: &[&str]) -> Output {
    let out = Command::new(BIN)
        .args(args)
        .current_dir(root())
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "langgrasp {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Every file under `dir`, relative to it, sorted.
fn files(dir: &Path) -> Vec<PathBuf> {
    fn walk(dir: &Path, base: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap().flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk(&path, base, out);
            } else {
                out.push(path.strip_prefix(base).unwrap().to_path_buf());
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// Draws the first scene of every set of the default suite into a fresh folder: the slice
/// `make regress` runs.
fn generate_slice(name: &str) -> PathBuf {
    let slice = temp(name);
    langgrasp(&[
        "suite",
        "generate",
        "--scenes-per-level",
        "1",
        "--out",
        slice.to_str().unwrap(),
    ]);
    slice
}

/// The slice against the committed suite's first scenes. The whole suite (three scenes a set)
/// takes three times as long to draw, and its scenes 2 and 3 come from the same code with the
/// next scene seeds.
fn assert_slice_is_the_committed_first_scenes(slice: &Path) {
    let committed = root().join("scenes/suite");
    let first = std::ffi::OsStr::new("scene_01.json");
    let names: Vec<PathBuf> = files(&committed)
        .into_iter()
        .filter(|name| name.file_name() == Some(first))
        .collect();
    assert_eq!(files(slice), names, "the same files");
    assert!(names.len() >= 16, "{} files", names.len());
    for name in &names {
        assert_eq!(
            std::fs::read(slice.join(name)).unwrap(),
            std::fs::read(committed.join(name)).unwrap(),
            "{} differs from the committed file",
            name.display()
        );
    }
}

#[test]
fn a_folder_with_another_suite_s_scene_is_refused_before_anything_is_written() {
    let out = temp("stale");
    let stale = out.join("table/level1/scene_09.json");
    std::fs::create_dir_all(stale.parent().unwrap()).unwrap();
    std::fs::write(&stale, "{}").unwrap();
    let run = Command::new(BIN)
        .args(["suite", "generate", "--scenes-per-level", "1", "--out"])
        .arg(&out)
        .current_dir(root())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("scene_09.json"), "{stderr}");
    assert!(!out.join("level0").exists(), "nothing written");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_shifted_scene_is_drawn_and_a_bad_level_is_refused_naming_the_field() {
    let scene = root().join("scenes/suite/light/level3/scene_01.json");
    let png = temp("light3.png");
    langgrasp(&[
        "scenes",
        "show",
        scene.to_str().unwrap(),
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
    let _ = std::fs::remove_file(&png);

    let text = std::fs::read_to_string(&scene).unwrap();
    let bad = temp("bad-level");
    std::fs::create_dir_all(&bad).unwrap();
    let file = bad.join("scene_01.json");
    std::fs::write(&file, text.replace("\"level\": 3", "\"level\": 7")).unwrap();
    let out = Command::new(BIN)
        .args(["scenes", "show", file.to_str().unwrap()])
        .current_dir(root())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("perturbation.level") && stderr.contains("scene_01.json"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&bad);
}

#[test]
fn the_slice_regenerates_byte_for_byte_and_two_shards_of_it_merge_into_the_reference_s_tables() {
    let slice = generate_slice("slice");
    assert_slice_is_the_committed_first_scenes(&slice);
    let shards: Vec<PathBuf> = (0..2).map(|i| temp(&format!("shard{i}"))).collect();
    for (i, dir) in shards.iter().enumerate() {
        langgrasp(&[
            "suite",
            "run",
            "--suite",
            slice.to_str().unwrap(),
            "--method",
            "oracle",
            "--factor",
            "depth",
            "--shard",
            &format!("{i}/2"),
            "--out",
            dir.to_str().unwrap(),
        ]);
    }
    let merged = temp("merged");
    langgrasp(&[
        "suite",
        "merge",
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    let reference =
        std::fs::read_to_string(root().join("results/suite-reference/robustness.csv")).unwrap();
    let expected: Vec<&str> = reference
        .lines()
        .enumerate()
        .filter(|(i, l)| *i == 0 || l.starts_with("oracle,depth,"))
        .map(|(_, l)| l)
        .collect();
    assert_eq!(expected.len(), 5, "the header and levels 0–3");
    let got = std::fs::read_to_string(merged.join("robustness.csv")).unwrap();
    assert_eq!(got.lines().collect::<Vec<_>>(), expected);

    let page = browser::url(&merged.join("report.html"));
    let (dom, log) = browser::browse(&page, &["--dump-dom"]);
    assert!(dom.contains("data-ready=\"yes\""), "the script ran:\n{log}");
    assert!(!log.contains("Uncaught"), "{log}");
    assert!(
        dom.contains("data-charts=\"1\""),
        "a chart for depth: {dom}"
    );
    assert!(
        dom.contains("data-sheet=\"1280\""),
        "the contact sheet loaded, four half-size panels wide: {dom}"
    );
    for dir in shards.iter().chain([&merged, &slice]) {
        let _ = std::fs::remove_dir_all(dir);
    }
}
