//! The table as the robot measures it: the plane the depth image shows most of, fitted by a
//! seeded RANSAC, and the height of its top in the world frame through the calibrated camera.
//!
//! Perception and planning use this measured height wherever they need the table (crops, shape
//! checks, the grounder's heights, silhouettes, clearance); the table's true height is a world
//! fact that reaches only the oracle stages and the judge (DESIGN.md, "Physical honesty").

use crate::geometry::Vector3;
use crate::geometry::{CameraPose, Intrinsics, Point3, backproject_pixel};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Depth pixels are sampled on this grid for the plane fit.
const PLANE_STRIDE: u32 = 4;
/// RANSAC tries this many planes (seeded, so a frame always gives the same one).
const PLANE_TRIES: usize = 200;
/// A point within this of the plane is the table (the depth model's noise included), metres.
pub const PLANE_BAND_M: f64 = 0.008;
/// A plane is the table only if at least this share of the sampled depth points lies on it, so
/// that a frame with next to no depth has no table to measure. It is low because an object
/// close to the camera can hide most of the table: two rendered benchmark images (seeds 515151
/// and the evaluation set's) show it in under a fifth of the frame, one in 4.5% of it. The
/// level and height bounds ([`MAX_TABLE_TILT_DEG`], [`TABLE_SEARCH_Z_M`]) keep the object's
/// walls and top from being taken for it.
const MIN_TABLE_SHARE: f64 = 0.02;
/// A plane is the table only if its normal lies within this of the vertical through the
/// calibrated camera (degrees): the table is level, and the calibration knows which way is up
/// to a degree or so. A wall of an object close to the camera can hold more depth points than
/// the table does.
const MAX_TABLE_TILT_DEG: f64 = 10.0;
/// Where the robot looks for its table: world heights (metres, the robot's base frame) from
/// 0.6 m below the base to 0.2 m above it. This is a fact of the robot's setup, like its
/// calibration, and far wider than where any table of the benchmark or the robustness suite
/// stands (0.19 m below, within 0.15 m of that); the floor (0.93 m below) and the top of an
/// object right in front of the camera lie outside it, and either can show more of the frame
/// than the table.
pub const TABLE_SEARCH_Z_M: (f64, f64) = (-0.6, 0.2);
/// Points per row of the sampling grid (a 640-pixel image at [`PLANE_STRIDE`]); rows with
/// pixels without depth hold fewer, so "a row down" is approximate, which RANSAC does not mind.
const GRID_ROW_POINTS: usize = 160;
/// RANSAC's second and third points lie up to this many grid steps from its first (about 15 cm
/// of table at a metre).
const LOCAL_SPAN: i64 = 40;

/// A plane `normal · p = offset` in the camera frame, `normal` pointing toward the camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// Unit normal, toward the camera.
    pub normal: Vector3,
    /// Offset along the normal, metres.
    pub offset: f64,
}

impl Plane {
    /// Height of `p` above the plane (toward the camera).
    pub fn height(&self, p: &Point3) -> f64 {
        self.normal.dot(&p.coords) - self.offset
    }

    /// How many of the points (by coordinate) lie within [`PLANE_BAND_M`] of the plane (the
    /// same sum as [`Plane::height`]'s, term by term), or None as soon as they cannot number
    /// more than `beat`: most random planes are far worse than the best one found.
    fn inliers(&self, xs: &[f64], ys: &[f64], zs: &[f64], beat: Option<usize>) -> Option<usize> {
        const CHUNK: usize = 1024;
        let n = self.normal;
        let mut count = 0;
        let mut left = xs.len();
        for ((xs, ys), zs) in xs.chunks(CHUNK).zip(ys.chunks(CHUNK)).zip(zs.chunks(CHUNK)) {
            count += xs
                .iter()
                .zip(ys)
                .zip(zs)
                .map(|((x, y), z)| {
                    let h = n.x * x + n.y * y + n.z * z - self.offset;
                    usize::from(h.abs() < PLANE_BAND_M)
                })
                .sum::<usize>();
            left -= xs.len();
            if beat.is_some_and(|b| count + left <= b) {
                return None;
            }
        }
        Some(count)
    }
}

/// The table as measured in one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeasuredTable {
    /// The table's plane in the camera frame.
    pub plane: Plane,
    /// The height of the table top in the world frame (through the calibrated camera): the
    /// median height of the depth points on the plane, metres.
    pub top_z: f64,
}

impl MeasuredTable {
    /// The table in the depth image `depth_m` (row-major z-depth, metres, 0 = no return) of a
    /// camera with intrinsics `k` at the calibrated pose `camera`; None when no plane holds
    /// [`MIN_TABLE_SHARE`] of the frame's depth points.
    pub fn measure(k: &Intrinsics, depth_m: &[f32], camera: &CameraPose) -> Option<MeasuredTable> {
        let pts = sampled_points(k, depth_m);
        let (plane, inliers) = fit_plane(&pts, camera)?;
        if (inliers as f64) < MIN_TABLE_SHARE * pts.len() as f64 {
            return None;
        }
        let on: Vec<Point3> = pts
            .iter()
            .filter(|p| plane.height(p).abs() < PLANE_BAND_M)
            .copied()
            .collect();
        let plane = least_squares(&on).unwrap_or(plane);
        let mut heights: Vec<f64> = on
            .iter()
            .filter(|p| plane.height(p).abs() < PLANE_BAND_M / 2.0)
            .map(|p| camera.to_world(p).z)
            .collect();
        if heights.is_empty() {
            return None;
        }
        heights.sort_unstable_by(f64::total_cmp);
        let top_z = heights[heights.len() / 2];
        Some(MeasuredTable { plane, top_z })
    }

    /// The table a camera at `camera` would measure if its top were exactly at world height
    /// `top_z` (level): what tests of stages that need a table give them.
    pub fn level(camera: &CameraPose, top_z: f64) -> MeasuredTable {
        let up = camera.world_from_camera.rotation.inverse() * Vector3::z();
        let on = camera.to_camera(&Point3::new(0.0, 0.0, top_z));
        MeasuredTable {
            plane: Plane {
                normal: up,
                offset: up.dot(&on.coords),
            },
            top_z,
        }
    }
}

/// The depth image's points on a [`PLANE_STRIDE`] grid, camera frame.
fn sampled_points(k: &Intrinsics, depth_m: &[f32]) -> Vec<Point3> {
    let mut pts = Vec::new();
    for v in (0..k.height).step_by(PLANE_STRIDE as usize) {
        for u in (0..k.width).step_by(PLANE_STRIDE as usize) {
            if let Some(p) = backproject_pixel(k, depth_m, u, v) {
                pts.push(p);
            }
        }
    }
    pts
}

/// The plane through `pts` that minimises their squared distances to it (its normal the
/// covariance's least eigenvector, toward the camera): a RANSAC plane through three noisy points
/// is tilted by their noise, this one by the noise of thousands.
fn least_squares(pts: &[Point3]) -> Option<Plane> {
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let mean = pts.iter().map(|p| p.coords).sum::<Vector3>() / n;
    let cov = pts
        .iter()
        .map(|p| {
            let d = p.coords - mean;
            d * d.transpose()
        })
        .sum::<crate::geometry::Matrix3>()
        / n;
    let eigen = cov.symmetric_eigen();
    let (least, _) = eigen
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    let mut normal = eigen.eigenvectors.column(least).into_owned();
    if normal.dot(&mean) > 0.0 {
        normal = -normal;
    }
    Some(Plane {
        normal,
        offset: normal.dot(&mean),
    })
}

/// The plane within [`MAX_TABLE_TILT_DEG`] of level and [`TABLE_SEARCH_Z_M`] through the
/// calibrated `camera` with the most of `pts` within [`PLANE_BAND_M`], and how many those are.
/// RANSAC draws each plane through three points near each other in the image (`pts` are in
/// row-major grid order), so that most tries lie on one surface: a table that shows in a small
/// part of the frame is still drawn, where three points drawn anywhere would seldom all lie on
/// it.
fn fit_plane(pts: &[Point3], camera: &CameraPose) -> Option<(Plane, usize)> {
    let up = camera.world_from_camera.rotation.inverse() * Vector3::z();
    let min_cos = MAX_TABLE_TILT_DEG.to_radians().cos();
    if pts.len() < 3 {
        return None;
    }
    // The points by coordinate, so that the inlier count below vectorises.
    let [xs, ys, zs] = [0, 1, 2].map(|c| pts.iter().map(|p| p[c]).collect::<Vec<f64>>());
    let row = GRID_ROW_POINTS as i64;
    let near = |i: usize, rows: i64, cols: i64| -> Point3 {
        let j = (i as i64 + rows * row + cols).clamp(0, pts.len() as i64 - 1);
        pts[j as usize]
    };
    let mut rng = ChaCha8Rng::seed_from_u64(0x7ab1e);
    let mut best: Option<(usize, Plane)> = None;
    for _ in 0..PLANE_TRIES {
        let i = rng.random_range(0..pts.len());
        let a = pts[i];
        let b = near(i, 0, rng.random_range(4..=LOCAL_SPAN));
        let c = near(
            i,
            rng.random_range(4..=LOCAL_SPAN),
            rng.random_range(-LOCAL_SPAN..=LOCAL_SPAN),
        );
        let n = (b - a).cross(&(c - a));
        if n.norm() < 1e-9 {
            continue;
        }
        let mut n = n.normalize();
        // Toward the camera (at the origin): a point on the plane has n · p < 0.
        if n.dot(&a.coords) > 0.0 {
            n = -n;
        }
        let z = camera.to_world(&a).z;
        if n.dot(&up) < min_cos || z < TABLE_SEARCH_Z_M.0 || z > TABLE_SEARCH_Z_M.1 {
            continue;
        }
        let plane = Plane {
            normal: n,
            offset: n.dot(&a.coords),
        };
        let beat = best.as_ref().map(|(count, _)| *count);
        if let Some(inliers) = plane.inliers(&xs, &ys, &zs, beat) {
            best = Some((inliers, plane));
        }
    }
    best.map(|(count, p)| (p, count))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_inlier_count_by_coordinate_is_the_count_by_height() {
        let plane = Plane {
            normal: Vector3::new(0.1, -0.7, -0.3).normalize(),
            offset: -0.6,
        };
        // Points on a grid around the plane, some exactly at the band's edge.
        let pts: Vec<Point3> = (0..400)
            .map(|i| {
                let (a, b) = ((i % 20) as f64 * 0.05 - 0.5, (i / 20) as f64 * 0.05 - 0.5);
                let on = Point3::new(a, b, 0.0);
                let lift = (i % 7) as f64 * 0.004 - 0.012;
                let h = plane.height(&on);
                on + plane.normal * (lift - h)
            })
            .collect();
        let [xs, ys, zs] = [0, 1, 2].map(|c| pts.iter().map(|p| p[c]).collect::<Vec<f64>>());
        let by_height = pts
            .iter()
            .filter(|p| plane.height(p).abs() < PLANE_BAND_M)
            .count();
        assert_eq!(plane.inliers(&xs, &ys, &zs, None), Some(by_height));
        assert_eq!(plane.inliers(&xs, &ys, &zs, Some(by_height)), None);
        assert!(by_height > 0 && by_height < pts.len());
    }

    /// The z-depth image of `camera`: each pixel's ray (from the eye, its world direction at
    /// unit z-depth) gives the z-depth it meets, or 0 where `meets` says it meets nothing.
    fn depth_of(
        k: &Intrinsics,
        camera: &CameraPose,
        meets: impl Fn(&Vector3, &Vector3) -> Option<f64>,
    ) -> Vec<f32> {
        let eye = camera.world_from_camera.translation.vector;
        let mut depth = vec![0.0f32; (k.width * k.height) as usize];
        for v in 0..k.height {
            for u in 0..k.width {
                let ray =
                    camera.world_from_camera.rotation * k.unproject(u as f64, v as f64, 1.0).coords;
                depth[(v * k.width + u) as usize] = meets(&eye, &ray).map_or(0.0, |t| t as f32);
            }
        }
        depth
    }

    /// A camera 0.59 m above the benchmark table, looking down at it obliquely.
    fn oblique_camera() -> CameraPose {
        CameraPose::looking_at(Point3::new(0.0, 0.0, 0.4), Point3::new(0.7, 0.1, -0.25))
    }

    /// The table `camera` measures in `depth` is at `top_z`.
    fn assert_measured_at(k: &Intrinsics, depth: &[f32], camera: &CameraPose, top_z: f64) {
        let measured = MeasuredTable::measure(k, depth, camera).expect("a table");
        assert!((measured.top_z - top_z).abs() < 1e-6, "{measured:?}");
    }

    /// Where a ray from `eye` along `ray` meets the level plane at world height `z`, as z-depth.
    fn level_at(z: f64, eye: &Vector3, ray: &Vector3) -> Option<f64> {
        (ray.z < -1e-6).then(|| (z - eye.z) / ray.z)
    }

    /// The depth of a level table at world height `top_z` seen by `camera` (0 where a ray
    /// misses it), with a block standing on it.
    fn table_depth(k: &Intrinsics, camera: &CameraPose, top_z: f64) -> Vec<f32> {
        let mut depth = depth_of(k, camera, |eye, ray| level_at(top_z, eye, ray));
        // A block nearer the camera in the middle of the frame.
        for v in 200..280 {
            for u in 280..360 {
                depth[(v * k.width + u) as usize] *= 0.9;
            }
        }
        depth
    }

    #[test]
    fn a_level_table_is_measured_at_its_height() {
        let k = Intrinsics::D415_640X480;
        let camera =
            CameraPose::looking_at(Point3::new(0.0, 0.0, 0.4), Point3::new(0.7, 0.1, -0.25));
        for top_z in [-0.29, -0.19, -0.09] {
            let depth = table_depth(&k, &camera, top_z);
            let measured = MeasuredTable::measure(&k, &depth, &camera).expect("a table");
            assert!(
                (measured.top_z - top_z).abs() < 1e-6,
                "{measured:?} for {top_z}"
            );
            let level = MeasuredTable::level(&camera, top_z);
            assert!((measured.plane.normal - level.plane.normal).norm() < 1e-6);
            assert!((measured.plane.offset - level.plane.offset).abs() < 1e-6);
        }
    }

    #[test]
    fn a_wall_that_fills_most_of_the_frame_is_not_the_table() {
        let (k, camera) = (Intrinsics::D415_640X480, oblique_camera());
        let top_z = -0.19;
        // An upright wall facing the camera 0.35 m ahead, in front of the table's far part.
        let wall = |eye: &Vector3, ray: &Vector3| (ray.x > 1e-6).then(|| (0.35 - eye.x) / ray.x);
        let depth = depth_of(&k, &camera, |eye, ray| {
            match (level_at(top_z, eye, ray), wall(eye, ray)) {
                (Some(t), Some(w)) => Some(t.min(w)),
                (t, w) => t.or(w),
            }
        });
        let on_wall = depth_of(&k, &camera, wall)
            .iter()
            .zip(&depth)
            .filter(|(w, d)| w == d && **d > 0.0)
            .count();
        assert!(
            on_wall * 2 > depth.len(),
            "the wall holds most of the frame"
        );
        assert_measured_at(&k, &depth, &camera, top_z);
    }

    #[test]
    fn the_floor_beyond_the_table_edge_is_not_the_table() {
        let (k, camera) = (Intrinsics::D415_640X480, oblique_camera());
        let (top_z, floor_z, edge_x) = (-0.19, -0.93, 0.45);
        let on_table = |eye: &Vector3, ray: &Vector3| {
            level_at(top_z, eye, ray).filter(|t| eye.x + t * ray.x < edge_x)
        };
        let depth = depth_of(&k, &camera, |eye, ray| {
            on_table(eye, ray).or_else(|| level_at(floor_z, eye, ray))
        });
        let on_table = depth_of(&k, &camera, on_table)
            .iter()
            .filter(|d| **d > 0.0)
            .count();
        let on_floor = depth.iter().filter(|d| **d > 0.0).count() - on_table;
        assert!(on_floor > on_table, "the floor shows more than the table");
        assert_measured_at(&k, &depth, &camera, top_z);
    }

    #[test]
    fn a_frame_without_depth_has_no_table() {
        let k = Intrinsics::D415_640X480;
        let camera =
            CameraPose::looking_at(Point3::new(0.0, 0.0, 0.4), Point3::new(0.7, 0.0, -0.2));
        let depth = vec![0.0f32; (k.width * k.height) as usize];
        assert_eq!(MeasuredTable::measure(&k, &depth, &camera), None);
    }
}
