//! Training the proposal head, much as Mask R-CNN trains its second stage. The crops:
//! - around the first stages' own candidates on the training images: an object where most of
//!   a candidate's mask lies on one instance (a fragment too, so that the head learns to draw
//!   the whole object), background where it lies on none;
//! - around every instance, with its mask coarsened the way the first stage draws it and its
//!   window jittered;
//! - around fragments of instances;
//! - random crops of the background.
//!
//! The targets are the instance's category, colour and full-resolution mask in the crop. Also
//! here: flips and colour jitter, the losses, and the export.

use crate::head_net::HeadNet;
use crate::{TrainConfig, fit, save_onnx, seeded_device};
use burn::tensor::activation::log_softmax;
use burn::tensor::{Device, Tensor, TensorData};
use langgrasp::dataset::eval_proposals::labels_of;
use langgrasp::dataset::render::observation;
use langgrasp::dataset::render::{load_image, load_rgb};
use langgrasp::geometry::PixelRect;
use langgrasp::objects::{COLOUR_NAMES, Library, colour_index};
use langgrasp::perception::proposals::category_slot;
use langgrasp::perception::proposals::head::{
    FirstStages, HEAD_CHANNELS, HEAD_COLOUR, HEAD_FEATURE, HEAD_MASK, HEAD_SIZE, Window,
    head_input, mirror_rows,
};
use langgrasp::perception::proposals::net::{CATEGORY_CHANNELS, DOWNSAMPLE};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

/// A proposal with at least this share of its mask on one instance is that object …
pub const POSITIVE_SHARE: f64 = 0.5;
/// … and one with less than this share on every instance is background.
pub const BACKGROUND_SHARE: f64 = 0.2;
/// Instances with fewer visible pixels than this get no crop of their own.
const MIN_INSTANCE_PIXELS: usize = 60;
/// Background crops drawn at random per image (the first stage makes few mistakes on the
/// images it was trained on, so its own false proposals are too rare to learn from) …
const RANDOM_BACKGROUNDS: usize = 3;
/// … each an ellipse of which at most this share lies on objects.
const BACKGROUND_ON_OBJECTS: f64 = 0.1;

/// One crop and its targets.
#[derive(Clone, Debug)]
pub struct HeadSample {
    /// `head_input`, channel-major.
    pub input: Vec<f32>,
    /// 0 = background, else 1 + the category's slot.
    pub class: u8,
    /// Colour index (meaningless on background).
    pub colour: u8,
    /// The instance's mask in the crop, 0/1 (all 0 on background).
    pub mask: Vec<f32>,
}

/// The mask as the first stage sees it: each pixel takes the value at its
/// [`DOWNSAMPLE`]-block's centre.
fn coarsened(mask: &[bool], width: usize) -> Vec<bool> {
    let height = mask.len() / width;
    (0..mask.len())
        .map(|i| {
            let (u, v) = (i % width, i / width);
            let cu = (u / DOWNSAMPLE * DOWNSAMPLE + DOWNSAMPLE / 2).min(width - 1);
            let cv = (v / DOWNSAMPLE * DOWNSAMPLE + DOWNSAMPLE / 2).min(height - 1);
            mask[cv * width + cu]
        })
        .collect()
}

/// `w` moved by up to a tenth of its side and scaled by 0.9–1.15.
fn jittered(w: Window, rng: &mut ChaCha8Rng) -> Window {
    let side = w.side * rng.random_range(0.9..1.15);
    let (cx, cy) = (w.x0 + w.side / 2.0, w.y0 + w.side / 2.0);
    let dx = rng.random_range(-0.1..0.1) * w.side;
    let dy = rng.random_range(-0.1..0.1) * w.side;
    Window {
        x0: cx + dx - side / 2.0,
        y0: cy + dy - side / 2.0,
        side,
    }
}

/// A piece of `mask` (box `b`): the part inside a band across its longer side, 35–70% of it,
/// at a random place.
fn fragment(mask: &[bool], b: &PixelRect, width: usize, rng: &mut ChaCha8Rng) -> Vec<bool> {
    let tall = b.y1 - b.y0 >= b.x1 - b.x0;
    let (lo, hi) = if tall { (b.y0, b.y1) } else { (b.x0, b.x1) };
    let len = (hi - lo) as f32;
    let keep = (len * rng.random_range(0.35..0.7)).max(1.0) as u32;
    let start = lo + rng.random_range(0..=(hi - lo).saturating_sub(keep));
    mask.iter()
        .enumerate()
        .map(|(i, &m)| {
            let along = if tall { i / width } else { i % width } as u32;
            m && (start..start + keep).contains(&along)
        })
        .collect()
}

/// A random ellipse mask in the frame of `k`, 24–160 pixels across.
fn random_blob(k: &langgrasp::geometry::Intrinsics, rng: &mut ChaCha8Rng) -> Vec<bool> {
    let (w, h) = (k.width as usize, k.height as usize);
    let (rx, ry) = (
        rng.random_range(12.0..80.0f32),
        rng.random_range(12.0..80.0f32),
    );
    let cx = rng.random_range(rx..w as f32 - rx);
    let cy = rng.random_range(ry..h as f32 - ry);
    (0..w * h)
        .map(|i| {
            let (u, v) = ((i % w) as f32 + 0.5, (i / w) as f32 + 0.5);
            ((u - cx) / rx).powi(2) + ((v - cy) / ry).powi(2) <= 1.0
        })
        .collect()
}

/// The crop's mask target for the frame mask `truth`.
fn mask_target(k: &langgrasp::geometry::Intrinsics, truth: &[bool], w: &Window) -> Vec<f32> {
    w.sources(k)
        .iter()
        .map(|s| f32::from(u8::from(s.is_some_and(|i| truth[i]))))
        .collect()
}

/// The samples of the first `images` images of the dataset in `dir`: around the candidates of
/// the `first` stages, around every instance and its fragments, and of random background.
pub fn head_samples(
    dir: &Path,
    library_dir: &Path,
    images: usize,
    first: &mut FirstStages,
    seed: u64,
    mut progress: impl FnMut(usize),
) -> anyhow::Result<Vec<HeadSample>> {
    let library = Library::load(library_dir)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x4ead);
    let mut out = Vec::new();
    for index in 0..images {
        let image = load_image(dir, index)?;
        let rgb = load_rgb(dir, index)?;
        let labels = labels_of(&image.meta, &library, library_dir)?;
        let obs = observation(&image.meta, &image, &rgb);
        let k = obs.intrinsics;
        let truths: Vec<(Vec<bool>, u8, u8)> = labels
            .iter()
            .map(|l| {
                let mask = image.instances.iter().map(|&v| v == l.index).collect();
                let colour = colour_index(&l.colour).unwrap_or(0) as u8;
                (mask, 1 + category_slot(l.category) as u8, colour)
            })
            .collect();
        let sample = |mask: &[bool], w: Window, truth: Option<&(Vec<bool>, u8, u8)>| HeadSample {
            input: head_input(&obs, mask, &w),
            class: truth.map_or(0, |t| t.1),
            colour: truth.map_or(0, |t| t.2),
            mask: truth.map_or(vec![0.0; HEAD_SIZE * HEAD_SIZE], |t| {
                mask_target(&k, &t.0, &w)
            }),
        };
        for p in first.candidates(&obs)?.all {
            let area = p.area().max(1) as f64;
            let best = truths
                .iter()
                .map(|t| p.mask.iter().zip(&t.0).filter(|(a, b)| **a && **b).count() as f64 / area)
                .enumerate()
                .fold((0, 0.0), |b, (i, v)| if v > b.1 { (i, v) } else { b });
            let w = Window::around(&p.bbox);
            if best.1 >= POSITIVE_SHARE {
                out.push(sample(&p.mask, w, Some(&truths[best.0])));
            } else if best.1 < BACKGROUND_SHARE {
                out.push(sample(&p.mask, w, None));
            }
        }
        for t in &truths {
            if t.0.iter().filter(|m| **m).count() < MIN_INSTANCE_PIXELS {
                continue;
            }
            let coarse = coarsened(&t.0, k.width as usize);
            let Some(b) = PixelRect::of_mask(&coarse, &k) else {
                continue;
            };
            out.push(sample(
                &coarse,
                jittered(Window::around(&b), &mut rng),
                Some(t),
            ));
            let part = fragment(&coarse, &b, k.width as usize, &mut rng);
            if let Some(pb) = PixelRect::of_mask(&part, &k) {
                out.push(sample(
                    &part,
                    jittered(Window::around(&pb), &mut rng),
                    Some(t),
                ));
            }
        }
        for _ in 0..RANDOM_BACKGROUNDS {
            let blob = random_blob(&k, &mut rng);
            let area = blob.iter().filter(|m| **m).count();
            let on_objects = blob
                .iter()
                .zip(image.instances.iter())
                .filter(|(b, v)| **b && **v != 0)
                .count();
            let Some(b) = PixelRect::of_mask(&blob, &k) else {
                continue;
            };
            if (on_objects as f64) <= BACKGROUND_ON_OBJECTS * area as f64 {
                out.push(sample(&blob, Window::around(&b), None));
            }
        }
        progress(index);
    }
    Ok(out)
}

/// `s` flipped left–right half the time, its colours jittered as the first stage's are.
fn augmented(s: &HeadSample, rng: &mut ChaCha8Rng) -> HeadSample {
    let mut out = s.clone();
    let n = HEAD_SIZE;
    if rng.random::<bool>() {
        mirror_rows(&mut out.input);
        mirror_rows(&mut out.mask);
    }
    let shift: f32 = rng.random_range(-0.05..0.05);
    for c in 0..3 {
        let gain: f32 = rng.random_range(0.92..1.08);
        for v in &mut out.input[c * n * n..(c + 1) * n * n] {
            *v = (*v * gain + shift).clamp(0.0, 1.0);
        }
    }
    out
}

/// The loss of a batch: cross-entropy of the class; over the objects, cross-entropy of the
/// colour and the mean binary cross-entropy of the mask.
fn loss(model: &HeadNet, samples: &[HeadSample], device: &Device) -> Tensor<1> {
    let b = samples.len();
    let plane = HEAD_SIZE * HEAD_SIZE;
    let input: Vec<f32> = samples.iter().flat_map(|s| s.input.clone()).collect();
    let x = Tensor::<4>::from_data(
        TensorData::new(input, [b, HEAD_CHANNELS, HEAD_SIZE, HEAD_SIZE]),
        device,
    );
    let hot = |value: fn(&HeadSample) -> u8, n: usize| {
        let mut v = vec![0.0f32; b * n];
        for (i, s) in samples.iter().enumerate() {
            v[i * n + value(s) as usize] = 1.0;
        }
        Tensor::<2>::from_data(TensorData::new(v, [b, n]), device)
    };
    let objects: Vec<f32> = samples
        .iter()
        .map(|s| f32::from(u8::from(s.class > 0)))
        .collect();
    let count = objects.iter().sum::<f32>().max(1.0);
    let objects = Tensor::<2>::from_data(TensorData::new(objects, [b, 1]), device);
    let masks: Vec<f32> = samples.iter().flat_map(|s| s.mask.clone()).collect();
    let masks = Tensor::<2>::from_data(TensorData::new(masks, [b, plane]), device);
    let out = model.forward(x);
    let class = -(log_softmax(out.clone().narrow(1, 0, CATEGORY_CHANNELS), 1)
        * hot(|s| s.class, CATEGORY_CHANNELS))
    .sum()
        / b as f32;
    let colour = -(log_softmax(
        out.clone()
            .narrow(1, HEAD_COLOUR, HEAD_FEATURE - HEAD_COLOUR),
        1,
    ) * hot(|s| s.colour, COLOUR_NAMES.len())
        * objects.clone())
    .sum()
        / count;
    let m = out.narrow(1, HEAD_MASK, plane);
    let softplus = (m.clone().abs().neg().exp() + 1.0).log();
    let mask = ((burn::tensor::activation::relu(m.clone()) - m * masks + softplus) * objects).sum()
        / (count * plane as f32);
    class + colour + mask * 4.0
}

/// Trains the head; returns it and the mean loss per epoch.
pub fn train_head(
    samples: &[HeadSample],
    config: TrainConfig,
    progress: impl FnMut(usize, f64),
) -> (HeadNet, Vec<f64>) {
    let device = seeded_device(config.seed);
    let rng = std::cell::RefCell::new(ChaCha8Rng::seed_from_u64(config.seed ^ 0x9e38));
    fit(
        HeadNet::new(&device),
        samples.len(),
        config,
        &device,
        progress,
        |model, chunk, device| {
            let mut rng = rng.borrow_mut();
            let chosen: Vec<HeadSample> = chunk
                .iter()
                .map(|&i| augmented(&samples[i], &mut rng))
                .collect();
            loss(model, &chosen, device)
        },
    )
}

/// Exports the head (input [1, HEAD_CHANNELS, HEAD_SIZE, HEAD_SIZE]) to `path`.
pub fn export_head(model: &HeadNet, path: &Path) -> anyhow::Result<()> {
    let device = Device::default();
    let sample = Tensor::<4>::zeros([1, HEAD_CHANNELS, HEAD_SIZE, HEAD_SIZE], &device);
    let onnx = burn_onnx::export::OnnxExporter::new()
        .export(model, sample, |m, x| m.forward(x))
        .map_err(|e| anyhow::anyhow!("exporting {}: {e}", path.display()))?;
    save_onnx(&onnx, path)
}

/// burn's output for one crop input.
pub fn head_burn(model: &HeadNet, input: &[f32]) -> Vec<f32> {
    let device = Device::default();
    let x = Tensor::<4>::from_data(
        TensorData::new(input.to_vec(), [1, HEAD_CHANNELS, HEAD_SIZE, HEAD_SIZE]),
        &device,
    );
    model
        .forward(x)
        .into_data()
        .try_to_vec::<f32>()
        .expect("f32 output")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_coarsened_mask_takes_each_block_centre_and_a_fragment_is_a_band_of_the_mask() {
        let width = 16;
        // A 6 × 12 rectangle at (3, 2).
        let mask: Vec<bool> = (0..width * 16)
            .map(|i| (3..9).contains(&(i % width)) && (2..14).contains(&(i / width)))
            .collect();
        let coarse = coarsened(&mask, width);
        // Block (0..4, 0..4) looks at pixel (2, 2): outside; block (4..8, 4..8) at (6, 6): inside.
        assert!(!coarse[width + 1]);
        assert!(coarse[5 * width + 5]);
        let b = PixelRect::of_mask(
            &mask,
            &langgrasp::geometry::Intrinsics {
                width: width as u32,
                height: 16,
                ..langgrasp::geometry::Intrinsics::D415_640X480
            },
        )
        .unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..20 {
            let part = fragment(&mask, &b, width, &mut rng);
            let rows: Vec<usize> = (0..16)
                .filter(|y| (0..width).any(|x| part[y * width + x]))
                .collect();
            // A band of whole rows of the tall mask, 35–70% of its 12 rows, inside it.
            assert!((4..=8).contains(&rows.len()), "{rows:?}");
            assert!(rows.windows(2).all(|r| r[1] == r[0] + 1));
            assert!(part.iter().zip(&mask).all(|(p, m)| !p || *m));
            let y = rows[0];
            assert_eq!((0..width).filter(|x| part[y * width + x]).count(), 6);
        }
    }
}
