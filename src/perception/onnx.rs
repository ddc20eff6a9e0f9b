//! Loading ONNX networks through ort, in one place: the session options every learned stage
//! uses, and the check of a model file against the input/output contract its stage expects
//! (models/README.md), so that a wrong file is one line at load time, not a wrong number later.

use crate::native;
use ort::session::Session;
use ort::value::TensorElementType;
use std::path::{Path, PathBuf};

/// A tensor a stage gives or takes: what it is, its element type and its shape (`None` for a
/// dimension of any size).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TensorSpec {
    /// What the tensor holds, in words (`points`, `category`, `pose`…).
    pub role: &'static str,
    /// Element type.
    pub dtype: Dtype,
    /// Dimensions.
    pub shape: &'static [Option<i64>],
}

/// Element types the harness's networks use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dtype {
    /// 32-bit float.
    F32,
    /// 64-bit integer (token ids).
    I64,
}

impl Dtype {
    fn matches(self, t: TensorElementType) -> bool {
        matches!(
            (self, t),
            (Dtype::F32, TensorElementType::Float32) | (Dtype::I64, TensorElementType::Int64)
        )
    }
}

/// What a learned stage expects of its ONNX file: inputs and outputs in order (their names are
/// free: burn's exporter numbers them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contract {
    /// What the network is, for messages (`the point segmenter`).
    pub network: &'static str,
    /// Inputs, in order.
    pub inputs: &'static [TensorSpec],
    /// Outputs, in order (only the first ones are read; more are allowed).
    pub outputs: &'static [TensorSpec],
    /// What to do when the file is missing or unusable.
    pub fix: &'static str,
}

/// Why a model could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file is not there.
    #[error("cannot find {network} at {path}: {fix}")]
    Missing {
        /// Which network.
        network: &'static str,
        /// Where it was looked for.
        path: PathBuf,
        /// The one fix.
        fix: &'static str,
    },
    /// ONNX Runtime could not read it.
    #[error("{path} is not a usable ONNX model for {network} ({reason}): {fix}")]
    Unreadable {
        /// Which network.
        network: &'static str,
        /// The file.
        path: PathBuf,
        /// ONNX Runtime's words.
        reason: String,
        /// The one fix.
        fix: &'static str,
    },
    /// It does not take or give what the stage expects.
    #[error("{path}: {what} of {network}: {mismatch}")]
    Contract {
        /// Which network.
        network: &'static str,
        /// The file.
        path: PathBuf,
        /// Which tensor, in words (`input 0 (points)`).
        what: String,
        /// Expected against found.
        mismatch: String,
    },
    /// ONNX Runtime itself is missing.
    #[error(transparent)]
    Native(#[from] native::NativeError),
}

/// Opens `path` as a single-threaded ort session and checks it against `contract`.
pub fn load_session(path: &Path, contract: &Contract) -> Result<Session, ModelError> {
    if !path.is_file() {
        return Err(ModelError::Missing {
            network: contract.network,
            path: path.to_path_buf(),
            fix: contract.fix,
        });
    }
    let environment = native::onnx_environment()?;
    let unreadable = |reason: String| ModelError::Unreadable {
        network: contract.network,
        path: path.to_path_buf(),
        reason,
        fix: contract.fix,
    };
    let session = Session::builder(environment)
        .map_err(|e| unreadable(e.to_string()))?
        .with_intra_threads(1)
        .map_err(|e| unreadable(e.to_string()))?
        .commit_from_file(path)
        .map_err(|e| unreadable(e.to_string()))?;
    check_contract(&session, path, contract)?;
    Ok(session)
}

/// Runs a session of float inputs, each `(name, shape, values)`, and returns its first
/// `outputs` outputs, flattened; the error says why (ort's message, or that an output holds NaN
/// or infinite values).
pub fn run_f32(
    session: &mut Session,
    inputs: Vec<(String, Vec<usize>, Vec<f32>)>,
    outputs: usize,
) -> Result<Vec<Vec<f32>>, String> {
    let mut values: Vec<(String, ort::session::SessionInputValue)> = Vec::new();
    for (name, shape, data) in inputs {
        let t = ort::value::Tensor::from_array((shape, data)).map_err(|e| e.to_string())?;
        values.push((name, t.into()));
    }
    let results = session.run(values).map_err(|e| e.to_string())?;
    (0..outputs)
        .map(|i| {
            let (_, data) = results[i]
                .try_extract_tensor::<f32>()
                .map_err(|e| e.to_string())?;
            check_finite(data).map_err(|why| format!("output {i} {why}"))?;
            Ok(data.to_vec())
        })
        .collect()
}

/// Runs a session of one float input (`name`, `shape`) and returns its first output, flattened;
/// the error says why (ort's message, or that the output holds NaN or infinite values).
pub fn run_one_f32(
    session: &mut Session,
    name: &str,
    shape: [usize; 4],
    input: Vec<f32>,
) -> Result<Vec<f32>, String> {
    let t = ort::value::Tensor::from_array((shape, input)).map_err(|e| e.to_string())?;
    let inputs: Vec<(String, ort::session::SessionInputValue)> = vec![(name.to_string(), t.into())];
    let outputs = session.run(inputs).map_err(|e| e.to_string())?;
    let (_, data) = outputs[0]
        .try_extract_tensor::<f32>()
        .map_err(|e| e.to_string())?;
    check_finite(data).map_err(|why| format!("the output {why}"))?;
    Ok(data.to_vec())
}

/// A network's output is only used when every value is finite: a NaN would otherwise travel
/// on into poses, masks and plans as silently wrong numbers.
pub fn check_finite(data: &[f32]) -> Result<(), String> {
    match data.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(format!(
            "holds NaN or infinite values (first at {i}: {})",
            data[i]
        )),
    }
}

fn check_contract(session: &Session, path: &Path, contract: &Contract) -> Result<(), ModelError> {
    let fail = |what: String, mismatch: String| ModelError::Contract {
        network: contract.network,
        path: path.to_path_buf(),
        what,
        mismatch,
    };
    let sides = [
        ("input", session.inputs(), contract.inputs),
        ("output", session.outputs(), contract.outputs),
    ];
    for (side, found, wanted) in sides {
        let exact = side == "input";
        if found.len() < wanted.len() || (exact && found.len() != wanted.len()) {
            return Err(fail(
                format!("its {side}s"),
                format!(
                    "expected {} ({}), found {}",
                    wanted.len(),
                    wanted.iter().map(|t| t.role).collect::<Vec<_>>().join(", "),
                    found.len()
                ),
            ));
        }
        for (i, (outlet, spec)) in found.iter().zip(wanted).enumerate() {
            let what = format!("{side} {i} `{}` ({})", outlet.name(), spec.role);
            let dtype = outlet.dtype();
            let (Some(ty), Some(shape)) = (dtype.tensor_type(), dtype.tensor_shape()) else {
                return Err(fail(what, "expected a tensor".into()));
            };
            if !spec.dtype.matches(ty) {
                return Err(fail(
                    what,
                    format!("element type {ty:?}, expected {:?}", spec.dtype),
                ));
            }
            if !shape_matches(shape, spec.shape) {
                return Err(fail(
                    what,
                    format!(
                        "shape {}, expected {}",
                        show_found(shape),
                        show_spec(spec.shape)
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Whether a model's declared shape (−1 for a dynamic dimension) fits a spec: same rank, and
/// each fixed dimension of the spec equal (a dynamic one in the model is accepted).
fn shape_matches(found: &[i64], spec: &[Option<i64>]) -> bool {
    found.len() == spec.len()
        && found
            .iter()
            .zip(spec)
            .all(|(&f, s)| s.is_none_or(|s| f == s || f < 0))
}

fn show_found(shape: &[i64]) -> String {
    let dims: Vec<String> = shape
        .iter()
        .map(|&d| if d < 0 { "?".into() } else { d.to_string() })
        .collect();
    format!("[{}]", dims.join(", "))
}

fn show_spec(spec: &[Option<i64>]) -> String {
    let dims: Vec<String> = spec
        .iter()
        .map(|d| d.map_or("any".into(), |d| d.to_string()))
        .collect();
    format!("[{}]", dims.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_match_by_rank_and_fixed_dimensions() {
        assert!(shape_matches(&[1, 256, 3], &[Some(1), Some(256), Some(3)]));
        assert!(shape_matches(&[-1, 7, 384], &[Some(1), None, Some(384)]));
        assert!(!shape_matches(&[1, 512, 3], &[Some(1), Some(256), Some(3)]));
        assert!(!shape_matches(&[1, 12], &[Some(1), Some(1), Some(12)]));
        assert_eq!(show_found(&[1, -1, 3]), "[1, ?, 3]");
        assert_eq!(show_spec(&[Some(1), None]), "[1, any]");
    }
}
