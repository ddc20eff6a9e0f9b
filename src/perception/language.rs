//! The language encoder: WordPiece tokens (the `tokenizers` crate) → per-token 384-d features
//! from all-MiniLM-L6-v2 (int8 ONNX, run through ort).

use super::onnx::{Contract, Dtype, ModelError, TensorSpec, load_session};
use crate::native::{self, NativeError};
use ort::session::Session;
use ort::value::Tensor;
use std::path::{Path, PathBuf};
use tokenizers::Tokenizer;

/// Width of MiniLM-L6's token features.
pub const TOKEN_FEATURE_DIM: usize = 384;
/// The most tokens one sentence is read with ([CLS] and [SEP] included): sentence-transformers'
/// window for all-MiniLM-L6-v2. Longer text is cut, and the cut is reported.
pub const MAX_TOKENS: usize = 256;

const TOKENS: TensorSpec = TensorSpec {
    role: "token ids",
    dtype: Dtype::I64,
    shape: &[None, None],
};

/// MiniLM's ONNX contract: token ids, attention mask and token types ([batch, tokens], i64) →
/// per-token features ([batch, tokens, 384]).
pub const MINILM_CONTRACT: Contract = Contract {
    network: "the language model (MiniLM ONNX)",
    inputs: &[TOKENS, TOKENS, TOKENS],
    outputs: &[TensorSpec {
        role: "token features",
        dtype: Dtype::F32,
        shape: &[None, None, Some(TOKEN_FEATURE_DIM as i64)],
    }],
    fix: "run `make deps`",
};

/// Errors of the language encoder.
#[derive(Debug, thiserror::Error)]
pub enum LanguageError {
    /// A native part (library, model, tokenizer) is missing or broken.
    #[error(transparent)]
    Native(#[from] NativeError),
    /// The tokenizer file would not load.
    #[error("tokenizer {path} would not load ({reason}): run `make deps` to fetch it again")]
    Tokenizer {
        /// The tokenizer.json.
        path: PathBuf,
        /// The parser's message.
        reason: String,
    },
    /// The ONNX model is missing, unreadable or of the wrong shape.
    #[error(transparent)]
    Load(#[from] ModelError),
    /// The ONNX model would not run.
    #[error("language model {path}: {reason}")]
    Model {
        /// The model file.
        path: PathBuf,
        /// ONNX Runtime's message.
        reason: String,
    },
}

impl From<LanguageError> for ModelError {
    /// A language model that will not load, as any other network that will not.
    fn from(e: LanguageError) -> ModelError {
        match e {
            LanguageError::Native(n) => ModelError::Native(n),
            LanguageError::Load(m) => m,
            LanguageError::Tokenizer { path, reason } | LanguageError::Model { path, reason } => {
                ModelError::Unreadable {
                    network: MINILM_CONTRACT.network,
                    path,
                    reason,
                    fix: MINILM_CONTRACT.fix,
                }
            }
        }
    }
}

/// One encoded sentence: its tokens and a row of features per token.
#[derive(Clone, Debug, PartialEq)]
pub struct TokenFeatures {
    /// WordPiece tokens, with [CLS] first and [SEP] last.
    pub tokens: Vec<String>,
    /// Row-major `tokens.len() × TOKEN_FEATURE_DIM` features.
    pub features: Vec<f32>,
    /// The text's length in tokens when it was longer than [`MAX_TOKENS`] and was cut.
    pub cut_from: Option<usize>,
}

impl TokenFeatures {
    /// The features of token `i`.
    pub fn token(&self, i: usize) -> &[f32] {
        &self.features[i * TOKEN_FEATURE_DIM..(i + 1) * TOKEN_FEATURE_DIM]
    }

    /// The sentence embedding: mean over tokens, unit length (as sentence-transformers pools).
    pub fn sentence(&self) -> Vec<f32> {
        let n = self.tokens.len().max(1) as f32;
        let mut mean = vec![0.0f32; TOKEN_FEATURE_DIM];
        for i in 0..self.tokens.len() {
            mean.iter_mut()
                .zip(self.token(i))
                .for_each(|(m, x)| *m += x / n);
        }
        let norm = mean.iter().map(|x| x * x).sum::<f32>().sqrt().max(1e-12);
        mean.iter_mut().for_each(|x| *x /= norm);
        mean
    }
}

/// Cosine similarity of two unit vectors.
pub fn cosine(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// MiniLM sentence encoder.
pub struct TextEncoder {
    tokenizer: Tokenizer,
    session: Session,
    input_names: Vec<String>,
    model_path: PathBuf,
}

impl TextEncoder {
    /// The encoder `make deps` fetched into the deps folder.
    pub fn load_default() -> Result<TextEncoder, LanguageError> {
        let dir = native::deps_dir().join("minilm");
        TextEncoder::load(&dir.join("model.onnx"), &dir.join("tokenizer.json"))
    }

    /// Loads a MiniLM-style ONNX model (inputs input_ids, attention_mask, token_type_ids).
    pub fn load(model: &Path, tokenizer: &Path) -> Result<TextEncoder, LanguageError> {
        let session = load_session(model, &MINILM_CONTRACT)?;
        let tokenizer_path =
            native::require_file("the MiniLM tokenizer.json", tokenizer.to_path_buf())?;
        let mut tokenizer =
            Tokenizer::from_file(&tokenizer_path).map_err(|e| LanguageError::Tokenizer {
                path: tokenizer_path.clone(),
                reason: e.to_string(),
            })?;
        // The published tokenizer pads and cuts every sentence to 128 tokens; we run one sentence
        // at a time and cut it ourselves (MAX_TOKENS), saying so.
        tokenizer.with_padding(None);
        tokenizer
            .with_truncation(None)
            .map_err(|e| LanguageError::Tokenizer {
                path: tokenizer_path.clone(),
                reason: e.to_string(),
            })?;
        let model = model.to_path_buf();
        let input_names = session
            .inputs()
            .iter()
            .map(|i| i.name().to_string())
            .collect();
        Ok(TextEncoder {
            tokenizer,
            session,
            input_names,
            model_path: model,
        })
    }

    /// Whether `word` (lower-cased) is one whole token of the model's vocabulary: a word it
    /// knows, so not a typo to correct.
    pub fn knows_word(&self, word: &str) -> bool {
        self.tokenizer.token_to_id(&word.to_lowercase()).is_some()
    }

    /// Tokenises `text` and returns per-token features.
    pub fn encode(&mut self, text: &str) -> Result<TokenFeatures, LanguageError> {
        let encoding = self
            .tokenizer
            .encode(text, true)
            .map_err(|e| LanguageError::Tokenizer {
                path: PathBuf::from("tokenizer.json"),
                reason: e.to_string(),
            })?;
        let whole = encoding.get_ids().len();
        let t = whole.min(MAX_TOKENS);
        // A cut sentence keeps its first tokens and ends with [SEP], as the model was trained.
        let as_i64 = |v: &[u32]| {
            let mut ids: Vec<i64> = v[..t].iter().map(|&x| x as i64).collect();
            if whole > t {
                ids[t - 1] = v[whole - 1] as i64;
            }
            ids
        };
        let model_err = |e: ort::Error| LanguageError::Model {
            path: self.model_path.clone(),
            reason: e.to_string(),
        };
        let mut inputs: Vec<(String, ort::session::SessionInputValue)> = Vec::new();
        for name in &self.input_names {
            let values = match name.as_str() {
                "input_ids" => as_i64(encoding.get_ids()),
                "attention_mask" => as_i64(encoding.get_attention_mask()),
                "token_type_ids" => as_i64(encoding.get_type_ids()),
                other => {
                    return Err(LanguageError::Model {
                        path: self.model_path.clone(),
                        reason: format!(
                            "unexpected input `{other}` (want input_ids, attention_mask, token_type_ids)"
                        ),
                    });
                }
            };
            let tensor = Tensor::from_array(([1usize, t], values)).map_err(model_err)?;
            inputs.push((name.clone(), tensor.into()));
        }
        let outputs = self.session.run(inputs).map_err(model_err)?;
        let (shape, data) = outputs[0].try_extract_tensor::<f32>().map_err(model_err)?;
        if shape.len() != 3 || shape[1] as usize != t || shape[2] as usize != TOKEN_FEATURE_DIM {
            return Err(LanguageError::Model {
                path: self.model_path.clone(),
                reason: format!("output shape {shape:?}, expected [1, {t}, {TOKEN_FEATURE_DIM}]"),
            });
        }
        super::onnx::check_finite(data).map_err(|why| LanguageError::Model {
            path: self.model_path.clone(),
            reason: format!("the output {why}"),
        })?;
        let mut tokens = encoding.get_tokens()[..t].to_vec();
        if whole > t {
            tokens[t - 1] = encoding.get_tokens()[whole - 1].clone();
        }
        Ok(TokenFeatures {
            tokens,
            features: data.to_vec(),
            cut_from: (whole > t).then_some(whole),
        })
    }
}
