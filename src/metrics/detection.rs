//! Detection metrics in COCO's sense: greedy matching of scored detections to ground truth at
//! an IoU threshold (highest score first, each truth matched once, truths marked "ignore"
//! neither reward nor penalise), and average precision as the area under the precision–recall
//! curve interpolated at 101 recall points.

use crate::geometry::PixelRect;

/// The mask IoU at which a proposal matches an instance: for recall, accuracy and false
/// positives, and for choosing the proposal stage 2 is judged on.
pub const MATCH_IOU: f64 = 0.5;

/// Intersection over union of two pixel boxes.
pub fn box_iou(a: &PixelRect, b: &PixelRect) -> f64 {
    let w = a.x1.min(b.x1).saturating_sub(a.x0.max(b.x0)) as f64;
    let h = a.y1.min(b.y1).saturating_sub(a.y0.max(b.y0)) as f64;
    let inter = w * h;
    let area = |r: &PixelRect| (r.x1 - r.x0) as f64 * (r.y1 - r.y0) as f64;
    let union = area(a) + area(b) - inter;
    if union <= 0.0 { 0.0 } else { inter / union }
}

/// What became of one detection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Matched {
    /// It matched the truth with this index.
    Truth(usize),
    /// It matched only an ignored truth: neither a hit nor a false positive.
    Ignored,
    /// It matched nothing.
    False,
}

/// Matches the detections of one image (`order`: their indices, highest score first) to the
/// truths, given `iou(detection, truth)`: each detection takes the unmatched, not-ignored truth
/// it overlaps most at ≥ `threshold`, else an ignored one it overlaps that much.
pub fn match_detections(
    order: &[usize],
    truths: usize,
    ignored: &[bool],
    threshold: f64,
    iou: impl Fn(usize, usize) -> f64,
) -> Vec<(usize, Matched)> {
    let mut taken = vec![false; truths];
    order
        .iter()
        .map(|&d| {
            let best = (0..truths)
                .filter(|&t| !taken[t] && !ignored[t])
                .map(|t| (t, iou(d, t)))
                .filter(|&(_, v)| v >= threshold)
                .max_by(|a, b| a.1.total_cmp(&b.1));
            let outcome = match best {
                Some((t, _)) => {
                    taken[t] = true;
                    Matched::Truth(t)
                }
                None if (0..truths).any(|t| ignored[t] && iou(d, t) >= threshold) => {
                    Matched::Ignored
                }
                None => Matched::False,
            };
            (d, outcome)
        })
        .collect()
}

/// Average precision of scored detections, each a hit or not (ignored ones left out), against
/// `truths` truths to find: COCO's 101-point interpolated area under the precision–recall
/// curve, in percent; `None` when there is nothing to find.
pub fn average_precision(detections: &[(f32, bool)], truths: usize) -> Option<f64> {
    if truths == 0 {
        return None;
    }
    let mut sorted = detections.to_vec();
    // Stable, so equal scores keep their order and the figure is reproducible.
    sorted.sort_by(|a, b| b.0.total_cmp(&a.0));
    let (mut tp, mut fp) = (0.0, 0.0);
    let mut curve = Vec::with_capacity(sorted.len());
    for (_, hit) in sorted {
        if hit {
            tp += 1.0;
        } else {
            fp += 1.0;
        }
        curve.push((tp / truths as f64, tp / (tp + fp)));
    }
    // Precision made monotone from the right, then read at recall 0, 0.01, …, 1.
    for i in (0..curve.len().saturating_sub(1)).rev() {
        curve[i].1 = curve[i].1.max(curve[i + 1].1);
    }
    let sum: f64 = (0..=100)
        .map(|k| {
            let r = k as f64 / 100.0;
            curve
                .iter()
                .find(|(recall, _)| *recall >= r - 1e-12)
                .map_or(0.0, |(_, p)| *p)
        })
        .sum();
    Some(100.0 * sum / 101.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perfect_detections_score_100_and_a_false_one_above_them_costs() {
        assert_eq!(
            average_precision(&[(0.9, true), (0.8, true)], 2),
            Some(100.0)
        );
        let ap = average_precision(&[(0.95, false), (0.9, true), (0.8, true)], 2).unwrap();
        assert!(
            (ap - 100.0 * (2.0 / 3.0 * 101.0) / 101.0).abs() < 1e-9,
            "{ap}"
        );
        // Half the truths never found: recall stops at 0.5.
        let ap = average_precision(&[(0.9, true)], 2).unwrap();
        assert!((ap - 100.0 * 51.0 / 101.0).abs() < 1e-9, "{ap}");
        assert_eq!(average_precision(&[], 0), None);
    }

    #[test]
    fn a_truth_is_matched_once_and_an_ignored_one_is_neither_hit_nor_miss() {
        // Detections 0 and 1 both overlap truth 0; truth 1 is ignored and overlaps detection 2.
        let iou = |d: usize, t: usize| match (d, t) {
            (0, 0) => 0.9,
            (1, 0) => 0.7,
            (2, 1) => 0.8,
            _ => 0.0,
        };
        let m = match_detections(&[0, 1, 2], 2, &[false, true], 0.5, iou);
        assert_eq!(
            m,
            vec![
                (0, Matched::Truth(0)),
                (1, Matched::False),
                (2, Matched::Ignored)
            ]
        );
    }

    #[test]
    fn box_iou_of_half_overlapping_boxes_is_a_third() {
        let a = PixelRect {
            x0: 0,
            y0: 0,
            x1: 10,
            y1: 10,
        };
        let b = PixelRect {
            x0: 5,
            y0: 0,
            x1: 15,
            y1: 10,
        };
        assert!((box_iou(&a, &b) - 1.0 / 3.0).abs() < 1e-12);
        let c = PixelRect {
            x0: 20,
            y0: 20,
            x1: 30,
            y1: 30,
        };
        assert_eq!(box_iou(&a, &c), 0.0);
    }
}
