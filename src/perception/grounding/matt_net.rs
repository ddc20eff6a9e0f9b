//! The learned MAttNet-style grounder through ort (models/grounder.onnx; trained by
//! `train-grounder`): the instruction's MiniLM token features and each proposal's subject,
//! location and relationship inputs ([`super::matt_inputs`]) → a score per proposal, the
//! module-weighted sum of three phrase-to-object matches; the best-scoring proposal is chosen
//! once the no-match gate has passed the instruction.

use super::matt_inputs::{
    CONTEXT, LOCATION, MAX_OBJECTS, MAX_WORDS, NEIGHBOURS, ObjectInputs, VISUAL, object_inputs,
    word_inputs,
};
use super::sentences::{Sentences, joined};
use crate::perception::language::TOKEN_FEATURE_DIM;
use crate::perception::onnx::{Contract, Dtype, ModelError, TensorSpec, load_session, run_f32};
use crate::perception::stages::Proposal;
use crate::perception::stages::{Choice, Grounder, Observation, StageError};
use ort::session::Session;
use std::path::{Path, PathBuf};

/// The grounder's file in a models folder.
pub const GROUNDER_FILE: &str = "grounder.onnx";
/// The score of a proposal the network did not see (beyond [`MAX_OBJECTS`]).
pub const UNSCORED: f32 = -2.0;

const fn f32_spec(role: &'static str, shape: &'static [Option<i64>]) -> TensorSpec {
    TensorSpec {
        role,
        dtype: Dtype::F32,
        shape,
    }
}

const W: i64 = MAX_WORDS as i64;
const N: i64 = MAX_OBJECTS as i64;
const K: i64 = NEIGHBOURS as i64;

/// The grounder's ONNX contract: words [1, 24, 384], word mask [1, 24], subject [1, 8, 22],
/// location [1, 8, 35], context [1, 8, 5, 28], context mask [1, 8, 5] → scores [1, 8] and
/// module weights [1, 3].
pub const GROUNDER_CONTRACT: Contract = Contract {
    network: "the grounder (MAttNet-style)",
    inputs: &[
        f32_spec(
            "word features",
            &[Some(1), Some(W), Some(TOKEN_FEATURE_DIM as i64)],
        ),
        f32_spec("word mask", &[Some(1), Some(W)]),
        f32_spec("subject inputs", &[Some(1), Some(N), Some(VISUAL as i64)]),
        f32_spec(
            "location inputs",
            &[Some(1), Some(N), Some(LOCATION as i64)],
        ),
        f32_spec(
            "context inputs",
            &[Some(1), Some(N), Some(K), Some(CONTEXT as i64)],
        ),
        f32_spec("context mask", &[Some(1), Some(N), Some(K)]),
    ],
    outputs: &[
        f32_spec("scores", &[Some(1), Some(N)]),
        f32_spec("module weights", &[Some(1), Some(3)]),
    ],
    fix: "run `make train` to train it, or pass the right file",
};

/// The network alone: inputs → scores and module weights.
pub struct GrounderNet {
    session: Session,
    inputs: Vec<String>,
    path: PathBuf,
}

/// One run's outputs.
#[derive(Clone, Debug, PartialEq)]
pub struct GrounderOutput {
    /// A score per slot.
    pub scores: Vec<f32>,
    /// Subject, location and relationship weights.
    pub weights: Vec<f32>,
}

impl GrounderNet {
    /// Loads and checks `path`.
    pub fn load(path: &Path) -> Result<GrounderNet, ModelError> {
        let session = load_session(path, &GROUNDER_CONTRACT)?;
        let inputs = session
            .inputs()
            .iter()
            .map(|i| i.name().to_string())
            .collect();
        Ok(GrounderNet {
            session,
            inputs,
            path: path.to_path_buf(),
        })
    }

    /// Runs the network on one instruction and frame, the inputs in the contract's order.
    pub fn run(&mut self, values: [Vec<f32>; 6]) -> Result<GrounderOutput, StageError> {
        let shapes: [Vec<usize>; 6] = [
            vec![1, MAX_WORDS, TOKEN_FEATURE_DIM],
            vec![1, MAX_WORDS],
            vec![1, MAX_OBJECTS, VISUAL],
            vec![1, MAX_OBJECTS, LOCATION],
            vec![1, MAX_OBJECTS, NEIGHBOURS, CONTEXT],
            vec![1, MAX_OBJECTS, NEIGHBOURS],
        ];
        let inputs = self
            .inputs
            .iter()
            .cloned()
            .zip(shapes)
            .zip(values)
            .map(|((n, s), v)| (n, s, v))
            .collect();
        let mut out = run_f32(&mut self.session, inputs, 2).map_err(|why| StageError {
            stage: "learned grounding",
            why: format!("{}: {why}", self.path.display()),
        })?;
        let weights = out.pop().expect("two outputs");
        let scores = out.pop().expect("two outputs");
        Ok(GrounderOutput { scores, weights })
    }
}

/// The MAttNet-style grounder: the no-match gate, then the network's best proposal.
pub struct MattGrounder {
    net: GrounderNet,
    sentences: Sentences,
    /// The current frame's object inputs: they depend on its proposals alone, so a scene's
    /// instructions share them (dropped by [`Grounder::new_frame`]).
    frame: Option<ObjectInputs>,
}

impl MattGrounder {
    /// The network at `path`, on the language model `make deps` fetched.
    pub fn load(path: &Path) -> Result<MattGrounder, ModelError> {
        Ok(MattGrounder {
            net: GrounderNet::load(path)?,
            sentences: Sentences::load_default()?,
            frame: None,
        })
    }
}

impl Grounder for MattGrounder {
    fn choose(&mut self, obs: &Observation, proposals: &[Proposal]) -> Result<Choice, StageError> {
        let (text, spelled) = self.sentences.as_read(obs.instruction);
        // Token features first: the gate's sentence vector then comes from the same run.
        self.sentences.token_features(&text)?;
        let mut cut = self.sentences.cut_note(&text)?;
        let in_view: Vec<_> = proposals.iter().map(|p| p.category).collect();
        if let Some(why) = self.sentences.no_match(&text, &in_view)? {
            return Ok(Choice {
                scores: vec![UNSCORED; proposals.len()],
                chosen: Err(why),
                note: joined(spelled, cut),
            });
        }
        let words = word_inputs(self.sentences.token_features(&text)?);
        if let (None, Some(n)) = (&cut, words.cut_from) {
            cut = Some(format!(
                "the instruction is {n} tokens long; the grounder read its first {MAX_WORDS}"
            ));
        }
        let note = joined(spelled, cut);
        let objects = self
            .frame
            .get_or_insert_with(|| object_inputs(obs, proposals))
            .clone();
        let out = self.net.run([
            words.words,
            words.mask,
            objects.visual,
            objects.location,
            objects.context,
            objects.context_mask,
        ])?;
        let mut scores = vec![UNSCORED; proposals.len()];
        for (slot, &p) in objects.slots.iter().enumerate() {
            scores[p] = out.scores[slot];
        }
        let chosen = (0..scores.len())
            .max_by(|&a, &b| scores[a].total_cmp(&scores[b]).then(b.cmp(&a)))
            .expect("the gate passes only frames with proposals");
        Ok(Choice {
            scores,
            chosen: Ok(chosen),
            note,
        })
    }

    fn new_frame(&mut self) {
        self.frame = None;
    }
}
