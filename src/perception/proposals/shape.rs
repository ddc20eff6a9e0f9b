//! A proposal's category checked against the shape its depth shows: the proposal head is nearly
//! always sure, and sometimes sure of a category that the object's shape rules out — a white can
//! called a bottle, a wide striped bottle called a can, a squat mug called a bowl.
//!
//! What rules a category out are facts of the training library (objects/objects.json, split
//! "train"; a test checks them against it), measured the way the benchmark images show them:
//! - no training bowl is taller than 7.0 cm, no mug than 12.4 cm, no can than 16.7 cm
//!   ([`TALLEST_M`]);
//! - a can's top is as wide as its middle, and a bottle narrows to a neck. Of the 756 cans
//!   measured in the 800 training images (their true masks, as [`shape_of`] measures them), no
//!   top band is narrower than 0.77 of the middle band and 0.7% are under 0.9; of the 461
//!   bottles, 96.5% are at or under 0.7 ([`NECKED_AT_MOST`]) and 1.1% at or over 0.9
//!   ([`NECKLESS_FROM`]). `cargo run --release --example shape_stats -- out/train-data`
//!   prints these figures.
//!
//! Only where the shape is measured: an opaque object (glass returns the depth of what lies
//! behind it) with enough points above the table and its top inside the frame. A taller
//! neighbour may hide a top and a frame's edge may cut one, so a measured height only rules out
//! the categories it exceeds, never those it falls short of.

use crate::geometry::{PixelRect, Point3, Vector3};
use crate::objects::Category;
use crate::perception::pose::crops::{crop_pixels, points_above_table};
use crate::perception::proposals::{category_slot, touching_groups};
use crate::perception::stages::Observation;
use crate::perception::stages::Proposal;
use crate::scene::resolve::table_axes;
use crate::stats::quantile;

/// The tallest training object of each category ([`Category::ALL`]'s order) plus 5 mm for the
/// depth's noise, metres.
pub const TALLEST_M: [f64; 4] = [0.330, 0.075, 0.129, 0.172];
/// A top band at most this share of the middle band's width is a neck: not a can.
pub const NECKED_AT_MOST: f64 = 0.7;
/// A top band at least this share of the middle band's width is no neck: not a bottle (unless
/// it is taller than any can).
pub const NECKLESS_FROM: f64 = 0.9;
/// The top band: the points within this of the top, metres.
const TOP_BAND_M: f64 = 0.02;
/// The middle band, as shares of the height: below a bottle's shoulder, above what a
/// neighbour in front most often hides.
const MIDDLE_BAND: (f64, f64) = (0.3, 0.6);
/// Fewest points for a shape, and for each band's width.
const MIN_POINTS: usize = 30;
const MIN_BAND_POINTS: usize = 8;
/// The share of a mask's points above the table that its largest surface must hold: a mask
/// that strays onto a neighbour keeps most of them (87% for a bowl's that took in a can's side,
/// on seed 2's tuning images), one that spans two objects does not (49% for a bowl and the
/// bottle behind it, on the committed scene 5), and its shape is not one object's.
const ONE_SURFACE_SHARE: f64 = 0.8;
/// A top-band pixel this close to the frame's edge may belong to a cut top, pixels.
const EDGE_PX: usize = 3;
/// Above this probability of clear glass, the depth is not the object's.
const GLASS_ABOVE: f32 = 0.5;

/// The shape of an object's points above the table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shape {
    /// Its top's height over the table (95th percentile), metres.
    pub height: f64,
    /// Width across the view of the top band over that of the middle band, where both have
    /// points.
    pub top_to_middle: Option<f64>,
}

/// The shape of `p`'s points above the table (those of its largest surface), or None with too
/// few of them, with most of them not on one surface, or with its top at the frame's edge.
pub fn shape_of(obs: &Observation, p: &Proposal) -> Option<Shape> {
    let k = &obs.intrinsics;
    let (w, h) = (k.width as usize, k.height as usize);
    let above = points_above_table(obs, p.bbox, Some(&p.mask));
    let points = largest_surface(&above, &p.bbox.clipped(k), w);
    if points.len() < MIN_POINTS || (points.len() as f64) < ONE_SURFACE_SHARE * above.len() as f64 {
        return None;
    }
    let table_z = obs.table_z();
    let mut heights: Vec<f64> = points.iter().map(|(_, wp)| wp.z - table_z).collect();
    let height = quantile(&mut heights, 0.95);
    let at_edge = |i: usize| {
        let (u, v) = (i % w, i / w);
        u < EDGE_PX || v < EDGE_PX || u + EDGE_PX >= w || v + EDGE_PX >= h
    };
    let top = height - TOP_BAND_M;
    if points
        .iter()
        .any(|(i, wp)| wp.z - table_z >= top && at_edge(*i))
    {
        return None;
    }
    let (_, right) = table_axes(&obs.camera);
    let band_width = |lo: f64, hi: f64| {
        let mut across: Vec<f64> = points
            .iter()
            .filter(|(_, wp)| (lo..=hi).contains(&(wp.z - table_z)))
            .map(|(_, wp)| wp.xy().dot(&right))
            .collect();
        (across.len() >= MIN_BAND_POINTS)
            .then(|| quantile(&mut across, 0.95) - quantile(&mut across, 0.05))
    };
    let top_width = band_width(top, f64::INFINITY);
    let middle_width = band_width(MIDDLE_BAND.0 * height, MIDDLE_BAND.1 * height);
    let top_to_middle = match (top_width, middle_width) {
        (Some(t), Some(m)) if m > 0.0 => Some(t / m),
        _ => None,
    };
    Some(Shape {
        height,
        top_to_middle,
    })
}

/// Of `above` (pixel index, world point) inside `bbox` of a `w`-pixel-wide frame, the points of
/// the largest surface as the depth surfaces join them ([`touching_groups`], walked over the
/// box's pixels alone), in the walk's order.
fn largest_surface(
    above: &[(usize, Vector3)],
    bbox: &PixelRect,
    w: usize,
) -> Vec<(usize, Vector3)> {
    let (x0, y0) = (bbox.x0 as usize, bbox.y0 as usize);
    let bw = bbox.x1 as usize - x0;
    let bh = bbox.y1 as usize - y0;
    let local = |i: usize| (i / w - y0) * bw + (i % w - x0);
    let mut slot = vec![u32::MAX; bw * bh];
    for (n, (i, _)) in above.iter().enumerate() {
        slot[local(*i)] = n as u32;
    }
    let point = |l: usize| {
        let n = slot[l];
        (n != u32::MAX).then(|| Point3::from(above[n as usize].1))
    };
    let groups = touching_groups(above.iter().map(|(i, _)| local(*i)), point, bw, bh);
    let Some(largest) = groups.iter().rev().max_by_key(|g| g.len()) else {
        return Vec::new();
    };
    largest.iter().map(|&l| above[slot[l] as usize]).collect()
}

/// Whether `shape` rules out category `c`.
pub fn rules_out(shape: &Shape, c: Category) -> bool {
    if shape.height > TALLEST_M[category_slot(c)] {
        return true;
    }
    match (c, shape.top_to_middle) {
        (Category::Can, Some(r)) => r <= NECKED_AT_MOST,
        (Category::Bottle, Some(r)) => {
            r >= NECKLESS_FROM && shape.height <= TALLEST_M[category_slot(Category::Can)]
        }
        _ => false,
    }
}

/// A proposal with fewer than this share of its mask's depth points above the table is a patch
/// of the table top, not an object standing on it: every object of the four categories rises
/// well above the table's depth band over most of what the camera sees of it (a bowl's floor is
/// the lowest part, its walls and rim stand higher).
pub const MIN_SHARE_ABOVE_TABLE: f64 = 0.25;
/// Fewest depth points a mask needs for [`lies_flat_on_table`] to judge it.
const MIN_FLAT_POINTS: usize = 50;

/// Whether `p` is a patch of the table rather than an object: opaque (glass returns the depth
/// of the table behind it), with enough depth points in its mask, and fewer than
/// [`MIN_SHARE_ABOVE_TABLE`] of them above the measured table. A table top of a finish the
/// proposal network never saw can be proposed as a flat, table-sized "bowl".
pub fn lies_flat_on_table(p: &Proposal, obs: &Observation) -> bool {
    if p.transparent() > GLASS_ABOVE {
        return false;
    }
    let points = crop_pixels(&obs.intrinsics, obs.depth_m, p.bbox, Some(&p.mask));
    if points.len() < MIN_FLAT_POINTS {
        return false;
    }
    let above = points_above_table(obs, p.bbox, Some(&p.mask)).len();
    (above as f64) < MIN_SHARE_ABOVE_TABLE * points.len() as f64
}

/// `p` with its category the head's likeliest of those its shape does not rule out: the two
/// categories' probabilities swap, so that the grounder reads the same certainty. Unchanged
/// where the shape is not measured or rules out every category.
pub fn with_shape_category(mut p: Proposal, obs: &Observation) -> Proposal {
    if p.transparent() > GLASS_ABOVE {
        return p;
    }
    let Some(shape) = shape_of(obs, &p) else {
        return p;
    };
    if !rules_out(&shape, p.category) {
        return p;
    }
    let best = Category::ALL
        .into_iter()
        .filter(|&c| !rules_out(&shape, c))
        .max_by(|&a, &b| {
            p.category_probs[category_slot(a)].total_cmp(&p.category_probs[category_slot(b)])
        });
    if let Some(c) = best {
        p.category_probs
            .swap(category_slot(c), category_slot(p.category));
        p.category = c;
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shape(height: f64, ratio: Option<f64>) -> Shape {
        Shape {
            height,
            top_to_middle: ratio,
        }
    }

    #[test]
    fn the_limits_hold_for_every_training_object() {
        let dir = crate::objects::Library::default_dir();
        let library = crate::objects::Library::load(&dir).expect("the committed object library");
        for c in Category::ALL {
            let tallest = library
                .objects
                .iter()
                .filter(|r| r.category == c && r.split == crate::objects::Split::Train)
                .map(|r| r.size[1])
                .fold(0.0, f64::max);
            let limit = TALLEST_M[category_slot(c)];
            assert!(tallest > 0.0, "{c:?}: no training objects");
            assert!(
                (limit - 0.005 - tallest).abs() < 0.0015,
                "{c:?}: tallest {tallest} against {limit}"
            );
        }
    }

    #[test]
    fn height_rules_out_only_the_categories_it_exceeds() {
        let squat_mug = shape(0.08, Some(0.95));
        assert!(rules_out(&squat_mug, Category::Bowl));
        assert!(!rules_out(&squat_mug, Category::Mug));
        assert!(!rules_out(&shape(0.04, None), Category::Bottle));
        assert!(rules_out(&shape(0.2, None), Category::Can));
    }

    #[test]
    fn a_neck_rules_out_a_can_and_none_rules_out_a_short_bottle() {
        assert!(rules_out(&shape(0.19, Some(0.5)), Category::Can));
        assert!(!rules_out(&shape(0.19, Some(0.5)), Category::Bottle));
        assert!(rules_out(&shape(0.15, Some(1.0)), Category::Bottle));
        assert!(!rules_out(&shape(0.15, Some(1.0)), Category::Can));
        // Taller than any can: a bottle whatever its top shows.
        assert!(!rules_out(&shape(0.25, Some(1.0)), Category::Bottle));
        assert!(!rules_out(&shape(0.15, Some(0.8)), Category::Bottle));
        assert!(!rules_out(&shape(0.15, Some(0.8)), Category::Can));
    }
}
