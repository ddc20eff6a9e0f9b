//! Training the MAttNet-style grounder on the training renders: each image's objects as the
//! resolver sees them, instructions for every object from the project's own generator (every
//! description type the scene allows, the resolver deciding the target, drawn twice: once in the
//! generator's words, once said again by `dataset::paraphrase` in the lexicon's training words
//! and shapes of its own; some with a typo), the objects as the learned proposals and as the
//! ground-truth proposals give them, and MAttNet's ranking loss. Benchmark instances and the
//! committed scenes never enter.

use crate::grounder_net::{GrounderInputs, GrounderNet};
use crate::{TrainConfig, fit, save_onnx, seeded_device};
use burn::tensor::{Device, Tensor, TensorData};
use langgrasp::dataset::eval_proposals::labels_of;
use langgrasp::dataset::paraphrase::Paraphraser;
use langgrasp::dataset::render::observation;
use langgrasp::dataset::render::{ImageMeta, load_image, load_rgb};
use langgrasp::geometry::CameraPose;
use langgrasp::geometry::Pose;
use langgrasp::metrics::mask_iou;
use langgrasp::objects::{Library, ObjectRecord};
use langgrasp::perception::grounding::matt_inputs::{
    CONTEXT, LOCATION, MAX_OBJECTS, MAX_WORDS, NEIGHBOURS, ObjectInputs, VISUAL, WordInputs,
    object_inputs, word_inputs,
};
use langgrasp::perception::language::{TOKEN_FEATURE_DIM, TextEncoder};
use langgrasp::perception::proposals::{ProposalSource, truth_proposals};
use langgrasp::scene::SceneView;
use langgrasp::scene::instructions::generate_instructions;
use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;
use std::path::Path;

/// MAttNet's ranking margin.
pub const MARGIN: f32 = 0.1;
/// Instructions are drawn this many times per image (the same targets, other words); every
/// draw after the first is paraphrased.
pub const WORDINGS: u64 = 2;
/// Share of instructions also learned with one typo.
pub const TYPO_SHARE: f64 = 0.2;
/// A proposal is an instance when their masks overlap by at least this IoU.
pub const SAME_OBJECT_IOU: f64 = 0.5;

/// One frame's objects as the network sees them.
#[derive(Clone, Debug)]
pub struct Frame {
    /// The inputs.
    pub objects: ObjectInputs,
}

/// One instruction on one frame.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// Index into the frames.
    pub frame: usize,
    /// Index into the texts.
    pub text: usize,
    /// The target's slot.
    pub target: usize,
}

/// Everything training reads.
pub struct GroundingData {
    /// The frames (each image once per proposal source).
    pub frames: Vec<Frame>,
    /// Each distinct text's word inputs.
    pub texts: Vec<WordInputs>,
    /// The text strings, in the same order.
    pub strings: Vec<String>,
    /// The samples.
    pub samples: Vec<Sample>,
    /// Per sample, the other samples of its frame with another target (negative sentences).
    pub others: Vec<Vec<usize>>,
}

/// The objects of an image as the resolver sees them, from its meta and the library.
fn view_of(meta: &ImageMeta, library: &Library, dir: &Path) -> anyhow::Result<SceneView> {
    let camera = CameraPose {
        world_from_camera: Pose::from(&meta.camera),
    };
    let mut objects: Vec<(String, &ObjectRecord, Pose)> = Vec::new();
    for inst in &meta.instances {
        let record = library.get(&inst.object, dir)?;
        let pose = camera.world_from_camera * Pose::from(&inst.pose_in_camera);
        objects.push((format!("o{}", inst.index), record, pose));
    }
    Ok(SceneView::new(&objects, &camera, &meta.intrinsics))
}

/// `text` with one typo: two neighbouring letters of a longer word swapped, or one dropped.
pub fn with_typo(text: &str, rng: &mut ChaCha8Rng) -> String {
    let words: Vec<&str> = text.split(' ').collect();
    let long: Vec<usize> = (0..words.len())
        .filter(|&i| words[i].chars().count() >= 4)
        .collect();
    let Some(&w) = long.choose(rng) else {
        return text.to_string();
    };
    let mut chars: Vec<char> = words[w].chars().collect();
    let at = rng.random_range(1..chars.len() - 1);
    if rng.random_bool(0.5) {
        chars.swap(at, at + 1);
    } else {
        chars.remove(at);
    }
    let typo: String = chars.into_iter().collect();
    words
        .iter()
        .enumerate()
        .map(|(i, word)| if i == w { typo.as_str() } else { word })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Builds the training data from the first `images` images of `data`.
pub fn grounding_data(
    data: &Path,
    objects_dir: &Path,
    images: usize,
    proposals: &mut dyn ProposalSource,
    encoder: &mut TextEncoder,
    seed: u64,
    mut on_image: impl FnMut(usize),
) -> anyhow::Result<GroundingData> {
    let library = Library::load(objects_dir)?;
    let mut out = GroundingData {
        frames: Vec::new(),
        texts: Vec::new(),
        strings: Vec::new(),
        samples: Vec::new(),
        others: Vec::new(),
    };
    let mut text_index: HashMap<String, usize> = HashMap::new();
    let paraphraser = Paraphraser::committed();
    for index in 0..images {
        let image = load_image(data, index)?;
        let rgb = load_rgb(data, index)?;
        let meta = &image.meta;
        let obs = observation(meta, &image, &rgb);
        let labels = labels_of(meta, &library, objects_dir)?;
        let view = view_of(meta, &library, objects_dir)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ (index as u64).wrapping_mul(0x9e37_79b9));
        let mut asked: Vec<(String, u16)> = Vec::new();
        for round in 0..WORDINGS {
            for ins in generate_instructions(&view, &mut rng) {
                let instance: u16 = ins.target[1..].parse()?;
                let text = if round == 0 {
                    ins.text
                } else {
                    paraphraser.paraphrase(&ins, &mut rng)
                };
                if rng.random_bool(TYPO_SHARE) {
                    asked.push((with_typo(&text, &mut rng), instance));
                }
                asked.push((text, instance));
            }
        }
        let learned = proposals
            .propose(&obs)
            .map_err(|e| anyhow::anyhow!("image {index}: {e}"))?;
        let truth = truth_proposals(&obs, &image.instances, &labels);
        for found in [learned, truth] {
            let objects = object_inputs(&obs, &found);
            let slot_of = |instance: u16| {
                let mask: Vec<bool> = image.instances.iter().map(|&v| v == instance).collect();
                objects
                    .slots
                    .iter()
                    .enumerate()
                    .map(|(s, &p)| (s, mask_iou(&found[p].mask, &mask)))
                    .filter(|(_, iou)| *iou >= SAME_OBJECT_IOU)
                    .max_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(s, _)| s)
            };
            let frame = out.frames.len();
            let first = out.samples.len();
            for (text, instance) in &asked {
                let Some(target) = slot_of(*instance) else {
                    continue;
                };
                let next = text_index.len();
                let t = *text_index.entry(text.clone()).or_insert(next);
                if t == out.texts.len() {
                    let features = encoder.encode(text)?;
                    out.texts.push(word_inputs(&features));
                    out.strings.push(text.clone());
                }
                out.samples.push(Sample {
                    frame,
                    text: t,
                    target,
                });
            }
            let here = first..out.samples.len();
            for i in here.clone() {
                let others = here
                    .clone()
                    .filter(|&j| out.samples[j].target != out.samples[i].target)
                    .collect();
                out.others.push(others);
            }
            out.frames.push(Frame { objects });
        }
        on_image(index);
    }
    Ok(out)
}

/// The network's inputs for frames and texts, batched.
fn batch_inputs(data: &GroundingData, pairs: &[(usize, usize)], device: &Device) -> GrounderInputs {
    let b = pairs.len();
    let mut words = Vec::with_capacity(b * MAX_WORDS * TOKEN_FEATURE_DIM);
    let mut word_mask = Vec::with_capacity(b * MAX_WORDS);
    let (mut visual, mut location, mut context, mut context_mask) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for &(frame, text) in pairs {
        let t = &data.texts[text];
        words.extend_from_slice(&t.words);
        word_mask.extend_from_slice(&t.mask);
        let o = &data.frames[frame].objects;
        visual.extend_from_slice(&o.visual);
        location.extend_from_slice(&o.location);
        context.extend_from_slice(&o.context);
        context_mask.extend_from_slice(&o.context_mask);
    }
    let t3 = |v: Vec<f32>, s: [usize; 3]| Tensor::<3>::from_data(TensorData::new(v, s), device);
    (
        (
            t3(words, [b, MAX_WORDS, TOKEN_FEATURE_DIM]),
            Tensor::<2>::from_data(TensorData::new(word_mask, [b, MAX_WORDS]), device),
        ),
        (
            t3(visual, [b, MAX_OBJECTS, VISUAL]),
            t3(location, [b, MAX_OBJECTS, LOCATION]),
        ),
        (
            Tensor::<4>::from_data(
                TensorData::new(context, [b, MAX_OBJECTS, NEIGHBOURS, CONTEXT]),
                device,
            ),
            t3(context_mask, [b, MAX_OBJECTS, NEIGHBOURS]),
        ),
    )
}

/// MAttNet's ranking loss for a batch: every other proposal of the frame as a negative object,
/// and another instruction of the frame (about another object) as the negative sentence, each
/// with margin [`MARGIN`].
fn loss(
    model: &GrounderNet,
    data: &GroundingData,
    chunk: &[usize],
    rng: &mut ChaCha8Rng,
    device: &Device,
) -> Tensor<1> {
    let b = chunk.len();
    let mut pairs: Vec<(usize, usize)> = chunk
        .iter()
        .map(|&i| (data.samples[i].frame, data.samples[i].text))
        .collect();
    let mut has_negative = Vec::with_capacity(b);
    for &i in chunk {
        let s = data.samples[i];
        match data.others[i].choose(rng) {
            Some(&j) => {
                pairs.push((s.frame, data.samples[j].text));
                has_negative.push(1.0f32);
            }
            None => {
                pairs.push((s.frame, s.text));
                has_negative.push(0.0);
            }
        }
    }
    let (scores, _) = model.forward(batch_inputs(data, &pairs, device));
    let own = scores.clone().slice([0..b, 0..MAX_OBJECTS]);
    let negative_sentence = scores.slice([b..2 * b, 0..MAX_OBJECTS]);
    let (mut target, mut others) = (Vec::new(), Vec::new());
    for &i in chunk {
        let s = data.samples[i];
        let filled = data.frames[s.frame].objects.slots.len();
        for slot in 0..MAX_OBJECTS {
            target.push(f32::from(u8::from(slot == s.target)));
            others.push(f32::from(u8::from(slot != s.target && slot < filled)));
        }
    }
    let t2 = |v: Vec<f32>| Tensor::<2>::from_data(TensorData::new(v, [b, MAX_OBJECTS]), device);
    let (target, others) = (t2(target), t2(others));
    let positive = (own.clone() * target.clone()).sum_dim(1);
    let object_count = others.clone().sum_dim(1).clamp_min(1.0);
    let object_term = ((own - positive.clone()).add_scalar(MARGIN).clamp_min(0.0) * others)
        .sum_dim(1)
        / object_count;
    let negative = (negative_sentence * target).sum_dim(1);
    let mask = Tensor::<2>::from_data(TensorData::new(has_negative, [b, 1]), device);
    let sentence_term = (negative - positive).add_scalar(MARGIN).clamp_min(0.0) * mask;
    (object_term + sentence_term).mean()
}

/// Trains the grounder; returns it and the mean loss per epoch.
pub fn train_grounder(
    data: &GroundingData,
    config: TrainConfig,
    progress: impl FnMut(usize, f64),
) -> (GrounderNet, Vec<f64>) {
    let device = seeded_device(config.seed);
    let rng = std::cell::RefCell::new(ChaCha8Rng::seed_from_u64(config.seed ^ 0x5eed));
    fit(
        GrounderNet::new(&device),
        data.samples.len(),
        config,
        &device,
        progress,
        |model, chunk, device| loss(model, data, chunk, &mut rng.borrow_mut(), device),
    )
}

/// Grounding accuracy (the target's slot scores highest) of `model` on `samples`, percent.
pub fn accuracy(model: &GrounderNet, data: &GroundingData, samples: &[usize]) -> f64 {
    let device = Device::default();
    let mut hits = 0;
    for chunk in samples.chunks(256) {
        let pairs: Vec<(usize, usize)> = chunk
            .iter()
            .map(|&i| (data.samples[i].frame, data.samples[i].text))
            .collect();
        let (scores, _) = model.forward(batch_inputs(data, &pairs, &device));
        let scores = scores.into_data().try_to_vec::<f32>().expect("f32 scores");
        for (row, &i) in scores.chunks(MAX_OBJECTS).zip(chunk) {
            let s = data.samples[i];
            let filled = data.frames[s.frame].objects.slots.len();
            let best = (0..filled)
                .max_by(|&a, &b| row[a].total_cmp(&row[b]))
                .unwrap_or(0);
            hits += usize::from(best == s.target);
        }
    }
    100.0 * hits as f64 / samples.len().max(1) as f64
}

/// Exports the grounder (batch 1) to `path`.
pub fn export_grounder(model: &GrounderNet, path: &Path) -> anyhow::Result<()> {
    let device = Device::default();
    let sample = zero_inputs(&device);
    let onnx = burn_onnx::export::OnnxExporter::new()
        .export(model, sample, |m, x| m.forward(x))
        .map_err(|e| anyhow::anyhow!("exporting {}: {e}", path.display()))?;
    save_onnx(&onnx, path)
}

fn zero_inputs(device: &Device) -> GrounderInputs {
    (
        (
            Tensor::<3>::zeros([1, MAX_WORDS, TOKEN_FEATURE_DIM], device),
            Tensor::<2>::zeros([1, MAX_WORDS], device),
        ),
        (
            Tensor::<3>::zeros([1, MAX_OBJECTS, VISUAL], device),
            Tensor::<3>::zeros([1, MAX_OBJECTS, LOCATION], device),
        ),
        (
            Tensor::<4>::zeros([1, MAX_OBJECTS, NEIGHBOURS, CONTEXT], device),
            Tensor::<3>::zeros([1, MAX_OBJECTS, NEIGHBOURS], device),
        ),
    )
}

/// burn's scores and weights for sample `i` (for the parity check), with its six inputs.
pub fn grounder_burn(
    model: &GrounderNet,
    data: &GroundingData,
    i: usize,
) -> (Vec<f32>, [Vec<f32>; 6]) {
    let device = Device::default();
    let s = data.samples[i];
    let (scores, weights) = model.forward(batch_inputs(data, &[(s.frame, s.text)], &device));
    let mut out = scores.into_data().try_to_vec::<f32>().expect("f32");
    out.extend(weights.into_data().try_to_vec::<f32>().expect("f32"));
    let t = &data.texts[s.text];
    let o = &data.frames[s.frame].objects;
    let inputs = [
        t.words.clone(),
        t.mask.clone(),
        o.visual.clone(),
        o.location.clone(),
        o.context.clone(),
        o.context_mask.clone(),
    ];
    (out, inputs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_typo_changes_one_longer_word_by_one_letter() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..20 {
            let t = with_typo("Hand the red mug to me", &mut rng);
            assert!(t.starts_with("Hand") || t.ends_with("to me"), "{t}");
            let changed: Vec<(&str, &str)> = t
                .split(' ')
                .zip("Hand the red mug to me".split(' '))
                .filter(|(a, b)| a != b)
                .collect();
            assert_eq!(changed.len(), 1, "{t}");
            assert!(changed[0].1 == "Hand", "{t}");
        }
    }
}
