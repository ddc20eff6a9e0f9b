//! The learned stage 2 through ort: crop the depth by the grounded box or mask, back-project,
//! keep the object's points with the point segmenter (or keep them all), and estimate the
//! category-level pose and size with the estimator. Both networks are trained by `make train`
//! (train/) and committed under models/.

use crate::geometry::{Point3, Pose};
use crate::objects::Category;
use crate::perception::onnx::{
    Contract, Dtype, ModelError, TensorSpec, check_finite, load_session,
};
use crate::perception::pose::crops::{
    CropKind, POSE_POINTS, SEG_POINTS, centroid, crop_points, mask_crop_points, normalise,
    pose_from_output, spread_indices,
};
use crate::perception::pose::silhouette;
use crate::perception::stages::{Estimate, Grounding, Observation, PoseEstimator, StageError};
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

/// How to get the committed networks back when they are missing or broken.
const TRAIN_FIX: &str = "run `make train`, or pass --models DIR with segmenter.onnx and pose.onnx";

/// The segmenter's ONNX contract: [`SEG_POINTS`] normalised points (camera axes, metres × 10,
/// centred on their centroid) and the category code → one object logit per point.
pub const SEGMENTER_CONTRACT: Contract = Contract {
    network: "the point segmenter",
    inputs: &[
        TensorSpec {
            role: "points",
            dtype: Dtype::F32,
            shape: &[Some(1), Some(SEG_POINTS as i64), Some(3)],
        },
        TensorSpec {
            role: "category",
            dtype: Dtype::F32,
            shape: &[Some(1), Some(1), Some(CATEGORY_CODES as i64)],
        },
    ],
    outputs: &[TensorSpec {
        role: "object logits",
        dtype: Dtype::F32,
        shape: &[Some(1), Some(SEG_POINTS as i64), Some(1)],
    }],
    fix: TRAIN_FIX,
};

/// The estimator's ONNX contract: [`POSE_POINTS`] normalised object points and the category
/// code → y axis, x axis, translation offset and size (see [`pose_from_output`]).
pub const ESTIMATOR_CONTRACT: Contract = Contract {
    network: "the pose/size estimator",
    inputs: &[
        TensorSpec {
            role: "points",
            dtype: Dtype::F32,
            shape: &[Some(1), Some(POSE_POINTS as i64), Some(3)],
        },
        TensorSpec {
            role: "category",
            dtype: Dtype::F32,
            shape: &[Some(1), Some(1), Some(CATEGORY_CODES as i64)],
        },
    ],
    outputs: &[TensorSpec {
        role: "pose",
        dtype: Dtype::F32,
        shape: &[Some(1), Some(1), Some(POSE_OUTPUTS as i64)],
    }],
    fix: TRAIN_FIX,
};

/// An ONNX point network (segmenter or estimator) checked against its contract.
pub struct PointNetwork {
    session: Session,
    inputs: Vec<String>,
    path: PathBuf,
    points: usize,
}

impl PointNetwork {
    /// Loads `path` and checks it against `contract` (whose first input fixes the point count).
    pub fn load(path: &Path, contract: &Contract) -> Result<PointNetwork, ModelError> {
        let session = load_session(path, contract)?;
        let inputs = session
            .inputs()
            .iter()
            .map(|i| i.name().to_string())
            .collect();
        let points = contract.inputs[0].shape[1].expect("point contracts fix the count") as usize;
        Ok(PointNetwork {
            session,
            inputs,
            path: path.to_path_buf(),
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
        check_finite(data).map_err(|why| fail(format!("the output {why}")))?;
        Ok(data.to_vec())
    }
}

/// Where a learned stage 2 finds its two networks.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct PoseModelFiles {
    /// The segmenter's ONNX file.
    pub segmenter: PathBuf,
    /// The estimator's ONNX file.
    pub estimator: PathBuf,
}

impl PoseModelFiles {
    /// The two files of a models folder.
    pub fn in_dir(dir: &Path) -> PoseModelFiles {
        PoseModelFiles {
            segmenter: dir.join(SEGMENTER_FILE),
            estimator: dir.join(ESTIMATOR_FILE),
        }
    }
}

/// The learned pose stage: crop kind, segmentation on or off.
pub struct LearnedPose {
    /// Loaded only when segmentation is on.
    segmenter: Option<PointNetwork>,
    estimator: PointNetwork,
    /// Crop by the grounding's box or its mask.
    pub crop: CropKind,
    /// A see-through target (too few depth returns, [`silhouette::SEE_THROUGH_SHARE`]) is
    /// estimated from its silhouette on the table instead of from its points.
    pub silhouette_for_glass: bool,
}

impl LearnedPose {
    /// Loads the estimator, and the segmenter when `segment` is on (each checked against its
    /// contract).
    pub fn load(
        files: &PoseModelFiles,
        crop: CropKind,
        segment: bool,
    ) -> Result<LearnedPose, ModelError> {
        let segmenter = segment
            .then(|| PointNetwork::load(&files.segmenter, &SEGMENTER_CONTRACT))
            .transpose()?;
        Ok(LearnedPose {
            segmenter,
            estimator: PointNetwork::load(&files.estimator, &ESTIMATOR_CONTRACT)?,
            crop,
            silhouette_for_glass: false,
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
        let object = match &mut self.segmenter {
            Some(segmenter) => object_points(segmenter, points, category)?,
            None => points.to_vec(),
        };
        let chosen: Vec<Point3> = spread_indices(object.len(), POSE_POINTS)
            .into_iter()
            .map(|i| object[i])
            .collect();
        let centre = centroid(&chosen);
        let out = self.estimator.run(&normalise(&chosen, &centre), category)?;
        Ok(pose_from_output(&out, &centre))
    }
}

/// The crop's points the segmenter labels object, of an even draw of `SEG_POINTS` (all the
/// drawn points if it keeps too few).
fn object_points(
    segmenter: &mut PointNetwork,
    points: &[Point3],
    category: Category,
) -> Result<Vec<Point3>, StageError> {
    let sampled: Vec<Point3> = spread_indices(points.len(), SEG_POINTS)
        .into_iter()
        .map(|i| points[i])
        .collect();
    let logits = segmenter.run(&normalise(&sampled, &centroid(&sampled)), category)?;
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

impl PoseEstimator for LearnedPose {
    fn estimate(
        &mut self,
        obs: &Observation,
        grounding: &Grounding,
    ) -> Result<Estimate, StageError> {
        if self.silhouette_for_glass
            && silhouette::depth_share(obs, grounding) < silhouette::SEE_THROUGH_SHARE
        {
            return silhouette::upright_estimate(obs, grounding);
        }
        let points = match (self.crop, grounding.mask.as_deref()) {
            (CropKind::Mask, Some(mask)) => mask_crop_points(obs, grounding.bbox, mask),
            _ => crop_points(&obs.intrinsics, obs.depth_m, grounding.bbox, None),
        };
        let (pose, size) = self.estimate_in_camera(&points, grounding.category)?;
        Ok(Estimate {
            category: grounding.category,
            pose: obs.camera.world_from_camera * pose,
            size,
        })
    }
}
