//! A seeded model of the D415's depth errors, applied to a rendered (exact) depth image.

use super::render::Frame;
use mujoco_rs::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// Stereo matching error of the D415, in pixels (Intel's depth-quality figure, ~0.08 px).
pub const SUBPIXEL_ERROR_PX: f64 = 0.08;
/// D415 stereo baseline, metres.
pub const BASELINE_M: f64 = 0.055;
/// Depth focal length at 640×480, pixels.
pub const FOCAL_PX: f64 = 615.0;

/// Axial (z) noise σ in metres at depth `z`: z²·subpixel / (focal·baseline), ≈1.5 mm at 0.8 m.
pub fn axial_sigma(z: f64) -> f64 {
    z * z * SUBPIXEL_ERROR_PX / (FOCAL_PX * BASELINE_M)
}

/// The depth sensor model: axial noise, missing returns at depth edges and on glass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepthSensor {
    /// Seed of every random draw the model makes.
    pub seed: u64,
    /// A neighbour this much nearer or farther (metres) makes a pixel a depth edge.
    pub edge_jump_m: f64,
    /// Probability that a pixel on a depth edge returns nothing.
    pub edge_dropout: f64,
    /// Probability that a ray hitting a transparent surface returns any depth at all.
    pub transparent_return: f64,
    /// The axial noise's σ as a multiple of the D415's.
    pub noise_scale: f64,
    /// Probability that a dark pixel (luminance below [`DARK_LUMINANCE`]) returns nothing, as
    /// stereo matching fails on surfaces without texture or light.
    pub dark_dropout: f64,
    /// Reported depths are multiples of this, metres (0: as measured).
    pub quantisation_m: f64,
}

/// A pixel darker than this (0–255 luminance) counts as dark for [`DepthSensor::dark_dropout`].
pub const DARK_LUMINANCE: f64 = 70.0;

impl DepthSensor {
    /// The D415-like defaults with the given seed.
    pub fn d415(seed: u64) -> DepthSensor {
        DepthSensor {
            seed,
            edge_jump_m: 0.02,
            edge_dropout: 0.6,
            transparent_return: 0.2,
            noise_scale: 1.0,
            dark_dropout: 0.0,
            quantisation_m: 0.0,
        }
    }

    /// The depth the sensor reports for `frame` (0 = no return).
    ///
    /// `transparent[g]` says whether geom `g` is see-through; its pixels mostly return nothing,
    /// and the few that do return the surface behind the glass (MuJoCo draws transparent geoms
    /// without writing depth, so the rendered depth there already is that surface).
    pub fn measure(&self, frame: &Frame, transparent: &[bool]) -> Vec<f32> {
        let k = frame.intrinsics;
        let (w, h) = (k.width as usize, k.height as usize);
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut out = vec![0.0f32; w * h];
        for v in 0..h {
            for u in 0..w {
                let i = v * w + u;
                let z = frame.depth_m[i] as f64;
                // Every pixel draws the same numbers whatever it shows, so one pixel's fate never
                // shifts another's noise.
                let noise: f64 = rng.sample(StandardNormal);
                let edge_draw: f64 = rng.random();
                let glass_draw: f64 = rng.random();
                // Drawn only by a sensor that drops dark pixels, so that the D415's images stay
                // the ones every reference was made with.
                let dark_draw: f64 = if self.dark_dropout > 0.0 {
                    rng.random()
                } else {
                    1.0
                };
                if z <= 0.0 {
                    continue;
                }
                let g = frame.geom[i];
                if g >= 0
                    && transparent.get(g as usize).copied().unwrap_or(false)
                    && glass_draw >= self.transparent_return
                {
                    continue;
                }
                if edge_draw < self.edge_dropout && self.is_depth_edge(&frame.depth_m, w, h, u, v) {
                    continue;
                }
                if dark_draw < self.dark_dropout
                    && luminance(&frame.rgb[3 * i..3 * i + 3]) < DARK_LUMINANCE
                {
                    continue;
                }
                let measured = z + noise * self.noise_scale * axial_sigma(z);
                out[i] = if self.quantisation_m > 0.0 {
                    ((measured / self.quantisation_m).round() * self.quantisation_m) as f32
                } else {
                    measured as f32
                };
            }
        }
        out
    }

    fn is_depth_edge(&self, depth: &[f32], w: usize, h: usize, u: usize, v: usize) -> bool {
        let z = depth[v * w + u];
        let neighbours = [
            (u.wrapping_sub(1), v),
            (u + 1, v),
            (u, v.wrapping_sub(1)),
            (u, v + 1),
        ];
        neighbours
            .into_iter()
            .filter(|&(x, y)| x < w && y < h)
            .any(|(x, y)| (depth[y * w + x] - z).abs() as f64 > self.edge_jump_m)
    }
}

/// Rec. 601 luma of an RGB pixel, 0–255.
fn luminance(rgb: &[u8]) -> f64 {
    0.299 * f64::from(rgb[0]) + 0.587 * f64::from(rgb[1]) + 0.114 * f64::from(rgb[2])
}

/// Per geom of `model`, whether it is see-through (its colour or material has alpha < 1).
pub fn transparent_geoms(model: &MjModel) -> Vec<bool> {
    let rgba = model.geom_rgba();
    let matid = model.geom_matid();
    let mat_rgba = model.mat_rgba();
    (0..rgba.len())
        .map(|g| {
            let alpha = match matid[g] {
                m if m >= 0 => mat_rgba[m as usize][3],
                _ => rgba[g][3],
            };
            alpha < 0.999
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat wall at 0.8 m, 40×30 pixels, the left half black and the right half white.
    fn wall() -> Frame {
        let (w, h) = (40u32, 30u32);
        let n = (w * h) as usize;
        let pose = crate::geometry::CameraPose::looking_at(
            crate::geometry::Point3::new(0.0, 0.0, 1.0),
            crate::geometry::Point3::new(0.5, 0.0, 0.0),
        );
        let rgb = (0..n)
            .flat_map(|i| {
                let v = if (i as u32 % w) < w / 2 { 10u8 } else { 240 };
                [v, v, v]
            })
            .collect();
        Frame {
            intrinsics: crate::geometry::Intrinsics {
                width: w,
                height: h,
                fx: 40.0,
                fy: 40.0,
                cx: 20.0,
                cy: 15.0,
            },
            rgb,
            depth_m: vec![0.8; n],
            instance: vec![super::super::render::NO_INSTANCE; n],
            geom: vec![-1; n],
            camera: pose,
            camera_actual: pose,
        }
    }

    fn spread(depths: &[f32]) -> f64 {
        let valid: Vec<f64> = depths
            .iter()
            .filter(|z| **z > 0.0)
            .map(|z| f64::from(*z))
            .collect();
        let mean = valid.iter().sum::<f64>() / valid.len() as f64;
        (valid.iter().map(|z| (z - mean).powi(2)).sum::<f64>() / valid.len() as f64).sqrt()
    }

    #[test]
    fn the_d415_s_noise_on_a_flat_wall_is_its_axial_sigma() {
        let d415 = DepthSensor::d415(5).measure(&wall(), &[]);
        assert!(d415.iter().all(|z| *z > 0.0), "a flat wall has no edges");
        let s = spread(&d415);
        assert!(
            (s - axial_sigma(0.8)).abs() < 0.3 * axial_sigma(0.8),
            "σ {s}"
        );
    }

    #[test]
    fn noise_scales_dark_pixels_drop_and_depths_quantise() {
        let frame = wall();
        let noisy = DepthSensor {
            noise_scale: 4.0,
            ..DepthSensor::d415(5)
        }
        .measure(&frame, &[]);
        assert!((spread(&noisy) / axial_sigma(0.8) - 4.0).abs() < 1.0);

        let dark = DepthSensor {
            dark_dropout: 0.5,
            ..DepthSensor::d415(5)
        }
        .measure(&frame, &[]);
        let missing = |left: bool| {
            dark.iter()
                .enumerate()
                .filter(|(i, z)| ((*i as u32 % 40) < 20) == left && **z == 0.0)
                .count()
        };
        assert_eq!(missing(false), 0, "white pixels always return");
        assert!(
            (200..400).contains(&missing(true)),
            "{} of 600 dark pixels",
            missing(true)
        );

        let coarse = DepthSensor {
            quantisation_m: 0.01,
            ..DepthSensor::d415(5)
        }
        .measure(&frame, &[]);
        assert!(
            coarse
                .iter()
                .all(|z| ((f64::from(*z) / 0.01) - (f64::from(*z) / 0.01).round()).abs() < 1e-3)
        );
    }

    #[test]
    fn axial_sigma_is_about_1_5_mm_at_0_8_m() {
        let s = axial_sigma(0.8);
        assert!((s - 0.00151).abs() < 0.00002, "σ {s}");
    }
}
