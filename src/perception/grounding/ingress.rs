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
//! captioner was likewise trained on other data). An instruction for something not in view is
//! a no-match ([`super::sentences::Sentences::no_match`]).

use super::captions::{Seen, caption, relational_captions};
use super::sentences::{Sentences, joined};
use crate::perception::language::LanguageError;
use crate::perception::stages::Proposal;
use crate::perception::stages::{Choice, Grounder, Observation, StageError};

/// Proposals whose caption scores within this of the best go to the relational step.
pub const CANDIDATE_GAP: f32 = 0.1;
/// At most this many candidates go to the relational step (INGRESS's limit).
pub const MAX_CANDIDATES: usize = 5;

/// The INGRESS-style caption matcher.
pub struct IngressGrounder {
    sentences: Sentences,
}

impl IngressGrounder {
    /// The grounder on the language model `make deps` fetched.
    pub fn load_default() -> Result<IngressGrounder, LanguageError> {
        Ok(IngressGrounder {
            sentences: Sentences::load_default()?,
        })
    }

    /// The best similarity of `expression` to any of `captions`.
    fn best_match(&mut self, expression: &[f32], captions: &[String]) -> Result<f32, StageError> {
        Ok(self.sentences.best_match(expression, captions)?.0)
    }
}

impl Grounder for IngressGrounder {
    fn choose(&mut self, obs: &Observation, proposals: &[Proposal]) -> Result<Choice, StageError> {
        let (text, spelled) = self.sentences.as_read(obs.instruction);
        let note = joined(spelled, self.sentences.cut_note(&text)?);
        let in_view: Vec<_> = proposals.iter().map(|p| p.category).collect();
        if let Some(why) = self.sentences.no_match(&text, &in_view)? {
            return Ok(Choice {
                scores: vec![0.0; proposals.len()],
                chosen: Err(why),
                note,
            });
        }
        let expression = self.sentences.vector(&text)?.to_vec();
        let seen = Seen::all(obs, proposals);
        let captions: Vec<String> = seen.iter().map(caption).collect();
        let mut scores = Vec::with_capacity(captions.len());
        for c in &captions {
            scores.push(self.best_match(&expression, std::slice::from_ref(c))?);
        }
        let mut order: Vec<usize> = (0..scores.len()).collect();
        order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]).then(a.cmp(&b)));
        let best = order[0];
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
