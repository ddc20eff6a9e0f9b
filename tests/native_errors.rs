//! A missing library, model file or EGL gives one clear line that says what to run.

use std::process::Command;

fn langgrasp(args: &[&str], env: &[(&str, &str)]) -> (i32, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_langgrasp"));
    cmd.args(args);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().expect("the binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn assert_one_line_naming(stderr: &str, needles: &[&str]) {
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "expected one line, got:\n{stderr}");
    for n in needles {
        assert!(lines[0].contains(n), "`{n}` missing from: {}", lines[0]);
    }
}

#[test]
fn missing_language_model_says_run_make_deps() {
    let (code, stderr) = langgrasp(
        &["encode", "hello"],
        &[("LANGGRASP_DEPS_DIR", "/nonexistent/deps")],
    );
    assert_eq!(code, 1);
    assert_one_line_naming(
        &stderr,
        &["/nonexistent/deps/minilm/model.onnx", "make deps"],
    );
}

#[test]
fn missing_onnx_runtime_says_run_make_deps() {
    let (code, stderr) = langgrasp(
        &["encode", "hello"],
        &[("ORT_DYLIB_PATH", "/nonexistent/libonnxruntime.so")],
    );
    assert_eq!(code, 1);
    assert_one_line_naming(
        &stderr,
        &[
            "ONNX Runtime",
            "/nonexistent/libonnxruntime.so",
            "make deps",
        ],
    );
}

#[test]
fn missing_egl_says_what_to_install() {
    let dir = std::env::temp_dir().join("langgrasp-no-egl");
    // glvnd finds no EGL vendor when pointed at a vendor file that does not exist.
    let (code, stderr) = langgrasp(
        &["render", "--out", dir.to_str().unwrap()],
        &[(
            "__EGL_VENDOR_LIBRARY_FILENAMES",
            "/nonexistent/egl_vendor.json",
        )],
    );
    assert_eq!(code, 1);
    assert_one_line_naming(&stderr, &["EGL", "make deps", "libegl1"]);
}
