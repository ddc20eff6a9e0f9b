//! Stage 1's second half: the instruction chooses one of the proposals (DESIGN.md's grounding
//! implementations; the ground-truth choice is [`super::stages::best_covering`]).
//!
//! - [`captions`]: what a captioner says about each proposal, from its labels and its box among
//!   the others;
//! - [`ingress`]: the INGRESS-style caption matcher (MiniLM sentence similarity, a
//!   self-referential then a relational step; nothing trained on this project's instructions);
//! - [`sentences`]: MiniLM sentence vectors, computed once per text, and the no-match gate;
//! - [`spelling`] and [`synonyms`]: typos corrected and a person's words read as the
//!   generator's, before either grounder reads the instruction;
//! - [`vocabulary`]: what the gate compares an instruction with.

pub mod captions;
pub mod ingress;
pub mod matt_inputs;
pub mod matt_net;
pub mod sentences;
pub mod spelling;
pub mod synonyms;
pub mod vocabulary;

pub use ingress::IngressGrounder;

use crate::perception::stages::Observation;
use crate::perception::stages::Proposal;

/// A proposal's box width and height in metres at the median depth of its mask's valid pixels,
/// or of its box's when the mask has none (glass), or at 0.8 m when neither has.
pub fn metric_extent(obs: &Observation, p: &Proposal) -> (f64, f64) {
    let w = obs.intrinsics.width as usize;
    let b = p.bbox;
    let median = |keep: &dyn Fn(usize) -> bool| {
        let mut depths: Vec<f32> = b
            .indices(w)
            .filter(|&i| keep(i) && obs.depth_m[i] > 0.0)
            .map(|i| obs.depth_m[i])
            .collect();
        if depths.is_empty() {
            return None;
        }
        Some(crate::stats::median(&mut depths) as f64)
    };
    let z = median(&|i| p.mask[i])
        .or_else(|| median(&|_| true))
        .unwrap_or(0.8);
    let k = &obs.intrinsics;
    (
        (b.x1 - b.x0) as f64 * z / k.fx,
        (b.y1 - b.y0) as f64 * z / k.fy,
    )
}
