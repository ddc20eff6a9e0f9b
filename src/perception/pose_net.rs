//! The learned stage 2 through ort: crop the depth by the grounded box or mask, back-project,
//! keep the object's points with the point segmenter (or keep them all), and estimate the
//! category-level pose and size with the estimator. Both networks are trained by `make train`
//! (train/) and committed under models/.

use super::stages::{Estimate, Grounding, Observation, PoseEstimator, StageError};
use crate::dataset::crops::{
    CropKind, POSE_POINTS, SEG_POINTS, centroid, cut, normalise, pose_from_output, spread_indices,
};
use crate::geometry::{Point3, Pose};
use crate::native;
use crate::objects::Category;
use ort::session::Session;
use ort::value::Tensor;
use std::path::{Path, PathBuf};

/// Length of the category code the networks take.
pub const CATEGORY_CODES: usize = 4;
/// Outputs of the estimator: y axis, x axis, translation offset, size (all scaled).
pub const POSE_OUTPUTS: usize = 12;
/// File names under models/.
pub const SEGMENTER_FILE: &str = "segmenter.onnx";
/// File names under models/.
pub const ESTIMATOR_FILE: &str = "pose.onnx";
/// Fewer object points than this after segmentation: keep the whole crop instead.
pub const MIN_OBJECT_POINTS: usize = 16;

/// The one-hot code of a category, in [`Category::ALL`] order.
pub fn category_code(c: Category) -> [f32; CATEGORY_CODES] {
    let mut code = [0.0; CATEGORY_CODES];
    let i = Category::ALL
        .iter()
        .position(|&x| x == c)
        .expect("known category");
    code[i] = 1.0;
    code
}

/// The committed models folder of this checkout.
pub fn default_models_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models")
}

/// An ONNX network with a fixed input layout: points [1, N, 3] and a category [1, 1, 4].
pub struct PointNetwork {
    session: Session,
    inputs: Vec<String>,
    path: PathBuf,
    points: usize,
}

impl PointNetwork {
    /// Loads `path`, which takes `points` points.
    pub fn load(path: &Path, points: usize) -> Result<PointNetwork, StageError> {
        let fail = |why: String| StageError {
            stage: "pose network",
            why: format!("{}: {why}", path.display()),
        };
        let path = native::require_file("a stage-2 network (run `make train`)", path.to_path_buf())
            .map_err(|e| fail(e.to_string()))?;
        let environment = native::onnx_environment().map_err(|e| fail(e.to_string()))?;
        let session = Session::builder(environment)
            .map_err(|e| fail(e.to_string()))?
            .with_intra_threads(1)
            .map_err(|e| fail(e.to_string()))?
            .commit_from_file(&path)
            .map_err(|e| fail(e.to_string()))?;
        let inputs: Vec<String> = session
            .inputs()
            .iter()
            .map(|i| i.name().to_string())
            .collect();
        if inputs.len() != 2 {
            return Err(fail(format!(
                "has {} inputs, expected points and category",
                inputs.len()
            )));
        }
        Ok(PointNetwork {
            session,
            inputs,
            path,
            points,
        })
    }

    /// Runs the network on normalised points (exactly `points` × 3 values) of a category.
    pub fn run(&mut self, points: &[f32], category: Category) -> Result<Vec<f32>, StageError> {
        let path = self.path.clone();
        let fail = |why: String| StageError {
            stage: "pose network",
            why: format!("{}: {why}", path.display()),
        };
        if points.len() != self.points * 3 {
            return Err(fail(format!(
                "given {} values, expected {}",
                points.len(),
                self.points * 3
            )));
        }
        let p = Tensor::from_array(([1usize, self.points, 3], points.to_vec()))
            .map_err(|e| fail(e.to_string()))?;
        let c = Tensor::from_array((
            [1usize, 1, CATEGORY_CODES],
            category_code(category).to_vec(),
        ))
        .map_err(|e| fail(e.to_string()))?;
        let inputs: Vec<(String, ort::session::SessionInputValue)> = vec![
            (self.inputs[0].clone(), p.into()),
            (self.inputs[1].clone(), c.into()),
        ];
        let outputs = self.session.run(inputs).map_err(|e| fail(e.to_string()))?;
        let (_, data) = outputs[0]
            .try_extract_tensor::<f32>()
            .map_err(|e| fail(e.to_string()))?;
        Ok(data.to_vec())
    }
}

/// The learned pose stage: crop kind, segmentation on or off.
pub struct LearnedPose {
    segmenter: PointNetwork,
    estimator: PointNetwork,
    /// Crop by the grounding's box or its mask.
    pub crop: CropKind,
    /// Remove background points with the segmenter first.
    pub segment: bool,
}

impl LearnedPose {
    /// Loads both networks from `dir`.
    pub fn load(dir: &Path, crop: CropKind, segment: bool) -> Result<LearnedPose, StageError> {
        Ok(LearnedPose {
            segmenter: PointNetwork::load(&dir.join(SEGMENTER_FILE), SEG_POINTS)?,
            estimator: PointNetwork::load(&dir.join(ESTIMATOR_FILE), POSE_POINTS)?,
            crop,
            segment,
        })
    }

    /// Pose (camera from canonical) and size from a crop's points in the camera frame.
    pub fn estimate_in_camera(
        &mut self,
        points: &[Point3],
        category: Category,
    ) -> Result<(Pose, [f64; 3]), StageError> {
        if points.is_empty() {
            return Err(StageError {
                stage: "learned pose",
                why: "the crop has no depth".into(),
            });
        }
        let object = if self.segment {
            self.object_points(points, category)?
        } else {
            points.to_vec()
        };
        let chosen: Vec<Point3> = spread_indices(object.len(), POSE_POINTS)
            .into_iter()
            .map(|i| object[i])
            .collect();
        let centre = centroid(&chosen);
        let out = self.estimator.run(&normalise(&chosen, &centre), category)?;
        Ok(pose_from_output(&out, &centre))
    }

    /// The crop's points the segmenter labels object, of an even draw of `SEG_POINTS` (all the
    /// drawn points if it keeps too few).
    fn object_points(
        &mut self,
        points: &[Point3],
        category: Category,
    ) -> Result<Vec<Point3>, StageError> {
        let sampled: Vec<Point3> = spread_indices(points.len(), SEG_POINTS)
            .into_iter()
            .map(|i| points[i])
            .collect();
        let logits = self
            .segmenter
            .run(&normalise(&sampled, &centroid(&sampled)), category)?;
        let kept: Vec<Point3> = sampled
            .iter()
            .zip(&logits)
            .filter(|(_, l)| **l > 0.0)
            .map(|(p, _)| *p)
            .collect();
        Ok(if kept.len() >= MIN_OBJECT_POINTS {
            kept
        } else {
            sampled
        })
    }
}

impl PoseEstimator for LearnedPose {
    fn estimate(
        &mut self,
        obs: &Observation,
        grounding: &Grounding,
    ) -> Result<Estimate, StageError> {
        let mask = match self.crop {
            CropKind::Mask => grounding.mask.as_deref(),
            CropKind::Bbox => None,
        };
        let crop = cut(&obs.intrinsics, obs.depth_m, grounding.bbox, mask, None);
        let (pose, size) = self.estimate_in_camera(&crop.points, grounding.category)?;
        Ok(Estimate {
            category: grounding.category,
            pose: obs.camera.world_from_camera * pose,
            size,
        })
    }
}
