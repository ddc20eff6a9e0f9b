//! `train-grounder`: trains the MAttNet-style grounder on instructions generated for a
//! `langgrasp dataset --split train` folder (objects from the learned proposals and from the
//! ground truth), exports it to ONNX, checks the export against burn through ort, and writes its
//! training record.

use anyhow::Result;
use clap::Parser;
use langgrasp::perception::TextEncoder;
use langgrasp::perception::grounding::matt_net::{GROUNDER_FILE, GrounderNet};
use langgrasp::perception::proposals::ProposalSource;
use langgrasp::perception::proposals::head::TwoStageProposals;
use langgrasp::perception::proposals::net::{LearnedProposals, PROPOSALS_FILE};
use langgrasp_train::grounder::{
    accuracy, export_grounder, grounder_burn, grounding_data, train_grounder,
};
use langgrasp_train::{TrainConfig, max_abs_difference};
use std::path::PathBuf;
use std::time::Instant;

/// Train langgrasp's learned grounder (MAttNet-style).
#[derive(Parser, Debug)]
#[command(name = "train-grounder", version)]
struct Args {
    /// The training images.
    #[arg(long)]
    data: PathBuf,
    /// The object library.
    #[arg(long, default_value = "objects")]
    objects: PathBuf,
    /// Where the proposal networks are read and grounder.onnx and grounder_training.json are
    /// written.
    #[arg(long, default_value = "models")]
    models: PathBuf,
    /// Use at most this many images.
    #[arg(long)]
    images: Option<usize>,
    /// Passes over the instructions (the committed model's 8).
    #[arg(long, default_value_t = 8)]
    epochs: usize,
    /// Instructions per step.
    #[arg(long, default_value_t = 64)]
    batch: usize,
    /// Adam learning rate.
    #[arg(long, default_value_t = 1e-3)]
    learning_rate: f64,
    /// Which proposals the training frames take besides the ground truth's: the proposal
    /// network alone (`first-stage`, so that training need not wait for the head) or both
    /// stages (`two-stage`).
    #[arg(long, value_enum, default_value = "first-stage")]
    proposals: Proposals,
    /// Seed of the instructions, the initial weights and the shuffling (the committed model's
    /// 12: of seeds 11 and 12 it did better on both tuning sets of scenes).
    #[arg(long, default_value_t = 12)]
    seed: u64,
}

/// The proposals of the training frames.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum Proposals {
    /// models/proposals.onnx alone.
    FirstStage,
    /// models/proposals.onnx and models/proposal_head.onnx.
    TwoStage,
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
    let mut proposals: Box<dyn ProposalSource> = match args.proposals {
        Proposals::FirstStage => {
            Box::new(LearnedProposals::load(&args.models.join(PROPOSALS_FILE))?)
        }
        Proposals::TwoStage => Box::new(TwoStageProposals::in_dir(&args.models)?),
    };
    let mut encoder = TextEncoder::load_default()?;
    let bar = indicatif::ProgressBar::new(images as u64).with_message("instructions");
    let data = grounding_data(
        &args.data,
        &args.objects,
        images,
        proposals.as_mut(),
        &mut encoder,
        args.seed,
        |_| bar.inc(1),
    )?;
    bar.finish_and_clear();
    eprintln!(
        "{} instructions ({} distinct texts) on {} frames",
        data.samples.len(),
        data.texts.len(),
        data.frames.len()
    );
    let config = TrainConfig {
        epochs: args.epochs,
        batch: args.batch,
        learning_rate: args.learning_rate,
        seed: args.seed,
    };
    let (model, losses) = train_grounder(&data, config, |epoch, loss| {
        eprintln!("epoch {:>2}: loss {loss:.4}", epoch + 1);
    });
    let all: Vec<usize> = (0..data.samples.len()).collect();
    let train_accuracy = accuracy(&model, &data, &all);
    eprintln!("training accuracy {train_accuracy:.1}%");
    let path = args.models.join(GROUNDER_FILE);
    export_grounder(&model, &path)?;
    let mut net = GrounderNet::load(&path)?;
    let mut gap = 0.0f32;
    for i in (0..data.samples.len()).step_by((data.samples.len() / 8).max(1)) {
        let (ours, inputs) = grounder_burn(&model, &data, i);
        let theirs = net.run(inputs)?;
        let mut both = theirs.scores;
        both.extend(theirs.weights);
        gap = gap.max(max_abs_difference(&ours, &both));
    }
    eprintln!("ONNX vs burn: max difference {gap:.2e}");
    if gap > 1e-3 {
        anyhow::bail!("the exported grounder differs from burn by {gap}");
    }
    let record = serde_json::json!({
        "network": "MAttNet-style grounder (train/src/grounder_net.rs)",
        "images": images,
        "instructions": data.samples.len(),
        "distinct_texts": data.texts.len(),
        "frames": data.frames.len(),
        "epochs": args.epochs,
        "batch": args.batch,
        "learning_rate": args.learning_rate,
        "seed": args.seed,
        "proposals": format!("{:?}", args.proposals),
        "loss_per_epoch": losses,
        "training_accuracy": train_accuracy,
        "onnx_vs_burn_max_difference": gap,
        "minutes": started.elapsed().as_secs_f64() / 60.0,
    });
    let json = serde_json::to_string_pretty(&record)? + "\n";
    std::fs::write(args.models.join("grounder_training.json"), json)?;
    eprintln!("wrote {}", path.display());
    Ok(())
}
