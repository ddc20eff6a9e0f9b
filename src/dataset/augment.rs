//! Training crops as the paper makes them, on top of stage 2's run-time crops
//! ([`crate::perception::pose::crops`]): the ground-truth box randomly expanded (strategy 1) or the
//! mask randomly dilated (strategy 2), points labelled object/background, Gaussian noise
//! (σ = 1 mm per axis) and random point draws.

use crate::geometry::{Intrinsics, PixelRect, Point3};
use crate::perception::pose::crops::crop_pixels;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Training noise per axis, metres (the paper's σ = 1 mm).
pub const NOISE_SIGMA_M: f64 = 0.001;
/// Instances less visible than this are cut into neither training nor evaluation crops.
pub const MIN_CROP_VISIBLE: f64 = 0.25;

/// A labelled crop: points in the camera frame and whether each is on the object.
#[derive(Clone, Debug, PartialEq)]
pub struct Crop {
    /// Points in the camera frame, metres.
    pub points: Vec<Point3>,
    /// Per point: on the object (ground truth).
    pub labels: Vec<bool>,
}

/// The crop of `rect` (or of `mask` if given), each point labelled by `truth` (the object's
/// pixels).
pub fn labelled_crop(
    k: &Intrinsics,
    depth_m: &[f32],
    rect: PixelRect,
    mask: Option<&[bool]>,
    truth: &[bool],
) -> Crop {
    let (labels, points) = crop_pixels(k, depth_m, rect, mask)
        .into_iter()
        .map(|(i, p)| (truth[i], p))
        .unzip();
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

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
