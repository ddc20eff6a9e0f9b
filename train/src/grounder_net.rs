//! The MAttNet-style grounder (Yu et al., CVPR 2018), compact, in the form burn-onnx exports
//! (../shared/ML-EXPORT.md): the GRU unrolled by hand over the fixed word window, softmax and
//! masked maxima written out, normalisation by `sum_dim` and `sqrt`.
//!
//! - language: MiniLM token features → Linear + ReLU → a bidirectional GRU (masked: past the
//!   sentence the state holds) → three phrase attentions (subject, location, relationship), each
//!   a softmax over the words of a Linear score, weighting the embedded words; module weights a
//!   softmax of a Linear of the two final states;
//! - each module: the object side and the phrase side each through Linear + ReLU + Linear to a
//!   unit vector, matched by cosine; the relationship module takes the best of the proposal's
//!   neighbours (masked);
//! - score = Σ module weight × module match, less, in the relationship module, how well the
//!   proposal itself fits the relationship phrase as a subject (its own subject embedding
//!   against the phrase through the subject branch), weighted by a sigmoid of the sentence
//!   state: the target of "the bowl next to the pink bowl" is not the pink bowl.

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::{relu, sigmoid};
use burn::tensor::{Device, Tensor};
use langgrasp::perception::grounding::matt_inputs::{
    CONTEXT, LOCATION, MAX_OBJECTS, NEIGHBOURS, VISUAL,
};
use langgrasp::perception::language::TOKEN_FEATURE_DIM;

/// Width of the embedded words.
const EMBED: usize = 128;
/// GRU state per direction.
const HIDDEN: usize = 64;
/// Width of the matching space.
const JOINT: usize = 128;

/// Linear → ReLU → Linear, the matching branches' shape.
#[derive(Module, Debug)]
pub struct Branch {
    first: Linear,
    second: Linear,
}

impl Branch {
    fn new(input: usize, device: &Device) -> Branch {
        Branch {
            first: LinearConfig::new(input, JOINT).init(device),
            second: LinearConfig::new(JOINT, JOINT).init(device),
        }
    }

    /// [.., input] → unit vectors [.., JOINT].
    fn unit<const D: usize>(&self, x: Tensor<D>) -> Tensor<D> {
        unit(self.second.forward(relu(self.first.forward(x))))
    }
}

/// `x` scaled to unit length along its last dimension.
fn unit<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    let norm = (x.clone() * x.clone())
        .sum_dim(D - 1)
        .add_scalar(1e-8)
        .sqrt();
    x / norm
}

/// Softmax along dimension 1 of [B, L], written out (max-shifted exp over its sum).
fn softmax_rows(x: Tensor<2>) -> Tensor<2> {
    let max = x.clone().max_dim_with_indices(1).0;
    let e = (x - max).exp();
    let sum = e.clone().sum_dim(1);
    e / sum
}

/// One GRU direction, its six projections kept apart so that the unrolled step exports.
#[derive(Module, Debug)]
pub struct GruCell {
    input_reset: Linear,
    input_update: Linear,
    input_new: Linear,
    hidden_reset: Linear,
    hidden_update: Linear,
    hidden_new: Linear,
}

impl GruCell {
    fn new(device: &Device) -> GruCell {
        let input = || LinearConfig::new(EMBED, HIDDEN).init(device);
        let hidden = || LinearConfig::new(HIDDEN, HIDDEN).init(device);
        GruCell {
            input_reset: input(),
            input_update: input(),
            input_new: input(),
            hidden_reset: hidden(),
            hidden_update: hidden(),
            hidden_new: hidden(),
        }
    }

    /// One step: word [B, EMBED], state [B, HIDDEN], mask [B, 1] (1 on a word) → new state.
    fn step(&self, x: Tensor<2>, h: Tensor<2>, m: Tensor<2>) -> Tensor<2> {
        let r = sigmoid(self.input_reset.forward(x.clone()) + self.hidden_reset.forward(h.clone()));
        let z =
            sigmoid(self.input_update.forward(x.clone()) + self.hidden_update.forward(h.clone()));
        let n = (self.input_new.forward(x) + r * self.hidden_new.forward(h.clone())).tanh();
        let next = (z.clone().neg().add_scalar(1.0)) * n + z * h.clone();
        next * m.clone() + h * (m.neg().add_scalar(1.0))
    }
}

/// The grounder.
#[derive(Module, Debug)]
pub struct GrounderNet {
    embed: Linear,
    forward_gru: GruCell,
    backward_gru: GruCell,
    attend_subject: Linear,
    attend_location: Linear,
    attend_relation: Linear,
    module_weights: Linear,
    anchor_weight: Linear,
    subject_object: Branch,
    subject_phrase: Branch,
    location_object: Branch,
    location_phrase: Branch,
    relation_object: Branch,
    relation_phrase: Branch,
}

/// The network's inputs, in the ONNX contract's order (`langgrasp`'s `GROUNDER_CONTRACT`).
pub type GrounderInputs = (
    (Tensor<3>, Tensor<2>),
    (Tensor<3>, Tensor<3>),
    (Tensor<4>, Tensor<3>),
);

impl GrounderNet {
    /// A fresh grounder.
    pub fn new(device: &Device) -> GrounderNet {
        let states = 2 * HIDDEN;
        GrounderNet {
            embed: LinearConfig::new(TOKEN_FEATURE_DIM, EMBED).init(device),
            forward_gru: GruCell::new(device),
            backward_gru: GruCell::new(device),
            attend_subject: LinearConfig::new(states, 1).init(device),
            attend_location: LinearConfig::new(states, 1).init(device),
            attend_relation: LinearConfig::new(states, 1).init(device),
            module_weights: LinearConfig::new(states, 3).init(device),
            anchor_weight: LinearConfig::new(states, 1).init(device),
            subject_object: Branch::new(VISUAL, device),
            subject_phrase: Branch::new(EMBED, device),
            location_object: Branch::new(LOCATION, device),
            location_phrase: Branch::new(EMBED, device),
            relation_object: Branch::new(CONTEXT, device),
            relation_phrase: Branch::new(EMBED, device),
        }
    }

    /// Inputs → (scores [B, MAX_OBJECTS], module weights [B, 3]).
    pub fn forward(&self, inputs: GrounderInputs) -> (Tensor<2>, Tensor<2>) {
        let ((words, word_mask), (visual, location), (context, context_mask)) = inputs;
        let [b, t, _] = words.dims();
        let embedded = relu(self.embed.forward(words));
        let step_of = |i: usize| {
            let x: Tensor<2> = embedded.clone().slice([0..b, i..i + 1]).reshape([b, EMBED]);
            let m: Tensor<2> = word_mask.clone().slice([0..b, i..i + 1]);
            (x, m)
        };
        let device = embedded.device();
        let mut h = Tensor::<2>::zeros([b, HIDDEN], &device);
        let mut forward_states = Vec::with_capacity(t);
        for i in 0..t {
            let (x, m) = step_of(i);
            h = self.forward_gru.step(x, h, m);
            forward_states.push(h.clone().reshape([b, 1, HIDDEN]));
        }
        let forward_last = h;
        let mut h = Tensor::<2>::zeros([b, HIDDEN], &device);
        let mut backward_states = Vec::with_capacity(t);
        for i in (0..t).rev() {
            let (x, m) = step_of(i);
            h = self.backward_gru.step(x, h, m);
            backward_states.push(h.clone().reshape([b, 1, HIDDEN]));
        }
        backward_states.reverse();
        let states = Tensor::cat(
            vec![
                Tensor::cat(forward_states, 1),
                Tensor::cat(backward_states, 1),
            ],
            2,
        );
        let last = Tensor::cat(vec![forward_last, h], 1);
        let weights = softmax_rows(self.module_weights.forward(last.clone()));
        let masking = (word_mask.clone() - 1.0) * 1e9;
        let phrase = |attend: &Linear| -> Tensor<2> {
            let s: Tensor<2> = attend.forward(states.clone()).reshape([b, t]);
            let a = softmax_rows(s + masking.clone()).reshape([b, t, 1]);
            (a * embedded.clone()).sum_dim(1).reshape([b, EMBED])
        };
        let (n, k) = (MAX_OBJECTS, NEIGHBOURS);
        let own = self.subject_object.unit(visual);
        let subject = matched(
            own.clone(),
            self.subject_phrase.unit(phrase(&self.attend_subject)),
            b,
        );
        let located = matched(
            self.location_object.unit(location),
            self.location_phrase.unit(phrase(&self.attend_location)),
            b,
        );
        let around = self
            .relation_object
            .unit(context.reshape([b, n * k, CONTEXT]));
        let relation_words = phrase(&self.attend_relation);
        let related: Tensor<3> =
            matched(around, self.relation_phrase.unit(relation_words.clone()), b)
                .reshape([b, n, k]);
        let is_anchor = relu(matched(own, self.subject_phrase.unit(relation_words), b));
        let anchor_weight = sigmoid(self.anchor_weight.forward(last.clone()));
        // Missing neighbours score −2 (below any cosine); a proposal with none scores 0.
        let masked = related * context_mask.clone() + (context_mask.clone() - 1.0) * 2.0;
        let best: Tensor<2> = masked.max_dim_with_indices(2).0.reshape([b, n]);
        let any: Tensor<2> = context_mask.max_dim_with_indices(2).0.reshape([b, n]);
        let relation = best * any - is_anchor * anchor_weight;
        let w = |i: usize| weights.clone().slice([0..b, i..i + 1]);
        let scores = subject * w(0) + located * w(1) + relation * w(2);
        (scores, weights)
    }
}

/// Cosines of [B, M, JOINT] unit vectors with one [B, JOINT] phrase → [B, M].
fn matched(objects: Tensor<3>, phrase: Tensor<2>, b: usize) -> Tensor<2> {
    let [_, m, _] = objects.dims();
    (objects * phrase.reshape([b, 1, JOINT]))
        .sum_dim(2)
        .reshape([b, m])
}
