//! A missing library, model file or EGL gives one clear line that says what to run.

mod common;

use common::{assert_one_line_naming, langgrasp};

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
