//! Stage 1's first half: every object the camera sees, each with a box, a full-resolution
//! mask, a category, attributes and a feature vector, for the grounder to choose from.
//!
//! Sources: [`truth_proposals`] (the instance image and the library's labels: the oracle
//! methods and the paper's "ground-truth proposals" setting) and [`DepthProposals`] (model-free:
//! the table plane found in the depth and removed, the rest split into surfaces that touch in
//! 3D). A source implements [`ProposalSource`] and sees the [`Observation`] only.

use crate::geometry::{PixelRect, Point3, Vector3, backproject_pixel};
use crate::objects::{COLOUR_NAMES, Category};
use crate::perception::proposals::colour::colour_of_pixels;
use crate::perception::stages::{LabelledInstance, Observation, Proposal, StageError};
use crate::perception::table::{PLANE_BAND_M, Plane};
use crate::timing::StepTimes;
use std::time::Instant;

/// Length of a proposal's feature vector from the model-free sources: mean RGB (0–1), its
/// spread, and the object's height and width above the table (metres).
pub const PLAIN_FEATURES: usize = 8;

/// A source of proposals that perceives: the frame alone.
pub trait ProposalSource: Send {
    /// Every object found in `obs`.
    fn propose(&mut self, obs: &Observation) -> Result<Vec<Proposal>, StageError>;

    /// The time its steps have taken over every call so far (none for a source that keeps no
    /// account).
    fn step_times(&self) -> StepTimes {
        StepTimes::default()
    }
}

/// A method's proposal stage: a source that perceives, or the ground truth.
pub enum ProposalStage {
    /// Sees the observation only.
    Perceives(Box<dyn ProposalSource>),
    /// The instance image and the labels ([`truth_proposals`]).
    Truth,
}

impl ProposalStage {
    /// Runs the stage; only `Truth` reads `instance` and `labels`.
    pub fn propose(
        &mut self,
        obs: &Observation,
        instance: &[u16],
        labels: &[LabelledInstance],
    ) -> Result<Vec<Proposal>, StageError> {
        match self {
            ProposalStage::Perceives(s) => s.propose(obs),
            ProposalStage::Truth => Ok(truth_proposals(obs, instance, labels)),
        }
    }
}

/// One proposal per labelled instance with visible pixels, from the instance image: certain
/// category and colour, score 1.
pub fn truth_proposals(
    obs: &Observation,
    instance: &[u16],
    labels: &[LabelledInstance],
) -> Vec<Proposal> {
    let k = &obs.intrinsics;
    labels
        .iter()
        .filter_map(|l| {
            let mask: Vec<bool> = instance.iter().map(|&v| v == l.index).collect();
            let bbox = PixelRect::of_mask(&mask, k)?;
            let mut category_probs = [0.0; 4];
            category_probs[category_slot(l.category)] = 1.0;
            let mut colour_probs = [0.0; COLOUR_NAMES.len()];
            if let Some(i) = crate::objects::colour_index(&l.colour) {
                colour_probs[i] = 1.0;
            }
            let feature = plain_features(obs, &pixels_of(&mask), None);
            Some(Proposal {
                bbox,
                mask,
                category: l.category,
                category_probs,
                score: 1.0,
                colour_probs,
                feature,
            })
        })
        .collect()
}

/// The index of `c` in [`Category::ALL`].
pub fn category_slot(c: Category) -> usize {
    Category::ALL
        .iter()
        .position(|&x| x == c)
        .expect("every category is in ALL")
}

/// Margin below the band within which a pixel's height from its ray slopes is not trusted and
/// the exact point is found (their difference is some 1e-15 m).
const ROUGH_HEIGHT_M: f64 = 1e-6;
/// Neighbouring pixels whose points are closer than this belong to one surface, metres.
const JOIN_M: f64 = 0.012;
/// Surfaces with fewer pixels than this are noise.
const MIN_PIXELS: usize = 150;
/// Above this height-to-width ratio an object is called a bottle…
const BOTTLE_RATIO: f64 = 1.6;
/// …and below this one a bowl; between them a mug.
const BOWL_RATIO: f64 = 0.55;

/// The model-free baseline: the table plane fitted to the depth (RANSAC) and removed, the
/// points above it split into 4-connected surfaces whose neighbouring points lie within
/// [`JOIN_M`] in 3D; the category from the shape's height-to-width ratio, the colour the
/// name most of its pixels take ([`colour_of_pixels`]). It cannot see what returns no depth
/// (glass).
#[derive(Clone, Debug, Default)]
pub struct DepthProposals {
    /// Each pixel's point above the table, kept between frames: a fresh frame-sized buffer cost
    /// more in page faults than filling it.
    points: AboveTable,
    /// Time per step.
    times: StepTimes,
}

/// The points above the table, by pixel: each pixel's slot in a list of them, so that the
/// table's pixels, most of a frame, cost four bytes each rather than an optional point.
#[derive(Clone, Debug, Default)]
struct AboveTable {
    /// Per pixel, row-major: its point's index in `points`, or [`AboveTable::NONE`].
    slots: Vec<u32>,
    /// The points, in pixel order.
    points: Vec<Point3>,
}

impl AboveTable {
    const NONE: u32 = u32::MAX;

    fn clear(&mut self) {
        self.slots.clear();
        self.points.clear();
    }

    fn push(&mut self, point: Option<Point3>) {
        self.slots.push(match point {
            Some(p) => {
                self.points.push(p);
                (self.points.len() - 1) as u32
            }
            None => Self::NONE,
        });
    }

    /// Fills the table with `obs`'s points above `plane`.
    fn fill(&mut self, obs: &Observation, plane: &Plane) {
        let k = &obs.intrinsics;
        let (w, h) = (k.width as usize, k.height as usize);
        self.clear();
        // Row by row (a division per pixel to find its row and column cost more than the rest),
        // and the table's pixels, most of the frame, told apart without dividing: their height
        // from the pixel's ray slopes (its point at unit depth, found once per row and column)
        // is within the band by far more than the few ulps it can differ from the exact point's.
        let n = plane.normal;
        let slope = |u: usize, v: usize| k.unproject(u as f64, v as f64, 1.0);
        let slopes_x: Vec<f64> = (0..w).map(|u| slope(u, 0).x).collect();
        for v in 0..h {
            let along = n.y * slope(0, v).y + n.z;
            let depths = &obs.depth_m[v * w..(v + 1) * w];
            for (u, (&z, sx)) in depths.iter().zip(&slopes_x).enumerate() {
                let rough = z as f64 * (n.x * sx + along) - plane.offset;
                self.push(if rough > PLANE_BAND_M - ROUGH_HEIGHT_M {
                    backproject_pixel(k, obs.depth_m, u as u32, v as u32)
                        .filter(|p| plane.height(p) > PLANE_BAND_M)
                } else {
                    None
                });
            }
        }
    }

    /// Pixel `i`'s point, if it is above the table.
    fn get(&self, i: usize) -> Option<Point3> {
        let slot = self.slots[i];
        (slot != Self::NONE).then(|| self.points[slot as usize])
    }

    /// Whether pixel `i` is above the table.
    fn has(&self, i: usize) -> bool {
        self.slots[i] != Self::NONE
    }
}

impl ProposalSource for DepthProposals {
    fn propose(&mut self, obs: &Observation) -> Result<Vec<Proposal>, StageError> {
        let fail = |why: &str| StageError {
            stage: "depth proposals",
            why: why.into(),
        };
        // The table was measured with the observation (`perception::table`).
        let plane = obs
            .table
            .map(|t| t.plane)
            .ok_or_else(|| fail("no table plane in the depth"))?;
        let started = Instant::now();
        self.points.fill(obs, &plane);
        self.times.add("depth: points above the table", started);
        let started = Instant::now();
        let (w, h) = (
            obs.intrinsics.width as usize,
            obs.intrinsics.height as usize,
        );
        let surfaces = connected_surfaces(&self.points, w, h);
        self.times.add("depth: connected surfaces", started);
        let started = Instant::now();
        let proposals = surfaces
            .into_iter()
            .filter_map(|pixels| depth_proposal(obs, pixels, &self.points, &plane))
            .collect();
        self.times.add("depth: their proposals", started);
        Ok(proposals)
    }

    fn step_times(&self) -> StepTimes {
        self.times.clone()
    }
}

/// The 4-connected groups of at least [`MIN_PIXELS`] pixels with points whose neighbours lie
/// within [`JOIN_M`], each as its pixels' indices in row-major order. (Pixel lists, not masks:
/// the depth noise leaves hundreds of specks, and walking a frame-sized mask for each cost a
/// frame's time.)
fn connected_surfaces(points: &AboveTable, w: usize, h: usize) -> Vec<Vec<usize>> {
    let starts = (0..w * h).filter(|&i| points.has(i));
    let mut surfaces = touching_groups(starts, |i| points.get(i), w, h);
    surfaces.retain(|g| g.len() >= MIN_PIXELS);
    for g in &mut surfaces {
        g.sort_unstable();
    }
    surfaces
}

/// The groups of the pixels `starts` (of a `w` × `h` frame; each pixel's point by `point`)
/// that the depth surfaces join: 4-neighbours with points within [`JOIN_M`] of each other, a
/// group grown from each start not yet in one, in the order of `starts`.
pub fn touching_groups(
    starts: impl Iterator<Item = usize>,
    point: impl Fn(usize) -> Option<Point3>,
    w: usize,
    h: usize,
) -> Vec<Vec<usize>> {
    let mut labelled = vec![false; w * h];
    let mut groups = Vec::new();
    let mut stack = Vec::new();
    for start in starts {
        if labelled[start] {
            continue;
        }
        let mut group = Vec::new();
        stack.push(start);
        labelled[start] = true;
        while let Some(i) = stack.pop() {
            group.push(i);
            let (x, y) = (i % w, i / w);
            let p = point(i).expect("labelled pixels have points");
            let neighbours = [
                (x > 0).then(|| i - 1),
                (x + 1 < w).then(|| i + 1),
                (y > 0).then(|| i - w),
                (y + 1 < h).then(|| i + w),
            ];
            for j in neighbours.into_iter().flatten() {
                if labelled[j] {
                    continue;
                }
                if let Some(q) = point(j)
                    && (q - p).norm() < JOIN_M
                {
                    labelled[j] = true;
                    stack.push(j);
                }
            }
        }
        groups.push(group);
    }
    groups
}

fn depth_proposal(
    obs: &Observation,
    pixels: Vec<usize>,
    points: &AboveTable,
    plane: &Plane,
) -> Option<Proposal> {
    let bbox = PixelRect::of_pixels(pixels.iter().copied(), &obs.intrinsics)?;
    let feature = plain_features(obs, &pixels, Some((points, plane)));
    let (height, width) = (feature[6] as f64, feature[7] as f64);
    let ratio = height / width.max(1e-3);
    let category = if ratio > BOTTLE_RATIO {
        Category::Bottle
    } else if ratio < BOWL_RATIO {
        Category::Bowl
    } else {
        Category::Mug
    };
    let mut category_probs = [0.0; 4];
    category_probs[category_slot(category)] = 1.0;
    let mut colour_probs = [0.0; COLOUR_NAMES.len()];
    if let Some(c) = colour_of_pixels(obs.rgb, pixels.iter().copied()) {
        colour_probs[c] = 1.0;
    }
    let area = pixels.len();
    let mut mask = vec![false; obs.depth_m.len()];
    pixels.into_iter().for_each(|i| mask[i] = true);
    Some(Proposal {
        bbox,
        mask,
        category,
        category_probs,
        // Larger surfaces are more surely objects.
        score: (area as f32 / (area as f32 + 2000.0)).min(1.0),
        colour_probs,
        feature,
    })
}

/// The indices of a mask's pixels, in row-major order.
fn pixels_of(mask: &[bool]) -> Vec<usize> {
    mask.iter()
        .enumerate()
        .filter(|(_, m)| **m)
        .map(|(i, _)| i)
        .collect()
}

/// Mean and spread of the RGB (0–1) of `pixels` (row-major indices, in order) and, given the
/// back-projected points and the table plane, the object's height above it and its largest
/// width across their points (else 0).
fn plain_features(
    obs: &Observation,
    pixels: &[usize],
    geometry: Option<(&AboveTable, &Plane)>,
) -> Vec<f32> {
    let mut sum = [0.0f64; 3];
    let mut sq = [0.0f64; 3];
    let mut n = 0.0;
    for &i in pixels {
        for c in 0..3 {
            let x = obs.rgb[3 * i + c] as f64 / 255.0;
            sum[c] += x;
            sq[c] += x * x;
        }
        n += 1.0;
    }
    let n = f64::max(n, 1.0);
    let mean = sum.map(|s| s / n);
    let spread: Vec<f64> = (0..3)
        .map(|c| (sq[c] / n - mean[c] * mean[c]).max(0.0).sqrt())
        .collect();
    let (height, width) =
        geometry.map_or((0.0, 0.0), |(points, plane)| extent(pixels, points, plane));
    let mut f: Vec<f32> = mean.iter().chain(&spread).map(|&x| x as f32).collect();
    f.push(height as f32);
    f.push(width as f32);
    debug_assert_eq!(f.len(), PLAIN_FEATURES);
    f
}

/// The highest point's height above `plane` and the widest horizontal spread (along the plane)
/// of the points of `pixels`, metres.
fn extent(pixels: &[usize], points: &AboveTable, plane: &Plane) -> (f64, f64) {
    let pts: Vec<Point3> = pixels.iter().filter_map(|&i| points.get(i)).collect();
    if pts.is_empty() {
        return (0.0, 0.0);
    }
    let n = plane.normal;
    let a = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = n.cross(&a).normalize();
    let e2 = n.cross(&e1);
    let height = pts.iter().map(|p| plane.height(p)).fold(0.0, f64::max);
    let span = |e: &Vector3| {
        let (lo, hi) = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                let x = e.dot(&p.coords);
                (lo.min(x), hi.max(x))
            });
        hi - lo
    };
    (height, span(&e1).max(span(&e2)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{CameraPose, Intrinsics};

    #[test]
    fn a_box_on_a_plane_is_one_proposal_and_the_plane_is_none() {
        let k = Intrinsics::D415_640X480;
        let (w, h) = (k.width as usize, k.height as usize);
        // A level table 1 m below a camera looking straight down; a block standing 5 cm on it.
        let mut depth = vec![1.0f32; w * h];
        for v in 200..280 {
            for u in 300..360 {
                depth[v * w + u] = 0.95;
            }
        }
        let rgb = vec![200u8; w * h * 3];
        let obs = Observation::of_frame(
            &rgb,
            &depth,
            k,
            CameraPose::looking_at(Point3::new(0.0, 0.0, 0.81), Point3::new(0.0, 0.0, -0.19)),
            "",
        );
        let found = DepthProposals::default().propose(&obs).unwrap();
        assert_eq!(found.len(), 1);
        let p = &found[0];
        assert_eq!(
            p.bbox,
            PixelRect {
                x0: 300,
                y0: 200,
                x1: 360,
                y1: 280
            }
        );
        assert_eq!(p.area(), 60 * 80);
        assert_eq!(p.colour(), "white");
        assert!((p.feature[6] - 0.05).abs() < 0.005, "{:?}", p.feature);
    }
}
