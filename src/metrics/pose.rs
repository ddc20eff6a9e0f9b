//! Category-level pose metrics as NOCS defines them: 3D box IoU (corners transformed, then the
//! min and max taken per axis — the original code's axis slip fixed), symmetric classes best
//! over the 20 rotations about y that NOCS's `compute_3d_iou_new` tries, and the n° m cm
//! fractions.

use crate::geometry::{Pose, Vector3};
use crate::objects::Symmetry;
use nalgebra::UnitQuaternion;

/// Rotations about y tried for symmetric classes, per full turn (NOCS's `compute_3d_iou_new`:
/// 20, every 18°).
pub const SYMMETRY_STEPS: usize = 20;

/// The IoU thresholds reported (IoU25, IoU50, IoU75).
pub const IOU_THRESHOLDS: [f64; 3] = [0.25, 0.5, 0.75];
/// The (degrees, centimetres) pairs reported: 5°2cm, 5°5cm, 10°2cm, 10°5cm.
pub const DEGREE_CM_THRESHOLDS: [(f64, f64); 4] =
    [(5.0, 2.0), (5.0, 5.0), (10.0, 2.0), (10.0, 5.0)];

/// An object's box: pose of its canonical frame and its extents.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Box3 {
    /// Frame from canonical (any fixed frame: camera or world, the same for both boxes).
    pub pose: Pose,
    /// Extents x, y, z.
    pub size: [f64; 3],
}

/// The box's eight corners; corners `i` and `j` share an edge when `i ^ j` is 1, 2 or 4.
pub fn corners(b: &Box3) -> [Vector3; 8] {
    std::array::from_fn(|i| {
        let h = Vector3::new(
            if i & 1 == 0 { -0.5 } else { 0.5 } * b.size[0],
            if i & 2 == 0 { -0.5 } else { 0.5 } * b.size[1],
            if i & 4 == 0 { -0.5 } else { 0.5 } * b.size[2],
        );
        b.pose.transform_point(&h.into()).coords
    })
}

/// Axis-aligned bounds of a box's transformed corners: (min, max) per axis.
fn bounds(b: &Box3) -> (Vector3, Vector3) {
    let c = corners(b);
    let mut lo = c[0];
    let mut hi = c[0];
    for p in &c[1..] {
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    (lo, hi)
}

/// IoU of the two boxes' axis-aligned bounds (NOCS's definition).
pub fn aligned_iou(a: &Box3, b: &Box3) -> f64 {
    let (alo, ahi) = bounds(a);
    let (blo, bhi) = bounds(b);
    let mut inter = 1.0;
    let (mut va, mut vb) = (1.0, 1.0);
    for i in 0..3 {
        inter *= (ahi[i].min(bhi[i]) - alo[i].max(blo[i])).max(0.0);
        va *= ahi[i] - alo[i];
        vb *= bhi[i] - blo[i];
    }
    let union = va + vb - inter;
    if union <= 0.0 { 0.0 } else { inter / union }
}

/// 3D IoU of an estimate against the truth; for a shape symmetric about y the best over
/// [`SYMMETRY_STEPS`] rotations of the estimate about its y axis.
pub fn iou_3d(estimate: &Box3, truth: &Box3, symmetry: Symmetry) -> f64 {
    if symmetry == Symmetry::None {
        return aligned_iou(estimate, truth);
    }
    (0..SYMMETRY_STEPS)
        .map(|k| {
            let turn = UnitQuaternion::from_axis_angle(
                &Vector3::y_axis(),
                std::f64::consts::TAU * k as f64 / SYMMETRY_STEPS as f64,
            );
            let mut turned = *estimate;
            turned.pose.rotation = estimate.pose.rotation * turn;
            aligned_iou(&turned, truth)
        })
        .fold(0.0, f64::max)
}

/// Per-instance errors that the n° m cm and IoU fractions count.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PoseScore {
    /// 3D IoU.
    pub iou: f64,
    /// Rotation error, degrees (symmetry-aware).
    pub rotation_deg: f64,
    /// Translation error, centimetres.
    pub translation_cm: f64,
}

/// Scores an estimate against the truth under `symmetry` (see [`super::symmetry_of`]).
pub fn score(estimate: &Box3, truth: &Box3, symmetry: Symmetry) -> PoseScore {
    PoseScore {
        iou: iou_3d(estimate, truth, symmetry),
        rotation_deg: super::rotation_error_deg(symmetry, &estimate.pose, &truth.pose),
        translation_cm: super::translation_error_cm(&estimate.pose, &truth.pose),
    }
}

/// Percentages over a set of scores, in the paper's columns.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct PoseSummary {
    /// Instances scored.
    pub count: usize,
    /// Of them, those without an estimate (each a miss in every column, left out of the means).
    pub missed: usize,
    /// IoU ≥ 0.25, %.
    pub iou25: f64,
    /// IoU ≥ 0.5, %.
    pub iou50: f64,
    /// IoU ≥ 0.75, %.
    pub iou75: f64,
    /// ≤ 5° and ≤ 2 cm, %.
    pub deg5_cm2: f64,
    /// ≤ 5° and ≤ 5 cm, %.
    pub deg5_cm5: f64,
    /// ≤ 10° and ≤ 2 cm, %.
    pub deg10_cm2: f64,
    /// ≤ 10° and ≤ 5 cm, %.
    pub deg10_cm5: f64,
    /// Mean rotation error, degrees.
    pub mean_rotation_deg: f64,
    /// Mean translation error, cm.
    pub mean_translation_cm: f64,
}

/// The summary of `scores`, `None` standing for an instance the method gave no estimate for.
pub fn summarise(scores: &[Option<PoseScore>]) -> PoseSummary {
    let n = scores.len();
    if n == 0 {
        return PoseSummary::default();
    }
    let estimated: Vec<&PoseScore> = scores.iter().flatten().collect();
    let pct = |f: &dyn Fn(&PoseScore) -> bool| {
        100.0 * estimated.iter().filter(|s| f(s)).count() as f64 / n as f64
    };
    let mean = |f: &dyn Fn(&PoseScore) -> f64| {
        if estimated.is_empty() {
            f64::NAN
        } else {
            estimated.iter().map(|s| f(s)).sum::<f64>() / estimated.len() as f64
        }
    };
    let within =
        |deg: f64, cm: f64| move |s: &PoseScore| s.rotation_deg <= deg && s.translation_cm <= cm;
    PoseSummary {
        count: n,
        missed: n - estimated.len(),
        iou25: pct(&|s| s.iou >= IOU_THRESHOLDS[0]),
        iou50: pct(&|s| s.iou >= IOU_THRESHOLDS[1]),
        iou75: pct(&|s| s.iou >= IOU_THRESHOLDS[2]),
        deg5_cm2: pct(&within(5.0, 2.0)),
        deg5_cm5: pct(&within(5.0, 5.0)),
        deg10_cm2: pct(&within(10.0, 2.0)),
        deg10_cm5: pct(&within(10.0, 5.0)),
        mean_rotation_deg: mean(&|s| s.rotation_deg),
        mean_translation_cm: mean(&|s| s.translation_cm),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box(x: f64) -> Box3 {
        Box3 {
            pose: Pose::translation(x, 0.0, 0.0),
            size: [1.0, 1.0, 1.0],
        }
    }

    #[test]
    fn identical_boxes_have_iou_one() {
        assert!((aligned_iou(&unit_box(0.0), &unit_box(0.0)) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_half_offset_gives_one_third() {
        // Overlap 0.5, union 1.5.
        assert!((aligned_iou(&unit_box(0.0), &unit_box(0.5)) - 1.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn corners_are_bounded_per_axis() {
        // A thin box turned 90° about z spans y, not x: per-axis bounds must follow it.
        let mut turned = Box3 {
            pose: Pose::identity(),
            size: [2.0, 0.5, 0.5],
        };
        turned.pose.rotation =
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
        let upright = Box3 {
            pose: Pose::identity(),
            size: [0.5, 2.0, 0.5],
        };
        assert!((aligned_iou(&turned, &upright) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn a_symmetric_object_turned_about_y_scores_zero_rotation_error_and_a_mug_does_not() {
        let truth = Box3 {
            pose: Pose::identity(),
            size: [0.1, 0.2, 0.1],
        };
        let mut est = truth;
        est.pose.rotation = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.7);
        let sym = score(&est, &truth, Symmetry::AboutY);
        assert!(sym.rotation_deg < 1e-4, "{sym:?}");
        let mug = score(&est, &truth, Symmetry::None);
        assert!((mug.rotation_deg - 0.7f64.to_degrees()).abs() < 1e-9);
    }

    #[test]
    fn symmetric_iou_tries_nocs_twenty_turns_about_y() {
        let truth = Box3 {
            pose: Pose::identity(),
            size: [0.1, 0.2, 0.1],
        };
        let turned_by = |deg: f64| {
            let mut est = truth;
            est.pose.rotation =
                UnitQuaternion::from_axis_angle(&Vector3::y_axis(), deg.to_radians());
            iou_3d(&est, &truth, Symmetry::AboutY)
        };
        // 36° is one of the 20 turns: exact. 45° is 9° from the nearest, as NOCS scores it.
        assert!((turned_by(36.0) - 1.0).abs() < 1e-9);
        let c = 9f64.to_radians().cos() + 9f64.to_radians().sin();
        assert!((turned_by(45.0) - 1.0 / (c * c)).abs() < 1e-9);
    }

    #[test]
    fn an_instance_without_an_estimate_is_a_miss_but_not_in_the_means() {
        let hit = PoseScore {
            iou: 0.9,
            rotation_deg: 1.0,
            translation_cm: 0.5,
        };
        let s = summarise(&[Some(hit), None]);
        assert_eq!((s.count, s.missed), (2, 1));
        assert_eq!(s.iou75, 50.0);
        assert_eq!(s.deg5_cm2, 50.0);
        assert_eq!(s.mean_rotation_deg, 1.0);
    }
}
