//! `train-proposals`: trains the proposal network on a `langgrasp dataset --split train`
//! folder, exports it to ONNX, checks the export against burn through ort, and writes its
//! training record.

use anyhow::{Context, Result};
use clap::Parser;
use langgrasp::dataset::render::observation;
use langgrasp::dataset::render::{load_image, load_rgb};
use langgrasp::perception::proposals::net::{LearnedProposals, PROPOSALS_FILE};
use langgrasp_train::proposals::{
    export_proposals, frame_samples, proposals_burn, train_proposals,
};
use langgrasp_train::{TrainConfig, max_abs_difference};
use std::path::PathBuf;
use std::time::Instant;

/// Train langgrasp's proposal network.
#[derive(Parser, Debug)]
#[command(name = "train-proposals", version)]
struct Args {
    /// The training images.
    #[arg(long)]
    data: PathBuf,
    /// The object library (the colour labels come from it).
    #[arg(long, default_value = "objects")]
    objects: PathBuf,
    /// Where proposals.onnx and proposals_training.json go.
    #[arg(long, default_value = "models")]
    out: PathBuf,
    /// Use at most this many images.
    #[arg(long)]
    images: Option<usize>,
    /// Passes over the images.
    #[arg(long, default_value_t = 14)]
    epochs: usize,
    /// Images per step.
    #[arg(long, default_value_t = 4)]
    batch: usize,
    /// Adam learning rate.
    #[arg(long, default_value_t = 1e-3)]
    learning_rate: f64,
    /// Seed of the augmentation, the initial weights and the shuffling.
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
    eprintln!("reading {images} images");
    let samples = frame_samples(&args.data, &args.objects, images)?;
    let config = TrainConfig {
        epochs: args.epochs,
        batch: args.batch,
        learning_rate: args.learning_rate,
        seed: args.seed,
    };
    let train_started = Instant::now();
    let (model, losses) = train_proposals(&samples, config, |e, l| {
        eprintln!(
            "proposals epoch {e}: loss {l:.4} ({:.0} s)",
            train_started.elapsed().as_secs_f64()
        );
    });
    let train_s = train_started.elapsed().as_secs_f64();
    let path = args.out.join(PROPOSALS_FILE);
    export_proposals(&model, &path)?;
    // The exported file must compute what burn computes, on a real frame.
    let image = load_image(&args.data, 0)?;
    let rgb = load_rgb(&args.data, 0)?;
    let obs = observation(&image.meta, &image, &rgb);
    let theirs = LearnedProposals::load(&path)?.heads(&obs)?;
    let ours = proposals_burn(&model, &samples[0].input);
    let gap = max_abs_difference(&ours, &theirs);
    if ours.len() != theirs.len() || gap > 1e-3 {
        anyhow::bail!(
            "{} differs from burn (max {gap}, {} against {} values)",
            path.display(),
            theirs.len(),
            ours.len()
        );
    }
    let record = serde_json::json!({
        "data": args.data.display().to_string(),
        "images": images,
        "epochs": args.epochs,
        "batch": args.batch,
        "learning_rate": args.learning_rate,
        "seed": args.seed,
        "loss_per_epoch": losses,
        "seconds": train_s,
        "onnx_max_abs_difference": gap,
        "wall_s": started.elapsed().as_secs_f64(),
    });
    let record_path = args.out.join("proposals_training.json");
    langgrasp::files::write_atomically(
        &record_path,
        (serde_json::to_string_pretty(&record)? + "\n").as_bytes(),
    )
    .with_context(|| format!("writing {}", record_path.display()))?;
    eprintln!("wrote {} and {}", path.display(), record_path.display());
    Ok(())
}
