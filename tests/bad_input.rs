//! The bad-input table of docs/reliability.md: one test per row, each through the command line
//! as a user meets it. An input the run cannot go on with is one line naming the file, field or
//! argument, exit 1, and nothing written; an instruction or a scene the run can go on with is a
//! recorded failure with its reason, and the run finishes.

mod common;

use common::assert_one_line_naming;
use langgrasp::bench::csv_rows::{EpisodeRow, read_rows};
use std::path::{Path, PathBuf};

fn langgrasp(args: &[&str]) -> (i32, String) {
    common::langgrasp(args, &[])
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("langgrasp-bad-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn scene_01() -> serde_json::Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/scene_01.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A scenes folder holding scene 1 with `edit` applied.
fn scenes_with(name: &str, edit: impl Fn(&mut serde_json::Value)) -> PathBuf {
    let mut scene = scene_01();
    edit(&mut scene);
    scenes_of_text(name, &serde_json::to_string_pretty(&scene).unwrap())
}

fn scenes_of_text(name: &str, text: &str) -> PathBuf {
    let dir = scratch(name).join("scenes");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("scene_01.json"), text).unwrap();
    dir
}

/// Runs `bench ARGS --scenes SCENES --out OUT` (OUT beside SCENES): the exit code, stderr and OUT.
fn bench(scenes: &Path, args: &[&str]) -> (i32, String, PathBuf) {
    let out = scenes.with_file_name("out");
    let mut all = vec![
        "bench",
        "--scenes",
        scenes.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    all.extend_from_slice(args);
    let (code, stderr) = langgrasp(&all);
    (code, stderr, out)
}

/// `langgrasp ARGS` fails with exit 1 and one line naming `needles`.
fn refused(args: &[&str], needles: &[&str]) {
    let (code, stderr) = langgrasp(args);
    assert_eq!(code, 1, "{stderr}");
    assert_one_line_naming(&stderr, needles);
}

/// `bench ARGS --scenes SCENES --out OUT` fails with one line naming `needles`, exit 1, and no
/// results folder.
fn bench_refuses(scenes: &Path, args: &[&str], needles: &[&str]) {
    let (code, stderr, out) = bench(scenes, args);
    assert_eq!(code, 1, "{stderr}");
    assert_one_line_naming(&stderr, needles);
    assert!(!out.exists(), "a results folder was written");
}

/// Runs `bench ARGS` on `scenes` to the end and returns its episodes.csv rows.
fn bench_records(scenes: &Path, args: &[&str]) -> Vec<EpisodeRow> {
    let (code, stderr, out) = bench(scenes, args);
    assert_eq!(code, 0, "{stderr}");
    read_rows(&std::fs::read_to_string(out.join("episodes.csv")).unwrap()).unwrap()
}

fn one_instruction(v: &mut serde_json::Value, text: &str) {
    let mut first = v["instructions"][0].clone();
    first["text"] = text.into();
    v["instructions"] = serde_json::json!([first]);
}

#[test]
fn a_truncated_scene_file() {
    let scenes = scenes_of_text("truncated", "{\"version\": 2, \"seed\": ");
    bench_refuses(&scenes, &[], &["scene_01.json", "line 1"]);
}

#[test]
fn an_object_the_library_lacks() {
    let scenes = scenes_with("unknown-object", |v| {
        v["objects"][2]["object"] = "mug_bench_99".into()
    });
    bench_refuses(
        &scenes,
        &[],
        &["scene_01.json", "objects[2].object", "mug_bench_99"],
    );
}

#[test]
fn a_target_that_is_not_in_the_scene() {
    let scenes = scenes_with("target", |v| v["instructions"][0]["target"] = "o9".into());
    bench_refuses(&scenes, &[], &["instructions[0].target", "`o9`"]);
}

#[test]
fn two_objects_in_one_place() {
    let scenes = scenes_with("overlap", |v| {
        for axis in 0..2 {
            v["objects"][1]["pose"]["position"][axis] =
                v["objects"][0]["pose"]["position"][axis].clone();
        }
    });
    bench_refuses(&scenes, &[], &["objects[1].pose", "overlaps `o1`"]);
}

#[test]
fn an_object_floating_20_cm_above_the_table() {
    let scenes = scenes_with("floating", |v| {
        let z = v["objects"][0]["pose"]["position"][2].as_f64().unwrap();
        v["objects"][0]["pose"]["position"][2] = (z + 0.2).into();
    });
    bench_refuses(
        &scenes,
        &[],
        &["objects[0].pose", "20.0 cm above the table top"],
    );
}

#[test]
fn an_object_sunk_into_the_table() {
    let scenes = scenes_with("sunk", |v| {
        let z = v["objects"][0]["pose"]["position"][2].as_f64().unwrap();
        v["objects"][0]["pose"]["position"][2] = (z - 0.05).into();
    });
    bench_refuses(
        &scenes,
        &[],
        &["objects[0].pose", "5.0 cm into the table top"],
    );
}

#[test]
fn an_object_off_the_table() {
    let scenes = scenes_with("off", |v| {
        v["objects"][0]["pose"]["position"][0] = 2.0.into()
    });
    bench_refuses(&scenes, &[], &["objects[0].pose", "off the table top"]);
}

#[test]
fn a_number_too_large_for_a_float() {
    let text = serde_json::to_string_pretty(&scene_01()).unwrap().replacen(
        "\"position\": [\n",
        "\"position\": [\n 1e999,",
        1,
    );
    let scenes = scenes_of_text("huge-number", &text);
    bench_refuses(&scenes, &[], &["scene_01.json", "number out of range"]);
}

#[test]
fn a_quaternion_that_is_not_unit() {
    let scenes = scenes_with("quaternion", |v| {
        v["objects"][0]["pose"]["quaternion_wxyz"] = serde_json::json!([0.0, 0.0, 0.0, 0.0])
    });
    bench_refuses(&scenes, &[], &["objects[0].pose", "unit quaternion"]);
}

#[test]
fn an_empty_scenes_folder() {
    let scenes = scratch("empty").join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    bench_refuses(&scenes, &[], &["has no scene_*.json files"]);
}

#[test]
fn zero_jobs() {
    let scenes = scenes_with("jobs", |_| {});
    bench_refuses(&scenes, &["--jobs", "0"], &["--jobs"]);
}

#[test]
fn an_unknown_method() {
    let scenes = scenes_with("method", |_| {});
    bench_refuses(&scenes, &["--method", "oracel"], &["oracel", "oracle"]);
}

#[test]
fn an_out_folder_that_cannot_be_made() {
    let scenes = scenes_with("unwritable", |_| {});
    refused(
        &[
            "bench",
            "--scenes",
            scenes.to_str().unwrap(),
            "--method",
            "oracle",
            "--out",
            "/proc/langgrasp-results",
        ],
        &["/proc/langgrasp-results"],
    );
}

/// Scene 1 with the one instruction `text`: both grounders that read it record `no_match`
/// with `why` in the detail.
fn recorded_no_match(name: &str, text: &str, why: &str) {
    let scenes = scenes_with(name, |v| one_instruction(v, text));
    for row in bench_records(&scenes, &["--method", "ours-mask", "--method", "ingress"]) {
        assert_eq!(row.failure, "no_match", "{row:?}");
        assert!(row.detail.contains(why), "{row:?}");
    }
}

#[test]
fn an_empty_instruction_is_a_recorded_no_match() {
    recorded_no_match("empty-instruction", "", "has no words");
}

#[test]
fn an_emoji_only_instruction_is_a_recorded_no_match() {
    recorded_no_match("emoji", "🍺🍺 🥤", "has no words");
}

#[test]
fn an_instruction_naming_a_category_the_library_lacks_is_a_recorded_no_match() {
    recorded_no_match("banana", "Hand me the banana", "banana");
}

#[test]
fn a_10000_character_instruction_is_cut_to_the_encoders_window_and_says_so() {
    let long = "please hand me the tall cup on the left ".repeat(250);
    assert!(long.len() >= 10_000);
    let scenes = scenes_with("long", |v| one_instruction(v, &long));
    let rows = bench_records(&scenes, &["--method", "ours-mask"]);
    assert_eq!(rows.len(), 1);
    assert!(
        rows[0].detail.contains("the language model read its first"),
        "{}",
        rows[0].detail
    );
}

#[test]
fn a_target_no_arm_can_reach_is_a_recorded_unreachable() {
    // o1 at the far edge of the table, in view, beyond both arms.
    let scenes = scenes_with("unreachable", |v| {
        v["objects"][0]["pose"]["position"][0] = 1.08.into();
        v["objects"][0]["pose"]["position"][1] = 0.0.into();
        let first = v["instructions"][0].clone();
        v["instructions"] = serde_json::json!([first]);
    });
    let rows = bench_records(&scenes, &["--method", "oracle"]);
    assert!(rows[0].localized, "{:?}", rows[0]);
    assert_eq!(rows[0].failure, "unreachable", "{:?}", rows[0]);
    assert!(rows[0].detail.contains("reaches"), "{:?}", rows[0]);
}

/// The byte ranges of the float initializers' raw data in an ONNX file (ModelProto field 7 is
/// the graph, GraphProto field 5 its initializers, TensorProto field 2 the data type, 1 =
/// float, and field 9 the raw data).
fn float_initializer_data(bytes: &[u8]) -> Vec<std::ops::Range<usize>> {
    fn varint(b: &[u8], at: &mut usize) -> u64 {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let byte = b[*at];
            *at += 1;
            v |= u64::from(byte & 0x7f) << shift;
            if byte & 0x80 == 0 {
                break;
            }
        }
        v
    }
    /// (field, wire type, range of a length-delimited payload) of each field in `range`.
    fn fields(b: &[u8], range: std::ops::Range<usize>) -> Vec<(u64, u64, std::ops::Range<usize>)> {
        let mut at = range.start;
        let mut out = Vec::new();
        while at < range.end {
            let key = varint(b, &mut at);
            let (field, wire) = (key >> 3, key & 7);
            let start = at;
            match wire {
                0 => {
                    varint(b, &mut at);
                }
                1 => at += 8,
                2 => {
                    let len = varint(b, &mut at) as usize;
                    out.push((field, wire, at..at + len));
                    at += len;
                    continue;
                }
                5 => at += 4,
                _ => panic!("wire type {wire} in an ONNX file"),
            }
            out.push((field, wire, start..at));
        }
        out
    }
    let mut ranges = Vec::new();
    for (_, _, graph) in fields(bytes, 0..bytes.len())
        .into_iter()
        .filter(|f| f.0 == 7 && f.1 == 2)
    {
        for (_, _, tensor) in fields(bytes, graph)
            .into_iter()
            .filter(|f| f.0 == 5 && f.1 == 2)
        {
            let parts = fields(bytes, tensor);
            let is_float = parts
                .iter()
                .any(|(f, w, r)| *f == 2 && *w == 0 && varint(bytes, &mut r.start.clone()) == 1);
            if is_float {
                ranges.extend(parts.into_iter().filter(|p| p.0 == 9).map(|p| p.2));
            }
        }
    }
    ranges
}

#[test]
fn a_network_whose_output_is_nan_is_a_recorded_no_output_and_the_run_goes_on() {
    let dir = scratch("nan-model");
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/pose.onnx");
    let mut bytes = std::fs::read(committed).unwrap();
    let ranges = float_initializer_data(&bytes);
    assert!(!ranges.is_empty(), "pose.onnx has float weights");
    for r in ranges {
        for w in bytes[r].chunks_exact_mut(4) {
            w.copy_from_slice(&f32::NAN.to_le_bytes());
        }
    }
    let nan = dir.join("nan_pose.onnx");
    std::fs::write(&nan, bytes).unwrap();
    let scenes = scenes_with("nan-model-scenes", |v| {
        let two = serde_json::json!([v["instructions"][0].clone(), v["instructions"][1].clone()]);
        v["instructions"] = two;
    });
    let compose = format!("pose=learned,estimator={}", nan.display());
    let rows = bench_records(
        &scenes,
        &[
            "--method",
            "oracle",
            "--compose",
            &compose,
            "--name",
            "nan-pose",
        ],
    );
    assert_eq!(rows.len(), 4, "both instructions, both methods");
    for row in &rows {
        if row.method == "nan-pose" {
            assert_eq!(row.failure, "no_output", "{row:?}");
            assert!(row.detail.contains("NaN"), "{row:?}");
        } else {
            assert!(row.grasped, "the run went on: {row:?}");
        }
    }
}

/// Set to skip the tests that need root (mounting a full disk).
const NO_ROOT: &str = "LANGGRASP_TEST_NO_ROOT";

#[test]
fn a_full_disk_leaves_only_whole_files() {
    // A 12 kB tmpfs holds the plan and the scene's episodes but not every table.
    let mount = scratch("full-disk").join("disk");
    std::fs::create_dir_all(&mount).unwrap();
    let mounted = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=12k", "tmpfs"])
        .arg(&mount)
        .output();
    let mounted = mounted.map_or_else(
        |e| Err(e.to_string()),
        |o| {
            o.status
                .success()
                .then_some(())
                .ok_or_else(|| String::from_utf8_lossy(&o.stderr).trim().to_string())
        },
    );
    if let Err(why) = mounted {
        // Skipping is a choice the caller makes out loud, never a quiet pass.
        if std::env::var_os(NO_ROOT).is_some() {
            eprintln!("skipped ({NO_ROOT} is set): {why}");
            return;
        }
        panic!(
            "mounting a 12 kB tmpfs failed ({why}): run the tests as root, as CI does, or set {NO_ROOT}=1 to skip this test"
        );
    }
    let scenes = scenes_with("full-disk-scenes", |v| {
        let first = v["instructions"][0].clone();
        v["instructions"] = serde_json::json!([first]);
    });
    let out = mount.join("out");
    let (code, stderr) = langgrasp(&[
        "bench",
        "--scenes",
        scenes.to_str().unwrap(),
        "--method",
        "oracle",
        "--out",
        out.to_str().unwrap(),
    ]);
    let mut left = Vec::new();
    for entry in walk(&out) {
        left.push(entry.display().to_string());
    }
    let _ = std::process::Command::new("umount").arg(&mount).status();
    assert_eq!(code, 1, "{stderr}");
    assert_one_line_naming(&stderr, &["No space left on device", "writing"]);
    assert!(
        left.iter().all(|f| !f.ends_with(".part")),
        "a half-written file was left: {left:?}"
    );
    assert!(
        !left.iter().any(|f| f.ends_with("run.json")),
        "run.json (written last) says a run finished: {left:?}"
    );
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let path = entry.path();
        if path.is_dir() {
            files.extend(walk(&path));
        } else {
            files.push(path);
        }
    }
    files
}

#[test]
fn robot_fk_with_six_joints() {
    refused(
        &["robot", "fk", "--arm", "left", "--joints", "0,0,0,0,0,0"],
        &["--joints takes 7"],
    );
}

#[test]
fn robot_fk_with_a_nan_joint() {
    refused(
        &[
            "robot",
            "fk",
            "--arm",
            "left",
            "--joints",
            "0,0,NaN,0,0,0,0",
        ],
        &["--joints", "NaN"],
    );
}

#[test]
fn robot_ik_with_a_zero_quaternion() {
    refused(
        &[
            "robot",
            "ik",
            "--arm",
            "right",
            "--position",
            "0.6,-0.2,-0.1",
            "--quaternion",
            "0,0,0,0",
        ],
        &["unit quaternion"],
    );
}

#[test]
fn robot_ik_for_a_pose_out_of_reach() {
    refused(
        &[
            "robot",
            "ik",
            "--arm",
            "right",
            "--position",
            "2.5,-0.2,-0.1",
            "--quaternion",
            "0,1,0,0",
        ],
        &["beyond the arm's reach"],
    );
}

#[test]
fn a_reach_cell_outside_its_range_or_no_ik_poses_is_refused_with_the_range() {
    for cell in ["0.0049", "0.25", "0"] {
        let (code, stderr) = langgrasp(&["robot", "reach", "--cell", cell]);
        assert_eq!(code, 1, "{stderr}");
        assert_one_line_naming(&stderr, &["--cell", "between 0.005 and 0.2 m"]);
    }
    let (code, stderr) = langgrasp(&["robot", "ik-bench", "--poses", "0"]);
    assert_eq!(code, 1, "{stderr}");
    assert_one_line_naming(&stderr, &["--poses 0", "at least one"]);
}
