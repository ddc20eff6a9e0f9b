//! Oracle stages: what a perfect stage 1 or stage 2 would give, from the episode's [`Truth`]
//! (used by the methods named oracle, and to isolate one stage's error from another's).

use super::stages::{
    Estimate, Grounding, Observation, OracleGrounder, OraclePoseEstimator, StageError, Truth,
};
use crate::geometry::PixelRect;

/// Ground-truth grounding: the target's visible mask in the rendered instance image.
#[derive(Clone, Copy, Debug, Default)]
pub struct TruthGrounder;

impl OracleGrounder for TruthGrounder {
    fn ground(&mut self, obs: &Observation, truth: &Truth) -> Result<Grounding, StageError> {
        let mask = truth.target_mask();
        let bbox = PixelRect::of_mask(&mask, &obs.intrinsics).ok_or_else(|| StageError {
            stage: "oracle grounding",
            why: "the target is not visible".into(),
        })?;
        Ok(Grounding {
            bbox,
            mask: Some(mask),
            category: truth.target.category,
            score: 1.0,
            note: None,
        })
    }
}

/// Ground-truth pose: what a perfect estimator would see in the camera frame (from the true
/// camera), placed in the world through the calibrated camera — so the calibration error
/// remains, as it would for any estimator.
#[derive(Clone, Copy, Debug, Default)]
pub struct TruthPose;

impl OraclePoseEstimator for TruthPose {
    fn estimate(
        &mut self,
        obs: &Observation,
        _grounding: &Grounding,
        truth: &Truth,
    ) -> Result<Estimate, StageError> {
        let in_camera = truth.camera_actual.world_from_camera.inverse() * truth.target.pose;
        Ok(Estimate {
            category: truth.target.category,
            pose: obs.camera.world_from_camera * in_camera,
            size: truth.target.size,
        })
    }
}
