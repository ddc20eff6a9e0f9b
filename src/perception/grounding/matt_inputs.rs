//! The MAttNet-style grounder's inputs, built in one place for the runtime and the trainer:
//! the instruction's MiniLM token features, and for each proposal what its three modules look
//! at (Yu et al., CVPR 2018, compact):
//!
//! - **subject** ([`VISUAL`] values): category probabilities, colour probabilities (clear glass
//!   is the last colour), the box's width and height in metres at the object's depth, the
//!   object's height over the table and its width across the view measured in 3D
//!   ([`measure`]), and its volume and height relative to the largest and the smallest
//!   proposal of its category (what "the small mug" and "the taller bottle" compare; MAttNet
//!   predicts such attributes from its visual feature, here they are measured);
//! - **location** ([`LOCATION`]): the box normalised to the image, `[x0/W, y0/H, x1/W, y1/H,
//!   area/(W·H)]`, then up to [`NEIGHBOURS`] nearest proposals of the same category, each as
//!   [`OFFSET`] values: the box's corners relative to this one's centre in its widths and
//!   heights, the volume and height ratios, the footprints' offset along and across the
//!   table in the view's table frame and the gap between them (what "leftmost", "closest to
//!   you", "next to" and "taller" compare);
//! - **relationship** ([`CONTEXT`] per neighbour): up to [`NEIGHBOURS`] nearest other proposals
//!   of any category, each its subject values and its offset, with a mask of which are there.
//!
//! At most [`MAX_OBJECTS`] proposals are scored (the best by proposal score) and
//! [`MAX_WORDS`] tokens read.

use crate::geometry::{PixelRect, Vector3};
use crate::objects::COLOUR_NAMES;
use crate::perception::language::{TOKEN_FEATURE_DIM, TokenFeatures};
use crate::perception::pose::crops::points_above_table;
use crate::perception::stages::Proposal;
use crate::perception::stages::{Observation, pixel_on_table};
use crate::scene::resolve::table_axes;
use crate::stats::quantile;

/// Proposals scored per frame.
pub const MAX_OBJECTS: usize = 8;
/// Tokens read per instruction ([CLS] and [SEP] included).
pub const MAX_WORDS: usize = 24;
/// Neighbours per proposal, in the location and in the relationship module.
pub const NEIGHBOURS: usize = 5;
/// Subject values per proposal.
pub const VISUAL: usize = 4 + COLOUR_NAMES.len() + 2 + 2 + 4;
/// Values per neighbour offset.
pub const OFFSET: usize = 9;
/// Location values per proposal.
pub const LOCATION: usize = 5 + NEIGHBOURS * OFFSET;
/// Relationship values per neighbour.
pub const CONTEXT: usize = VISUAL + OFFSET;
/// The metric extents enter the subject values in these units (metres × 5: about 0.2–1).
const EXTENT_SCALE: f64 = 5.0;
/// Offsets and ratios are clipped to this magnitude.
const OFFSET_CLIP: f64 = 5.0;
/// A proposal is measured in 3D when at least this many of its mask's points stand above the
/// table; with fewer (glass returns the surface behind it) its box stands in.
const MIN_POINTS_ABOVE_TABLE: usize = 30;

/// The word inputs: `[MAX_WORDS, TOKEN_FEATURE_DIM]` features and `[MAX_WORDS]` mask (1 on a
/// token), and whether the instruction was longer.
#[derive(Clone, Debug, PartialEq)]
pub struct WordInputs {
    /// Row-major token features, zero past the sentence.
    pub words: Vec<f32>,
    /// 1 on a token, 0 past the sentence.
    pub mask: Vec<f32>,
    /// The sentence's length in tokens when it was cut to [`MAX_WORDS`].
    pub cut_from: Option<usize>,
}

/// The word inputs of an encoded instruction; a longer one keeps its first tokens and its
/// final [SEP].
pub fn word_inputs(t: &TokenFeatures) -> WordInputs {
    let n = t.tokens.len().min(MAX_WORDS);
    let mut words = vec![0.0f32; MAX_WORDS * TOKEN_FEATURE_DIM];
    for i in 0..n {
        let from = if i == n - 1 { t.tokens.len() - 1 } else { i };
        words[i * TOKEN_FEATURE_DIM..(i + 1) * TOKEN_FEATURE_DIM].copy_from_slice(t.token(from));
    }
    let mask = (0..MAX_WORDS).map(|i| f32::from(u8::from(i < n))).collect();
    WordInputs {
        words,
        mask,
        cut_from: (t.tokens.len() > MAX_WORDS).then_some(t.tokens.len()),
    }
}

/// The object inputs of a frame's proposals.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectInputs {
    /// Which proposal each of the (up to [`MAX_OBJECTS`]) slots holds.
    pub slots: Vec<usize>,
    /// `[MAX_OBJECTS, VISUAL]`.
    pub visual: Vec<f32>,
    /// `[MAX_OBJECTS, LOCATION]`.
    pub location: Vec<f32>,
    /// `[MAX_OBJECTS, NEIGHBOURS, CONTEXT]`.
    pub context: Vec<f32>,
    /// `[MAX_OBJECTS, NEIGHBOURS]`: 1 where a neighbour is there.
    pub context_mask: Vec<f32>,
}

/// What the inputs need of one proposal.
#[derive(Clone, Debug, PartialEq)]
struct Described {
    visual: [f32; VISUAL],
    category: usize,
    bbox: PixelRect,
    /// Measured in 3D.
    measured: Measured,
}

/// A proposal measured from its mask's depth points in the view's table frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measured {
    /// Height of its top over the table, metres.
    pub height: f64,
    /// Width across the view, metres.
    pub width: f64,
    /// Its footprint's distance along the table from the camera, metres.
    pub forward: f64,
    /// Its footprint's distance across the table, positive to the image's right, metres.
    pub sideways: f64,
}

impl Measured {
    /// The volume the size words compare (the resolver's bounding box, round objects assumed).
    fn volume(&self) -> f64 {
        self.width * self.width * self.height
    }
}

/// The object inputs of `proposals` in `obs`.
pub fn object_inputs(obs: &Observation, proposals: &[Proposal]) -> ObjectInputs {
    let mut slots: Vec<usize> = (0..proposals.len()).collect();
    slots.sort_by(|&a, &b| {
        proposals[b]
            .score
            .total_cmp(&proposals[a].score)
            .then(a.cmp(&b))
    });
    slots.truncate(MAX_OBJECTS);
    let mut described: Vec<Described> = slots
        .iter()
        .map(|&i| describe(obs, &proposals[i]))
        .collect();
    add_relative_sizes(&mut described);
    let k = &obs.intrinsics;
    let (w, h) = (k.width as f64, k.height as f64);
    let mut out = ObjectInputs {
        slots,
        visual: vec![0.0; MAX_OBJECTS * VISUAL],
        location: vec![0.0; MAX_OBJECTS * LOCATION],
        context: vec![0.0; MAX_OBJECTS * NEIGHBOURS * CONTEXT],
        context_mask: vec![0.0; MAX_OBJECTS * NEIGHBOURS],
    };
    for (s, me) in described.iter().enumerate() {
        out.visual[s * VISUAL..(s + 1) * VISUAL].copy_from_slice(&me.visual);
        let b = &me.bbox;
        let location = &mut out.location[s * LOCATION..(s + 1) * LOCATION];
        location[..5].copy_from_slice(&[
            (b.x0 as f64 / w) as f32,
            (b.y0 as f64 / h) as f32,
            (b.x1 as f64 / w) as f32,
            (b.y1 as f64 / h) as f32,
            (((b.x1 - b.x0) * (b.y1 - b.y0)) as f64 / (w * h)) as f32,
        ]);
        let same = nearest(&described, s, |o| o.category == me.category);
        for (n, &j) in same.iter().enumerate() {
            location[5 + n * OFFSET..5 + (n + 1) * OFFSET]
                .copy_from_slice(&offset(me, &described[j]));
        }
        let around = nearest(&described, s, |_| true);
        for (n, &j) in around.iter().enumerate() {
            let at = (s * NEIGHBOURS + n) * CONTEXT;
            out.context[at..at + VISUAL].copy_from_slice(&described[j].visual);
            out.context[at + VISUAL..at + CONTEXT].copy_from_slice(&offset(me, &described[j]));
            out.context_mask[s * NEIGHBOURS + n] = 1.0;
        }
    }
    out
}

fn describe(obs: &Observation, p: &Proposal) -> Described {
    let extent = super::metric_extent(obs, p);
    let measured = measure(obs, p, extent);
    let mut visual = [0.0f32; VISUAL];
    visual[..4].copy_from_slice(&p.category_probs);
    visual[4..4 + COLOUR_NAMES.len()].copy_from_slice(&p.colour_probs);
    let metric = 4 + COLOUR_NAMES.len();
    visual[metric..metric + 4].copy_from_slice(&[
        (extent.0 * EXTENT_SCALE) as f32,
        (extent.1 * EXTENT_SCALE) as f32,
        (measured.height * EXTENT_SCALE) as f32,
        (measured.width * EXTENT_SCALE) as f32,
    ]);
    Described {
        visual,
        category: crate::perception::proposals::category_slot(p.category),
        bbox: p.bbox,
        measured,
    }
}

/// `p` measured from its mask's depth points above the table (the calibrated camera puts them
/// in the world): the top's height (95th percentile) and the footprint (median), with the
/// width across the view of its widest rows (`widest_rows`). With too few such points it is
/// measured from its box and the table (`measured_from_box`); `extent` stands in only where
/// even that fails (a box whose bottom is above the horizon).
pub fn measure(obs: &Observation, p: &Proposal, extent: (f64, f64)) -> Measured {
    let (ahead, right) = table_axes(&obs.camera);
    let eye = obs.camera.position().coords.xy();
    let on_table = |w: &Vector3| {
        let from_eye = w.xy() - eye;
        (from_eye.dot(&ahead), from_eye.dot(&right))
    };
    let points: Vec<Vector3> = points_above_table(obs, p.bbox, Some(&p.mask))
        .into_iter()
        .map(|(_, w)| w)
        .collect();
    if points.len() < MIN_POINTS_ABOVE_TABLE {
        return measured_from_box(obs, p, extent, on_table);
    }
    let table_z = obs.table_z();
    let mut heights: Vec<f64> = points.iter().map(|w| w.z - table_z).collect();
    let (mut forwards, mut sideways): (Vec<f64>, Vec<f64>) = points.iter().map(on_table).unzip();
    Measured {
        height: quantile(&mut heights, 0.95),
        width: widest_rows(obs, p, None)
            .unwrap_or_else(|| quantile(&mut sideways, 0.95) - quantile(&mut sideways, 0.05)),
        forward: quantile(&mut forwards, 0.5),
        sideways: quantile(&mut sideways, 0.5),
    }
}

/// A proposal without enough depth of its own (glass returns what lies behind it) measured
/// from its box and the table: the footprint where the ray through the box's bottom centre
/// meets the table, its rows' width at that footprint's distance, and the height where the ray
/// through the box's top centre passes over the object's axis (half its width beyond the
/// footprint).
fn measured_from_box(
    obs: &Observation,
    p: &Proposal,
    extent: (f64, f64),
    on_table: impl Fn(&Vector3) -> (f64, f64),
) -> Measured {
    let b = &p.bbox;
    let centre_u = (b.x0 + b.x1) as f64 / 2.0;
    let Some(foot) = pixel_on_table(obs, centre_u, b.y1 as f64) else {
        let (forward, sideways) = on_table(&obs.camera.position().coords);
        return Measured {
            height: extent.1,
            width: extent.0,
            forward,
            sideways,
        };
    };
    let eye = obs.camera.position().coords;
    let z = obs.camera.to_camera(&foot.into()).z.max(1e-3);
    let width =
        widest_rows(obs, p, Some(z)).unwrap_or((b.x1 - b.x0) as f64 * z / obs.intrinsics.fx);
    let reach = (foot.xy() - eye.xy()).norm() + width / 2.0;
    let top = obs.camera.world_from_camera.rotation * obs.intrinsics.ray(centre_u, b.y0 as f64);
    let height = match top.xy().norm() {
        n if n > 1e-6 => (eye.z + top.z * reach / n - obs.table_z()).max(0.0),
        _ => extent.1,
    };
    let (forward, sideways) = on_table(&foot);
    Measured {
        height,
        width,
        forward,
        sideways,
    }
}

/// The width across the view of `p`'s widest rows: each mask row's span times its median
/// depth (or `depth` for every row), the 90th percentile over the rows with depth. A bottle's
/// neck and the mask's ragged edge narrow a spread of points, and an upright object near the
/// image's edge leans in the image, widening its box; a row's span does neither. `None`
/// without such rows.
fn widest_rows(obs: &Observation, p: &Proposal, depth: Option<f64>) -> Option<f64> {
    let w = obs.intrinsics.width as usize;
    let b = p.bbox.clipped(&obs.intrinsics);
    let mut widths = Vec::new();
    let mut depths = Vec::new();
    for v in b.y0 as usize..b.y1 as usize {
        let (mut lo, mut hi) = (usize::MAX, 0);
        depths.clear();
        for u in b.x0 as usize..b.x1 as usize {
            let i = v * w + u;
            if p.mask[i] {
                (lo, hi) = (lo.min(u), hi.max(u));
                let z = obs.depth_m[i];
                if z > 0.0 && z.is_finite() {
                    depths.push(z as f64);
                }
            }
        }
        let z = match depth {
            Some(z) if hi >= lo => Some(z),
            None if !depths.is_empty() => Some(quantile(&mut depths, 0.5)),
            _ => None,
        };
        if let Some(z) = z {
            widths.push((hi - lo + 1) as f64 * z / obs.intrinsics.fx);
        }
    }
    (!widths.is_empty()).then(|| quantile(&mut widths, 0.9))
}

/// Fills the last four subject values: volume and height over the largest and over the
/// smallest of the category (1 when alone), clipped.
fn add_relative_sizes(described: &mut [Described]) {
    let sizes: Vec<(usize, f64, f64)> = described
        .iter()
        .map(|d| (d.category, d.measured.volume(), d.measured.height))
        .collect();
    for (d, &(category, area, height)) in described.iter_mut().zip(&sizes) {
        let same = sizes.iter().filter(|s| s.0 == category);
        let (mut lo_a, mut hi_a, mut lo_h, mut hi_h) = (area, area, height, height);
        for &(_, a, h) in same {
            (lo_a, hi_a, lo_h, hi_h) = (lo_a.min(a), hi_a.max(a), lo_h.min(h), hi_h.max(h));
        }
        let ratio = |x: f64, y: f64| (x / y.max(1e-6)).min(OFFSET_CLIP) as f32;
        d.visual[VISUAL - 4..].copy_from_slice(&[
            ratio(area, hi_a),
            ratio(area, lo_a),
            ratio(height, hi_h),
            ratio(height, lo_h),
        ]);
    }
}

/// Up to [`NEIGHBOURS`] slots other than `s` that pass `keep`, nearest box centre first.
fn nearest(all: &[Described], s: usize, keep: impl Fn(&Described) -> bool) -> Vec<usize> {
    let centre = |b: &PixelRect| ((b.x0 + b.x1) as f64 / 2.0, (b.y0 + b.y1) as f64 / 2.0);
    let (cx, cy) = centre(&all[s].bbox);
    let mut others: Vec<(f64, usize)> = (0..all.len())
        .filter(|&j| j != s && keep(&all[j]))
        .map(|j| {
            let (x, y) = centre(&all[j].bbox);
            ((x - cx).hypot(y - cy), j)
        })
        .collect();
    others.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    others
        .into_iter()
        .take(NEIGHBOURS)
        .map(|(_, j)| j)
        .collect()
}

/// `other`'s box relative to `me`'s (MAttNet's 5-d offset, with the measured volume ratio for
/// the area's), the measured height ratio, `other`'s footprint relative to `me`'s along and
/// across the table, and the gap between the two footprints (metres × [`EXTENT_SCALE`]).
fn offset(me: &Described, other: &Described) -> [f32; OFFSET] {
    let (a, b) = (&me.bbox, &other.bbox);
    let (cx, cy) = ((a.x0 + a.x1) as f64 / 2.0, (a.y0 + a.y1) as f64 / 2.0);
    let (w, h) = (
        ((a.x1 - a.x0) as f64).max(1.0),
        ((a.y1 - a.y0) as f64).max(1.0),
    );
    let ratio = |x: f64, y: f64| (x / y.max(1e-6)).min(OFFSET_CLIP);
    let clip = |x: f64| x.clamp(-OFFSET_CLIP, OFFSET_CLIP);
    let (m, o) = (&me.measured, &other.measured);
    let (forward, sideways) = (o.forward - m.forward, o.sideways - m.sideways);
    // What "next to" measures: the space between the two footprints.
    let gap = forward.hypot(sideways) - (m.width + o.width) / 2.0;
    [
        clip((b.x0 as f64 - cx) / w) as f32,
        clip((b.y0 as f64 - cy) / h) as f32,
        clip((b.x1 as f64 - cx) / w) as f32,
        clip((b.y1 as f64 - cy) / h) as f32,
        ratio(other.measured.volume(), me.measured.volume()) as f32,
        ratio(other.measured.height, me.measured.height) as f32,
        clip(forward * EXTENT_SCALE) as f32,
        clip(sideways * EXTENT_SCALE) as f32,
        clip(gap * EXTENT_SCALE) as f32,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{CameraPose, Intrinsics};
    use crate::objects::Category;

    fn proposal(category: Category, x0: u32, score: f32, k: &Intrinsics) -> Proposal {
        let bbox = PixelRect {
            x0,
            y0: 200,
            x1: x0 + 40,
            y1: 260,
        };
        let w = k.width as usize;
        let mask = (0..k.pixel_count())
            .map(|i| bbox.contains((i % w) as u32, (i / w) as u32))
            .collect();
        let mut category_probs = [0.0; 4];
        category_probs[crate::perception::proposals::category_slot(category)] = 1.0;
        Proposal {
            bbox,
            mask,
            category,
            category_probs,
            score,
            colour_probs: [0.0; COLOUR_NAMES.len()],
            feature: Vec::new(),
        }
    }

    /// A camera 0.6 m above the table, looking down at a point 0.6 m ahead on it.
    fn over_the_table() -> CameraPose {
        let top = crate::sim::TABLE.top_z;
        CameraPose::looking_at(
            crate::geometry::Point3::new(0.0, 0.0, top + 0.6),
            crate::geometry::Point3::new(0.6, 0.0, top),
        )
    }

    /// A D415 observation from `camera` with `depth` and no colour or words.
    fn seen_from(camera: CameraPose, depth: &[f32]) -> Observation<'_> {
        Observation {
            rgb: &[],
            depth_m: depth,
            intrinsics: Intrinsics::D415_640X480,
            camera,
            instruction: "",
            table: Some(crate::perception::table::MeasuredTable::level(
                &camera,
                crate::sim::TABLE.top_z,
            )),
        }
    }

    /// A proposal whose mask is `rows`: (v, u0, u1) spans, its box their bounds.
    fn spans(rows: &[(u32, u32, u32)], k: &Intrinsics) -> Proposal {
        let mut p = proposal(Category::Bottle, 0, 1.0, k);
        let w = k.width as usize;
        p.mask = vec![false; k.pixel_count()];
        for &(v, u0, u1) in rows {
            for u in u0..u1 {
                p.mask[v as usize * w + u as usize] = true;
            }
        }
        p.bbox = PixelRect::of_mask(&p.mask, k).expect("the mask has pixels");
        p
    }

    #[test]
    fn a_leaning_object_is_as_wide_as_its_rows_not_its_box() {
        let k = Intrinsics::D415_640X480;
        let depth = vec![0.8f32; k.pixel_count()];
        let obs = seen_from(over_the_table(), &depth);
        // 60 rows of 20 pixels, each one pixel to the right of the row above: an 80-pixel box.
        let rows: Vec<(u32, u32, u32)> = (0..60).map(|i| (200 + i, 300 + i, 320 + i)).collect();
        let p = spans(&rows, &k);
        assert_eq!(p.bbox.x1 - p.bbox.x0, 79);
        let width = widest_rows(&obs, &p, None).expect("rows with depth");
        assert!((width - 20.0 * 0.8 / k.fx).abs() < 1e-9, "{width}");
    }

    #[test]
    fn glass_is_measured_at_its_footprint_not_at_the_depth_behind_it() {
        let k = Intrinsics::D415_640X480;
        // Glass: its pixels' depth is the floor far behind it, nothing above the table.
        let depth = vec![3.0f32; k.pixel_count()];
        let camera = over_the_table();
        let obs = seen_from(camera, &depth);
        // A 6 cm wide object standing on the table 0.6 m ahead: its bottom row is where that
        // point projects, its rows as wide as 6 cm at that point's depth.
        let foot = crate::geometry::Point3::new(0.6, 0.0, crate::sim::TABLE.top_z);
        let seen = camera.to_camera(&foot);
        let (u, v) = k.project(&seen).expect("in front of the camera");
        let half = (0.03 * k.fx / seen.z).round() as u32;
        let (u, v) = (u.round() as u32, v.round() as u32);
        let rows: Vec<(u32, u32, u32)> = (v - 80..v).map(|r| (r, u - half, u + half)).collect();
        let p = spans(&rows, &k);
        let measured = measure(&obs, &p, super::super::metric_extent(&obs, &p));
        assert!((measured.width - 0.06).abs() < 0.003, "{measured:?}");
        assert!((measured.forward - 0.6).abs() < 0.01, "{measured:?}");
        // Measured at the depth behind it, the same box would be more than three times as wide.
        assert!(super::super::metric_extent(&obs, &p).0 > 0.18);
    }

    #[test]
    fn neighbours_are_the_nearest_and_same_category_ones_fill_the_location() {
        let k = Intrinsics::D415_640X480;
        let depth = vec![0.8f32; k.pixel_count()];
        let obs = Observation {
            rgb: &[],
            depth_m: &depth,
            intrinsics: k,
            camera: CameraPose::looking_at(
                crate::geometry::Point3::new(0.0, -1.0, 1.0),
                crate::geometry::Point3::origin(),
            ),
            instruction: "",
            table: None,
        };
        let proposals = vec![
            proposal(Category::Mug, 100, 0.9, &k),
            proposal(Category::Bowl, 200, 0.95, &k),
            proposal(Category::Mug, 400, 0.8, &k),
        ];
        let inputs = object_inputs(&obs, &proposals);
        assert_eq!(inputs.slots, [1, 0, 2]);
        // The first mug (slot 1) has one same-category neighbour: the other mug, 300 px (7.5
        // widths) to its right, clipped.
        let loc = &inputs.location[LOCATION..2 * LOCATION];
        assert!((loc[5] - OFFSET_CLIP as f32).abs() < 1e-6, "{loc:?}");
        assert_eq!(&loc[5 + OFFSET..], &[0.0; (NEIGHBOURS - 1) * OFFSET]);
        // Its context: the bowl first (nearest), then the other mug.
        let mask = &inputs.context_mask[NEIGHBOURS..2 * NEIGHBOURS];
        assert_eq!(mask, &[1.0, 1.0, 0.0, 0.0, 0.0]);
        let first = &inputs.context[NEIGHBOURS * CONTEXT..NEIGHBOURS * CONTEXT + VISUAL];
        assert_eq!(first[1], 1.0, "the bowl's category");
        // 40 px at 0.8 m is 5.2 cm.
        let visual = &inputs.visual[VISUAL..2 * VISUAL];
        let metric = 4 + COLOUR_NAMES.len();
        assert!((visual[metric] - (40.0 * 0.8 / 615.0 * 5.0) as f32).abs() < 1e-4);
        // The two mugs are the same size: each is the largest and the smallest of its kind.
        assert_eq!(&visual[VISUAL - 4..], &[1.0; 4]);
    }
}
