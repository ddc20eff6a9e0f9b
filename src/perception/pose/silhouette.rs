//! Stage 2 for what the depth camera does not see: glass returns depth on few of its pixels, and
//! those are the surface behind it, so a point network given them places the object behind
//! itself (the paper's failure case of "transparent objects' defective depth"). For such a
//! target the pose and size come from its silhouette instead: an upright body of revolution
//! standing on the calibrated table, whose projection is fitted to the grounding's 2D box.
//!
//! The model: a body of radius r from the table top to a shoulder, and a top of a category's
//! radius at height h (a bottle's neck prior; the full radius otherwise). Its base centre on the
//! table and r and h are found by damped Gauss–Newton on the four box edges (edges cut by the
//! frame's border are left out); when the border cuts a side, or the top or the bottom, the
//! radius or the height is pulled toward the category's typical one instead. The yaw of a body
//! of revolution is not observable and not needed. The box is that of the mask's largest piece
//! less its opaque margins (rows and columns that return depth: the table or a neighbour a
//! predicted mask spills onto beside the glass).

use crate::geometry::{PixelRect, Point3, Pose, Vector3};
use crate::objects::{Category, NECK_DIAMETER_PRIOR};
use crate::perception::stages::{Estimate, Grounding, Observation, StageError, pixel_on_table};
use nalgebra::{Rotation3, Translation3, UnitQuaternion};

/// Below this share of the grounding's mask pixels with any depth return, the target is taken
/// as see-through (glass returns about a fifth; opaque objects lose only their edges).
pub const SEE_THROUGH_SHARE: f64 = 0.5;
/// A bottle's body is upright up to this fraction of its height (its shoulder).
const BOTTLE_SHOULDER: f64 = 0.6;
/// Radius and height are kept within these (metres): the tabletop objects' range.
const RADIUS_RANGE: (f64, f64) = (0.01, 0.15);
/// See [`RADIUS_RANGE`].
const HEIGHT_RANGE: (f64, f64) = (0.02, 0.45);
/// The training split's median radius and height per category (metres; a mug's radius without
/// its handle), which the fit is pulled toward.
fn typical_size(category: Category) -> (f64, f64) {
    match category {
        Category::Bottle => (0.035, 0.24),
        Category::Bowl => (0.09, 0.043),
        Category::Mug => (0.044, 0.10),
        Category::Can => (0.031, 0.126),
    }
}
/// How strongly the typical size pulls where the frame cuts the object, pixels of residual per
/// metre off: a centimetre weighs as much as 3 px of a box edge, about a third of what it moves
/// an edge it shapes at 60 cm.
const TYPICAL_PULL_PX_PER_M: f64 = 300.0;
/// Residuals: the four box edges, then the two pulls.
const RESIDUALS: usize = 6;
/// Points per circle of the model's outline.
const OUTLINE_POINTS: usize = 96;
/// Gauss–Newton iterations (the fit converges in a few).
const ITERATIONS: usize = 30;

/// The share of `grounding`'s pixels (its mask, else its box) with a depth return.
pub fn depth_share(obs: &Observation, grounding: &Grounding) -> f64 {
    let w = obs.intrinsics.width as usize;
    let b = grounding.bbox;
    let (mut seen, mut all) = (0usize, 0usize);
    for y in b.y0..b.y1 {
        for x in b.x0..b.x1 {
            let i = y as usize * w + x as usize;
            if grounding.mask.as_ref().is_none_or(|m| m[i]) {
                all += 1;
                seen += usize::from(obs.depth_m[i] > 0.0);
            }
        }
    }
    seen as f64 / all.max(1) as f64
}

/// A line (row or column) of the grounding whose pixels return depth but for this share is
/// opaque.
const OPAQUE_SHARE: f64 = 0.25;

/// Per line (row or column): the grounding's pixels on it and how many of them return no depth.
type LineCounts = Vec<(usize, usize)>;

/// The [`LineCounts`] of the grounding's columns in `xs` and rows in `ys`.
fn line_counts(
    obs: &Observation,
    grounding: &Grounding,
    xs: std::ops::Range<u32>,
    ys: std::ops::Range<u32>,
) -> (LineCounts, LineCounts) {
    let w = obs.intrinsics.width as usize;
    let mut columns = vec![(0usize, 0usize); xs.len()];
    let mut rows = vec![(0usize, 0usize); ys.len()];
    for y in ys.clone() {
        for x in xs.clone() {
            let i = y as usize * w + x as usize;
            if grounding.mask.as_ref().is_none_or(|m| m[i]) {
                let dark = usize::from(obs.depth_m[i] <= 0.0);
                let (c, r) = (
                    &mut columns[(x - xs.start) as usize],
                    &mut rows[(y - ys.start) as usize],
                );
                *c = (c.0 + 1, c.1 + dark);
                *r = (r.0 + 1, r.1 + dark);
            }
        }
    }
    (columns, rows)
}

/// How many of `lines` (outermost first) to trim as opaque: the most such that the last trimmed
/// line is opaque and so are all trimmed together, within the outer half. A sparse line at the
/// very edge (an edge's dropouts) does not stop the trim; glass, about four fifths dark, does.
fn opaque_margin<'a>(lines: impl Iterator<Item = &'a (usize, usize)>, len: usize) -> usize {
    let opaque = |n: usize, none: usize| n > 0 && (none as f64) < OPAQUE_SHARE * n as f64;
    let (mut n, mut none, mut trim) = (0, 0, 0);
    for (k, &(ln, lnone)) in lines.take(len / 2).enumerate() {
        n += ln;
        none += lnone;
        if opaque(ln, lnone) && opaque(n, none) {
            trim = k + 1;
        }
    }
    trim
}

/// The largest 8-connected piece of `mask` within `b` (a predicted mask's stray fragments are
/// not the object), as a full-frame mask, and its box.
fn largest_piece(mask: &[bool], b: &PixelRect, width: usize) -> (Vec<bool>, PixelRect) {
    let mut label = vec![0u32; mask.len()];
    let (mut best, mut best_size, mut next) = (0u32, 0usize, 0u32);
    for y in b.y0..b.y1 {
        for x in b.x0..b.x1 {
            let start = y as usize * width + x as usize;
            if !mask[start] || label[start] != 0 {
                continue;
            }
            next += 1;
            label[start] = next;
            let (mut stack, mut size) = (vec![(x, y)], 0usize);
            while let Some((x, y)) = stack.pop() {
                size += 1;
                for (dx, dy) in [
                    (-1i64, -1i64),
                    (0, -1),
                    (1, -1),
                    (-1, 0),
                    (1, 0),
                    (-1, 1),
                    (0, 1),
                    (1, 1),
                ] {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if nx < b.x0 as i64
                        || ny < b.y0 as i64
                        || nx >= b.x1 as i64
                        || ny >= b.y1 as i64
                    {
                        continue;
                    }
                    let i = ny as usize * width + nx as usize;
                    if mask[i] && label[i] == 0 {
                        label[i] = next;
                        stack.push((nx as u32, ny as u32));
                    }
                }
            }
            if size > best_size {
                (best, best_size) = (next, size);
            }
        }
    }
    let piece: Vec<bool> = label.iter().map(|&l| l == best && best != 0).collect();
    let (mut x0, mut y0, mut x1, mut y1) = (b.x1, b.y1, b.x0, b.y0);
    for y in b.y0..b.y1 {
        for x in b.x0..b.x1 {
            if piece[y as usize * width + x as usize] {
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1));
            }
        }
    }
    let bbox = if best == 0 {
        *b
    } else {
        PixelRect { x0, y0, x1, y1 }
    };
    (piece, bbox)
}

/// The grounding's box less its opaque margins: the rows and columns at its sides whose pixels
/// return depth ([`OPAQUE_SHARE`]), which a predicted mask spills onto beside the glass (the
/// table, an opaque neighbour). Only the mask's largest piece counts; columns are trimmed
/// first, then rows within them.
pub fn see_through_box(obs: &Observation, grounding: &Grounding) -> PixelRect {
    let piece = grounding.mask.as_ref().map(|mask| {
        let (mask, bbox) = largest_piece(mask, &grounding.bbox, obs.intrinsics.width as usize);
        Grounding {
            bbox,
            mask: Some(mask),
            ..grounding.clone()
        }
    });
    let grounding = piece.as_ref().unwrap_or(grounding);
    let b = grounding.bbox;
    let (columns, _) = line_counts(obs, grounding, b.x0..b.x1, b.y0..b.y1);
    let x0 = b.x0 + opaque_margin(columns.iter(), columns.len()) as u32;
    let x1 = b.x1 - opaque_margin(columns.iter().rev(), columns.len()) as u32;
    let (_, rows) = line_counts(obs, grounding, x0..x1, b.y0..b.y1);
    let y0 = b.y0 + opaque_margin(rows.iter(), rows.len()) as u32;
    let y1 = b.y1 - opaque_margin(rows.iter().rev(), rows.len()) as u32;
    PixelRect { x0, y0, x1, y1 }
}

/// An upright body of revolution on the table: base centre (x, y), radius, height.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Upright {
    x: f64,
    y: f64,
    radius: f64,
    height: f64,
}

impl Upright {
    fn from_params(p: [f64; 4]) -> Upright {
        Upright {
            x: p[0],
            y: p[1],
            radius: p[2].clamp(RADIUS_RANGE.0, RADIUS_RANGE.1),
            height: p[3].clamp(HEIGHT_RANGE.0, HEIGHT_RANGE.1),
        }
    }

    fn params(&self) -> [f64; 4] {
        [self.x, self.y, self.radius, self.height]
    }

    /// The outline's circles in the world: (height above the table, radius).
    fn circles(&self, category: Category) -> [(f64, f64); 3] {
        let (shoulder, top) = match category {
            Category::Bottle => (
                BOTTLE_SHOULDER * self.height,
                (NECK_DIAMETER_PRIOR / 2.0).min(self.radius),
            ),
            _ => (self.height, self.radius),
        };
        [
            (0.0, self.radius),
            (shoulder, self.radius),
            (self.height, top),
        ]
    }

    /// The extent (u0, u1, v0, v1) of the projected outline's part inside the frame, in
    /// continuous pixel coordinates (what a mask's tight box measures when the border cuts the
    /// object), or `None` if any of it is behind the camera or none of it in the frame.
    fn projected_box(&self, obs: &Observation, category: Category) -> Option<[f64; 4]> {
        let k = &obs.intrinsics;
        let (u_end, v_end) = (k.width as f64 - 0.5, k.height as f64 - 0.5);
        let mut out = [f64::MAX, f64::MIN, f64::MAX, f64::MIN];
        for (z, r) in self.circles(category) {
            for i in 0..OUTLINE_POINTS {
                let a = std::f64::consts::TAU * i as f64 / OUTLINE_POINTS as f64;
                let world = Point3::new(
                    self.x + r * a.cos(),
                    self.y + r * a.sin(),
                    obs.table_z() + z,
                );
                let (u, v) = k.project(&obs.camera.to_camera(&world))?;
                if (-0.5..=u_end).contains(&u) && (-0.5..=v_end).contains(&v) {
                    out = [out[0].min(u), out[1].max(u), out[2].min(v), out[3].max(v)];
                }
            }
        }
        (out[0] <= out[1]).then_some(out)
    }
}

/// A box edge this near the frame's border (pixels) is taken as cut by it: a trimmed mask's
/// last columns at the border are the spill's, not the glass's end.
const BORDER_PX: u32 = 3;

/// The box's edges in continuous pixel coordinates (a pixel's centre is its index), and which
/// of them the frame's border does not cut.
fn box_edges(b: &PixelRect, obs: &Observation) -> ([f64; 4], [bool; 4]) {
    let k = &obs.intrinsics;
    (
        [
            b.x0 as f64 - 0.5,
            b.x1 as f64 - 0.5,
            b.y0 as f64 - 0.5,
            b.y1 as f64 - 0.5,
        ],
        [
            b.x0 >= BORDER_PX,
            b.x1 + BORDER_PX <= k.width,
            b.y0 >= BORDER_PX,
            b.y1 + BORDER_PX <= k.height,
        ],
    )
}

/// A first guess from the box: the bottom edge's middle is the base's nearest point, the width
/// at that distance gives the radius (the typical one when the frame cuts a side, whose middle
/// then lies that far from the side that is seen), and the top edge's ray passing over the axis
/// the height.
fn first_guess(
    obs: &Observation,
    category: Category,
    edges: &[f64; 4],
    counted: &[bool; 4],
) -> Option<Upright> {
    let fx = obs.intrinsics.fx;
    let mut mid = (edges[0] + edges[1]) / 2.0;
    let depth_at = |u: f64| {
        let front = pixel_on_table(obs, u, edges[3])?;
        Some((front, obs.camera.to_camera(&Point3::from(front)).z))
    };
    let (mut front, z) = depth_at(mid)?;
    let radius = if counted[0] && counted[1] {
        (edges[1] - edges[0]) * z / fx / 2.0
    } else {
        let radius = typical_size(category).0;
        let half = radius * fx / z;
        mid = if counted[1] {
            edges[1] - half
        } else {
            edges[0] + half
        };
        front = depth_at(mid)?.0;
        radius
    };
    let eye = obs.camera.position().coords;
    let away = Vector3::new(front.x - eye.x, front.y - eye.y, 0.0).normalize();
    let centre = front + away * radius;
    let ray = obs.camera.world_from_camera.rotation * obs.intrinsics.ray(mid, edges[2]);
    let along = Vector3::new(ray.x, ray.y, 0.0);
    let t = (centre - eye).xy().dot(&along.xy()) / along.norm_squared().max(1e-12);
    let height = eye.z + ray.z * t - obs.table_z();
    Some(Upright::from_params([centre.x, centre.y, radius, height]))
}

/// The residuals of `model`'s projected box against the box edges that count, and of its size
/// against the category's typical one where the frame cuts what would measure it (the radius
/// when a side is cut, the height when the top or the bottom is).
fn residuals(
    model: &Upright,
    obs: &Observation,
    category: Category,
    edges: &[f64; 4],
    counted: &[bool; 4],
) -> Option<[f64; RESIDUALS]> {
    let projected = model.projected_box(obs, category)?;
    let (radius, height) = typical_size(category);
    let sides_cut = !(counted[0] && counted[1]);
    let ends_cut = !(counted[2] && counted[3]);
    Some(std::array::from_fn(|i| match i {
        0..4 if counted[i] => projected[i] - edges[i],
        4 if sides_cut => (model.radius - radius) * TYPICAL_PULL_PX_PER_M,
        5 if ends_cut => (model.height - height) * TYPICAL_PULL_PX_PER_M,
        _ => 0.0,
    }))
}

/// Fits the upright model to the box by damped Gauss–Newton (numerical Jacobian).
fn fit(obs: &Observation, bbox: &PixelRect, category: Category) -> Option<Upright> {
    let (edges, counted) = box_edges(bbox, obs);
    let mut model = first_guess(obs, category, &edges, &counted)?;
    let mut damping = 1e-3;
    let cost = |r: &[f64; RESIDUALS]| r.iter().map(|v| v * v).sum::<f64>();
    let mut current = residuals(&model, obs, category, &edges, &counted)?;
    for _ in 0..ITERATIONS {
        let p = model.params();
        let mut jacobian = nalgebra::SMatrix::<f64, RESIDUALS, 4>::zeros();
        for j in 0..4 {
            let mut q = p;
            q[j] += 1e-5;
            let r = residuals(&Upright::from_params(q), obs, category, &edges, &counted)?;
            for i in 0..RESIDUALS {
                jacobian[(i, j)] = (r[i] - current[i]) / 1e-5;
            }
        }
        let r = nalgebra::SVector::<f64, RESIDUALS>::from_row_slice(&current);
        let normal = jacobian.transpose() * jacobian;
        let lhs = normal
            + nalgebra::Matrix4::from_diagonal(&normal.diagonal()) * damping
            + nalgebra::Matrix4::identity() * 1e-9;
        let Some(step) = lhs.lu().solve(&(-(jacobian.transpose() * r))) else {
            break;
        };
        let next = Upright::from_params(std::array::from_fn(|i| p[i] + step[i]));
        match residuals(&next, obs, category, &edges, &counted) {
            Some(r) if cost(&r) < cost(&current) => {
                model = next;
                current = r;
                damping = (damping / 3.0).max(1e-9);
            }
            _ => damping *= 10.0,
        }
    }
    Some(model)
}

/// The pose and size of an upright body of revolution whose projection fills `grounding`'s box:
/// canonical y up, centred on the box (the yaw is arbitrary).
pub fn upright_estimate(obs: &Observation, grounding: &Grounding) -> Result<Estimate, StageError> {
    let fail = |why: &str| StageError {
        stage: "silhouette pose",
        why: why.into(),
    };
    let bbox = see_through_box(obs, grounding);
    let model = fit(obs, &bbox, grounding.category)
        .ok_or_else(|| fail("the box's rays do not meet the table in front of the camera"))?;
    Ok(upright_cylinder(
        [model.x, model.y, obs.table_z()],
        model.radius,
        model.height,
        grounding.category,
    ))
}

/// An upright cylinder whose base centre is at `base` (on the table) as an [`Estimate`]
/// (canonical y up).
pub fn upright_cylinder(base: [f64; 3], radius: f64, height: f64, category: Category) -> Estimate {
    let upright = Rotation3::from_matrix_unchecked(crate::geometry::Matrix3::from_columns(&[
        Vector3::x(),
        Vector3::z(),
        -Vector3::y(),
    ]));
    Estimate {
        category,
        pose: Pose::from_parts(
            Translation3::new(base[0], base[1], base[2] + height / 2.0),
            UnitQuaternion::from_rotation_matrix(&upright),
        ),
        size: [2.0 * radius, height, 2.0 * radius],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{CameraPose, Intrinsics};
    use crate::sim::TABLE;

    fn observation<'a>(depth: &'a [f32], rgb: &'a [u8]) -> Observation<'a> {
        let camera = CameraPose::looking_at(
            Point3::new(0.2, 0.1, 0.35),
            Point3::new(0.75, 0.0, TABLE.top_z),
        );
        Observation {
            rgb,
            depth_m: depth,
            intrinsics: Intrinsics::D415_640X480,
            camera,
            instruction: "",
            table: Some(crate::perception::table::MeasuredTable::level(
                &camera,
                TABLE.top_z,
            )),
        }
    }

    /// A grounding of `bbox` (and `mask`) as stage 1 would give it.
    fn grounded(bbox: PixelRect, mask: Option<Vec<bool>>, category: Category) -> Grounding {
        Grounding {
            bbox,
            mask,
            category,
            score: 1.0,
            note: None,
        }
    }

    /// The box a model projects to, as a mask's tight box would give it.
    fn pixel_box(model: &Upright, obs: &Observation, category: Category) -> PixelRect {
        let [u0, u1, v0, v1] = model.projected_box(obs, category).unwrap();
        let k = &obs.intrinsics;
        PixelRect {
            x0: (u0 + 0.5).round().max(0.0) as u32,
            x1: ((u1 + 0.5).round() as u32).min(k.width),
            y0: (v0 + 0.5).round().max(0.0) as u32,
            y1: ((v1 + 0.5).round() as u32).min(k.height),
        }
    }

    #[test]
    fn an_upright_bottle_is_found_again_from_its_projected_box() {
        let (depth, rgb) = (vec![0.0f32; 640 * 480], vec![0u8; 640 * 480 * 3]);
        let obs = observation(&depth, &rgb);
        for (category, truth) in [
            (
                Category::Bottle,
                Upright {
                    x: 0.7,
                    y: 0.05,
                    radius: 0.03,
                    height: 0.26,
                },
            ),
            (
                Category::Bowl,
                Upright {
                    x: 0.6,
                    y: -0.12,
                    radius: 0.09,
                    height: 0.05,
                },
            ),
        ] {
            let bbox = pixel_box(&truth, &obs, category);
            let grounding = grounded(bbox, None, category);
            let e = upright_estimate(&obs, &grounding).unwrap();
            let c = e.centre();
            // Half-pixel rounding of the box is all the error there is.
            assert!((c.x - truth.x).abs() < 0.006, "{category:?} x {}", c.x);
            assert!((c.y - truth.y).abs() < 0.006, "{category:?} y {}", c.y);
            assert!(
                (e.size[0] / 2.0 - truth.radius).abs() < 0.004,
                "{:?}",
                e.size
            );
            assert!((e.size[1] - truth.height).abs() < 0.006, "{:?}", e.size);
            let axis = e.pose.rotation * Vector3::y();
            assert!((axis - Vector3::z()).norm() < 1e-9);
        }
    }

    #[test]
    fn a_bottle_cut_by_the_frame_takes_the_typical_radius_for_the_hidden_side() {
        let (depth, rgb) = (vec![0.0f32; 640 * 480], vec![0u8; 640 * 480 * 3]);
        let obs = observation(&depth, &rgb);
        let truth = Upright {
            x: 0.62,
            y: -0.33,
            radius: 0.032,
            height: 0.22,
        };
        let bbox = pixel_box(&truth, &obs, Category::Bottle);
        let wide = Observation {
            intrinsics: Intrinsics {
                width: 2000,
                ..obs.intrinsics
            },
            ..obs
        };
        let [_, u1, _, _] = truth.projected_box(&wide, Category::Bottle).unwrap();
        assert!(
            bbox.x1 == 640 && u1 > 660.0,
            "the bottle must leave the frame: {u1}"
        );
        let grounding = grounded(bbox, None, Category::Bottle);
        let e = upright_estimate(&obs, &grounding).unwrap();
        let off = (e.centre().xy() - Vector3::new(truth.x, truth.y, 0.0).xy()).norm();
        assert!(off < 0.015, "centre {off} m off, size {:?}", e.size);
        assert!((e.size[1] - truth.height).abs() < 0.01, "{:?}", e.size);
    }

    #[test]
    fn the_see_through_box_leaves_out_an_opaque_neighbour_and_a_stray_fragment_of_the_mask() {
        let (w, h) = (640usize, 480usize);
        let mut depth = vec![0.6f32; w * h];
        let rgb = vec![0u8; w * h * 3];
        let mut mask = vec![false; w * h];
        for y in 100..200 {
            for x in 100..160 {
                mask[y * w + x] = true;
                // Glass: about one pixel in five returns depth.
                depth[y * w + x] = if (x + 3 * y) % 5 == 0 { 0.7 } else { 0.0 };
            }
            for x in 160..190 {
                // The opaque neighbour, with a dropout column at its far edge.
                mask[y * w + x] = y >= 120;
                depth[y * w + x] = if x == 189 { 0.0 } else { 0.65 };
            }
        }
        // A stray fragment of the mask, apart from the rest.
        for y in 150..153 {
            for x in 220..224 {
                mask[y * w + x] = true;
            }
        }
        let obs = observation(&depth, &rgb);
        let bbox = PixelRect::of_mask(&mask, &obs.intrinsics).unwrap();
        let grounding = grounded(bbox, Some(mask), Category::Bottle);
        assert_eq!(
            see_through_box(&obs, &grounding),
            PixelRect {
                x0: 100,
                y0: 100,
                x1: 160,
                y1: 200
            }
        );
    }

    #[test]
    fn depth_share_counts_the_mask_pixels_that_return_depth() {
        let mut depth = vec![0.0f32; 640 * 480];
        let rgb = vec![0u8; 640 * 480 * 3];
        let mut mask = vec![false; 640 * 480];
        for i in 0..10 {
            mask[100 * 640 + 100 + i] = true;
        }
        for i in 0..2 {
            depth[100 * 640 + 100 + i] = 0.5;
        }
        depth[101 * 640 + 100] = 0.5;
        let obs = observation(&depth, &rgb);
        let bbox = PixelRect::of_mask(&mask, &obs.intrinsics).unwrap();
        let grounding = grounded(bbox, Some(mask), Category::Bottle);
        assert!((depth_share(&obs, &grounding) - 0.2).abs() < 1e-12);
    }
}
