//! The perception stages of DESIGN.md's data flow, each behind a small trait so that methods are
//! compositions: grounding (image + instruction → every object proposed → the target's box and
//! mask) and pose (the grounded crop → category, R, t, size).
//!
//! A stage that perceives implements
//! [`ProposalSource`](super::proposals::ProposalSource), [`Grounder`] or [`PoseEstimator`] and
//! is given the [`Observation`] alone. A stage that stands in for perception with the ground
//! truth implements [`OracleGrounder`] or [`OraclePoseEstimator`] and is also given the
//! episode's [`Truth`]. The slots [`GroundingStage`](super::slots::GroundingStage) and
//! [`PoseStage`](super::slots::PoseStage) hold one of either, so a perceiving stage cannot see
//! the truth by construction.

use crate::geometry::{CameraPose, Intrinsics, PixelRect, Pose, Vector3, backproject};
use crate::objects::{COLOUR_NAMES, Category};
use crate::perception::table::MeasuredTable;
use crate::sim::Percept;

/// What the robot perceives in one episode: the sensor's RGB-D frame, the calibrated camera,
/// and the instruction.
#[derive(Clone, Copy, Debug)]
pub struct Observation<'a> {
    /// Row-major RGB8.
    pub rgb: &'a [u8],
    /// Row-major z-depth from the sensor model, metres (0 = no return).
    pub depth_m: &'a [f32],
    /// Intrinsics.
    pub intrinsics: Intrinsics,
    /// The camera pose the robot's calibration gives.
    pub camera: CameraPose,
    /// What the person said.
    pub instruction: &'a str,
    /// The table as measured in the depth through the calibrated camera (`None` when the depth
    /// shows no table plane: [`Stages::run`](crate::method::Stages::run) then stops the
    /// episode before any stage).
    pub table: Option<MeasuredTable>,
}

impl<'a> Observation<'a> {
    /// The observation of `percept` with the instruction `instruction` (the table measured in
    /// its depth, once per observation).
    pub fn new(percept: &'a Percept, instruction: &'a str) -> Observation<'a> {
        Observation::of_frame(
            &percept.rgb,
            &percept.depth_m,
            percept.intrinsics,
            percept.camera,
            instruction,
        )
    }

    /// The observation of an RGB-D frame from a camera calibrated at `camera`, with the table
    /// measured in its depth.
    pub fn of_frame(
        rgb: &'a [u8],
        depth_m: &'a [f32],
        intrinsics: Intrinsics,
        camera: CameraPose,
        instruction: &'a str,
    ) -> Observation<'a> {
        Observation {
            rgb,
            depth_m,
            intrinsics,
            camera,
            instruction,
            table: MeasuredTable::measure(&intrinsics, depth_m, &camera),
        }
    }

    /// The measured table top's height in the world frame, metres; NaN when the depth shows no
    /// table (no stage runs on such an observation: see [`Observation::table`]).
    pub fn table_z(&self) -> f64 {
        self.table.map_or(f64::NAN, |t| t.top_z)
    }
}

/// The target as stage 1 finds it in the image.
#[derive(Clone, Debug, PartialEq)]
pub struct Grounding {
    /// Bounding box.
    pub bbox: PixelRect,
    /// Per-pixel mask (row-major, whole image), when the grounder gives one.
    pub mask: Option<Vec<bool>>,
    /// Category of the chosen object.
    pub category: Category,
    /// The grounder's score for it (1 for the truth).
    pub score: f64,
    /// What the grounder noted on the way (the instruction cut to the encoder's window…).
    pub note: Option<String>,
}

/// The target's category-level pose and size as stage 2 estimates it, in the world frame
/// (through the calibrated camera).
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// Category.
    pub category: Category,
    /// World from the object's canonical (NOCS) frame.
    pub pose: Pose,
    /// Extents of the canonical box, metres.
    pub size: [f64; 3],
}

impl Estimate {
    /// The centre of the estimated 3D box in the world.
    pub fn centre(&self) -> Vector3 {
        self.pose.translation.vector
    }
}

/// One object found in the frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Proposal {
    /// Tight box of the mask.
    pub bbox: PixelRect,
    /// Row-major mask of the whole frame.
    pub mask: Vec<bool>,
    /// Most likely category.
    pub category: Category,
    /// Probability of each of [`Category::ALL`], in that order.
    pub category_probs: [f32; 4],
    /// Confidence that this is an object, 0–1 (ranks proposals for AP).
    pub score: f32,
    /// Probability of each of [`COLOUR_NAMES`], in that order.
    pub colour_probs: [f32; COLOUR_NAMES.len()],
    /// A visual feature vector for grounding (its length is the source's).
    pub feature: Vec<f32>,
}

impl Proposal {
    /// The most likely colour name.
    pub fn colour(&self) -> &'static str {
        COLOUR_NAMES[argmax(&self.colour_probs)]
    }

    /// The probability that the object is clear glass.
    pub fn transparent(&self) -> f32 {
        self.colour_probs[COLOUR_NAMES.len() - 1]
    }

    /// The probability of the most likely category.
    pub fn category_prob(&self) -> f32 {
        self.category_probs[argmax(&self.category_probs)]
    }

    /// Pixels in the mask.
    pub fn area(&self) -> usize {
        self.mask.iter().filter(|m| **m).count()
    }
}

fn argmax(v: &[f32]) -> usize {
    v.iter()
        .enumerate()
        .fold((0, f32::NEG_INFINITY), |best, (i, &p)| {
            if p > best.1 { (i, p) } else { best }
        })
        .0
}

/// An object as the truth labels it: its value in the instance image, category and colour name.
#[derive(Clone, Debug, PartialEq)]
pub struct LabelledInstance {
    /// Its value in the instance image.
    pub index: u16,
    /// Category.
    pub category: Category,
    /// Colour name (one of [`COLOUR_NAMES`]).
    pub colour: String,
}

/// Why a stage produced nothing.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{stage}: {why}")]
pub struct StageError {
    /// Which stage.
    pub stage: &'static str,
    /// What happened.
    pub why: String,
}

/// The instruction's target as the simulator knows it.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetTruth {
    /// MuJoCo body id of the target (its value in the instance image).
    pub body: usize,
    /// Category.
    pub category: Category,
    /// True pose of its canonical frame in the world.
    pub pose: Pose,
    /// True size.
    pub size: [f64; 3],
}

/// The ground truth of one episode, built by the benchmark from the world and handed to oracle
/// stages (and the metrics) only.
#[derive(Clone, Copy, Debug)]
pub struct Truth<'a> {
    /// The target.
    pub target: &'a TargetTruth,
    /// Row-major MuJoCo body id per pixel of the frame.
    pub instance: &'a [u16],
    /// The pose the camera really rendered from.
    pub camera_actual: CameraPose,
    /// Every object of the scene as the instance image labels it (ground-truth proposals).
    pub labels: &'a [LabelledInstance],
}

impl Truth<'_> {
    /// The target's visible pixels.
    pub fn target_mask(&self) -> Vec<bool> {
        self.instance
            .iter()
            .map(|&b| b as usize == self.target.body)
            .collect()
    }
}

/// What a grounder made of the instruction: a score per proposal (higher is a better match),
/// and the proposal chosen, or why none matches.
#[derive(Clone, Debug, PartialEq)]
pub struct Choice {
    /// One score per proposal, in the proposals' order.
    pub scores: Vec<f32>,
    /// The index of the chosen proposal, or why nothing matches.
    pub chosen: Result<usize, String>,
    /// What the grounder noted on the way (the instruction cut to the encoder's window…).
    pub note: Option<String>,
}

/// Stage 1's second half from what the camera sees: the instruction's target among the
/// proposals of `obs`.
pub trait Grounder: Send {
    /// Scores every proposal against `obs.instruction` and chooses one, or none.
    fn choose(&mut self, obs: &Observation, proposals: &[Proposal]) -> Result<Choice, StageError>;

    /// Called before the first instruction on a new frame's proposals: a grounder that keeps
    /// what it derives from a frame's proposals (for its later instructions) drops it here.
    fn new_frame(&mut self) {}
}

/// Stage 1 from the ground truth.
pub trait OracleGrounder: Send {
    /// The target as the truth has it.
    fn ground(&mut self, obs: &Observation, truth: &Truth) -> Result<Grounding, StageError>;
}

/// Stage 2 from what the camera sees: the grounded object's pose and size.
pub trait PoseEstimator: Send {
    /// The pose and size of the grounded object.
    fn estimate(
        &mut self,
        obs: &Observation,
        grounding: &Grounding,
    ) -> Result<Estimate, StageError>;
}

/// Stage 2 from the ground truth.
pub trait OraclePoseEstimator: Send {
    /// The target's pose and size as the truth has it.
    fn estimate(
        &mut self,
        obs: &Observation,
        grounding: &Grounding,
        truth: &Truth,
    ) -> Result<Estimate, StageError>;
}

/// Why stage 1 gave no target.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GroundingFailure {
    /// The grounder found nothing that the instruction describes.
    #[error("no match: {0}")]
    NoMatch(String),
    /// A stage failed.
    #[error(transparent)]
    Stage(#[from] StageError),
}

/// Where the ray through pixel (u, v) meets the measured table top, in the world (`None` when
/// it does not head down toward it, or no table was measured).
pub fn pixel_on_table(obs: &Observation, u: f64, v: f64) -> Option<Vector3> {
    let eye = obs.camera.position().coords;
    let ray = obs.camera.world_from_camera.rotation * obs.intrinsics.ray(u, v);
    let top_z = obs.table?.top_z;
    (ray.z < -1e-6).then(|| eye + ray * ((top_z - eye.z) / ray.z))
}

/// The 3D point a 2D method takes for its target: the centre pixel of the box back-projected
/// at the median depth of the valid pixels in the box's central fifth (the one definition,
/// shared by the INGRESS-style planner and the localization metric).
pub fn box_centre_point(obs: &Observation, bbox: &PixelRect) -> Option<Vector3> {
    let k = &obs.intrinsics;
    let (cx, cy) = (
        (bbox.x0 + bbox.x1) as f64 / 2.0,
        (bbox.y0 + bbox.y1) as f64 / 2.0,
    );
    let (hw, hh) = (
        ((bbox.x1 - bbox.x0) as f64 / 10.0).max(1.0),
        ((bbox.y1 - bbox.y0) as f64 / 10.0).max(1.0),
    );
    let centre = PixelRect {
        x0: (cx - hw).max(0.0) as u32,
        y0: (cy - hh).max(0.0) as u32,
        x1: (cx + hw) as u32,
        y1: (cy + hh) as u32,
    };
    let mut depths: Vec<f64> = backproject(k, obs.depth_m, centre, |_| true)
        .iter()
        .map(|p| p.z)
        .collect();
    if depths.is_empty() {
        return None;
    }
    let z = crate::stats::median(&mut depths);
    let p = k.unproject(cx - 0.5, cy - 0.5, z);
    Some(obs.camera.to_world(&p).coords)
}
