//! The INGRESS-style grounder (Shridhar & Hsu, RSS 2018, as re-implemented here).
//!
//! 1. **Self-referential step**: each proposal's caption ("a red mug") is compared with the
//!    whole expression by MiniLM sentence similarity (mean-pooled, cosine). The proposals
//!    within [`CANDIDATE_GAP`] of the best, at most [`MAX_CANDIDATES`], are the candidates; a
//!    single one is the answer.
//! 2. **Relational step**: for several candidates, every caption of each candidate with its
//!    size, place and relations to the other proposals ([`super::captions`]) is compared with
//!    the expression, and the candidate of the best-matching caption wins.
//!
//! Nothing is learned from this project's instructions: the words come from the proposals'
//! labels and the boxes, and the similarity from the frozen, general-purpose MiniLM (INGRESS's
//! captioner was likewise trained on other data). When even the best caption is far from the
//! expression ([`NO_MATCH_BELOW`]), nothing in view matches it.

use super::captions::{Seen, caption, relational_captions};
use crate::perception::language::{LanguageError, TextEncoder, cosine};
use crate::perception::proposals::Proposal;
use crate::perception::stages::{Choice, Grounder, Observation, StageError};
use std::collections::HashMap;

/// Below this similarity of the best self-referential caption, nothing in view matches.
pub const NO_MATCH_BELOW: f32 = 0.35;
/// Proposals whose caption scores within this of the best go to the relational step.
pub const CANDIDATE_GAP: f32 = 0.1;
/// At most this many candidates go to the relational step (INGRESS's limit).
pub const MAX_CANDIDATES: usize = 5;
/// How much of an instruction a message quotes, in characters.
const QUOTED_CHARS: usize = 60;

/// The INGRESS-style caption matcher, with the sentence vectors it has computed (captions
/// repeat across a scene's instructions, and instructions across methods).
pub struct IngressGrounder {
    encoder: TextEncoder,
    sentences: HashMap<String, (Vec<f32>, Option<usize>)>,
}

impl IngressGrounder {
    /// The grounder on the language model `make deps` fetched.
    pub fn load_default() -> Result<IngressGrounder, LanguageError> {
        Ok(IngressGrounder::new(TextEncoder::load_default()?))
    }

    /// The grounder on `encoder`.
    pub fn new(encoder: TextEncoder) -> IngressGrounder {
        IngressGrounder {
            encoder,
            sentences: HashMap::new(),
        }
    }

    /// The sentence vector of `text`, and its length in tokens when it was cut.
    fn sentence(&mut self, text: &str) -> Result<&(Vec<f32>, Option<usize>), StageError> {
        if !self.sentences.contains_key(text) {
            let features = self.encoder.encode(text).map_err(|e| StageError {
                stage: "INGRESS-style grounding",
                why: e.to_string(),
            })?;
            let entry = (features.sentence(), features.cut_from);
            self.sentences.insert(text.to_string(), entry);
        }
        Ok(&self.sentences[text])
    }

    /// The best similarity of `expression` to any of `captions`.
    fn best_match(&mut self, expression: &[f32], captions: &[String]) -> Result<f32, StageError> {
        let mut best = f32::NEG_INFINITY;
        for c in captions {
            best = best.max(cosine(expression, &self.sentence(c)?.0));
        }
        Ok(best)
    }
}

impl Grounder for IngressGrounder {
    fn choose(&mut self, obs: &Observation, proposals: &[Proposal]) -> Result<Choice, StageError> {
        let (expression, cut_from) = self.sentence(obs.instruction)?.clone();
        let note = cut_from.map(|n| {
            format!(
                "the instruction is {n} tokens long; the language model read its first {}",
                crate::perception::language::MAX_TOKENS
            )
        });
        let seen = Seen::all(obs, proposals);
        let captions: Vec<String> = seen.iter().map(caption).collect();
        let mut scores = Vec::with_capacity(captions.len());
        for c in &captions {
            scores.push(self.best_match(&expression, std::slice::from_ref(c))?);
        }
        let mut order: Vec<usize> = (0..scores.len()).collect();
        order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]).then(a.cmp(&b)));
        let Some(&best) = order.first() else {
            return Ok(Choice {
                scores,
                chosen: Err("the proposal stage found no objects in view".into()),
                note,
            });
        };
        if scores[best] < NO_MATCH_BELOW {
            let why = format!(
                "nothing in view matches \"{}\": the closest caption, \"{}\", scores {:.2} (below {NO_MATCH_BELOW})",
                quoted(obs.instruction),
                captions[best],
                scores[best]
            );
            return Ok(Choice {
                scores,
                chosen: Err(why),
                note,
            });
        }
        let candidates: Vec<usize> = order
            .iter()
            .copied()
            .take_while(|&i| scores[i] >= scores[best] - CANDIDATE_GAP)
            .take(MAX_CANDIDATES)
            .collect();
        if candidates.len() == 1 {
            return Ok(Choice {
                scores,
                chosen: Ok(best),
                note,
            });
        }
        for &i in &candidates {
            scores[i] = self.best_match(&expression, &relational_captions(&seen, i))?;
        }
        let chosen = candidates
            .iter()
            .copied()
            .max_by(|&a, &b| scores[a].total_cmp(&scores[b]).then(b.cmp(&a)))
            .expect("at least two candidates");
        Ok(Choice {
            scores,
            chosen: Ok(chosen),
            note,
        })
    }
}

/// The start of `text` for a message, with an ellipsis when cut.
fn quoted(text: &str) -> String {
    let mut q: String = text.chars().take(QUOTED_CHARS).collect();
    if text.chars().count() > QUOTED_CHARS {
        q.push('…');
    }
    q
}
