//! NOCS-style evaluation of the learned stage 2 on rendered images of unseen (benchmark)
//! instances: crops from the ground-truth masks or boxes, with or without segmentation, and
//! the paper's Table II ablation over both.

use super::render::{DatasetError, image_count, load_image, load_rgb, observation};
use crate::geometry::{Pose, PoseRecord};
use crate::metrics::detection::MATCH_IOU;
use crate::metrics::mask_iou;
use crate::metrics::pose::{Box3, PoseScore, PoseSummary, score, summarise};
use crate::metrics::symmetry_of;
use crate::objects::Category;
use crate::perception::onnx::ModelError;
use crate::perception::pose::crops::CropKind;
use crate::perception::pose::net::{LearnedPose, PoseModelFiles};
use crate::perception::proposals::ProposalSource;
use crate::perception::stages::Proposal;
use crate::perception::stages::{Grounding, PoseEstimator, StageError};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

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

/// Why an evaluation could not run.
#[derive(Debug, thiserror::Error)]
pub enum EvaluateError {
    /// The folder holds no dataset images.
    #[error(
        "{0} holds no dataset images (000000/meta.json): render some with `langgrasp dataset --split benchmark --images 60 --out {0}`"
    )]
    NoImages(PathBuf),
    /// An image could not be read.
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    /// A model could not be loaded.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The object library could not be read, or lacks an image's object.
    #[error("{0}")]
    Library(String),
    /// An output file could not be written.
    #[error("writing {path}: {why} (check that the folder is writable)")]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        why: String,
    },
}

/// Where the 2D input of stage 2 comes from.
pub enum CropSource<'a> {
    /// The ground-truth mask and box of each instance.
    Truth,
    /// The proposal that matches the instance best (mask IoU ≥ [`MATCH_IOU`]), with its
    /// predicted category; an instance no proposal matches is a miss.
    Proposals(&'a mut dyn ProposalSource),
}

/// Evaluates `pose` over the first `images` images (all when `None`) of `dir`, cutting crops
/// from `source`.
pub fn evaluate(
    pose: &mut LearnedPose,
    dir: &Path,
    images: Option<usize>,
    source: &mut CropSource,
) -> Result<Evaluation, EvaluateError> {
    let available = image_count(dir);
    if available == 0 {
        return Err(EvaluateError::NoImages(dir.to_path_buf()));
    }
    let n = images.unwrap_or(usize::MAX).min(available);
    let mut results = Vec::new();
    let mut inference_s = Vec::new();
    for index in 0..n {
        let image = load_image(dir, index)?;
        let rgb = load_rgb(dir, index)?;
        let obs = observation(&image.meta, &image, &rgb);
        let proposals = match source {
            CropSource::Truth => None,
            CropSource::Proposals(p) => Some(p.propose(&obs).unwrap_or_default()),
        };
        for (inst, mask, rect) in image.evaluable() {
            let (mask, rect, category) = match &proposals {
                None => (mask, rect, Some(inst.category)),
                Some(found) => match best_match(found, &mask) {
                    Some(p) => (p.mask.clone(), p.bbox, Some(p.category)),
                    None => (mask, rect, None),
                },
            };
            let started = std::time::Instant::now();
            let estimate = match category {
                // Stage 2 as the benchmark runs it (the crop, and glass from its silhouette when
                // asked), its world estimate put back in the camera frame.
                Some(category) => pose
                    .estimate(
                        &obs,
                        &Grounding {
                            bbox: rect,
                            mask: Some(mask),
                            category,
                            score: 1.0,
                            note: None,
                        },
                    )
                    .map(|e| (obs.camera.world_from_camera.inverse() * e.pose, e.size)),
                None => Err(StageError {
                    stage: "proposals",
                    why: format!("no proposal matches at mask IoU {MATCH_IOU}"),
                }),
            };
            inference_s.push(started.elapsed().as_secs_f64());
            let truth = Box3 {
                pose: Pose::from(&inst.pose_in_camera),
                size: inst.size,
            };
            let symmetry = symmetry_of(inst.category, inst.handle_visible);
            let (estimate_pose, estimate_size, score, missed_why) = match estimate {
                Ok((pose, size)) => (
                    Some(PoseRecord::from(&pose)),
                    Some(size),
                    Some(score(&Box3 { pose, size }, &truth, symmetry)),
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

/// The proposal overlapping `truth` most, if by at least [`MATCH_IOU`].
fn best_match<'p>(proposals: &'p [Proposal], truth: &[bool]) -> Option<&'p Proposal> {
    proposals
        .iter()
        .map(|p| (p, mask_iou(&p.mask, truth)))
        .filter(|(_, iou)| *iou >= MATCH_IOU)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(p, _)| p)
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

/// One row of the ablation: a crop and segmentation setting and its overall scores.
#[derive(Clone, Debug)]
pub struct AblationRow {
    /// Box or mask crop.
    pub crop: CropKind,
    /// Segmentation on or off.
    pub segment: bool,
    /// The evaluation.
    pub evaluation: Evaluation,
}

/// The paper's Table II ablation: box and mask crops, each without and with segmentation, on
/// the first `images` images of `dir`, the crops cut from `source`; glass from its silhouette
/// when `silhouette_for_glass`.
pub fn ablation(
    files: &PoseModelFiles,
    dir: &Path,
    images: Option<usize>,
    source: &mut CropSource,
    silhouette_for_glass: bool,
) -> Result<Vec<AblationRow>, EvaluateError> {
    let mut rows = Vec::new();
    for crop in [CropKind::Bbox, CropKind::Mask] {
        for segment in [false, true] {
            let mut pose = LearnedPose::load(files, crop, segment)?;
            pose.silhouette_for_glass = silhouette_for_glass;
            rows.push(AblationRow {
                crop,
                segment,
                evaluation: evaluate(&mut pose, dir, images, source)?,
            });
        }
    }
    Ok(rows)
}

/// The evaluation of the `crop` × `segment` row of an [`ablation`] (the one `eval-pose --crop
/// --seg` writes out).
pub fn ablation_row(rows: Vec<AblationRow>, crop: CropKind, segment: bool) -> Evaluation {
    rows.into_iter()
        .find(|r| r.crop == crop && r.segment == segment)
        .expect("the ablation has every crop × segmentation")
        .evaluation
}

/// The ablation as a Markdown table (overall scores per row).
pub fn ablation_table(rows: &[AblationRow]) -> String {
    let mut out = String::from(
        "| crop | segmentation | IoU25 | IoU50 | IoU75 | 5°2cm | 5°5cm | 10°2cm | 10°5cm | instances | no estimate |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for row in rows {
        let a = &row.evaluation.report["all"];
        out.push_str(&format!(
            "| {} | {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {} | {} |\n",
            row.crop.name(),
            if row.segment { "on" } else { "off" },
            a.iou25,
            a.iou50,
            a.iou75,
            a.deg5_cm2,
            a.deg5_cm5,
            a.deg10_cm2,
            a.deg10_cm5,
            a.count,
            a.missed
        ));
    }
    out
}
