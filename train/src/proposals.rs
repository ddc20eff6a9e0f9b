//! Training the proposal network: per image the network input (`network_input`) and the
//! per-pixel targets from the instance image and the library's labels — category (background
//! first), a Gaussian centre heatmap, the offset to the object's centre, the colour — with
//! colour jitter and horizontal flips; the losses; training and ONNX export.

use crate::proposal_net::ProposalNet;
use crate::{TrainConfig, fit, save_onnx, seeded_device};
use burn::tensor::activation::log_softmax;
use burn::tensor::{Device, Tensor, TensorData};
use langgrasp::dataset::eval_proposals::labels_of;
use langgrasp::dataset::render::{load_image, load_rgb};
use langgrasp::objects::{COLOUR_NAMES, Library, colour_index};
use langgrasp::perception::proposals::category_slot;
use langgrasp::perception::proposals::net::{
    CATEGORY_CHANNELS, CENTRE_CHANNEL, CENTRE_SIGMA_PX, COLOUR_CHANNEL, DOWNSAMPLE, INPUT_CHANNELS,
    OFFSET_CHANNEL, input_size, network_input,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

/// Instances smaller than this many input pixels are left as background (too small to learn).
const MIN_PIXELS: usize = 4;

/// One training image at the network's resolution.
///
/// (`DOWNSAMPLE` fixes the block each input pixel averages; targets take the block's centre.)
#[derive(Clone, Debug)]
pub struct FrameSample {
    /// Input width and height.
    pub size: (usize, usize),
    /// `network_input`, channel-major.
    pub input: Vec<f32>,
    /// Category class per pixel (0 = background).
    pub class: Vec<u8>,
    /// Centre heatmap target, 0–1.
    pub centre: Vec<f32>,
    /// Offset to the centre (dx plane, then dy), input pixels; 0 on background.
    pub offset: Vec<f32>,
    /// Colour class per pixel ([`COLOUR_NAMES`] index; meaningless on background).
    pub colour: Vec<u8>,
}

/// The samples of the first `images` images of the dataset in `dir`.
pub fn frame_samples(
    dir: &Path,
    library_dir: &Path,
    images: usize,
) -> anyhow::Result<Vec<FrameSample>> {
    let library = Library::load(library_dir)?;
    (0..images)
        .map(|index| {
            let image = load_image(dir, index)?;
            let rgb = load_rgb(dir, index)?;
            let labels = labels_of(&image.meta, &library, library_dir)?;
            let k = image.meta.intrinsics;
            let (w, h) = input_size(&k);
            let input = network_input(&k, &rgb, &image.depth_m);
            // Each input pixel takes the instance at its block's centre.
            let at = |x: usize, y: usize| {
                image.instances[(y * DOWNSAMPLE + DOWNSAMPLE / 2) * k.width as usize
                    + x * DOWNSAMPLE
                    + DOWNSAMPLE / 2]
            };
            let mut class = vec![0u8; w * h];
            let mut colour = vec![0u8; w * h];
            let mut centre = vec![0.0f32; w * h];
            let mut offset = vec![0.0f32; 2 * w * h];
            for l in &labels {
                let pixels: Vec<(usize, usize)> = (0..h)
                    .flat_map(|y| (0..w).map(move |x| (x, y)))
                    .filter(|&(x, y)| at(x, y) == l.index)
                    .collect();
                if pixels.len() < MIN_PIXELS {
                    continue;
                }
                let n = pixels.len() as f32;
                let cx = pixels.iter().map(|p| p.0 as f32).sum::<f32>() / n;
                let cy = pixels.iter().map(|p| p.1 as f32).sum::<f32>() / n;
                let c = colour_index(&l.colour).unwrap_or(0) as u8;
                for &(x, y) in &pixels {
                    let i = y * w + x;
                    class[i] = 1 + category_slot(l.category) as u8;
                    colour[i] = c;
                    offset[i] = cx - x as f32;
                    offset[w * h + i] = cy - y as f32;
                }
                let s2 = 2.0 * CENTRE_SIGMA_PX * CENTRE_SIGMA_PX;
                for y in 0..h {
                    for x in 0..w {
                        let d2 = (x as f32 - cx).powi(2) + (y as f32 - cy).powi(2);
                        let g = (-d2 / s2).exp();
                        centre[y * w + x] = centre[y * w + x].max(g);
                    }
                }
            }
            Ok(FrameSample {
                size: (w, h),
                input,
                class,
                centre,
                offset,
                colour,
            })
        })
        .collect()
}

/// `s` flipped left–right (the x offsets change sign).
fn flipped(s: &FrameSample) -> FrameSample {
    let (w, h) = s.size;
    let flip = |plane: &[f32]| -> Vec<f32> {
        (0..h)
            .flat_map(|y| (0..w).rev().map(move |x| plane[y * w + x]))
            .collect()
    };
    let flip_u8 = |plane: &[u8]| -> Vec<u8> {
        (0..h)
            .flat_map(|y| (0..w).rev().map(move |x| plane[y * w + x]))
            .collect()
    };
    let input = (0..INPUT_CHANNELS)
        .flat_map(|c| flip(&s.input[c * w * h..(c + 1) * w * h]))
        .collect();
    let mut offset = flip(&s.offset[..w * h]);
    offset.iter_mut().for_each(|d| *d = -*d);
    offset.extend(flip(&s.offset[w * h..]));
    FrameSample {
        size: s.size,
        input,
        class: flip_u8(&s.class),
        centre: flip(&s.centre),
        offset,
        colour: flip_u8(&s.colour),
    }
}

/// `s` with its colours jittered: a gain per channel (±8%), a brightness shift (±0.05), and
/// half the time a left–right flip; never so far that a colour crosses into its neighbour's
/// name.
fn augmented(s: &FrameSample, rng: &mut ChaCha8Rng) -> FrameSample {
    let mut out = if rng.random::<bool>() {
        flipped(s)
    } else {
        s.clone()
    };
    let (w, h) = s.size;
    let shift: f32 = rng.random_range(-0.05..0.05);
    for c in 0..3 {
        let gain: f32 = rng.random_range(0.92..1.08);
        for v in &mut out.input[c * w * h..(c + 1) * w * h] {
            *v = (*v * gain + shift).clamp(0.0, 1.0);
        }
    }
    out
}

/// A batch's input [B, 5, H, W] and its targets.
struct Batch {
    input: Tensor<4>,
    class: Tensor<4>,
    centre: Tensor<4>,
    offset: Tensor<4>,
    foreground: Tensor<4>,
    colour: Tensor<4>,
    foreground_pixels: f32,
}

fn one_hot(classes: &[u8], n: usize, plane: usize) -> Vec<f32> {
    let mut out = vec![0.0; n * plane];
    for (i, &c) in classes.iter().enumerate() {
        out[c as usize * plane + i] = 1.0;
    }
    out
}

fn batch(samples: &[FrameSample], device: &Device) -> Batch {
    let (w, h) = samples[0].size;
    let plane = w * h;
    let b = samples.len();
    let mut input = Vec::new();
    let mut class = Vec::new();
    let mut centre = Vec::new();
    let mut offset = Vec::new();
    let mut foreground = Vec::new();
    let mut colour = Vec::new();
    for s in samples {
        input.extend_from_slice(&s.input);
        class.extend(one_hot(&s.class, CATEGORY_CHANNELS, plane));
        centre.extend_from_slice(&s.centre);
        offset.extend_from_slice(&s.offset);
        foreground.extend(s.class.iter().map(|&c| f32::from(u8::from(c > 0))));
        colour.extend(one_hot(&s.colour, COLOUR_NAMES.len(), plane));
    }
    let fg: f32 = foreground.iter().sum();
    let t =
        |v: Vec<f32>, c: usize| Tensor::<4>::from_data(TensorData::new(v, [b, c, h, w]), device);
    Batch {
        input: t(input, INPUT_CHANNELS),
        class: t(class, CATEGORY_CHANNELS),
        centre: t(centre, 1),
        offset: t(offset, 2),
        foreground: t(foreground, 1),
        colour: t(colour, COLOUR_NAMES.len()),
        foreground_pixels: fg.max(1.0),
    }
}

/// Object pixels weigh this much more than background in the category loss (they are a
/// twentieth of a frame).
const FOREGROUND_WEIGHT: f32 = 5.0;
/// Heatmap pixels near a centre weigh up to this much more (the peaks are a few pixels).
const PEAK_WEIGHT: f32 = 20.0;

/// The loss of one batch: cross-entropy of the categories (object pixels weighted up), binary
/// cross-entropy of the centre heatmap (weighted up near the centres), L1 of the offsets and
/// cross-entropy of the colours over the object pixels.
fn loss(model: &ProposalNet, b: Batch) -> Tensor<1> {
    let out = model.forward(b.input);
    let [n, _, h, w] = out.dims();
    let pixels = (n * h * w) as f32;
    let slice = |from: usize, len: usize| out.clone().narrow(1, from, len);
    let pixel_weight = b.foreground.clone() * (FOREGROUND_WEIGHT - 1.0) + 1.0;
    let category =
        -(log_softmax(slice(0, CATEGORY_CHANNELS), 1) * b.class * pixel_weight).sum() / pixels;
    let x = slice(CENTRE_CHANNEL, 1);
    let softplus = (x.clone().abs().neg().exp() + 1.0).log();
    let heat_weight = b.centre.clone() * PEAK_WEIGHT + 1.0;
    let centre =
        ((burn::tensor::activation::relu(x.clone()) - x * b.centre + softplus) * heat_weight).sum()
            / pixels;
    let offset = ((slice(OFFSET_CHANNEL, 2) - b.offset).abs() * b.foreground.clone()).sum()
        * (0.1 / b.foreground_pixels);
    let colour =
        -(log_softmax(slice(COLOUR_CHANNEL, COLOUR_NAMES.len()), 1) * b.colour * b.foreground)
            .sum()
            / b.foreground_pixels;
    category + centre + offset + colour
}

/// Trains the proposal network; returns it and the mean loss per epoch.
pub fn train_proposals(
    samples: &[FrameSample],
    config: TrainConfig,
    progress: impl FnMut(usize, f64),
) -> (ProposalNet, Vec<f64>) {
    let device = seeded_device(config.seed);
    let rng = std::cell::RefCell::new(ChaCha8Rng::seed_from_u64(config.seed ^ 0x9e37));
    fit(
        ProposalNet::new(&device),
        samples.len(),
        config,
        &device,
        progress,
        |model, chunk, device| {
            let mut rng = rng.borrow_mut();
            let chosen: Vec<FrameSample> = chunk
                .iter()
                .map(|&i| augmented(&samples[i], &mut rng))
                .collect();
            loss(model, batch(&chosen, device))
        },
    )
}

/// Exports the proposal network for a 640 × 480 frame (input [1, 5, 120, 160]) to `path`.
pub fn export_proposals(model: &ProposalNet, path: &Path) -> anyhow::Result<()> {
    let device = Device::default();
    let sample = Tensor::<4>::zeros([1, INPUT_CHANNELS, 120, 160], &device);
    let onnx = burn_onnx::export::OnnxExporter::new()
        .export(model, sample, |m, x| m.forward(x))
        .map_err(|e| anyhow::anyhow!("exporting {}: {e}", path.display()))?;
    save_onnx(&onnx, path)
}

/// burn's output for one network input (channel-major 5 × 120 × 160).
pub fn proposals_burn(model: &ProposalNet, input: &[f32]) -> Vec<f32> {
    let device = Device::default();
    let x = Tensor::<4>::from_data(
        TensorData::new(input.to_vec(), [1, INPUT_CHANNELS, 120, 160]),
        &device,
    );
    model
        .forward(x)
        .into_data()
        .try_to_vec::<f32>()
        .expect("f32 output")
}
