//! Training langgrasp's stage-2 networks: samples cut from `langgrasp dataset` images as the
//! paper makes them, training in burn (flex backend with autodiff), export to ONNX with
//! burn-onnx, and a parity check of the exported file through ort.

pub mod grounder;
pub mod grounder_net;
pub mod head;
pub mod head_net;
pub mod nets;
pub mod proposal_net;
pub mod proposals;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor, TensorData};
use langgrasp::dataset::augment::{
    NOISE_SIGMA_M, add_noise, dilated, expanded_box, labelled_crop, sample_indices,
};
use langgrasp::dataset::render::{ImageMeta, load_image};
use langgrasp::geometry::{PixelRect, Point3, Pose};
use langgrasp::objects::Category;
use langgrasp::perception::pose::crops::{
    POSE_POINTS, SEG_POINTS, centroid, normalise, pose_target,
};
use langgrasp::perception::pose::net::{
    CATEGORY_CODES, ESTIMATOR_CONTRACT, POSE_OUTPUTS, PointNetwork, SEGMENTER_CONTRACT,
    category_code,
};
use nets::{PoseNet, Segmenter};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

/// One segmentation sample: normalised points, category code, labels (1 = object).
#[derive(Clone, Debug)]
pub struct SegSample {
    /// `SEG_POINTS` × 3.
    pub points: Vec<f32>,
    /// One-hot category.
    pub category: [f32; CATEGORY_CODES],
    /// `SEG_POINTS` labels.
    pub labels: Vec<f32>,
}

/// One pose sample: the object's normalised points, category, target and per-output weight
/// (the x axis counts only where the object is not symmetric about y).
#[derive(Clone, Debug)]
pub struct PoseSample {
    /// `POSE_POINTS` × 3.
    pub points: Vec<f32>,
    /// One-hot category.
    pub category: [f32; CATEGORY_CODES],
    /// Regression target.
    pub target: [f32; POSE_OUTPUTS],
    /// Loss weight per output.
    pub weight: [f32; POSE_OUTPUTS],
}

/// Samples of `images` images of the dataset in `dir`: per visible instance a box crop (the
/// box grown 0–30% and shifted up to 5%) and a mask crop (dilated 0–10 px) for the segmenter,
/// and the mask crop's object points for the estimator (up to 10% of them dropped, as a
/// segmenter misses some); all with σ = 1 mm noise.
pub fn samples(
    dir: &Path,
    images: usize,
    seed: u64,
) -> anyhow::Result<(Vec<SegSample>, Vec<PoseSample>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut seg = Vec::new();
    let mut pose = Vec::new();
    for index in 0..images {
        let image = load_image(dir, index)?;
        let k = image.meta.intrinsics;
        for (inst, truth, bbox) in image.croppable() {
            let code = category_code(inst.category);
            let pose_in_camera = Pose::from(&inst.pose_in_camera);
            let rect = expanded_box(bbox, 1.3, 0.05, &mut rng);
            let mut crop = labelled_crop(&k, &image.depth_m, rect, None, &truth);
            add_noise(&mut crop, NOISE_SIGMA_M, &mut rng);
            if let Some(s) = seg_sample(&crop.points, &crop.labels, code, &mut rng) {
                seg.push(s);
            }
            // Radius 0 is the exact mask, as a mask crop gives at inference.
            let r = rng.random_range(0..=10);
            let grown = dilated(&truth, &k, r);
            let rect = PixelRect {
                x0: bbox.x0.saturating_sub(r),
                y0: bbox.y0.saturating_sub(r),
                x1: bbox.x1 + r,
                y1: bbox.y1 + r,
            };
            let mut crop = labelled_crop(&k, &image.depth_m, rect, Some(&grown), &truth);
            add_noise(&mut crop, NOISE_SIGMA_M, &mut rng);
            if let Some(s) = seg_sample(&crop.points, &crop.labels, code, &mut rng) {
                seg.push(s);
            }
            let object = with_some_dropped(&crop.points, &crop.labels, &mut rng);
            if object.len() >= 16 {
                pose.push(pose_sample(
                    &object,
                    inst.category,
                    inst.handle_visible,
                    &pose_in_camera,
                    &inst.size,
                    &mut rng,
                ));
            }
        }
    }
    Ok((seg, pose))
}

/// A crop's object points with up to 10% of them dropped, as a segmenter misses some.
fn with_some_dropped(points: &[Point3], labels: &[bool], rng: &mut ChaCha8Rng) -> Vec<Point3> {
    let drop = rng.random_range(0.0..0.10);
    points
        .iter()
        .zip(labels)
        .filter(|(_, l)| **l)
        .filter(|_| rng.random::<f64>() >= drop)
        .map(|(p, _)| *p)
        .collect()
}

fn seg_sample(
    points: &[Point3],
    labels: &[bool],
    code: [f32; 4],
    rng: &mut ChaCha8Rng,
) -> Option<SegSample> {
    if points.len() < 16 {
        return None;
    }
    let idx = sample_indices(points.len(), SEG_POINTS, rng);
    let chosen: Vec<Point3> = idx.iter().map(|&i| points[i]).collect();
    let centre = centroid(&chosen);
    Some(SegSample {
        points: normalise(&chosen, &centre),
        category: code,
        labels: idx
            .iter()
            .map(|&i| f32::from(u8::from(labels[i])))
            .collect(),
    })
}

fn pose_sample(
    object: &[Point3],
    category: Category,
    handle_visible: bool,
    pose: &Pose,
    size: &[f64; 3],
    rng: &mut ChaCha8Rng,
) -> PoseSample {
    let idx = sample_indices(object.len(), POSE_POINTS, rng);
    let chosen: Vec<Point3> = idx.iter().map(|&i| object[i]).collect();
    let centre = centroid(&chosen);
    let mut weight = [1.0; POSE_OUTPUTS];
    let asymmetric = category == Category::Mug && handle_visible;
    if !asymmetric {
        weight[3..6].fill(0.0);
    }
    PoseSample {
        points: normalise(&chosen, &centre),
        category: category_code(category),
        target: pose_target(pose, size, &centre),
        weight,
    }
}

/// What both kinds of sample carry: normalised points and the category code.
trait PointSample {
    fn points(&self) -> &[f32];
    fn category(&self) -> [f32; CATEGORY_CODES];
}

impl PointSample for SegSample {
    fn points(&self) -> &[f32] {
        &self.points
    }
    fn category(&self) -> [f32; CATEGORY_CODES] {
        self.category
    }
}

impl PointSample for PoseSample {
    fn points(&self) -> &[f32] {
        &self.points
    }
    fn category(&self) -> [f32; CATEGORY_CODES] {
        self.category
    }
}

/// The samples `chunk` of `samples` (of `n` points each) as input tensors.
fn batch_inputs<S: PointSample>(
    samples: &[S],
    chunk: &[usize],
    n: usize,
    device: &Device,
) -> (Tensor<3>, Tensor<3>) {
    let points = chunk
        .iter()
        .flat_map(|&i| samples[i].points().iter().copied())
        .collect();
    let cats = chunk.iter().flat_map(|&i| samples[i].category()).collect();
    inputs(points, cats, chunk.len(), n, device)
}

/// A batch as tensors: points [B, N, 3] and category [B, 1, 4].
fn inputs(
    points: Vec<f32>,
    categories: Vec<f32>,
    b: usize,
    n: usize,
    device: &Device,
) -> (Tensor<3>, Tensor<3>) {
    (
        Tensor::from_data(TensorData::new(points, [b, n, 3]), device),
        Tensor::from_data(TensorData::new(categories, [b, 1, CATEGORY_CODES]), device),
    )
}

/// Binary cross-entropy of logits against 0/1 targets, mean over elements.
fn bce_with_logits(x: Tensor<3>, y: Tensor<3>) -> Tensor<1> {
    let softplus = (x.clone().abs().neg().exp() + 1.0).log();
    (relu(x.clone()) - x * y + softplus).mean()
}

/// How training goes.
#[derive(Clone, Copy, Debug)]
pub struct TrainConfig {
    /// Passes over the samples.
    pub epochs: usize,
    /// Samples per step.
    pub batch: usize,
    /// Adam learning rate.
    pub learning_rate: f64,
    /// Shuffling seed.
    pub seed: u64,
}

/// Cosine decay of the learning rate over the epochs, to a tenth at the end.
pub fn lr_scale(epoch: usize, epochs: usize) -> f64 {
    let t = epoch as f64 / epochs.max(1) as f64;
    0.1 + 0.9 * 0.5 * (1.0 + (std::f64::consts::PI * t).cos())
}

/// The training loop both networks share: shuffled batches, Adam with the cosine-decayed rate,
/// the mean loss per epoch; `batch_loss` computes a batch's loss from its sample indices.
pub(crate) fn fit<M: Module>(
    mut model: M,
    samples: usize,
    config: TrainConfig,
    device: &Device,
    mut progress: impl FnMut(usize, f64),
    batch_loss: impl Fn(&M, &[usize], &Device) -> Tensor<1>,
) -> (M, Vec<f64>) {
    let mut optim = AdamConfig::new().init();
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let mut order: Vec<usize> = (0..samples).collect();
    let mut losses = Vec::new();
    for epoch in 0..config.epochs {
        order.shuffle(&mut rng);
        let mut total = 0.0;
        let mut steps = 0;
        for chunk in order.chunks(config.batch) {
            let loss = batch_loss(&model, chunk, device);
            total += loss
                .clone()
                .into_data()
                .try_to_vec::<f32>()
                .expect("f32 loss")[0] as f64;
            steps += 1;
            let grads = GradientsParams::from_grads(loss.backward(), &model);
            model = optim.step(
                config.learning_rate * lr_scale(epoch, config.epochs),
                model,
                grads,
            );
        }
        let mean = total / steps.max(1) as f64;
        losses.push(mean);
        progress(epoch, mean);
    }
    (model.valid(), losses)
}

/// The autodiff CPU device with burn's random source seeded, so that the initial weights, and
/// with them a whole training run, repeat bit for bit.
pub(crate) fn seeded_device(seed: u64) -> Device {
    let device = Device::default().autodiff();
    device.seed(seed);
    device
}

/// Trains the segmenter; returns it (off the autodiff device) and the mean loss per epoch.
pub fn train_segmenter(
    samples: &[SegSample],
    config: TrainConfig,
    progress: impl FnMut(usize, f64),
) -> (Segmenter, Vec<f64>) {
    let device = seeded_device(config.seed);
    fit(
        Segmenter::new(&device),
        samples.len(),
        config,
        &device,
        progress,
        |model, chunk, device| {
            let b = chunk.len();
            let labels: Vec<f32> = chunk
                .iter()
                .flat_map(|&i| samples[i].labels.iter().copied())
                .collect();
            let (p, c) = batch_inputs(samples, chunk, SEG_POINTS, device);
            let y = Tensor::<3>::from_data(TensorData::new(labels, [b, SEG_POINTS, 1]), device);
            bce_with_logits(model.forward(p, c), y)
        },
    )
}

/// Trains the estimator; returns it and the mean loss per epoch.
pub fn train_pose(
    samples: &[PoseSample],
    config: TrainConfig,
    progress: impl FnMut(usize, f64),
) -> (PoseNet, Vec<f64>) {
    let device = seeded_device(config.seed);
    fit(
        PoseNet::new(&device),
        samples.len(),
        config,
        &device,
        progress,
        |model, chunk, device| {
            let b = chunk.len();
            let target: Vec<f32> = chunk.iter().flat_map(|&i| samples[i].target).collect();
            let weight: Vec<f32> = chunk.iter().flat_map(|&i| samples[i].weight).collect();
            let (p, c) = batch_inputs(samples, chunk, POSE_POINTS, device);
            let t = Tensor::<3>::from_data(TensorData::new(target, [b, 1, POSE_OUTPUTS]), device);
            let w = Tensor::<3>::from_data(TensorData::new(weight, [b, 1, POSE_OUTPUTS]), device);
            ((model.forward(p, c) - t).abs() * w).sum() / b as f64
        },
    )
}

/// Exports a point network (points [1, N, 3], category [1, 1, 4]) to `path`.
pub fn export<M: Module>(
    model: &M,
    points: usize,
    forward: impl FnOnce(&M, (Tensor<3>, Tensor<3>)) -> Tensor<3>,
    path: &Path,
) -> anyhow::Result<()> {
    let device = Device::default();
    let sample = (
        Tensor::<3>::zeros([1, points, 3], &device),
        Tensor::<3>::zeros([1, 1, CATEGORY_CODES], &device),
    );
    let onnx = burn_onnx::export::OnnxExporter::new()
        .export(model, sample, forward)
        .map_err(|e| anyhow::anyhow!("exporting {}: {e}", path.display()))?;
    save_onnx(&onnx, path)
}

/// Writes an exported network to `path`, making its folder.
pub(crate) fn save_onnx(onnx: &burn_onnx::export::OnnxModel, path: &Path) -> anyhow::Result<()> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent)?;
    }
    onnx.save(path)
        .map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))
}

/// Runs a burn network on one normalised input (for parity checks against ort).
pub fn run_burn(
    forward: impl Fn(Tensor<3>, Tensor<3>) -> Tensor<3>,
    points: &[f32],
    n: usize,
    category: Category,
) -> Vec<f32> {
    let device = Device::default();
    let (p, c) = inputs(
        points.to_vec(),
        category_code(category).to_vec(),
        1,
        n,
        &device,
    );
    forward(p, c)
        .into_data()
        .try_to_vec::<f32>()
        .expect("f32 output")
}

/// The largest difference between burn's output (`forward`) and the exported network's at
/// `path` (through ort, as langgrasp runs it) on one input; an error if their sizes differ.
pub fn ort_gap(
    path: &Path,
    n: usize,
    points: &[f32],
    category: Category,
    forward: impl Fn(Tensor<3>, Tensor<3>) -> Tensor<3>,
) -> anyhow::Result<f32> {
    let ours = run_burn(forward, points, n, category);
    let contract = if n == SEG_POINTS {
        &SEGMENTER_CONTRACT
    } else {
        &ESTIMATOR_CONTRACT
    };
    let mut net = PointNetwork::load(path, contract)?;
    let theirs = net.run(points, category)?;
    if ours.len() != theirs.len() {
        anyhow::bail!(
            "{} gives {} outputs, burn {}",
            path.display(),
            theirs.len(),
            ours.len()
        );
    }
    Ok(max_abs_difference(&ours, &theirs))
}

/// How many of the training images in `data` a run uses: `wanted` or all of them; an error that
/// says how to render them when there are none.
pub fn images_to_use(data: &Path, wanted: Option<usize>) -> anyhow::Result<usize> {
    let available = langgrasp::dataset::render::image_count(data);
    if available == 0 {
        anyhow::bail!(
            "{} has no images: render them with `langgrasp dataset --split train --out {}`",
            data.display(),
            data.display()
        );
    }
    Ok(wanted.unwrap_or(available).min(available))
}

/// The largest absolute difference between two outputs of the same length.
pub fn max_abs_difference(ours: &[f32], theirs: &[f32]) -> f32 {
    ours.iter()
        .zip(theirs)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f32::max)
}

/// The meta of image `index` (re-exported for the binary).
pub fn meta(dir: &Path, index: usize) -> anyhow::Result<ImageMeta> {
    Ok(langgrasp::dataset::render::read_meta(dir, index)?)
}
