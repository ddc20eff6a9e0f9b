//! `langgrasp-train`: trains the point segmenter and the pose/size estimator on a rendered
//! dataset, exports both to ONNX, checks the exports against burn through ort, and writes the
//! training record.

use anyhow::{Context, Result};
use clap::Parser;
use langgrasp::objects::Category;
use langgrasp::perception::pose::crops::{POSE_POINTS, SEG_POINTS};
use langgrasp::perception::pose::net::{ESTIMATOR_FILE, SEGMENTER_FILE};
use langgrasp_train::{TrainConfig, export, ort_gap, samples, train_pose, train_segmenter};
use std::path::PathBuf;
use std::time::Instant;

/// Train langgrasp's stage-2 networks (point segmenter, pose/size estimator) on a `langgrasp
/// dataset --split train` folder and export them to ONNX.
#[derive(Parser, Debug)]
#[command(name = "langgrasp-train", version)]
struct Args {
    /// The training images.
    #[arg(long)]
    data: PathBuf,
    /// Where the ONNX files and training.json go.
    #[arg(long, default_value = "models")]
    out: PathBuf,
    /// Use at most this many images.
    #[arg(long)]
    images: Option<usize>,
    /// Segmenter epochs.
    #[arg(long, default_value_t = 12)]
    seg_epochs: usize,
    /// Estimator epochs.
    #[arg(long, default_value_t = 60)]
    pose_epochs: usize,
    /// Samples per step.
    #[arg(long, default_value_t = 32)]
    batch: usize,
    /// Adam learning rate.
    #[arg(long, default_value_t = 1e-3)]
    learning_rate: f64,
    /// Seed of the crops, the initial weights and the shuffling (a run repeats bit for bit).
    #[arg(long, default_value_t = 7)]
    seed: u64,
}

fn main() {
    if let Err(e) = run(Args::parse()) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn run(args: Args) -> Result<()> {
    let started = Instant::now();
    let images = langgrasp_train::images_to_use(&args.data, args.images)?;
    eprintln!("cutting crops from {images} images");
    let (seg, pose) = samples(&args.data, images, args.seed)?;
    eprintln!("{} segmentation and {} pose samples", seg.len(), pose.len());
    let config = |epochs| TrainConfig {
        epochs,
        batch: args.batch,
        learning_rate: args.learning_rate,
        seed: args.seed,
    };
    let seg_started = Instant::now();
    let (segmenter, seg_losses) = train_segmenter(&seg, config(args.seg_epochs), |e, l| {
        eprintln!("segmenter epoch {e}: loss {l:.4}");
    });
    let seg_s = seg_started.elapsed().as_secs_f64();
    let pose_started = Instant::now();
    let (estimator, pose_losses) = train_pose(&pose, config(args.pose_epochs), |e, l| {
        eprintln!("estimator epoch {e}: loss {l:.4}");
    });
    let pose_s = pose_started.elapsed().as_secs_f64();
    let seg_path = args.out.join(SEGMENTER_FILE);
    let pose_path = args.out.join(ESTIMATOR_FILE);
    export(
        &segmenter,
        SEG_POINTS,
        |m, (p, c)| m.forward(p, c),
        &seg_path,
    )?;
    export(
        &estimator,
        POSE_POINTS,
        |m, (p, c)| m.forward(p, c),
        &pose_path,
    )?;
    // The exported files must compute what burn computes.
    let seg_gap = parity(&seg_path, SEG_POINTS, &seg[0].points, |p, c| {
        segmenter.forward(p, c)
    })?;
    let pose_gap = parity(&pose_path, POSE_POINTS, &pose[0].points, |p, c| {
        estimator.forward(p, c)
    })?;
    let record = serde_json::json!({
        "data": args.data.display().to_string(),
        "images": images,
        "segmentation_samples": seg.len(),
        "pose_samples": pose.len(),
        "batch": args.batch,
        "learning_rate": args.learning_rate,
        "seed": args.seed,
        "segmenter": {"epochs": args.seg_epochs, "loss_per_epoch": seg_losses, "seconds": seg_s, "onnx_max_abs_difference": seg_gap},
        "estimator": {"epochs": args.pose_epochs, "loss_per_epoch": pose_losses, "seconds": pose_s, "onnx_max_abs_difference": pose_gap},
        "wall_s": started.elapsed().as_secs_f64(),
    });
    let path = args.out.join("training.json");
    langgrasp::files::write_atomically(
        &path,
        (serde_json::to_string_pretty(&record)? + "\n").as_bytes(),
    )
    .with_context(|| format!("writing {}", path.display()))?;
    eprintln!(
        "wrote {}, {} and {}",
        seg_path.display(),
        pose_path.display(),
        path.display()
    );
    Ok(())
}

/// The largest difference between burn's and ort's output on one input; an error above 1e-4.
fn parity(
    path: &std::path::Path,
    n: usize,
    points: &[f32],
    forward: impl Fn(burn::tensor::Tensor<3>, burn::tensor::Tensor<3>) -> burn::tensor::Tensor<3>,
) -> Result<f64> {
    let gap = ort_gap(path, n, points, Category::Mug, forward)? as f64;
    if gap > 1e-4 {
        anyhow::bail!("{} differs from burn by {gap}", path.display());
    }
    Ok(gap)
}
