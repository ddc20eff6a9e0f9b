//! The harness's metric definitions (DESIGN.md), one place each: grounding hit, localization,
//! the symmetry rule and pose errors under it, and the paper's rates L_Auc and G_Suc;
//! [`pose`]: NOCS's 3D IoU and n° m cm fractions.

pub mod detection;
pub mod pose;

use crate::geometry::{CameraPose, Intrinsics, PixelRect, Pose, Vector3, backproject, inside_box};
use crate::objects::{Category, ObjectRecord, Symmetry};

/// A grounding hits when its mask overlaps the target's visible mask by at least this IoU.
pub const GROUNDING_IOU: f64 = 0.5;

/// Intersection over union of two masks of the same image.
pub fn mask_iou(a: &[bool], b: &[bool]) -> f64 {
    let (mut inter, mut union) = (0usize, 0usize);
    for (&x, &y) in a.iter().zip(b) {
        inter += usize::from(x && y);
        union += usize::from(x || y);
    }
    if union == 0 {
        0.0
    } else {
        inter as f64 / union as f64
    }
}

/// Pixels of two masks of an image `width` pixels wide whose pixels lie inside the boxes `box_a`
/// and `box_b` (tight or not), counted inside the boxes only: (in both, in `a`, in `b`).
pub fn mask_overlap_in_boxes(
    (a, box_a): (&[bool], &PixelRect),
    (b, box_b): (&[bool], &PixelRect),
    width: usize,
) -> (usize, usize, usize) {
    let count = |m: &[bool], r: &PixelRect| -> usize {
        (r.y0 as usize..r.y1 as usize)
            .map(|y| {
                m[y * width + r.x0 as usize..y * width + r.x1 as usize]
                    .iter()
                    .filter(|v| **v)
                    .count()
            })
            .sum()
    };
    let (x0, y0) = (box_a.x0.max(box_b.x0), box_a.y0.max(box_b.y0));
    let (x1, y1) = (box_a.x1.min(box_b.x1), box_a.y1.min(box_b.y1));
    let inter = if x0 < x1 && y0 < y1 {
        (y0 as usize..y1 as usize)
            .map(|y| {
                (x0 as usize..x1 as usize)
                    .filter(|&x| a[y * width + x] && b[y * width + x])
                    .count()
            })
            .sum()
    } else {
        0
    };
    (inter, count(a, box_a), count(b, box_b))
}

/// [`mask_iou`] of two masks of an image `width` pixels wide whose pixels lie inside the boxes
/// `box_a` and `box_b`: the same number, counting only inside the boxes.
pub fn mask_iou_in_boxes(a: (&[bool], &PixelRect), b: (&[bool], &PixelRect), width: usize) -> f64 {
    let (inter, in_a, in_b) = mask_overlap_in_boxes(a, b, width);
    let union = in_a + in_b - inter;
    if union == 0 {
        0.0
    } else {
        inter as f64 / union as f64
    }
}

/// Localized (counts toward L_Auc): a grounding hit, and the method's 3D point for the target
/// (its estimated box centre, or a 2D method's back-projected box centre) inside the target's
/// true box.
pub fn localized(
    grounding_hit: bool,
    point: Option<&Vector3>,
    truth: &Pose,
    size: &[f64; 3],
) -> bool {
    grounding_hit && point.is_some_and(|p| inside_box(truth, size, p, 0.0))
}

/// The symmetry a pose metric applies to an instance (DESIGN.md): bottles, bowls and cans are
/// symmetric about y; a mug only when its handle is not visible in the view.
pub fn symmetry_of(category: Category, handle_visible: bool) -> Symmetry {
    match category {
        Category::Mug if !handle_visible => Symmetry::AboutY,
        c => c.symmetry(),
    }
}

/// Points beyond the mug's body that make its handle count as visible.
pub const HANDLE_MIN_POINTS: usize = 15;

/// Whether a mug's handle shows in a view: enough of its visible depth points (`mask` over the
/// exact depth, seen from the true camera) lie beyond the body on the handle's side, in the
/// mug's canonical frame at its true `pose`.
pub fn handle_visible(
    k: &Intrinsics,
    depth_m: &[f32],
    mask: &[bool],
    camera: &CameraPose,
    pose: &Pose,
    record: &ObjectRecord,
) -> bool {
    if record.category != Category::Mug {
        return false;
    }
    let axis_offset = -(record.size[0] - record.size[2]) / 2.0;
    let beyond = axis_offset + record.size[2] / 2.0 + 0.004;
    let points = backproject(k, depth_m, PixelRect::full(k), |i| mask[i]);
    let on_handle = points
        .iter()
        .filter(|p| pose.inverse_transform_point(&camera.to_world(p)).x > beyond)
        .count();
    on_handle >= HANDLE_MIN_POINTS
}

/// Rotation error in degrees: for objects symmetric about their y axis, the angle between the
/// estimated and true y axes; otherwise the full relative rotation angle.
pub fn rotation_error_deg(symmetry: Symmetry, estimate: &Pose, truth: &Pose) -> f64 {
    match symmetry {
        Symmetry::AboutY => {
            let a = estimate.rotation * Vector3::y();
            let b = truth.rotation * Vector3::y();
            a.dot(&b).clamp(-1.0, 1.0).acos().to_degrees()
        }
        Symmetry::None => estimate.rotation.angle_to(&truth.rotation).to_degrees(),
    }
}

/// Translation error in centimetres.
pub fn translation_error_cm(estimate: &Pose, truth: &Pose) -> f64 {
    (estimate.translation.vector - truth.translation.vector).norm() * 100.0
}

/// A rate in percent (L_Auc = T/(T+F), G_Suc = S/(S+F)); `None` with no episodes.
pub fn rate_percent(hits: usize, episodes: usize) -> Option<f64> {
    (episodes > 0).then(|| 100.0 * hits as f64 / episodes as f64)
}

/// The 95% Wilson score interval of a rate, in percent; `None` with no episodes.
pub fn wilson_interval_percent(hits: usize, episodes: usize) -> Option<(f64, f64)> {
    const Z: f64 = 1.959_963_984_540_054;
    (episodes > 0).then(|| {
        let n = episodes as f64;
        let p = hits as f64 / n;
        let z2 = Z * Z;
        let denominator = 1.0 + z2 / n;
        let centre = (p + z2 / (2.0 * n)) / denominator;
        let half = Z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denominator;
        (
            100.0 * (centre - half).max(0.0),
            100.0 * (centre + half).min(1.0),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    #[test]
    fn wilson_intervals_match_published_values() {
        // 81 of 263: 0.2553–0.3662 (Newcombe 1998, Statistics in Medicine, method 3).
        let (lo, hi) = wilson_interval_percent(81, 263).unwrap();
        assert!(
            (lo - 25.53).abs() < 0.01 && (hi - 36.62).abs() < 0.01,
            "{lo} {hi}"
        );
        let (lo, hi) = wilson_interval_percent(10, 10).unwrap();
        assert!(
            (lo - 72.25).abs() < 0.01 && (hi - 100.0).abs() < 1e-9,
            "{lo} {hi}"
        );
        assert_eq!(wilson_interval_percent(0, 0), None);
    }

    #[test]
    fn a_symmetric_object_turned_about_y_has_no_rotation_error_and_a_mug_does() {
        let truth = Pose::identity();
        let mut turned = Pose::identity();
        turned.rotation = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 1.0);
        assert!(rotation_error_deg(Symmetry::AboutY, &turned, &truth) < 1e-9);
        assert!(
            (rotation_error_deg(Symmetry::None, &turned, &truth) - 1f64.to_degrees()).abs() < 1e-9
        );
    }

    #[test]
    fn the_iou_counted_in_boxes_is_the_whole_masks_iou() {
        let width = 20;
        let rect = |x0, y0, x1, y1| PixelRect { x0, y0, x1, y1 };
        let fill = |r: PixelRect| -> Vec<bool> {
            (0..width * 10)
                .map(|i| {
                    let (x, y) = ((i % width) as u32, (i / width) as u32);
                    (r.x0..r.x1).contains(&x) && (r.y0..r.y1).contains(&y)
                })
                .collect()
        };
        let (ra, rb, rc) = (rect(2, 1, 9, 6), rect(5, 3, 15, 9), rect(16, 0, 20, 2));
        let (a, b, c) = (fill(ra), fill(rb), fill(rc));
        // Loose boxes give the same number as tight ones.
        let loose = rect(0, 0, 12, 8);
        let whole = mask_iou(&a, &b);
        assert!(whole > 0.0);
        assert_eq!(mask_iou_in_boxes((&a, &ra), (&b, &rb), width), whole);
        assert_eq!(mask_iou_in_boxes((&a, &loose), (&b, &rb), width), whole);
        assert_eq!(mask_iou_in_boxes((&a, &ra), (&c, &rc), width), 0.0);
    }

    #[test]
    fn localization_needs_the_hit_and_the_point_inside() {
        let truth = Pose::translation(0.6, 0.0, -0.1);
        let size = [0.1, 0.2, 0.1];
        let inside = Vector3::new(0.62, 0.0, -0.05);
        let outside = Vector3::new(0.7, 0.0, -0.1);
        assert!(localized(true, Some(&inside), &truth, &size));
        assert!(!localized(true, Some(&outside), &truth, &size));
        assert!(!localized(false, Some(&inside), &truth, &size));
        assert!(!localized(true, None, &truth, &size));
    }

    #[test]
    fn iou_of_masks() {
        assert_eq!(mask_iou(&[true, true, false], &[true, false, false]), 0.5);
        assert_eq!(mask_iou(&[false], &[false]), 0.0);
    }
}
