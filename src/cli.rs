//! The command line: parses arguments, calls the library, prints what it did. Nothing else.

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use langgrasp::geometry::{Pose, PoseRecord};
use langgrasp::imaging;
use langgrasp::objects::{self, Split};
use langgrasp::perception::language::{TextEncoder, cosine};
use langgrasp::robot::reach::ReachMap;
use langgrasp::robot::{ARM_DOF, Arm, ArmChain, ArmFrame, ArmJoints, DampedLeastSquares, IkSolver};
use langgrasp::scene;
use langgrasp::sim::{self, DepthSensor, RenderQuality};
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
    /// Baxter's kinematics: forward and inverse kinematics of either arm, and the table's
    /// reachability map.
    #[command(subcommand)]
    Robot(RobotCommand),
    /// Run the grasping benchmark: every scene × instruction × method, judged in MuJoCo; writes
    /// episodes.csv, summary.csv, table.md/table.csv (the paper's Table IV), report.html and
    /// run.json. A killed run's --out folder is resumed by the same command.
    Bench(BenchArgs),
    /// Compare a finished run with a reference run: episodes that flipped, each method ×
    /// category's L_Auc and G_Suc with 95% Wilson intervals; writes compare.md. Exits 0 when
    /// nothing got worse beyond --tolerance, 1 when something did, 2 when the runs cannot be
    /// compared (other scenes, methods or versions).
    Compare(CompareArgs),
    /// Write a finished run's report.html again (tables, chart, method matrix, a row per
    /// episode with its picture from OUT/images/ when the run had --images).
    Report(ReportArgs),
    /// Join the folders of a run's shards (`bench --shard I/N`) into the whole run's folder:
    /// its tables are those of an unsharded run.
    Merge(MergeArgs),
    /// Render training or evaluation images of randomised tabletop scenes (rgb.png, depth.png,
    /// instances.png, meta.json per image).
    Dataset(DatasetArgs),
    /// Evaluate the learned pose stage on rendered benchmark-split images (NOCS metrics),
    /// printing the box/mask × with/without segmentation ablation.
    EvalPose(EvalPoseArgs),
    /// Evaluate a proposal stage (every object's box, mask, category and colour) on rendered
    /// benchmark-split images: per category box AP50, mask AP50/AP75, recall, mask IoU, false
    /// positives per image, category and colour accuracy, time per frame.
    EvalProposals(EvalProposalsArgs),
    /// Evaluate stage 1 (proposals + grounding) on the benchmark scenes: grounding accuracy
    /// (the chosen mask's IoU with the target's ≥ 0.5) overall, per description type, per
    /// category and per prefix, and on the scenes' hand-written paraphrases.
    EvalGrounding(EvalGroundingArgs),
    /// Ground free-form instructions on one scene, as a person would type them: which object
    /// each means, or why none.
    Ground(GroundArgs),
    /// The benchmark scenes: generate them from seeds, or draw one with its instructions.
    #[command(subcommand)]
    Scenes(ScenesCommand),
    /// The robustness suite: clean scenes and copies shifted one factor at a time (table top,
    /// light, viewpoint, calibration, depth sensor, object look; clutter as new scenes) at
    /// levels 1–3; every method run on each level, G_Suc per factor × level and each method's
    /// robustness score (docs/robustness.md).
    #[command(subcommand)]
    Suite(SuiteCommand),
}

#[derive(Subcommand, Debug)]
enum SuiteCommand {
    /// Write the suite: clean scenes of --seed under OUT/level0/ and their shifted copies under
    /// OUT/<factor>/level<k>/, each an ordinary scene file that records its factor, level and
    /// every shifted value. The same arguments write the same bytes.
    Generate(SuiteGenerateArgs),
    /// Run methods on every set of a suite as `bench` runs them (a run folder per set, resumed
    /// when cut short), then write OUT/robustness.csv, OUT/robustness.md, OUT/report.html (a
    /// chart per factor) and OUT/contact_sheet.png (one camera image per factor × level).
    Run(SuiteRunArgs),
    /// Join the folders of a suite run's shards (`suite run --shard I/N`) into the whole run's,
    /// set by set, and write its tables.
    Merge(MergeArgs),
}

#[derive(Args, Debug)]
struct SuiteGenerateArgs {
    /// Master seed of the clean scenes (the default suite's is 4040, a seed no figure was tuned
    /// on).
    #[arg(long, default_value_t = langgrasp::bench::suite::SUITE_SEED)]
    seed: u64,
    /// Clean scenes per level (each factor's levels shift the same scenes).
    #[arg(long, default_value_t = langgrasp::bench::suite::DEFAULT_SCENES_PER_LEVEL)]
    scenes_per_level: usize,
    /// The suite's folder.
    #[arg(long, default_value = "scenes/suite")]
    out: PathBuf,
    /// Object library folder.
    #[arg(long, default_value = "objects")]
    objects: PathBuf,
    /// Worker threads (default: all cores); the scene files do not depend on it.
    #[arg(long)]
    jobs: Option<usize>,
}

#[derive(Args, Debug)]
struct SuiteRunArgs {
    /// The suite's folder (`suite generate --out`).
    #[arg(long, default_value = "scenes/suite")]
    suite: PathBuf,
    /// Named methods to run (repeat; default: ingress, ours-bbox, ours-mask, oracle-grounding,
    /// oracle). `langgrasp bench --help` lists them.
    #[arg(long = "method")]
    methods: Vec<String>,
    /// Factors to run (repeat; default: all); level 0, the clean scenes, always runs.
    #[arg(long = "factor")]
    factors: Vec<String>,
    /// Object library folder.
    #[arg(long, default_value = "objects")]
    objects: PathBuf,
    /// Learned models folder.
    #[arg(long, default_value = "models")]
    models: PathBuf,
    /// Output folder (default: results/suite-<UTC timestamp>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads (default: all cores); results do not depend on it.
    #[arg(long)]
    jobs: Option<usize>,
    /// Also write a PNG per episode in each set's images/.
    #[arg(long)]
    images: bool,
    /// Run only share I of N of each set's scenes; `langgrasp suite merge` joins the shards.
    #[arg(long)]
    shard: Option<langgrasp::bench::shard::Shard>,
    /// After the run, compare each set with the same set of the finished suite run in REF,
    /// writing OUT/compare.md; exit 1 if an episode got worse beyond --tolerance.
    #[arg(long, value_name = "REF")]
    check: Option<PathBuf>,
    #[command(flatten)]
    strictness: StrictnessArgs,
}

#[derive(Args, Debug)]
struct BenchArgs {
    /// Folder of scene_*.json files.
    #[arg(long, default_value = "scenes")]
    scenes: PathBuf,
    /// Instead of --scenes, generate fresh scenes from this master seed (as `scenes generate
    /// --seed`) into OUT/scenes/ and run those: a measurement on scenes nobody tuned for.
    #[arg(long)]
    scene_seed: Option<u64>,
    /// How many scenes --scene-seed generates.
    #[arg(long, default_value_t = scene::generate::DEFAULT_COUNT, requires = "scene_seed")]
    count: usize,
    /// Object library folder.
    #[arg(long, default_value = "objects")]
    objects: PathBuf,
    /// Learned models folder (segmenter.onnx, pose.onnx; their contracts are in
    /// models/README.md and are checked before the first episode).
    #[arg(long, default_value = "models")]
    models: PathBuf,
    /// Named methods to run (repeat the option; default: all named methods unless --compose is
    /// given). The paper's Table IV rows: `ingress` (learned proposals, INGRESS-style caption
    /// grounding, its 2D box into the INGRESS-style planner), `ours-bbox` and `ours-mask`
    /// (learned proposals, MAttNet-style grounding, box or mask crop, learned segmenter and
    /// estimator, the 6-DoF planner); ablations `ours-bbox-noseg`, `ours-mask-noseg` (no 3D
    /// segmentation); oracles `oracle` (true grounding and pose), `ingress-oracle` (true 2D box
    /// into the INGRESS-style planner), `box-centre-oracle` (true 2D box, top-down at its
    /// centre), `oracle-grounding` (true mask into the learned segmenter and estimator).
    #[arg(long = "method")]
    methods: Vec<String>,
    /// Also run a composition of stages of your own (repeat for several, each with a --name):
    /// comma-separated key=value among proposals=learned|truth|depth,
    /// grounding=oracle|ingress|learned, crop=mask|bbox, seg=on|off, pose=none|oracle|learned,
    /// glass=silhouette|points (a see-through target's pose from its silhouette on the table, or
    /// from its few depth points as the paper's pipeline does), planner=six-dof|ingress|box-centre,
    /// and segmenter=FILE / estimator=FILE for your own ONNX networks. Keys left out take
    /// defaults (grounding=oracle with no proposals, or learned proposals for a grounder that
    /// reads the instruction; crop=mask, pose=learned, seg=on and glass=silhouette with a learned
    /// pose, planner=six-dof with a pose stage). Example: --compose
    /// proposals=depth,grounding=learned,crop=bbox,seg=off --name depth-box-noseg
    #[arg(long = "compose")]
    compositions: Vec<String>,
    /// The name of each --compose, in order (used in tables and file names).
    #[arg(long = "name")]
    names: Vec<String>,
    /// Output folder (default: results/<UTC timestamp>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads; scenes run in parallel and results do not depend on it (default: all
    /// cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Also write a PNG per episode under OUT/images/ (shown in OUT/report.html): the camera
    /// image with the chosen mask and box against the target's, the estimated 3D box against
    /// the true one and the planned grasp, beside the view at the top of the lift.
    #[arg(long)]
    images: bool,
    /// Run only share I of N of the scenes (whole scenes, balanced by episode count, the same
    /// on every machine), counted from 0 like SLURM_ARRAY_TASK_ID: `--shard 0/2` and `--shard
    /// 1/2` together are the whole run; `langgrasp merge` joins their folders.
    #[arg(long)]
    shard: Option<langgrasp::bench::shard::Shard>,
    /// After the run, compare it with the finished run in REF (e.g. results/reference) as
    /// `langgrasp compare` does, writing OUT/compare.md; exit 1 if an episode got worse beyond
    /// --tolerance, 2 (before running) if REF ran other scenes, methods or versions.
    #[arg(long, value_name = "REF")]
    check: Option<PathBuf>,
    #[command(flatten)]
    strictness: StrictnessArgs,
}

/// How strict a comparison with a reference is.
#[derive(Args, Debug)]
struct StrictnessArgs {
    /// Percent of a method × category cell's episodes that may get worse (grasped → not, or
    /// localized → not) before the check fails. Default 0: the simulation is deterministic, so
    /// any such flip is a real change.
    #[arg(long, default_value_t = 0.0)]
    tolerance: f64,
    /// Compare although the versions differ (a model file's sha256, MuJoCo, ONNX Runtime or
    /// langgrasp): to see what a retrained model changed.
    #[arg(long)]
    allow_version_change: bool,
}

#[derive(Args, Debug)]
struct CompareArgs {
    /// The finished run's folder.
    run: PathBuf,
    /// The reference run's folder (e.g. results/reference).
    reference: PathBuf,
    #[command(flatten)]
    strictness: StrictnessArgs,
    /// The run may cover part of the reference (some of its methods or scenes, or a shard).
    #[arg(long)]
    subset: bool,
    /// Folder for compare.md (default: the run's folder).
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct ReportArgs {
    /// The finished run's folder.
    dir: PathBuf,
}

#[derive(Args, Debug)]
struct MergeArgs {
    /// The shards' --out folders (every shard of the run, each once).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// The whole run's folder (new, empty, or an earlier merge of the same run).
    #[arg(long)]
    out: PathBuf,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum SplitArg {
    /// Training instances (what `make train` learns from).
    Train,
    /// Benchmark instances (evaluation only; never used for training).
    Benchmark,
}

#[derive(Args, Debug)]
struct DatasetArgs {
    /// Which instances the scenes are made of.
    #[arg(long, value_enum)]
    split: SplitArg,
    /// Number of images.
    #[arg(long)]
    images: usize,
    /// Output folder (one numbered folder per image; images already complete there are kept).
    #[arg(long)]
    out: PathBuf,
    /// Master seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Object library folder (the train split's meshes come from `langgrasp objects generate`).
    #[arg(long, default_value = "objects")]
    objects: PathBuf,
    /// Worker threads (default: all cores; images do not depend on it).
    #[arg(long)]
    jobs: Option<usize>,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum CropArg {
    /// The ground-truth mask.
    Mask,
    /// The ground-truth 2D box.
    Bbox,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum OnOff {
    /// Segment the crop's points first.
    On,
    /// Give the estimator every crop point.
    Off,
}

#[derive(Args, Debug)]
struct EvalPoseArgs {
    /// Rendered evaluation images (`langgrasp dataset --split benchmark`).
    #[arg(long)]
    data: PathBuf,
    /// Crop for the JSON report.
    #[arg(long, value_enum, default_value = "mask")]
    crop: CropArg,
    /// Segmentation for the JSON report.
    #[arg(long, value_enum, default_value = "on")]
    seg: OnOff,
    /// The ONNX models folder.
    #[arg(long, default_value = "models")]
    models: PathBuf,
    /// Evaluate at most this many images.
    #[arg(long)]
    images: Option<usize>,
    /// Write the report JSON here (`{"all": {...}, "bottle": {...}, ...}`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write one JSON line per evaluated instance here.
    #[arg(long)]
    dump: Option<PathBuf>,
    /// Where the box and mask crops come from: the ground truth, or the learned proposal that
    /// matches each instance (models/proposals.onnx; an unmatched instance is a miss).
    #[arg(long, value_enum, default_value = "truth")]
    proposals: CropFrom,
    /// How a see-through instance (glass) is estimated: from its few depth points, as the
    /// paper's Table II does (`points`), or from its silhouette on the table, as the benchmark's
    /// learned methods do by default (`silhouette`).
    #[arg(long, value_enum, default_value = "points")]
    glass: GlassArg,
}

/// `eval-pose --glass`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum GlassArg {
    /// The estimator on the crop's depth points.
    Points,
    /// The silhouette standing on the table (perception::pose::silhouette).
    Silhouette,
}

/// Where eval-pose's crops come from.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum CropFrom {
    /// Ground-truth masks and boxes.
    Truth,
    /// The learned proposals (both stages).
    Learned,
}

/// Which proposal stage `eval-proposals` scores.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum ProposalsArg {
    /// The proposal network and its head (models/proposals.onnx and
    /// models/proposal_head.onnx, or --model and --head).
    Learned,
    /// The proposal network alone, without the head (--model).
    FirstStage,
    /// Model-free: table plane removed, the rest split into surfaces that touch in 3D.
    Depth,
    /// The instance image and the library's labels (a check of the metric: scores 100).
    Truth,
}

/// A grounder for `eval-grounding`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum GrounderArg {
    /// The learned MAttNet-style grounder (models/grounder.onnx).
    Learned,
    /// The INGRESS-style caption matcher (MiniLM similarity; not trained on instructions).
    Ingress,
    /// The proposal that covers the target best (measures the proposals alone).
    Truth,
}

/// Proposals for `eval-grounding`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum GroundingProposalsArg {
    /// The learned two-stage proposals (models/proposals.onnx + models/proposal_head.onnx).
    Learned,
    /// The instance image and the labels (the paper's Table I setting).
    Truth,
    /// Model-free depth surfaces.
    Depth,
}

#[derive(Args, Debug)]
struct GroundArgs {
    /// The scene file.
    #[arg(long, default_value = "scenes/scene_01.json")]
    scene: PathBuf,
    /// The grounder (`learned` or `ingress`).
    #[arg(long, value_enum, default_value = "learned")]
    grounder: GrounderArg,
    /// Where the proposals come from.
    #[arg(long, value_enum, default_value = "learned")]
    proposals: GroundingProposalsArg,
    /// Object library folder.
    #[arg(long, default_value = "objects")]
    objects: PathBuf,
    /// Learned models folder.
    #[arg(long, default_value = "models")]
    models: PathBuf,
    /// The instructions.
    #[arg(required = true)]
    texts: Vec<String>,
}

#[derive(Args, Debug)]
struct EvalGroundingArgs {
    /// Folder of scene_*.json files.
    #[arg(long, default_value = "scenes")]
    scenes: PathBuf,
    /// The grounder.
    #[arg(long, value_enum, default_value = "learned")]
    grounder: GrounderArg,
    /// Where the proposals come from.
    #[arg(long, value_enum, default_value = "learned")]
    proposals: GroundingProposalsArg,
    /// Hand-written paraphrases of the scenes' instructions, reported separately (default:
    /// SCENES/paraphrases.json when it exists).
    #[arg(long)]
    paraphrases: Option<PathBuf>,
    /// Object library folder.
    #[arg(long, default_value = "objects")]
    objects: PathBuf,
    /// Learned models folder.
    #[arg(long, default_value = "models")]
    models: PathBuf,
    /// Write the report JSON here (`{"all": {...}, "by_type": {...}, ...}`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write one JSON line per instruction here: its scene, instruction id, text, type and
    /// category, the target's object id, the object chosen (`chosen`, null when nothing was),
    /// hit, no_match and why.
    #[arg(long)]
    dump: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct EvalProposalsArgs {
    /// Rendered evaluation images (`langgrasp dataset --split benchmark`).
    #[arg(long)]
    data: PathBuf,
    /// The proposal stage.
    #[arg(long, value_enum, default_value = "learned")]
    proposals: ProposalsArg,
    /// The proposal network's ONNX file (with `--proposals learned` or `first-stage`).
    #[arg(long, default_value = "models/proposals.onnx")]
    model: PathBuf,
    /// The proposal head's ONNX file (with `--proposals learned`).
    #[arg(long, default_value = "models/proposal_head.onnx")]
    head: PathBuf,
    /// Object library folder (the colour names come from it).
    #[arg(long, default_value = "objects")]
    objects: PathBuf,
    /// Evaluate at most this many images.
    #[arg(long)]
    images: Option<usize>,
    /// Write the report JSON here (`{"all": {...}, "bottle": {...}, ...}`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write one JSON line per instance to find here (its match, IoU, predicted labels).
    #[arg(long)]
    dump: Option<PathBuf>,
    /// Draw every frame's proposals (tinted masks, labelled boxes, false ones marked FP) and
    /// its missed instances (red) as overlay_NNNNNN.png in this folder.
    #[arg(long)]
    overlays: Option<PathBuf>,
    /// Also print where the time per frame goes: each step of the stage (its input, each
    /// network's ONNX Runtime run, the grouping, the depth surfaces…), ms per frame and runs per
    /// frame.
    #[arg(long)]
    profile: bool,
}

#[derive(Subcommand, Debug)]
enum ScenesCommand {
    /// Generate scene files. Without --count or --seed, regenerates every scene_*.json in
    /// --out from the seed recorded in it.
    Generate(ScenesGenerateArgs),
    /// Render a scene with each object's id and list its instructions, for a person to check;
    /// or audit one instruction (--instruction) or all of them (--audit) as pictures.
    Show(ScenesShowArgs),
    /// Write the exact MuJoCo model the benchmark simulates for a scene (scene.xml and its mesh
    /// files, by relative path), to open in MuJoCo's own viewer (`python -m mujoco.viewer
    /// --mjcf=DIR/scene.xml`) or step with one's own code.
    ExportMjcf(ExportMjcfArgs),
}

#[derive(Args, Debug)]
struct ExportMjcfArgs {
    /// The scene file.
    file: PathBuf,
    /// Folder for scene.xml and assets/.
    #[arg(long)]
    out: PathBuf,
    /// Object library folder.
    #[arg(long, default_value = "objects")]
    objects: PathBuf,
}

#[derive(Args, Debug)]
struct ScenesGenerateArgs {
    /// How many scenes (scene k gets seed SEED·100 + k).
    #[arg(long)]
    count: Option<usize>,
    /// Master seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Scenes folder.
    #[arg(long, default_value = "scenes")]
    out: PathBuf,
    /// Object library folder.
    #[arg(long, default_value = "objects")]
    objects: PathBuf,
    /// Worker threads (default: all cores); the scene files do not depend on it.
    #[arg(long)]
    jobs: Option<usize>,
}

#[derive(Args, Debug)]
struct ScenesShowArgs {
    /// The scene file.
    file: PathBuf,
    /// PNG to write (default: the scene file with .png, or with _iNN.png / _audit.png).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Draw one instruction for a person to check: its target ringed green, the objects its
    /// anchors mean ringed orange, its words above.
    #[arg(long, conflicts_with = "audit")]
    instruction: Option<String>,
    /// Draw every instruction of the scene that way, half size, four to a row.
    #[arg(long)]
    audit: bool,
    /// Object library folder.
    #[arg(long, default_value = "objects")]
    objects: PathBuf,
}

#[derive(Subcommand, Debug)]
enum RobotCommand {
    /// Print the pose of an arm frame in the base frame for given joint angles, as JSON.
    Fk(FkArgs),
    /// Solve the joint angles that put an arm's grip site at a pose, or say why none do.
    Ik(IkArgs),
    /// Draw which arm reaches each point of the table top with a top-down and a side grasp.
    Reach(ReachArgs),
    /// Time IK solves to random reachable grip poses of both arms and print the figures as
    /// JSON.
    IkBench(IkBenchArgs),
}

#[derive(Args, Debug)]
struct IkBenchArgs {
    /// Poses per arm.
    #[arg(long, default_value_t = 1000)]
    poses: usize,
    /// Seed of the random joint angles the poses come from.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum ArmArg {
    Left,
    Right,
}

impl From<ArmArg> for Arm {
    fn from(a: ArmArg) -> Arm {
        match a {
            ArmArg::Left => Arm::Left,
            ArmArg::Right => Arm::Right,
        }
    }
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum FrameArg {
    /// The URDF's `<arm>_hand` link.
    Hand,
    /// The grip site between the finger pads.
    Grip,
}

#[derive(Args, Debug)]
struct FkArgs {
    /// Which arm.
    #[arg(long, value_enum)]
    arm: ArmArg,
    /// The seven joint angles s0,s1,e0,e1,w0,w1,w2 in radians, comma-separated.
    #[arg(long, allow_hyphen_values = true)]
    joints: String,
    /// Which frame to report.
    #[arg(long, value_enum, default_value = "grip")]
    frame: FrameArg,
}

#[derive(Args, Debug)]
struct IkArgs {
    /// Which arm.
    #[arg(long, value_enum)]
    arm: ArmArg,
    /// Grip-site position x,y,z in the base frame, metres.
    #[arg(long, allow_hyphen_values = true)]
    position: String,
    /// Grip-site orientation as a unit quaternion w,x,y,z (z approaches, y closes the fingers).
    #[arg(long, allow_hyphen_values = true)]
    quaternion: String,
    /// Joint angles to start from (default: the arm's home).
    #[arg(long, allow_hyphen_values = true)]
    seed: Option<String>,
}

#[derive(Args, Debug)]
struct ReachArgs {
    /// PNG to write.
    #[arg(long, default_value = "results/reach.png")]
    out: PathBuf,
    /// Grid cell size, metres.
    #[arg(long, default_value_t = 0.025)]
    cell: f64,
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
            Command::Render(args) if args.profile => profile(&args.out),
            Command::Render(args) => render(args),
            Command::Encode(args) => encode(args),
            Command::Objects(ObjectsCommand::Generate(args)) => generate_objects(args),
            Command::Bench(args) => bench(args),
            Command::Merge(args) => merge(args),
            Command::Report(args) => {
                let path = langgrasp::bench::run::rewrite_report(&args.dir)?;
                println!("wrote {}", path.display());
                Ok(())
            }
            Command::Compare(args) => {
                let out = args.out.unwrap_or_else(|| args.run.clone());
                compare(
                    &args.run,
                    &args.reference,
                    &args.strictness,
                    args.subset,
                    &out,
                )
            }
            Command::Dataset(args) => dataset(args),
            Command::EvalPose(args) => eval_pose(args),
            Command::EvalProposals(args) => eval_proposals(args),
            Command::EvalGrounding(args) => eval_grounding(args),
            Command::Ground(args) => ground(args),
            Command::Scenes(ScenesCommand::Generate(args)) => generate_scenes(args),
            Command::Scenes(ScenesCommand::Show(args)) => show_scene(args),
            Command::Scenes(ScenesCommand::ExportMjcf(args)) => export_mjcf(args),
            Command::Suite(SuiteCommand::Generate(args)) => generate_suite(args),
            Command::Suite(SuiteCommand::Run(args)) => run_suite(args),
            Command::Suite(SuiteCommand::Merge(args)) => merge_suite(args),
            Command::Robot(RobotCommand::Fk(args)) => robot_fk(args),
            Command::Robot(RobotCommand::Ik(args)) => robot_ik(args),
            Command::Robot(RobotCommand::Reach(args)) => robot_reach(args),
            Command::Robot(RobotCommand::IkBench(args)) => {
                if args.poses == 0 {
                    anyhow::bail!("--poses 0: give at least one pose per arm");
                }
                let report = langgrasp::robot::ik::benchmark(args.poses, args.seed);
                println!("{}", serde_json::to_string_pretty(&report)?);
                Ok(())
            }
        }
    }
}

fn render(args: RenderArgs) -> Result<()> {
    let quality = RenderQuality {
        shadows: args.shadows,
        samples: args.samples,
    };
    let mut world = scene::default_world(quality)?;
    let observed = sim::Camera::new(&world, DepthSensor::d415(args.seed))?.observe(&mut world)?;
    let files = sim::write_capture(&args.out, &observed, args.no_noise)
        .with_context(|| format!("writing the capture to {}", args.out.display()))?;
    for path in [&files.rgb, &files.depth, &files.instances, &files.camera] {
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn export_mjcf(args: ExportMjcfArgs) -> Result<()> {
    let library = objects::Library::load(&args.objects)?;
    let scene = scene::SceneFile::load(&args.file, &library)?;
    let world = scene::scene_world(&scene, &library, &args.objects, RenderQuality::default())?;
    let path = sim::export::export_mjcf(&world.world, &args.out)
        .with_context(|| format!("writing {}", args.out.display()))?;
    println!(
        "wrote {} (open it with `python -m mujoco.viewer --mjcf={}`)",
        path.display(),
        path.display()
    );
    Ok(())
}

fn profile(out: &std::path::Path) -> Result<()> {
    let (report, path) = langgrasp::bench::speed::measure_speed(out, &|step| eprintln!("{step}"))?;
    print!("{}", report.table());
    println!("(all figures in {})", path.display());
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

/// Parses `n` comma-separated finite numbers given to option `--{name}`.
fn parse_numbers<const N: usize>(name: &str, text: &str) -> Result<[f64; N]> {
    let values: Vec<f64> = text
        .split(',')
        .map(|v| {
            let v = v.trim();
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| anyhow::anyhow!("--{name}: `{v}` is not a finite number"))
        })
        .collect::<Result<_>>()?;
    values.try_into().map_err(|v: Vec<f64>| {
        anyhow::anyhow!(
            "--{name} takes {N} comma-separated numbers, got {}",
            v.len()
        )
    })
}

fn parse_joints(chain: &ArmChain, name: &str, text: &str) -> Result<ArmJoints> {
    let q: ArmJoints = parse_numbers::<ARM_DOF>(name, text)?;
    if let Some(why) = chain.limit_violation(&q) {
        anyhow::bail!("--{name}: {why}");
    }
    Ok(q)
}

fn robot_fk(args: FkArgs) -> Result<()> {
    let chain = ArmChain::baxter(args.arm.into());
    let q = parse_joints(&chain, "joints", &args.joints)?;
    let frame = match args.frame {
        FrameArg::Hand => ArmFrame::Hand,
        FrameArg::Grip => ArmFrame::Grip,
    };
    let pose = chain.fk(&q, frame);
    println!("{}", serde_json::to_string(&PoseRecord::from(&pose))?);
    Ok(())
}

fn robot_ik(args: IkArgs) -> Result<()> {
    let arm: Arm = args.arm.into();
    let chain = ArmChain::baxter(arm);
    let position = parse_numbers::<3>("position", &args.position)?;
    let quaternion = parse_numbers::<4>("quaternion", &args.quaternion)?;
    let norm = quaternion.iter().map(|v| v * v).sum::<f64>().sqrt();
    if (norm - 1.0).abs() > 1e-3 {
        anyhow::bail!("--quaternion has norm {norm:.4}: give a unit quaternion w,x,y,z");
    }
    let target = Pose::from(&PoseRecord {
        position,
        quaternion_wxyz: quaternion,
    });
    let seed = match &args.seed {
        Some(text) => parse_joints(&chain, "seed", text)?,
        None => langgrasp::robot::home(arm),
    };
    let q = DampedLeastSquares::default().solve(&chain, &target, &seed)?;
    let report = serde_json::json!({
        "arm": arm,
        "joints": q,
        "names": chain.joint_names(),
    });
    println!("{report}");
    Ok(())
}

fn robot_reach(args: ReachArgs) -> Result<()> {
    langgrasp::robot::reach::check_cell(args.cell).map_err(anyhow::Error::msg)?;
    let bar = indicatif::ProgressBar::new_spinner().with_message("solving IK over the table top");
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    let map = ReachMap::compute(&sim::TABLE, args.cell);
    bar.finish_and_clear();
    let image = map.image(((0.2 / args.cell).round() as u32).clamp(2, 40));
    imaging::write_rgb_png(&args.out, image.width, image.height, &image.rgb)?;
    let near_edge = sim::TABLE.centre_xy[0];
    println!(
        "wrote {}; {:.1}% of the table's near half is reached by some arm with both a top-down and a side grasp",
        args.out.display(),
        100.0 * map.covered_fraction(near_edge)
    );
    Ok(())
}

fn generate_scenes(args: ScenesGenerateArgs) -> Result<()> {
    let library = objects::Library::load(&args.objects)?;
    let jobs = scene::generate::planned_scenes(&args.out, args.count, args.seed)?;
    let bar = indicatif::ProgressBar::new(jobs.len() as u64).with_message("generating scenes");
    let workers = workers(args.jobs)?;
    scene::generate::write_scenes(&jobs, &library, &args.objects, workers, &|| bar.inc(1))?;
    bar.finish_and_clear();
    println!("wrote {} scenes to {}", jobs.len(), args.out.display());
    Ok(())
}

fn show_scene(args: ScenesShowArgs) -> Result<()> {
    let library = objects::Library::load(&args.objects)?;
    let scene = scene::SceneFile::load(&args.file, &library)?;
    let (sheet, suffix) = match (&args.instruction, args.audit) {
        (Some(id), _) => (
            scene::show::instruction_picture(&scene, &library, &args.objects, id)?,
            format!("_{id}.png"),
        ),
        (None, true) => (
            scene::show::audit_sheet(&scene, &library, &args.objects)?,
            "_audit.png".to_string(),
        ),
        (None, false) => (
            scene::show::scene_sheet(&scene, &library, &args.objects)?,
            ".png".to_string(),
        ),
    };
    let out = args.out.unwrap_or_else(|| {
        let stem = args.file.with_extension("");
        PathBuf::from(format!("{}{suffix}", stem.display()))
    });
    imaging::write_rgb_png(&out, sheet.width, sheet.height, &sheet.rgb)?;
    println!("wrote {}", out.display());
    Ok(())
}

/// The methods a bench command line asks for: its --method names, then its --compose
/// compositions under their --name.
fn bench_methods(args: &BenchArgs) -> Result<Vec<langgrasp::method::Method>> {
    use langgrasp::method;
    if args.names.len() != args.compositions.len() {
        anyhow::bail!(
            "{} --compose but {} --name: give each composition one --name",
            args.compositions.len(),
            args.names.len()
        );
    }
    let mut methods = if args.methods.is_empty() && args.compositions.is_empty() {
        method::named_methods()
    } else {
        args.methods
            .iter()
            .map(|m| method::method(m).map_err(|e| anyhow::anyhow!("--method: {e}")))
            .collect::<Result<Vec<_>>>()?
    };
    for (spec, name) in args.compositions.iter().zip(&args.names) {
        methods.push(method::composed_method(name, spec).map_err(anyhow::Error::msg)?);
    }
    Ok(methods)
}

/// `--jobs`, or every core; refuses 0.
fn workers(jobs: Option<usize>) -> Result<usize> {
    let jobs = jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    if jobs == 0 {
        anyhow::bail!("--jobs 0: give at least one worker");
    }
    Ok(jobs)
}

fn bench(args: BenchArgs) -> Result<()> {
    use langgrasp::bench;
    let methods = bench_methods(&args)?;
    let jobs = workers(args.jobs)?;
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from("results").join(bench::run::utc_timestamp()));
    let mut options = bench::BenchOptions {
        scenes_dir: args.scenes,
        objects_dir: args.objects,
        models_dir: args.models,
        methods,
        out,
        jobs,
        images: args.images,
        command: std::env::args().collect::<Vec<_>>().join(" "),
        scene_seed: args.scene_seed,
        shard: args.shard,
    };
    let library = objects::Library::load(&options.objects_dir)?;
    if let Some(seed) = args.scene_seed {
        let bar = indicatif::ProgressBar::new(args.count as u64)
            .with_message(format!("generating {} scenes of seed {seed}", args.count));
        bench::run::use_generated_scenes(&mut options, &library, seed, args.count, &|| bar.inc(1))?;
        bar.finish_and_clear();
    }
    let planned = bench::run::plan_run(&options)?;
    if let Some(reference) = &args.check {
        bench::compare::check_reference(
            &planned.plan.identity,
            reference,
            options.shard.is_some(),
            args.strictness.allow_version_change,
        )?;
    }
    if !planned.done.is_empty() {
        eprintln!(
            "resuming {}: {} episodes of {} scenes already finished there are kept, {} to run \
             (give a new --out to start over)",
            options.out.display(),
            planned.episodes_done(),
            planned.done.len(),
            planned.episodes_to_run()
        );
    }
    let bar = indicatif::ProgressBar::new(planned.episodes_to_run() as u64).with_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} episodes [{elapsed_precise} elapsed, ~{eta} left]",
        )
        .expect("valid template"),
    );
    let result = bench::run::run_planned(&options, planned, &|| bar.inc(1))?;
    bar.finish_and_clear();
    print!("{}", bench::report::summary_csv(&result.episodes));
    println!(
        "{} episodes in {:.1} s; wrote {}",
        result.episodes.len(),
        result.wall_s,
        options.out.display()
    );
    match &args.check {
        Some(reference) => compare(
            &options.out,
            reference,
            &args.strictness,
            options.shard.is_some(),
            &options.out,
        ),
        None => Ok(()),
    }
}

/// An episode got worse beyond the tolerance (exit status 1).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
struct Regression(String);

fn compare(
    run: &std::path::Path,
    reference: &std::path::Path,
    strictness: &StrictnessArgs,
    subset: bool,
    out: &std::path::Path,
) -> Result<()> {
    use langgrasp::bench::compare;
    if !(strictness.tolerance >= 0.0 && strictness.tolerance <= 100.0) {
        anyhow::bail!(
            "--tolerance {}: give a percentage from 0 to 100",
            strictness.tolerance
        );
    }
    let options = compare::CompareOptions {
        tolerance: strictness.tolerance,
        allow_version_change: strictness.allow_version_change,
        subset,
    };
    let comparison = compare::compare_runs(run, reference, options)?;
    let path = out.join("compare.md");
    langgrasp::files::write_atomically(&path, comparison.markdown.as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    print!("{}", comparison.markdown);
    if comparison.failed {
        return Err(Regression(format!(
            "{} got worse than in {} (see {})",
            langgrasp::bench::compare::episodes(comparison.worse),
            reference.display(),
            path.display()
        ))
        .into());
    }
    Ok(())
}

fn generate_suite(args: SuiteGenerateArgs) -> Result<()> {
    use langgrasp::bench::suite;
    let library = objects::Library::load(&args.objects)?;
    let sets = suite::suite_sets(&scene::shift::Factor::ALL).len();
    let bar = indicatif::ProgressBar::new((sets * args.scenes_per_level) as u64)
        .with_message(format!("writing the suite of seed {}", args.seed));
    let written = suite::generate_suite(
        &library,
        &args.objects,
        args.seed,
        args.scenes_per_level,
        &args.out,
        workers(args.jobs)?,
        &|| bar.inc(1),
    )?;
    bar.finish_and_clear();
    println!(
        "wrote {written} scene files in {sets} sets to {}",
        args.out.display()
    );
    Ok(())
}

fn run_suite(args: SuiteRunArgs) -> Result<()> {
    use langgrasp::bench::{self, suite};
    let names: Vec<String> = if args.methods.is_empty() {
        suite::DEFAULT_METHODS
            .iter()
            .map(|m| m.to_string())
            .collect()
    } else {
        args.methods.clone()
    };
    let methods = names
        .iter()
        .map(|m| langgrasp::method::method(m).map_err(|e| anyhow::anyhow!("--method: {e}")))
        .collect::<Result<Vec<_>>>()?;
    let factors = suite_factors(&args.factors)?;
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("results").join(format!("suite-{}", bench::run::utc_timestamp()))
    });
    let options = suite::SuiteOptions {
        suite_dir: args.suite.clone(),
        factors,
        bench: bench::BenchOptions {
            scenes_dir: args.suite.clone(),
            objects_dir: args.objects.clone(),
            models_dir: args.models.clone(),
            methods,
            out: out.clone(),
            jobs: workers(args.jobs)?,
            images: args.images,
            command: std::env::args().collect::<Vec<_>>().join(" "),
            scene_seed: None,
            shard: args.shard,
        },
    };
    let planned = suite::plan_suite(&options)?;
    if let Some(reference) = &args.check {
        planned.check_reference(reference, args.strictness.allow_version_change)?;
    }
    if planned.episodes_done() > 0 {
        eprintln!(
            "resuming {}: {} finished episodes kept, {} to run",
            out.display(),
            planned.episodes_done(),
            planned.episodes_to_run()
        );
    }
    let bar = indicatif::ProgressBar::new(planned.episodes_to_run() as u64).with_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} episodes {msg} [{elapsed_precise} elapsed, ~{eta} left]",
        )
        .expect("valid template"),
    );
    let cells = suite::run_suite(
        planned,
        &|set| bar.set_message(set.folder.display().to_string()),
        &|| bar.inc(1),
    )?;
    bar.finish_and_clear();
    print!("{}", langgrasp::bench::robustness::robustness_md(&cells));
    println!("wrote {}", out.display());
    match &args.check {
        Some(reference) => check_suite(&out, reference, &args.strictness),
        None => Ok(()),
    }
}

/// `--factor` names, or every factor.
fn suite_factors(names: &[String]) -> Result<Vec<scene::shift::Factor>> {
    use scene::shift::Factor;
    if names.is_empty() {
        return Ok(Factor::ALL.to_vec());
    }
    names
        .iter()
        .map(|n| {
            Factor::named(n).ok_or_else(|| {
                let known: Vec<&str> = Factor::ALL.iter().map(|f| f.name()).collect();
                anyhow::anyhow!("--factor {n}: no such factor (known: {})", known.join(", "))
            })
        })
        .collect()
}

fn check_suite(
    run: &std::path::Path,
    reference: &std::path::Path,
    strictness: &StrictnessArgs,
) -> Result<()> {
    use langgrasp::bench::{compare, suite};
    let options = compare::CompareOptions {
        tolerance: strictness.tolerance,
        allow_version_change: strictness.allow_version_change,
        subset: false,
    };
    let comparison = suite::compare_suite(run, reference, options)?;
    let path = run.join("compare.md");
    langgrasp::files::write_atomically(&path, comparison.markdown.as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    if comparison.failed {
        return Err(Regression(format!(
            "{} got worse than in {} (see {})",
            compare::episodes(comparison.worse),
            reference.display(),
            path.display()
        ))
        .into());
    }
    println!("no episode got worse than in {}", reference.display());
    Ok(())
}

fn merge_suite(args: MergeArgs) -> Result<()> {
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let cells = langgrasp::bench::suite::merge_suite(&args.dirs, &args.out, &command)?;
    print!("{}", langgrasp::bench::robustness::robustness_md(&cells));
    println!(
        "merged {} folders into {}",
        args.dirs.len(),
        args.out.display()
    );
    Ok(())
}

fn merge(args: MergeArgs) -> Result<()> {
    use langgrasp::bench;
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let result = bench::merge::merge_runs(&args.dirs, &args.out, &command)?;
    print!("{}", bench::report::summary_csv(&result.episodes));
    println!(
        "{} episodes from {} folders; wrote {}",
        result.episodes.len(),
        args.dirs.len(),
        args.out.display()
    );
    Ok(())
}

fn dataset(args: DatasetArgs) -> Result<()> {
    let split = match args.split {
        SplitArg::Train => Split::Train,
        SplitArg::Benchmark => Split::Benchmark,
    };
    let library = objects::Library::load(&args.objects)?;
    let jobs = workers(args.jobs)?;
    let bar = indicatif::ProgressBar::new(args.images as u64);
    let spec = langgrasp::dataset::render::DatasetSpec {
        split,
        seed: args.seed,
        images: args.images,
    };
    let rendered = langgrasp::dataset::render::render_dataset(
        &library,
        &args.objects,
        spec,
        &args.out,
        jobs,
        &|| bar.inc(1),
    )?;
    bar.finish_and_clear();
    println!(
        "wrote {rendered} {} images to {} ({} were already there)",
        split.name(),
        args.out.display(),
        args.images - rendered
    );
    Ok(())
}

fn eval_proposals(args: EvalProposalsArgs) -> Result<()> {
    use langgrasp::dataset::eval_proposals::{ProposalEvaluation, evaluate_proposals};
    use langgrasp::method::{ProposalsChoice, stages::build_proposals};
    use langgrasp::perception::proposals::ProposalStage;
    use langgrasp::perception::proposals::net::LearnedProposals;
    let count = langgrasp::dataset::render::image_count(&args.data);
    let n = args.images.unwrap_or(count).min(count);
    let bar = indicatif::ProgressBar::new(n as u64).with_message("proposing");
    let on_image = || bar.inc(1);
    let choice = match args.proposals {
        ProposalsArg::FirstStage => None,
        ProposalsArg::Learned => Some(ProposalsChoice::Learned),
        ProposalsArg::Depth => Some(ProposalsChoice::Depth),
        ProposalsArg::Truth => Some(ProposalsChoice::Truth),
    };
    let mut stage = match choice {
        Some(choice) => build_proposals(choice, &args.model, &args.head)?,
        // The network's own proposals, without the head: only eval-proposals asks for them.
        None => ProposalStage::Perceives(Box::new(LearnedProposals::load(&args.model)?)),
    };
    let evaluation: ProposalEvaluation = evaluate_proposals(
        &mut stage,
        &args.data,
        &args.objects,
        args.images,
        args.overlays.as_deref(),
        &on_image,
    )?;
    bar.finish_and_clear();
    print!(
        "{}",
        langgrasp::dataset::eval_proposals::table(&evaluation.report)
    );
    let ms: Vec<f64> = evaluation.frame_s.iter().map(|s| s * 1e3).collect();
    let t = langgrasp::timing::Spread::of(&ms);
    eprintln!(
        "{} proposals, one thread: mean {:.1} ms, p90 {:.1} ms, max {:.1} ms per frame",
        args.proposals
            .to_possible_value()
            .map_or_else(String::new, |v| v.get_name().to_string()),
        t.mean,
        t.p90,
        t.max
    );
    if args.profile {
        let table_ms = evaluation.table_s.iter().sum::<f64>() * 1e3 / ms.len().max(1) as f64;
        eprintln!("of which the table measured in the depth: {table_ms:.2} ms per frame");
        if let ProposalStage::Perceives(source) = &stage {
            eprint!("{}", step_table(&source.step_times(), ms.len()));
        }
    }
    write_report(
        &evaluation.report,
        &evaluation.results,
        args.out.as_deref(),
        args.dump.as_deref(),
    )
}

/// A stage's step times as a table: ms per frame and runs per frame over `frames` frames, and
/// the share of the steps' sum.
fn step_table(times: &langgrasp::timing::StepTimes, frames: usize) -> String {
    let frames = frames.max(1) as f64;
    let total: f64 = times.steps().iter().map(|s| s.total.as_secs_f64()).sum();
    let width = times
        .steps()
        .iter()
        .map(|s| s.name.len())
        .fold(34, usize::max);
    let mut out = format!(
        "{:<width$} {:>12} {:>14} {:>7}\n",
        "step", "ms / frame", "runs / frame", "share"
    );
    for s in times.steps() {
        let secs = s.total.as_secs_f64();
        out += &format!(
            "{:<width$} {:>12.2} {:>14.1} {:>6.1}%\n",
            s.name,
            secs * 1e3 / frames,
            s.calls as f64 / frames,
            100.0 * secs / total.max(1e-12)
        );
    }
    out += &format!("{:<width$} {:>12.2}\n", "all steps", total * 1e3 / frames);
    out
}

/// Stage 1 of a grounder and a proposal source from the command line.
fn stage_one(
    grounder: GrounderArg,
    proposals: GroundingProposalsArg,
) -> langgrasp::method::Composition {
    use langgrasp::method::{Composition, GroundingChoice, ProposalsChoice};
    let grounding = match grounder {
        GrounderArg::Learned => GroundingChoice::Learned,
        GrounderArg::Ingress => GroundingChoice::Ingress,
        GrounderArg::Truth => GroundingChoice::Oracle,
    };
    let proposals = match proposals {
        GroundingProposalsArg::Learned => ProposalsChoice::Learned,
        GroundingProposalsArg::Truth => ProposalsChoice::Truth,
        GroundingProposalsArg::Depth => ProposalsChoice::Depth,
    };
    Composition::stage_one(proposals, grounding)
}

fn ground(args: GroundArgs) -> Result<()> {
    use langgrasp::perception::stages::GroundingFailure;
    if matches!(args.grounder, GrounderArg::Truth) {
        anyhow::bail!(
            "--grounder truth needs a known target: use `eval-grounding --grounder truth` on the scene's own instructions"
        );
    }
    let composition = stage_one(args.grounder, args.proposals);
    let asked = langgrasp::bench::grounding::ground_texts(
        &composition,
        &args.scene,
        &args.objects,
        &args.models,
        &args.texts,
    )?;
    for a in asked {
        let shown = langgrasp::perception::grounding::sentences::quoted(&a.text);
        match a.outcome {
            Ok((g, object)) => {
                println!(
                    "\"{shown}\" → {} ({}, score {:.3}, box {}–{} × {}–{})",
                    object.as_deref().unwrap_or("no scene object"),
                    g.category.name(),
                    g.score,
                    g.bbox.x0,
                    g.bbox.x1,
                    g.bbox.y0,
                    g.bbox.y1
                );
                if let Some(note) = g.note {
                    println!("  note: {note}");
                }
            }
            Err(GroundingFailure::NoMatch(why)) => println!("\"{shown}\" → no_match: {why}"),
            Err(GroundingFailure::Stage(e)) => println!("\"{shown}\" → no_output: {e}"),
        }
    }
    Ok(())
}

fn eval_grounding(args: EvalGroundingArgs) -> Result<()> {
    use langgrasp::bench::grounding::{default_paraphrases, evaluate_grounding, table};
    let composition = stage_one(args.grounder, args.proposals);
    let paraphrases = args
        .paraphrases
        .clone()
        .or_else(|| Some(default_paraphrases(&args.scenes)).filter(|p| p.is_file()));
    let scenes = langgrasp::scene::scene_files(&args.scenes)?.len();
    let bar = indicatif::ProgressBar::new(scenes as u64).with_message("grounding");
    let (evaluation, grounded) = evaluate_grounding(
        &composition,
        &args.scenes,
        &args.objects,
        &args.models,
        paraphrases.as_deref(),
        &|| bar.inc(1),
    )?;
    bar.finish_and_clear();
    print!("{}", table(&evaluation));
    write_report(
        &evaluation,
        &grounded,
        args.out.as_deref(),
        args.dump.as_deref(),
    )
}

/// Writes an evaluation's report as JSON to `out` (else prints it) and one JSON line per result
/// to `dump`.
fn write_report<R: serde::Serialize, L: serde::Serialize>(
    report: &R,
    results: &[L],
    out: Option<&std::path::Path>,
    dump: Option<&std::path::Path>,
) -> Result<()> {
    let json = serde_json::to_string_pretty(report)? + "\n";
    match out {
        Some(path) => langgrasp::files::write_atomically(path, json.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?,
        None => print!("{json}"),
    }
    if let Some(path) = dump {
        let lines: String = results
            .iter()
            .map(|r| serde_json::to_string(r).map(|l| l + "\n"))
            .collect::<Result<_, _>>()?;
        langgrasp::files::write_atomically(path, lines.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

fn eval_pose(args: EvalPoseArgs) -> Result<()> {
    use langgrasp::dataset::evaluate::{CropSource, ablation, ablation_row, ablation_table};
    use langgrasp::perception::pose::crops::CropKind;
    use langgrasp::perception::pose::net::PoseModelFiles;
    use langgrasp::perception::proposals::head::TwoStageProposals;
    let mut learned;
    let mut source = match args.proposals {
        CropFrom::Truth => CropSource::Truth,
        CropFrom::Learned => {
            learned = TwoStageProposals::in_dir(&args.models)?;
            CropSource::Proposals(&mut learned)
        }
    };
    let rows = ablation(
        &PoseModelFiles::in_dir(&args.models),
        &args.data,
        args.images,
        &mut source,
        args.glass == GlassArg::Silhouette,
    )?;
    print!("{}", ablation_table(&rows));
    let crop = match args.crop {
        CropArg::Mask => CropKind::Mask,
        CropArg::Bbox => CropKind::Bbox,
    };
    let segment = args.seg == OnOff::On;
    let evaluation = ablation_row(rows, crop, segment);
    let ms: Vec<f64> = evaluation.inference_s.iter().map(|s| s * 1e3).collect();
    let t = langgrasp::timing::Spread::of(&ms);
    eprintln!(
        "inference ({} crop, segmentation {:?}, one thread): mean {:.2} ms, p90 {:.2} ms, max {:.2} ms per object",
        crop.name(),
        args.seg,
        t.mean,
        t.p90,
        t.max
    );
    write_report(
        &evaluation.report,
        &evaluation.results,
        args.out.as_deref(),
        args.dump.as_deref(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;
    use proptest::prelude::*;

    /// Every `langgrasp …` line inside the code blocks of README.md and docs/*.md (with the
    /// file and line it is on): lines ending in `\` joined with the next, a `# comment` cut.
    fn documented_command_lines() -> Vec<(String, String)> {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut files = vec![root.join("README.md")];
        let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
            .expect("docs/ exists")
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|e| e == "md"))
            .collect();
        docs.sort();
        files.extend(docs);
        let mut out = Vec::new();
        for file in files {
            let text = std::fs::read_to_string(&file).unwrap();
            let mut in_block = false;
            let mut pending = String::new();
            for (n, line) in text.lines().enumerate() {
                if line.trim_start().starts_with("```") {
                    in_block = !in_block;
                    continue;
                }
                if !in_block {
                    continue;
                }
                pending.push_str(line.trim().trim_start_matches("$ "));
                if let Some(open) = pending.strip_suffix('\\') {
                    pending = open.to_string() + " ";
                    continue;
                }
                let whole = std::mem::take(&mut pending);
                let whole = whole.split(" # ").next().unwrap().trim().to_string();
                let command = whole
                    .strip_prefix("./target/release/langgrasp ")
                    .or_else(|| whole.strip_prefix("langgrasp "));
                if let Some(command) = command {
                    let place = format!("{}:{}", file.display(), n + 1);
                    out.push((place, command.to_string()));
                }
            }
        }
        out
    }

    /// Words as a shell splits them: on spaces, with '…' and "…" kept whole.
    fn shell_words(line: &str) -> Vec<String> {
        let (mut words, mut word, mut quote) = (Vec::new(), String::new(), None);
        let mut started = false;
        for c in line.chars() {
            match (quote, c) {
                (Some(q), c) if c == q => quote = None,
                (Some(_), c) => word.push(c),
                (None, '"' | '\'') => {
                    quote = Some(c);
                    started = true;
                }
                (None, ' ') => {
                    if started || !word.is_empty() {
                        words.push(std::mem::take(&mut word));
                    }
                    started = false;
                }
                (None, c) => word.push(c),
            }
        }
        if started || !word.is_empty() {
            words.push(word);
        }
        words
    }

    /// A synopsis line (`[--seed S]`, `A|B`, `...`): its subcommands exist and every `--flag`
    /// it names is one of the last subcommand's options.
    fn check_synopsis(place: &str, line: &str) {
        let mut command = Cli::command();
        let words = shell_words(line);
        let mut at = 0;
        while let Some(sub) = words
            .get(at)
            .and_then(|w| command.find_subcommand(w).cloned())
        {
            command = sub;
            at += 1;
        }
        assert!(at > 0, "{place}: `langgrasp {line}`: no such subcommand");
        for word in &words[at..] {
            let flag = word.trim_start_matches(['[', '(']);
            let Some(flag) = flag.strip_prefix("--") else {
                continue;
            };
            let flag: String = flag
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '-')
                .collect();
            let known = flag == "help"
                || command
                    .get_arguments()
                    .any(|a| a.get_long() == Some(flag.as_str()));
            assert!(
                known,
                "{place}: `langgrasp {line}`: `{}` has no --{flag}",
                command.get_name()
            );
        }
    }

    #[test]
    fn every_command_line_in_the_readme_and_docs_parses() {
        let lines = documented_command_lines();
        assert!(
            lines.len() >= 20,
            "only {} command lines found",
            lines.len()
        );
        for (place, line) in &lines {
            check_synopsis(place, line);
            let synopsis = line.contains(['[', '|', '…']) || line.contains("...");
            if synopsis {
                continue;
            }
            let words = shell_words(line);
            match Cli::try_parse_from(std::iter::once("langgrasp".to_string()).chain(words)) {
                Ok(_) => {}
                Err(e) if e.kind() == clap::error::ErrorKind::DisplayHelp => {}
                Err(e) => panic!("{place}: `langgrasp {line}` does not parse:\n{e}"),
            }
        }
    }

    proptest! {
        /// The robot commands' numbers: any text gives the numbers or one message naming the
        /// option, never a panic; what is accepted is finite and prints back to itself.
        #[test]
        fn fuzz_number_lists_parse_or_name_the_option(text in prop_oneof![
            ".{0,40}",
            "[-+0-9.,eEnaNIif ]{0,60}",
            proptest::collection::vec(any::<f64>(), 0..9).prop_map(|v| {
                v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(",")
            }),
        ]) {
            match parse_numbers::<7>("joints", &text) {
                Ok(values) => {
                    prop_assert!(values.iter().all(|v| v.is_finite()));
                    let again = values.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(",");
                    prop_assert_eq!(parse_numbers::<7>("joints", &again).unwrap(), values);
                }
                Err(e) => prop_assert!(e.to_string().starts_with("--joints"), "{}", e),
            }
            let chain = ArmChain::baxter(Arm::Left);
            if let Err(e) = parse_joints(&chain, "joints", &text) {
                prop_assert!(e.to_string().starts_with("--joints"), "{}", e);
            }
        }
    }
}
