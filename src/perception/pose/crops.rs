//! Stage 2's point crops at run time, in one place: the depth inside a grounded box or mask,
//! back-projected to the camera frame; the even point draws the networks take; the
//! normalisation of their inputs; and the meaning of the estimator's outputs. Training
//! (dataset/, train/) builds on these and adds its own augmentation.

use crate::geometry::{
    Intrinsics, PixelRect, Point3, Pose, Vector3, backproject_indexed, in_largest_cluster,
    largest_cluster,
};
use crate::perception::stages::Observation;

/// Points this close above the table top are the table (noise included), metres.
pub const TABLE_BAND_M: f64 = 0.01;
/// Clustering voxel: points in touching voxels of this size are one object, metres.
pub const CLUSTER_VOXEL_M: f64 = 0.01;

/// Points per segmentation crop.
pub const SEG_POINTS: usize = 512;
/// Object points given to the pose estimator.
pub const POSE_POINTS: usize = 256;
/// Networks see points as (p − centroid) × this (metres → decimetres, values near 1).
pub const POINT_SCALE: f32 = 10.0;

/// How a crop is cut from the image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CropKind {
    /// The 2D box.
    Bbox,
    /// The mask.
    Mask,
}

impl CropKind {
    /// The name on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            CropKind::Bbox => "bbox",
            CropKind::Mask => "mask",
        }
    }
}

/// The valid depth pixels of `rect` (only those of `mask`, if given), back-projected: each
/// with its row-major pixel index and its camera-frame point.
pub fn crop_pixels(
    k: &Intrinsics,
    depth_m: &[f32],
    rect: PixelRect,
    mask: Option<&[bool]>,
) -> Vec<(usize, Point3)> {
    backproject_indexed(k, depth_m, rect, |i| mask.is_none_or(|m| m[i]))
}

/// The camera-frame points of a crop (see [`crop_pixels`]).
pub fn crop_points(
    k: &Intrinsics,
    depth_m: &[f32],
    rect: PixelRect,
    mask: Option<&[bool]>,
) -> Vec<Point3> {
    crop_pixels(k, depth_m, rect, mask)
        .into_iter()
        .map(|(_, p)| p)
        .collect()
}

/// The crop's depth points above the table (the table as measured, `perception::table`:
/// points within [`TABLE_BAND_M`] of its top are it), in the world, each with its row-major
/// pixel index.
pub fn points_above_table(
    obs: &Observation,
    rect: PixelRect,
    mask: Option<&[bool]>,
) -> Vec<(usize, Vector3)> {
    crop_pixels(&obs.intrinsics, obs.depth_m, rect, mask)
        .into_iter()
        .map(|(i, p)| (i, obs.camera.to_world(&p).coords))
        .filter(|(_, p)| above_table(p, obs.table_z()))
        .collect()
}

/// Whether world point `p` lies above the table top at `table_z` by more than [`TABLE_BAND_M`].
fn above_table(p: &Vector3, table_z: f64) -> bool {
    p.z > table_z + TABLE_BAND_M
}

/// Of [`points_above_table`], the largest cluster of [`CLUSTER_VOXEL_M`] voxels: the object's
/// own, without a neighbour the crop takes in.
pub fn object_cluster(obs: &Observation, rect: PixelRect, mask: Option<&[bool]>) -> Vec<Vector3> {
    let above: Vec<Vector3> = points_above_table(obs, rect, mask)
        .into_iter()
        .map(|(_, p)| p)
        .collect();
    largest_cluster(&above, CLUSTER_VOXEL_M)
}

/// Fewest points of a mask crop's largest cluster for [`mask_crop_points`] to keep it alone.
const MIN_CLUSTER_POINTS: usize = 30;

/// The camera-frame points of a mask crop, less those above the table outside the largest
/// cluster of them ([`object_cluster`]'s): a predicted mask that strays onto a neighbour would
/// give stage 2 the neighbour's points too. The table's own points stay, as in training.
pub fn mask_crop_points(obs: &Observation, rect: PixelRect, mask: &[bool]) -> Vec<Point3> {
    let pixels = crop_pixels(&obs.intrinsics, obs.depth_m, rect, Some(mask));
    let world: Vec<Vector3> = pixels
        .iter()
        .map(|(_, p)| obs.camera.to_world(p).coords)
        .collect();
    let above: Vec<usize> = (0..world.len())
        .filter(|&n| above_table(&world[n], obs.table_z()))
        .collect();
    let above_points: Vec<Vector3> = above.iter().map(|&n| world[n]).collect();
    let members = in_largest_cluster(&above_points, CLUSTER_VOXEL_M);
    if members.iter().filter(|m| **m).count() < MIN_CLUSTER_POINTS {
        return pixels.into_iter().map(|(_, p)| p).collect();
    }
    let mut keep = vec![true; pixels.len()];
    for (&n, member) in above.iter().zip(members) {
        keep[n] = member;
    }
    pixels
        .into_iter()
        .zip(keep)
        .filter(|(_, k)| *k)
        .map(|((_, p), _)| p)
        .collect()
}

/// Evenly spread indices (deterministic, for inference).
pub fn spread_indices(n: usize, count: usize) -> Vec<usize> {
    if n == 0 {
        return Vec::new();
    }
    (0..count).map(|i| i * n / count % n).collect()
}

/// The centroid of points.
pub fn centroid(points: &[Point3]) -> Point3 {
    let n = points.len().max(1) as f64;
    Point3::from(
        points
            .iter()
            .map(|p| p.coords)
            .sum::<nalgebra::Vector3<f64>>()
            / n,
    )
}

/// Points as the networks take them: `(p − centre) × POINT_SCALE`, flattened x, y, z.
pub fn normalise(points: &[Point3], centre: &Point3) -> Vec<f32> {
    points
        .iter()
        .flat_map(|p| {
            let d = (p - centre) * POINT_SCALE as f64;
            [d.x as f32, d.y as f32, d.z as f32]
        })
        .collect()
}

/// The estimator's regression target for an object at `pose` (camera from canonical) of `size`,
/// whose points were centred on `centre`: canonical y axis, x axis, translation offset (scaled)
/// and size (scaled).
pub fn pose_target(pose: &Pose, size: &[f64; 3], centre: &Point3) -> [f32; 12] {
    let r = pose.rotation.to_rotation_matrix();
    let y = r.matrix().column(1);
    let x = r.matrix().column(0);
    let t = (pose.translation.vector - centre.coords) * POINT_SCALE as f64;
    let s = size.map(|v| v * POINT_SCALE as f64);
    [
        y[0] as f32,
        y[1] as f32,
        y[2] as f32,
        x[0] as f32,
        x[1] as f32,
        x[2] as f32,
        t.x as f32,
        t.y as f32,
        t.z as f32,
        s[0] as f32,
        s[1] as f32,
        s[2] as f32,
    ]
}

/// The pose and size an estimator output means (the inverse of [`pose_target`]): rotation by
/// Gram–Schmidt from the predicted y and x axes.
pub fn pose_from_output(out: &[f32], centre: &Point3) -> (Pose, [f64; 3]) {
    use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
    let y = Vector3::new(out[0] as f64, out[1] as f64, out[2] as f64);
    let y = if y.norm() > 1e-9 {
        y.normalize()
    } else {
        Vector3::y()
    };
    let x_raw = Vector3::new(out[3] as f64, out[4] as f64, out[5] as f64);
    let mut x = x_raw - y * x_raw.dot(&y);
    if x.norm() < 1e-9 {
        x = y.cross(&Vector3::z());
        if x.norm() < 1e-9 {
            x = y.cross(&Vector3::x());
        }
    }
    let x = x.normalize();
    let z = x.cross(&y);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    let scale = POINT_SCALE as f64;
    let t = centre.coords + Vector3::new(out[6] as f64, out[7] as f64, out[8] as f64) / scale;
    let size = [
        out[9] as f64 / scale,
        out[10] as f64 / scale,
        out[11] as f64 / scale,
    ]
    .map(|v| v.max(0.005));
    (
        Pose::from_parts(
            Translation3::from(t),
            UnitQuaternion::from_rotation_matrix(&r),
        ),
        size,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::TABLE;

    #[test]
    fn pose_target_and_output_invert_each_other() {
        let pose = Pose::from_parts(
            nalgebra::Translation3::new(0.1, -0.05, 0.8),
            nalgebra::UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1),
        );
        let centre = Point3::new(0.09, -0.04, 0.79);
        let size = [0.08, 0.2, 0.08];
        let (back, s) = pose_from_output(&pose_target(&pose, &size, &centre), &centre);
        assert!((back.translation.vector - pose.translation.vector).norm() < 1e-6);
        assert!(back.rotation.angle_to(&pose.rotation) < 1e-6);
        assert!((s[1] - 0.2).abs() < 1e-6);
    }

    #[test]
    fn a_mask_crop_keeps_only_masked_pixels_with_depth() {
        let k = Intrinsics {
            width: 3,
            height: 2,
            ..Intrinsics::D415_640X480
        };
        let mut depth = vec![0.5f32; 6];
        depth[1] = 0.0;
        let mask = [true, true, false, false, true, true];
        let got: Vec<usize> = crop_pixels(&k, &depth, PixelRect::full(&k), Some(&mask))
            .into_iter()
            .map(|(i, _)| i)
            .collect();
        assert_eq!(got, vec![0, 4, 5]);
        assert_eq!(crop_points(&k, &depth, PixelRect::full(&k), None).len(), 5);
    }

    #[test]
    fn a_mask_crop_drops_a_neighbour_it_strays_onto_and_keeps_the_table() {
        let k = Intrinsics {
            width: 64,
            height: 48,
            fx: 60.0,
            fy: 60.0,
            cx: 31.5,
            cy: 23.5,
        };
        let eye = Point3::new(0.0, 0.0, TABLE.top_z + 0.5);
        let camera =
            crate::geometry::CameraPose::looking_at(eye, Point3::new(0.1, 0.0, TABLE.top_z));
        // Heights above the table seen at each pixel: an object's top (100 pixels) and, far
        // from it, a patch of a neighbour (9 pixels); the table elsewhere.
        let height = |u: usize, v: usize| match (u, v) {
            (20..30, 15..25) => 0.10,
            (50..53, 5..8) => 0.05,
            _ => 0.0,
        };
        let depth: Vec<f32> = (0..64 * 48)
            .map(|i| {
                let (u, v) = (i % 64, i / 64);
                let ray =
                    camera.world_from_camera.rotation * k.unproject(u as f64, v as f64, 1.0).coords;
                ((TABLE.top_z + height(u, v) - eye.z) / ray.z) as f32
            })
            .collect();
        let obs = Observation {
            rgb: &[],
            depth_m: &depth,
            intrinsics: k,
            camera,
            instruction: "",
            table: Some(crate::perception::table::MeasuredTable::level(
                &camera,
                TABLE.top_z,
            )),
        };
        let mask = vec![true; 64 * 48];
        let got = mask_crop_points(&obs, PixelRect::full(&k), &mask);
        assert_eq!(got.len(), 64 * 48 - 9);
        let highest = got
            .iter()
            .map(|p| camera.to_world(p).z - TABLE.top_z)
            .fold(0.0, f64::max);
        assert!((highest - 0.10).abs() < 1e-6, "{highest}");
        // Without a cluster big enough to be an object, every point stays.
        let small = |i: usize| (50..53).contains(&(i % 64)) && (5..8).contains(&(i / 64));
        let mask: Vec<bool> = (0..64 * 48).map(small).collect();
        assert_eq!(mask_crop_points(&obs, PixelRect::full(&k), &mask).len(), 9);
    }
}
