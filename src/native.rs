//! Where the fetched native dependencies live, and loading them with errors that say what to run.
//!
//! `make deps` (scripts/fetch_deps.py) puts MuJoCo, ONNX Runtime and the language model
//! into `.deps/`; the build bakes that folder's absolute path into every binary.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The ONNX Runtime version `make deps` fetches (the library file below carries it).
pub const ORT_VERSION: &str = "1.31.1";

/// The ONNX Runtime shared library inside the deps folder.
const ORT_LIBRARY: &str = "onnxruntime/libonnxruntime.so.1.31.1";

/// What went wrong while finding or loading a native dependency.
#[derive(Debug, thiserror::Error)]
pub enum NativeError {
    /// A file that `make deps` provides is not where it should be.
    #[error("cannot find {what} at {path}: run `make deps`")]
    MissingFile {
        /// What the file is, in words.
        what: &'static str,
        /// Where it was looked for.
        path: PathBuf,
    },
    /// ONNX Runtime was found but failed to load or initialise.
    #[error("ONNX Runtime at {path} failed to load ({reason}): run `make deps` to fetch it again")]
    OnnxRuntime {
        /// The library that was loaded.
        path: PathBuf,
        /// ONNX Runtime's own message.
        reason: String,
    },
    /// No headless OpenGL context could be made.
    #[error(
        "headless EGL rendering is unavailable ({0}): run `make deps` (as root it installs \
         Debian's libegl1 libegl-mesa0 libgl1-mesa-dri)"
    )]
    Egl(String),
}

/// The folder that `make deps` fills: `$LANGGRASP_DEPS_DIR` if set, else the one the build saw.
pub fn deps_dir() -> PathBuf {
    std::env::var_os("LANGGRASP_DEPS_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("LANGGRASP_DEPS_DIR")))
}

/// Returns `path` if it is a file, else the error that says to run `make deps`.
pub fn require_file(what: &'static str, path: PathBuf) -> Result<PathBuf, NativeError> {
    if path.is_file() {
        Ok(path)
    } else {
        Err(NativeError::MissingFile { what, path })
    }
}

/// The ONNX Runtime library: `$ORT_DYLIB_PATH` if set, else the one in the deps folder.
pub fn ort_library_path() -> Result<PathBuf, NativeError> {
    let path = std::env::var_os("ORT_DYLIB_PATH")
        .map(PathBuf::from)
        .unwrap_or_else(|| deps_dir().join(ORT_LIBRARY));
    require_file("the ONNX Runtime library", path)
}

/// The process-wide ONNX Runtime environment (ONNX Runtime allows one per process).
pub fn onnx_environment() -> Result<&'static ort::environment::Environment, NativeError> {
    static ENVIRONMENT: OnceLock<Result<ort::environment::Environment, String>> = OnceLock::new();
    let path = ort_library_path()?;
    let made = ENVIRONMENT.get_or_init(|| build_environment(&path));
    made.as_ref().map_err(|reason| NativeError::OnnxRuntime {
        path,
        reason: reason.clone(),
    })
}

fn build_environment(path: &Path) -> Result<ort::environment::Environment, String> {
    let builder = ort::init_from(path).map_err(|e| e.to_string())?;
    builder
        .with_name("langgrasp")
        .build()
        .map_err(|e| e.to_string())
}
