//! NOCS-style evaluation of the learned stage 2 on rendered images of unseen (benchmark)
//! instances: crops from the ground-truth masks or boxes, with or without segmentation.

use super::pose_net::LearnedPose;
use crate::dataset::crops::{CropKind, cut};
use crate::dataset::render::{DatasetError, image_count, load_image};
use crate::geometry::{Pose, PoseRecord};
use crate::metrics::pose::{Box3, PoseScore, PoseSummary, score, summarise};
use crate::objects::{Category, Symmetry};
use std::collections::BTreeMap;
use std::path::Path;

/// One evaluated instance (a line of `--dump`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct InstanceResult {
    /// Image index.
    pub image: usize,
    /// Library id.
    pub object: String,
    /// Category.
    pub category: Category,
    /// Whether the mug's handle shows (it decides the mug's symmetry).
    pub handle_visible: bool,
    /// True pose, camera frame.
    pub truth_pose: PoseRecord,
    /// True size.
    pub truth_size: [f64; 3],
    /// Estimated pose, camera frame (null when the method gave none).
    pub estimate_pose: Option<PoseRecord>,
    /// Estimated size (null when the method gave none).
    pub estimate_size: Option<[f64; 3]>,
    /// The scores (null when the method gave no estimate: a miss).
    pub score: Option<PoseScore>,
    /// Why there is no estimate.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub missed_why: Option<String>,
}

/// Summaries keyed `all`, `bottle`, `bowl`, `can`, `mug`.
pub type Report = BTreeMap<String, PoseSummary>;

/// What an evaluation gives.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// The summaries.
    pub report: Report,
    /// One line per instance.
    pub results: Vec<InstanceResult>,
    /// Wall time of each instance's inference (segmenter + estimator, from the crop's points),
    /// seconds; kept out of `results` so that those stay the same from run to run.
    pub inference_s: Vec<f64>,
}

/// Evaluates `pose` over the first `images` images (all when `None`) of `dir`.
pub fn evaluate(
    pose: &mut LearnedPose,
    dir: &Path,
    images: Option<usize>,
) -> Result<Evaluation, DatasetError> {
    let n = images.unwrap_or(usize::MAX).min(image_count(dir));
    let mut results = Vec::new();
    let mut inference_s = Vec::new();
    for index in 0..n {
        let image = load_image(dir, index)?;
        let k = image.meta.intrinsics;
        for (inst, mask, rect) in image.croppable() {
            let crop = match pose.crop {
                CropKind::Mask => cut(&k, &image.depth_m, rect, Some(&mask), None),
                CropKind::Bbox => cut(&k, &image.depth_m, rect, None, None),
            };
            let started = std::time::Instant::now();
            let estimate = pose.estimate_in_camera(&crop.points, inst.category);
            inference_s.push(started.elapsed().as_secs_f64());
            let truth = Box3 {
                pose: Pose::from(&inst.pose_in_camera),
                size: inst.size,
            };
            let symmetric = inst.category.symmetry() == Symmetry::AboutY
                || (inst.category == Category::Mug && !inst.handle_visible);
            let (estimate_pose, estimate_size, score, missed_why) = match estimate {
                Ok((pose, size)) => (
                    Some(PoseRecord::from(&pose)),
                    Some(size),
                    Some(score(&Box3 { pose, size }, &truth, symmetric)),
                    None,
                ),
                Err(e) => (None, None, None, Some(e.to_string())),
            };
            results.push(InstanceResult {
                image: index,
                object: inst.object.clone(),
                category: inst.category,
                handle_visible: inst.handle_visible,
                truth_pose: inst.pose_in_camera,
                truth_size: inst.size,
                estimate_pose,
                estimate_size,
                score,
                missed_why,
            });
        }
    }
    Ok(Evaluation {
        report: report(&results),
        results,
        inference_s,
    })
}

/// The per-category and overall summaries of `results`.
pub fn report(results: &[InstanceResult]) -> Report {
    let mut out = Report::new();
    out.insert(
        "all".into(),
        summarise(&results.iter().map(|r| r.score).collect::<Vec<_>>()),
    );
    for c in Category::ALL {
        let scores: Vec<Option<PoseScore>> = results
            .iter()
            .filter(|r| r.category == c)
            .map(|r| r.score)
            .collect();
        if !scores.is_empty() {
            out.insert(c.name().into(), summarise(&scores));
        }
    }
    out
}
