//! The command line: parses arguments, calls the library, prints what it did. Nothing else.

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use langgrasp::imaging;
use langgrasp::objects::{self, Split};
use langgrasp::perception::language::{TextEncoder, cosine};
use langgrasp::sim::{self, DepthSensor, RenderQuality, Renderer};
use std::path::PathBuf;

/// Benchmark language-guided, category-level 6-DoF grasping with a simulated Baxter.
#[derive(Parser, Debug)]
#[command(name = "langgrasp", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Render the default world from the D415 and write rgb.png, depth.png, instances.png and
    /// camera.json.
    Render(RenderArgs),
    /// Encode sentences with the language model and print tokens and pairwise similarities.
    Encode(EncodeArgs),
    /// The object library: generate it, or draw its contact sheet.
    #[command(subcommand)]
    Objects(ObjectsCommand),
}

#[derive(Subcommand, Debug)]
enum ObjectsCommand {
    /// Generate every instance (meshes, collision pieces, objects.json) and the benchmark
    /// split's contact sheet.
    Generate(GenerateArgs),
}

#[derive(Args, Debug)]
struct GenerateArgs {
    /// Master seed (the committed library uses the default).
    #[arg(long, default_value_t = objects::DEFAULT_SEED)]
    seed: u64,
    /// Library folder.
    #[arg(long, default_value = "objects")]
    out: PathBuf,
    /// Training instances per category.
    #[arg(long, default_value_t = objects::TRAIN_PER_CATEGORY)]
    train: usize,
    /// Skip rendering the contact sheet.
    #[arg(long)]
    no_sheet: bool,
}

#[derive(Args, Debug)]
struct RenderArgs {
    /// Folder to write the images into (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Seed of the depth sensor's noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Write the exact rendered depth instead of the D415 sensor model's.
    #[arg(long)]
    no_noise: bool,
    /// Turn on shadow mapping (costly on a software renderer).
    #[arg(long)]
    shadows: bool,
    /// Multisample anti-aliasing samples for the RGB pass (0 = off).
    #[arg(long, default_value_t = 0)]
    samples: u32,
    /// Instead of writing images, measure physics steps per second and ms per frame at several
    /// quality settings, and print them as JSON.
    #[arg(long)]
    profile: bool,
}

#[derive(Args, Debug)]
struct EncodeArgs {
    /// Sentences to encode.
    #[arg(required = true)]
    sentences: Vec<String>,
}

impl Cli {
    /// Runs the chosen command.
    pub fn run(self) -> Result<()> {
        match self.command {
            Command::Render(args) if args.profile => profile(),
            Command::Render(args) => render(args),
            Command::Encode(args) => encode(args),
            Command::Objects(ObjectsCommand::Generate(args)) => generate_objects(args),
        }
    }
}

fn render(args: RenderArgs) -> Result<()> {
    let quality = RenderQuality {
        shadows: args.shadows,
        samples: args.samples,
    };
    let mut world = sim::props::default_world(quality)?;
    let mut renderer = Renderer::new(&world)?;
    let frame = renderer.render(&mut world)?;
    let depth = if args.no_noise {
        frame.depth_m.clone()
    } else {
        DepthSensor::d415(args.seed).measure(&frame, &sim::transparent_geoms(world.model()))
    };
    let files = sim::write_capture(&args.out, &frame, &depth)
        .with_context(|| format!("writing the capture to {}", args.out.display()))?;
    for path in [&files.rgb, &files.depth, &files.instances, &files.camera] {
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn profile() -> Result<()> {
    let steps = 5000;
    let physics = sim::physics_steps_per_second(steps)?;
    let mut renders = Vec::new();
    for quality in [
        RenderQuality {
            shadows: false,
            samples: 0,
        },
        RenderQuality {
            shadows: true,
            samples: 0,
        },
        RenderQuality {
            shadows: false,
            samples: 4,
        },
    ] {
        eprintln!(
            "profiling shadows={} samples={}",
            quality.shadows, quality.samples
        );
        renders.push(sim::profile_rendering(quality, 30)?);
    }
    let report = serde_json::json!({
        "physics_steps_per_second": physics,
        "physics_steps_measured": steps,
        "render": renders,
        "frame": "640x480",
    });
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}

fn encode(args: EncodeArgs) -> Result<()> {
    let mut encoder = TextEncoder::load_default()?;
    let mut sentences = Vec::new();
    for s in &args.sentences {
        let features = encoder.encode(s)?;
        println!(
            "{s:?}: {} tokens × {} features: {}",
            features.tokens.len(),
            langgrasp::perception::language::TOKEN_FEATURE_DIM,
            features.tokens.join(" ")
        );
        sentences.push(features.sentence());
    }
    for i in 0..sentences.len() {
        for j in i + 1..sentences.len() {
            println!(
                "cos({i}, {j}) = {:.4}",
                cosine(&sentences[i], &sentences[j])
            );
        }
    }
    Ok(())
}

fn generate_objects(args: GenerateArgs) -> Result<()> {
    let generated = objects::generate_library(args.seed, args.train);
    let library = objects::write_library(&args.out, args.seed, &generated)?;
    println!(
        "wrote {} instances and {}",
        library.objects.len(),
        args.out.join("objects.json").display()
    );
    if !args.no_sheet {
        let sheet = objects::contact_sheet(&args.out, &library, Split::Benchmark)?;
        let path = args.out.join("benchmark_sheet.png");
        imaging::write_rgb_png(&path, sheet.width, sheet.height, &sheet.rgb)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
