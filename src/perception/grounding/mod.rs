//! Stage 1's second half: the instruction chooses one of the proposals (DESIGN.md's grounding
//! implementations; the ground-truth choice is [`super::stages::best_covering`]).
//!
//! - [`captions`]: what a captioner says about each proposal, from its labels and its box among
//!   the others;
//! - [`ingress`]: the INGRESS-style caption matcher (MiniLM sentence similarity, a
//!   self-referential then a relational step; nothing trained on this project's instructions).

pub mod captions;
pub mod ingress;

pub use ingress::IngressGrounder;
