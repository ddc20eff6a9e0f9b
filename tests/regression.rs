//! Regression mode: `compare`'s exit statuses on the committed reference, shards merged into
//! the tables of an unsharded run, a run killed while its first or second scene runs and resumed
//! to the same tables, and folders of other runs refused.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_langgrasp");
/// The tables that must not depend on how a run was split, stopped or resumed.
const TABLES: [&str; 4] = ["episodes.csv", "summary.csv", "table.md", "table.csv"];

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "langgrasp-regression-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn langgrasp(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

fn reference() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("results/reference")
}

/// Edits the first failed episode of `method` in `dir`'s episodes.csv to grasped; gives its
/// scene and instruction.
fn edit_first_failure_to_grasped(dir: &Path, method: &str) -> (String, String) {
    let path = dir.join("episodes.csv");
    let csv = std::fs::read_to_string(&path).unwrap();
    let mut lines: Vec<String> = csv.lines().map(String::from).collect();
    let header: Vec<String> = lines[0].split(',').map(String::from).collect();
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let (method_col, grasped_col, failure_col) = (col("method"), col("grasped"), col("failure"));
    let localized_col = col("localized");
    for line in lines.iter_mut().skip(1) {
        // The committed texts of this method's failures carry no quoted commas before `detail`.
        let mut fields: Vec<String> = line.split(',').map(String::from).collect();
        if line.contains('"') || fields[method_col] != method || fields[grasped_col] != "0" {
            continue;
        }
        fields[grasped_col] = "1".into();
        fields[localized_col] = "1".into();
        fields[failure_col] = String::new();
        let found = (fields[0].clone(), fields[1].clone());
        *line = fields.join(",");
        std::fs::write(&path, lines.join("\n") + "\n").unwrap();
        return found;
    }
    panic!("{method} has no failed episode to edit");
}

#[test]
fn a_reference_edited_from_failed_to_grasped_fails_the_check_and_names_the_episode() {
    let (run, edited) = (temp("run"), temp("edited"));
    copy_dir(&reference(), &run);
    copy_dir(&reference(), &edited);
    let same = langgrasp(&[
        "compare",
        run.to_str().unwrap(),
        reference().to_str().unwrap(),
    ]);
    assert_eq!(same.status.code(), Some(0), "{}", text(&same));
    assert!(text(&same).contains("**PASSED**: no episode got worse"));
    assert!(run.join("compare.md").is_file());

    // ours-bbox: the reference's ours-mask has grasped every episode since commit 80d7cd7.
    let (scene, instruction) = edit_first_failure_to_grasped(&edited, "ours-bbox");
    let out = langgrasp(&["compare", run.to_str().unwrap(), edited.to_str().unwrap()]);
    let said = text(&out);
    assert_eq!(out.status.code(), Some(1), "{said}");
    assert!(said.contains("**FAILED**: 1 episode got worse"), "{said}");
    let row = format!("| {scene} | {instruction} | ours-bbox |");
    let worse = said.split("## Episodes that got better").next().unwrap();
    assert!(worse.contains(&row), "names {row}: {said}");
    let compare_md = std::fs::read_to_string(run.join("compare.md")).unwrap();
    assert!(compare_md.contains(&row));

    // One flip in 78 is 1.3% of the mug cell (or more of a smaller one): a 50% tolerance passes.
    let tolerant = langgrasp(&[
        "compare",
        run.to_str().unwrap(),
        edited.to_str().unwrap(),
        "--tolerance",
        "50",
    ]);
    assert_eq!(tolerant.status.code(), Some(0), "{}", text(&tolerant));
}

/// Edits REF's run.json with `edit`; gives the folder.
fn reference_with_run_json(name: &str, edit: impl Fn(&mut serde_json::Value)) -> PathBuf {
    let dir = temp(name);
    copy_dir(&reference(), &dir);
    let path = dir.join("run.json");
    let mut record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    edit(&mut record);
    std::fs::write(&path, serde_json::to_string_pretty(&record).unwrap()).unwrap();
    dir
}

#[test]
fn a_reference_of_other_methods_scenes_or_versions_is_unusable() {
    let run = temp("unusable-run");
    copy_dir(&reference(), &run);
    let other_methods = reference_with_run_json("other-methods", |r| {
        r["identity"]["methods"][0]["name"] = "my-method".into();
    });
    let other_scene = reference_with_run_json("other-scene", |r| {
        r["identity"]["scenes"][3]["seed"] = 7.into();
    });
    let other_model = reference_with_run_json("other-model", |r| {
        r["identity"]["versions"]["models"]["models/pose.onnx"] = "0".repeat(64).into();
    });
    let no_identity = reference_with_run_json("no-identity", |r| {
        r.as_object_mut().unwrap().remove("identity");
    });
    let compare = |reference: &Path, extra: &[&str]| {
        let mut args = vec![
            "compare",
            run.to_str().unwrap(),
            reference.to_str().unwrap(),
        ];
        args.extend(extra);
        langgrasp(&args)
    };
    for (reference, words) in [
        (&other_methods, "my-method"),
        (&other_scene, "scene_04 differs"),
        (&other_model, "models/pose.onnx differs"),
        (&no_identity, "older langgrasp"),
    ] {
        let out = compare(reference, &[]);
        assert_eq!(out.status.code(), Some(2), "{}", text(&out));
        assert!(text(&out).contains(words), "{words}: {}", text(&out));
    }
    let allowed = compare(&other_model, &["--allow-version-change"]);
    assert_eq!(allowed.status.code(), Some(0), "{}", text(&allowed));
    assert!(text(&allowed).contains("Versions differ (allowed by --allow-version-change)"));
}

/// Three committed scenes cut to their first three instructions: a small run of real episodes.
fn small_scenes() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = temp("scenes");
        std::fs::create_dir_all(&dir).unwrap();
        for name in ["scene_02", "scene_05", "scene_09"] {
            let from = langgrasp::scene::default_dir().join(format!("{name}.json"));
            let mut scene: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(from).unwrap()).unwrap();
            scene["instructions"].as_array_mut().unwrap().truncate(3);
            std::fs::write(
                dir.join(format!("{name}.json")),
                serde_json::to_string_pretty(&scene).unwrap(),
            )
            .unwrap();
        }
        dir
    })
}

/// `bench` on the small scenes with `methods` into `out`, then `extra`.
fn small_bench<'a>(methods: &[&'a str], out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["bench", "--scenes", small_scenes().to_str().unwrap()];
    for m in methods {
        args.extend(["--method", m]);
    }
    args.extend(["--out", out.to_str().unwrap()]);
    args.extend(extra);
    args
}

/// The small run's arguments: `oracle` and `ours-mask`.
fn bench_args<'a>(out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    small_bench(&["oracle", "ours-mask"], out, extra)
}

/// The small scenes with `oracle` alone: another run than [`bench_args`]'s.
fn oracle_only<'a>(out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    small_bench(&["oracle"], out, extra)
}

/// The small run, whole and uninterrupted.
fn whole_run() -> &'static PathBuf {
    static RUN: OnceLock<PathBuf> = OnceLock::new();
    RUN.get_or_init(|| {
        let out = temp("whole");
        let done = langgrasp(&bench_args(&out, &["--jobs", "1"]));
        assert!(done.status.success(), "{}", text(&done));
        out
    })
}

fn assert_same_tables(a: &Path, b: &Path) {
    for file in TABLES {
        let read = |d: &Path| std::fs::read_to_string(d.join(file)).unwrap();
        assert_eq!(
            read(a),
            read(b),
            "{file} of {} and {}",
            a.display(),
            b.display()
        );
    }
}

#[test]
fn two_shards_merged_write_the_tables_of_the_unsharded_run() {
    let whole = whole_run();
    let shards: Vec<PathBuf> = (0..2).map(|i| temp(&format!("shard{i}"))).collect();
    for (i, dir) in shards.iter().enumerate() {
        let shard = format!("{i}/2");
        let out = langgrasp(&bench_args(dir, &["--shard", &shard]));
        assert!(out.status.success(), "{}", text(&out));
    }
    let count = |d: &Path| std::fs::read_dir(d.join("episodes")).unwrap().count();
    assert_eq!(count(&shards[0]) + count(&shards[1]), 3, "every scene once");
    assert!(count(&shards[0]) >= 1 && count(&shards[1]) >= 1);
    let merged = temp("merged");
    let missing = langgrasp(&[
        "merge",
        shards[0].to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert!(!missing.status.success());
    assert!(
        text(&missing).contains("in none of the folders (it falls to shard 1/2)"),
        "{}",
        text(&missing)
    );
    let out = langgrasp(&[
        "merge",
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    assert_same_tables(whole, &merged);
    // The merged folder is a whole run: it compares with the unsharded one as equal.
    let check = langgrasp(&["compare", merged.to_str().unwrap(), whole.to_str().unwrap()]);
    assert_eq!(check.status.code(), Some(0), "{}", text(&check));
}

/// Kills `bench` on the small scenes into `out` once `finished` of its three scenes are on disk
/// (0: once its plan is), and checks that the folder holds a run cut short there.
fn kill_after_scenes(out: &Path, finished: usize) {
    let mut child = Command::new(BIN)
        .args(bench_args(out, &["--jobs", "1"]))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Scene files are written whole through a temporary `.part` name: count the finished ones.
    let scenes_done = || {
        std::fs::read_dir(out.join("episodes")).map_or(0, |d| {
            d.flatten()
                .filter(|e| e.path().extension().is_some_and(|x| x == "json"))
                .count()
        })
    };
    let started = Instant::now();
    while !(out.join(langgrasp::bench::store::PLAN_FILE).exists() && scenes_done() >= finished) {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it could be killed"
        );
        assert!(started.elapsed() < Duration::from_secs(300), "no progress");
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(scenes_done(), finished, "killed after {finished} scenes");
    assert!(
        !out.join("episodes.csv").exists(),
        "the tables were not written"
    );
}

#[test]
fn a_run_killed_before_or_between_scenes_resumes_to_the_uninterrupted_tables() {
    let whole = whole_run();
    for finished in [0, 1] {
        let out = temp(&format!("killed-after-{finished}"));
        kill_after_scenes(&out, finished);
        let resumed = langgrasp(&bench_args(&out, &[]));
        assert!(resumed.status.success(), "{}", text(&resumed));
        assert_same_tables(whole, &out);
    }
}

#[test]
fn bench_check_passes_against_its_own_reference_and_refuses_another_before_running() {
    let whole = whole_run();
    let out = temp("checked");
    let passed = langgrasp(&bench_args(&out, &["--check", whole.to_str().unwrap()]));
    assert_eq!(passed.status.code(), Some(0), "{}", text(&passed));
    assert!(out.join("compare.md").is_file());
    let refused = temp("refused");
    let other = langgrasp(&oracle_only(
        &refused,
        &["--check", whole.to_str().unwrap()],
    ));
    assert_eq!(other.status.code(), Some(2), "{}", text(&other));
    assert!(
        text(&other).contains("methods oracle vs oracle,ours-mask"),
        "{}",
        text(&other)
    );
    assert!(!refused.exists(), "nothing is run or written");
}

#[test]
fn a_folder_of_another_run_or_command_is_refused() {
    let whole = whole_run();
    let other = langgrasp(&oracle_only(whole, &[]));
    assert!(!other.status.success());
    assert!(
        text(&other).contains("holds another run (methods oracle vs oracle,ours-mask)"),
        "{}",
        text(&other)
    );
    let foreign = temp("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("meta.json"), "{}").unwrap();
    let out = langgrasp(&bench_args(&foreign, &[]));
    assert!(!out.status.success());
    assert!(
        text(&out).contains("holds meta.json but no plan.json"),
        "{}",
        text(&out)
    );
}
