//! The perception stages of DESIGN.md's data flow, each behind a small trait so that methods are
//! compositions: grounding (image + instruction → the target's box and mask) and pose (the
//! grounded crop → category, R, t, size).
//!
//! A stage that perceives implements [`Grounder`] or [`PoseEstimator`] and is given the
//! [`Observation`] alone. A stage that stands in for perception with the ground truth implements
//! [`OracleGrounder`] or [`OraclePoseEstimator`] and is also given the episode's [`Truth`]. The
//! slots [`GroundingStage`] and [`PoseStage`] hold one of either, so a perceiving stage cannot
//! see the truth by construction.

use crate::geometry::{CameraPose, Intrinsics, PixelRect, Pose, Vector3, backproject};
use crate::objects::Category;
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
}

impl<'a> Observation<'a> {
    /// The observation of `percept` with the instruction `instruction`.
    pub fn new(percept: &'a Percept, instruction: &'a str) -> Observation<'a> {
        Observation {
            rgb: &percept.rgb,
            depth_m: &percept.depth_m,
            intrinsics: percept.intrinsics,
            camera: percept.camera,
            instruction,
        }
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
    /// Confidence, 0–1.
    pub score: f64,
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

/// Stage 1 from what the camera sees: the target's box (and mask) in `obs`.
pub trait Grounder: Send {
    /// The target of `obs.instruction`.
    fn ground(&mut self, obs: &Observation) -> Result<Grounding, StageError>;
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

/// A method's stage 1: a grounder that perceives, or an oracle.
pub enum GroundingStage {
    /// Sees the observation only.
    Perceives(Box<dyn Grounder>),
    /// Also sees the truth.
    Oracle(Box<dyn OracleGrounder>),
}

impl GroundingStage {
    /// Runs the stage; only an oracle reads `truth`.
    pub fn ground(&mut self, obs: &Observation, truth: &Truth) -> Result<Grounding, StageError> {
        match self {
            GroundingStage::Perceives(g) => g.ground(obs),
            GroundingStage::Oracle(g) => g.ground(obs, truth),
        }
    }
}

/// A method's stage 2: none (2D methods), an estimator that perceives, or an oracle.
pub enum PoseStage {
    /// No 3D estimate.
    None,
    /// Sees the observation and the grounding only.
    Perceives(Box<dyn PoseEstimator>),
    /// Also sees the truth.
    Oracle(Box<dyn OraclePoseEstimator>),
}

impl PoseStage {
    /// Runs the stage (`None` for a method without one); only an oracle reads `truth`.
    pub fn estimate(
        &mut self,
        obs: &Observation,
        grounding: &Grounding,
        truth: &Truth,
    ) -> Result<Option<Estimate>, StageError> {
        match self {
            PoseStage::None => Ok(None),
            PoseStage::Perceives(p) => p.estimate(obs, grounding).map(Some),
            PoseStage::Oracle(p) => p.estimate(obs, grounding, truth).map(Some),
        }
    }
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
    depths.sort_by(f64::total_cmp);
    let z = depths[depths.len() / 2];
    let p = k.unproject(cx - 0.5, cy - 0.5, z);
    Some(obs.camera.to_world(&p).coords)
}
