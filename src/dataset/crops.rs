//! Point crops as the paper makes them: the depth inside a grounded box (randomly expanded, for
//! training) or a mask (randomly dilated), back-projected, optionally noised (σ = 1 mm per
//! axis), sampled to a fixed count and labelled object/background per point. Also the
//! normalisation the networks take their points in, in one place.

use crate::geometry::{Intrinsics, PixelRect, Point3, Pose};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Points per segmentation crop.
pub const SEG_POINTS: usize = 512;
/// Object points given to the pose estimator.
pub const POSE_POINTS: usize = 256;
/// Networks see points as (p − centroid) × this (metres → decimetres, values near 1).
pub const POINT_SCALE: f32 = 10.0;
/// Training noise per axis, metres (the paper's σ = 1 mm).
pub const NOISE_SIGMA_M: f64 = 0.001;
/// Instances less visible than this are cut into neither training nor evaluation crops.
pub const MIN_CROP_VISIBLE: f64 = 0.25;

/// How a crop is cut from the image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CropKind {
    /// The 2D box.
    Bbox,
    /// The mask.
    Mask,
}

/// A crop: points in the camera frame and, for training, whether each is on the object.
#[derive(Clone, Debug, PartialEq)]
pub struct Crop {
    /// Points in the camera frame, metres.
    pub points: Vec<Point3>,
    /// Per point: on the object (ground truth, when known).
    pub labels: Vec<bool>,
}

/// Back-projects the depth pixels of `rect` (or of `mask` if given) into a crop, labelling each
/// point by `truth` (the object's pixels) when given.
pub fn cut(
    k: &Intrinsics,
    depth_m: &[f32],
    rect: PixelRect,
    mask: Option<&[bool]>,
    truth: Option<&[bool]>,
) -> Crop {
    let rect = rect.clipped(k);
    let mut points = Vec::new();
    let mut labels = Vec::new();
    for v in rect.y0..rect.y1 {
        for u in rect.x0..rect.x1 {
            let i = v as usize * k.width as usize + u as usize;
            if mask.is_some_and(|m| !m[i]) {
                continue;
            }
            let z = depth_m[i];
            if z > 0.0 && z.is_finite() {
                points.push(k.unproject(u as f64, v as f64, z as f64));
                labels.push(truth.is_some_and(|t| t[i]));
            }
        }
    }
    Crop { points, labels }
}

/// A box grown by a random factor in 1–`grow` and shifted by up to `shift` of its size (the
/// paper's strategy 1).
pub fn expanded_box(b: PixelRect, grow: f64, shift: f64, rng: &mut ChaCha8Rng) -> PixelRect {
    let (w, h) = ((b.x1 - b.x0) as f64, (b.y1 - b.y0) as f64);
    let f = rng.random_range(1.0..grow.max(1.0 + 1e-9));
    let (cx, cy) = (
        (b.x0 + b.x1) as f64 / 2.0 + rng.random_range(-shift..=shift) * w,
        (b.y0 + b.y1) as f64 / 2.0 + rng.random_range(-shift..=shift) * h,
    );
    PixelRect {
        x0: (cx - f * w / 2.0).max(0.0) as u32,
        y0: (cy - f * h / 2.0).max(0.0) as u32,
        x1: (cx + f * w / 2.0).max(1.0) as u32,
        y1: (cy + f * h / 2.0).max(1.0) as u32,
    }
}

/// A mask dilated by `radius` pixels (square neighbourhood; the paper's strategy 2).
pub fn dilated(mask: &[bool], k: &Intrinsics, radius: u32) -> Vec<bool> {
    let (w, h) = (k.width as i64, k.height as i64);
    let r = radius as i64;
    // Separable: rows, then columns.
    let mut rows = vec![false; mask.len()];
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            rows[i] = (x - r..=x + r).any(|xx| xx >= 0 && xx < w && mask[(y * w + xx) as usize]);
        }
    }
    let mut out = vec![false; mask.len()];
    for y in 0..h {
        for x in 0..w {
            out[(y * w + x) as usize] =
                (y - r..=y + r).any(|yy| yy >= 0 && yy < h && rows[(yy * w + x) as usize]);
        }
    }
    out
}

/// Adds Gaussian noise of σ per axis.
pub fn add_noise(crop: &mut Crop, sigma: f64, rng: &mut ChaCha8Rng) {
    let n = Normal::new(0.0, sigma).expect("σ > 0");
    for p in &mut crop.points {
        p.x += n.sample(rng);
        p.y += n.sample(rng);
        p.z += n.sample(rng);
    }
}

/// Indices of `count` points of `n`: all of them in a random order repeated as needed, so every
/// point is used before any twice.
pub fn sample_indices(n: usize, count: usize, rng: &mut ChaCha8Rng) -> Vec<usize> {
    let mut out = Vec::with_capacity(count);
    while out.len() < count && n > 0 {
        let mut round: Vec<usize> = (0..n).collect();
        rand::seq::SliceRandom::shuffle(round.as_mut_slice(), rng);
        out.extend(round.into_iter().take(count - out.len()));
    }
    out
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
    use rand::SeedableRng;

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
    fn dilation_grows_a_pixel_into_a_square() {
        let k = Intrinsics {
            width: 5,
            height: 5,
            ..Intrinsics::D415_640X480
        };
        let mut m = vec![false; 25];
        m[12] = true;
        assert_eq!(dilated(&m, &k, 1).iter().filter(|&&b| b).count(), 9);
    }

    #[test]
    fn sampling_uses_every_point_before_repeating() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut idx = sample_indices(5, 10, &mut rng);
        idx[..5].sort();
        assert_eq!(&idx[..5], &[0, 1, 2, 3, 4]);
    }
}
