//! The perception stages of DESIGN.md's data flow, each behind a small trait so that methods are
//! compositions: grounding (image + instruction → the target's box and mask) and pose (the
//! grounded crop → category, R, t, size). Oracle implementations take the ground truth they
//! stand in for when they are built; the others see only the [`Observation`].

use crate::geometry::{CameraPose, Intrinsics, PixelRect, Pose, Vector3};
use crate::objects::Category;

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

/// Stage 1: find the instruction's target in the image.
pub trait Grounder {
    /// The target's box (and mask) in `obs`.
    fn ground(&mut self, obs: &Observation) -> Result<Grounding, StageError>;
}

/// Stage 2: the target's pose and size from its grounded crop.
pub trait PoseEstimator {
    /// The pose and size of the grounded object.
    fn estimate(
        &mut self,
        obs: &Observation,
        grounding: &Grounding,
    ) -> Result<Estimate, StageError>;
}

/// What an oracle stage knows about the target (given only to stages named oracle).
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

/// Ground-truth grounding: the target's visible mask in the rendered instance image.
#[derive(Clone, Debug)]
pub struct OracleGrounder<'a> {
    truth: &'a TargetTruth,
    instance: &'a [u16],
}

impl<'a> OracleGrounder<'a> {
    /// An oracle for `truth` over the frame's instance image.
    pub fn new(truth: &'a TargetTruth, instance: &'a [u16]) -> OracleGrounder<'a> {
        OracleGrounder { truth, instance }
    }
}

impl Grounder for OracleGrounder<'_> {
    fn ground(&mut self, obs: &Observation) -> Result<Grounding, StageError> {
        let mask: Vec<bool> = self
            .instance
            .iter()
            .map(|&b| b as usize == self.truth.body)
            .collect();
        let bbox = mask_box(&mask, &obs.intrinsics).ok_or_else(|| StageError {
            stage: "oracle grounding",
            why: "the target is not visible".into(),
        })?;
        Ok(Grounding {
            bbox,
            mask: Some(mask),
            category: self.truth.category,
            score: 1.0,
        })
    }
}

/// Ground-truth pose: what a perfect estimator would see in the camera frame (from the true
/// camera), placed in the world through the calibrated camera — so the calibration error
/// remains, as it would for any estimator.
#[derive(Clone, Debug)]
pub struct OraclePose<'a> {
    truth: &'a TargetTruth,
    camera_actual: CameraPose,
}

impl<'a> OraclePose<'a> {
    /// An oracle for `truth` as seen by the camera at `camera_actual`.
    pub fn new(truth: &'a TargetTruth, camera_actual: CameraPose) -> OraclePose<'a> {
        OraclePose {
            truth,
            camera_actual,
        }
    }
}

impl PoseEstimator for OraclePose<'_> {
    fn estimate(
        &mut self,
        obs: &Observation,
        _grounding: &Grounding,
    ) -> Result<Estimate, StageError> {
        let in_camera = self.camera_actual.world_from_camera.inverse() * self.truth.pose;
        Ok(Estimate {
            category: self.truth.category,
            pose: obs.camera.world_from_camera * in_camera,
            size: self.truth.size,
        })
    }
}

/// The tight box of a mask; `None` if it is empty.
pub fn mask_box(mask: &[bool], k: &Intrinsics) -> Option<PixelRect> {
    let w = k.width as usize;
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for (i, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
        let (x, y) = (i % w, i / w);
        x0 = x0.min(x);
        y0 = y0.min(y);
        x1 = x1.max(x + 1);
        y1 = y1.max(y + 1);
    }
    (x0 != usize::MAX).then_some(PixelRect {
        x0: x0 as u32,
        y0: y0 as u32,
        x1: x1 as u32,
        y1: y1 as u32,
    })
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
    let mut depths: Vec<f32> = Vec::new();
    for v in (cy - hh).max(0.0) as u32..((cy + hh) as u32).min(k.height) {
        for u in (cx - hw).max(0.0) as u32..((cx + hw) as u32).min(k.width) {
            let z = obs.depth_m[v as usize * k.width as usize + u as usize];
            if z > 0.0 && z.is_finite() {
                depths.push(z);
            }
        }
    }
    if depths.is_empty() {
        return None;
    }
    depths.sort_by(f32::total_cmp);
    let z = depths[depths.len() / 2] as f64;
    let p = k.unproject(cx - 0.5, cy - 0.5, z);
    Some(obs.camera.to_world(&p).coords)
}
