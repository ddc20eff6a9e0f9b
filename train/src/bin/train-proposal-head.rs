//! `train-proposal-head`: trains the proposals' second stage on crops around the first stages'
//! candidates (and around every instance, its fragments and random background) of a `langgrasp dataset --split train` folder,
//! exports it to ONNX, checks the export against burn through ort, and writes its training
//! record.

use anyhow::{Context, Result};
use clap::Parser;
use langgrasp::perception::proposals::head::{FirstStages, HEAD_FILE, ProposalHead};
use langgrasp::perception::proposals::net::PROPOSALS_FILE;
use langgrasp_train::head::{export_head, head_burn, head_samples, train_head};
use langgrasp_train::{TrainConfig, max_abs_difference};
use std::path::PathBuf;
use std::time::Instant;

/// Train langgrasp's proposal head (the second stage of the learned proposals).
#[derive(Parser, Debug)]
#[command(name = "train-proposal-head", version)]
struct Args {
    /// The training images.
    #[arg(long)]
    data: PathBuf,
    /// The object library (the colour labels come from it).
    #[arg(long, default_value = "objects")]
    objects: PathBuf,
    /// Where the first stage (proposals.onnx) is read and proposal_head.onnx and
    /// proposal_head_training.json are written.
    #[arg(long, default_value = "models")]
    models: PathBuf,
    /// Use at most this many images.
    #[arg(long)]
    images: Option<usize>,
    /// Passes over the crops.
    #[arg(long, default_value_t = 8)]
    epochs: usize,
    /// Crops per step.
    #[arg(long, default_value_t = 16)]
    batch: usize,
    /// Adam learning rate.
    #[arg(long, default_value_t = 1e-3)]
    learning_rate: f64,
    /// Seed of the window jitter, the augmentation, the initial weights and the shuffling.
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
    let mut first = FirstStages::load(&args.models.join(PROPOSALS_FILE))?;
    eprintln!("cutting crops from {images} images");
    let samples = head_samples(
        &args.data,
        &args.objects,
        images,
        &mut first,
        args.seed,
        |_| {},
    )?;
    let objects = samples.iter().filter(|s| s.class > 0).count();
    eprintln!("{} crops, {objects} of objects", samples.len());
    let config = TrainConfig {
        epochs: args.epochs,
        batch: args.batch,
        learning_rate: args.learning_rate,
        seed: args.seed,
    };
    let train_started = Instant::now();
    let (model, losses) = train_head(&samples, config, |e, l| {
        eprintln!(
            "head epoch {e}: loss {l:.4} ({:.0} s)",
            train_started.elapsed().as_secs_f64()
        );
    });
    let train_s = train_started.elapsed().as_secs_f64();
    let path = args.models.join(HEAD_FILE);
    export_head(&model, &path)?;
    // The exported file must compute what burn computes, on a real crop.
    let theirs = ProposalHead::load(&path)?.run(samples[0].input.clone())?;
    let ours = head_burn(&model, &samples[0].input);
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
        "crops": samples.len(),
        "object_crops": objects,
        "epochs": args.epochs,
        "batch": args.batch,
        "learning_rate": args.learning_rate,
        "seed": args.seed,
        "loss_per_epoch": losses,
        "seconds": train_s,
        "onnx_max_abs_difference": gap,
        "wall_s": started.elapsed().as_secs_f64(),
    });
    let record_path = args.models.join("proposal_head_training.json");
    langgrasp::files::write_atomically(
        &record_path,
        (serde_json::to_string_pretty(&record)? + "\n").as_bytes(),
    )
    .with_context(|| format!("writing {}", record_path.display()))?;
    eprintln!("wrote {} and {}", path.display(), record_path.display());
    Ok(())
}
