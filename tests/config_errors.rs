//! Configuration errors fail before the first episode: one line that names the file, folder or
//! tensor and the one fix, a non-zero exit, and no results folder.

mod common;

use common::assert_one_line_naming;
use std::path::{Path, PathBuf};

fn langgrasp(args: &[&str]) -> (i32, String) {
    common::langgrasp(args, &[])
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("langgrasp-config-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn committed(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models")
        .join(file)
}

/// Runs `bench --method oracle-grounding` on the models in `models` and checks that it fails
/// before writing anything, with one line naming `needles`.
fn bench_fails_on_models(models: &Path, needles: &[&str]) {
    let out = models.with_extension("out");
    let (code, stderr) = langgrasp(&[
        "bench",
        "--method",
        "oracle-grounding",
        "--models",
        models.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{stderr}");
    assert_one_line_naming(&stderr, needles);
    assert!(!out.exists(), "a results folder was written");
}

#[test]
fn a_missing_model_names_the_file_and_one_fix() {
    let models = scratch("missing");
    std::fs::copy(committed("segmenter.onnx"), models.join("segmenter.onnx")).unwrap();
    let pose = models.join("pose.onnx");
    bench_fails_on_models(&models, &[pose.to_str().unwrap(), "make train"]);
    let (_, stderr) = langgrasp(&[
        "bench",
        "--method",
        "oracle-grounding",
        "--models",
        models.to_str().unwrap(),
    ]);
    assert!(!stderr.contains("make deps"), "two fixes: {stderr}");
}

#[test]
fn a_truncated_model_names_the_file() {
    let models = scratch("truncated");
    std::fs::copy(committed("segmenter.onnx"), models.join("segmenter.onnx")).unwrap();
    let bytes = std::fs::read(committed("pose.onnx")).unwrap();
    let pose = models.join("pose.onnx");
    std::fs::write(&pose, &bytes[..5000]).unwrap();
    bench_fails_on_models(
        &models,
        &[pose.to_str().unwrap(), "not a usable ONNX model"],
    );
}

#[test]
fn a_model_of_the_wrong_shape_names_the_tensor_and_both_shapes() {
    let models = scratch("shape");
    std::fs::copy(committed("segmenter.onnx"), models.join("segmenter.onnx")).unwrap();
    // The segmenter takes 512 points; the estimator's contract is 256.
    std::fs::copy(committed("segmenter.onnx"), models.join("pose.onnx")).unwrap();
    bench_fails_on_models(
        &models,
        &[
            "pose.onnx",
            "input 0",
            "[1, 512, 3]",
            "expected [1, 256, 3]",
        ],
    );
}

#[test]
fn an_out_path_that_is_a_file_is_one_line() {
    let dir = scratch("outfile");
    let file = dir.join("afile");
    std::fs::write(&file, "x").unwrap();
    let (code, stderr) = langgrasp(&[
        "bench",
        "--method",
        "oracle",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert_one_line_naming(&stderr, &[file.to_str().unwrap(), "not a folder"]);
}

#[test]
fn eval_pose_on_a_folder_without_images_names_it() {
    let dir = scratch("nodata").join("nowhere");
    let (code, stderr) = langgrasp(&["eval-pose", "--data", dir.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert_one_line_naming(&stderr, &[dir.to_str().unwrap(), "langgrasp dataset"]);
}

#[test]
fn eval_proposals_on_a_folder_without_images_names_it() {
    let dir = scratch("noprops").join("nowhere");
    let (code, stderr) = langgrasp(&[
        "eval-proposals",
        "--data",
        dir.to_str().unwrap(),
        "--proposals",
        "depth",
    ]);
    assert_eq!(code, 1);
    assert_one_line_naming(&stderr, &[dir.to_str().unwrap(), "langgrasp dataset"]);
}

#[test]
fn eval_proposals_with_a_missing_model_names_the_file_and_the_fix() {
    let model = scratch("nomodel").join("proposals.onnx");
    let (code, stderr) = langgrasp(&[
        "eval-proposals",
        "--data",
        "out/eval-data",
        "--model",
        model.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert_one_line_naming(&stderr, &[model.to_str().unwrap(), "make train"]);
}

#[test]
fn eval_proposals_with_a_missing_head_names_the_file_and_the_fix() {
    let head = scratch("nohead").join("proposal_head.onnx");
    let (code, stderr) = langgrasp(&[
        "eval-proposals",
        "--data",
        "out/eval-data",
        "--head",
        head.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert_one_line_naming(&stderr, &[head.to_str().unwrap(), "make train"]);
}

#[test]
fn a_bad_composition_names_the_key() {
    let (code, stderr) = langgrasp(&[
        "bench",
        "--compose",
        "pose=oracle,planner=sideways",
        "--name",
        "x",
    ]);
    assert_eq!(code, 1);
    assert_one_line_naming(
        &stderr,
        &["planner=sideways", "six-dof, ingress or box-centre"],
    );
}

#[test]
fn a_model_with_the_wrong_output_shape_is_refused_at_load() {
    use langgrasp::perception::onnx::{Contract, load_session};
    use langgrasp::perception::pose::net::{ESTIMATOR_CONTRACT, SEGMENTER_CONTRACT};
    // The segmenter's inputs, but the estimator's output: what a pose network trained on 512
    // points would have to give. The segmenter file gives per-point logits instead.
    let wrong = Contract {
        outputs: ESTIMATOR_CONTRACT.outputs,
        ..SEGMENTER_CONTRACT
    };
    let Err(err) = load_session(&committed("segmenter.onnx"), &wrong) else {
        panic!("the output shape differs, yet the model loaded");
    };
    let err = err.to_string();
    for needle in [
        "segmenter.onnx",
        "output 0",
        "shape [1, 512, 1]",
        "expected [1, 1, 12]",
    ] {
        assert!(err.contains(needle), "`{needle}` missing from: {err}");
    }
    assert!(load_session(&committed("segmenter.onnx"), &SEGMENTER_CONTRACT).is_ok());
}

#[test]
fn a_composition_with_its_own_wrong_estimator_names_that_file() {
    let out = scratch("own-estimator").join("out");
    let (code, stderr) = langgrasp(&[
        "bench",
        "--compose",
        "crop=bbox,seg=off,pose=learned,estimator=models/segmenter.onnx",
        "--name",
        "mine",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert_one_line_naming(
        &stderr,
        &[
            "method `mine`",
            "models/segmenter.onnx",
            "expected [1, 256, 3]",
        ],
    );
    assert!(!out.exists());
}
