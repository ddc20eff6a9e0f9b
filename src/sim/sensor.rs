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
}

impl DepthSensor {
    /// The D415-like defaults with the given seed.
    pub fn d415(seed: u64) -> DepthSensor {
        DepthSensor {
            seed,
            edge_jump_m: 0.02,
            edge_dropout: 0.6,
            transparent_return: 0.2,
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
                out[i] = (z + noise * axial_sigma(z)) as f32;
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

    #[test]
    fn axial_sigma_is_about_1_5_mm_at_0_8_m() {
        let s = axial_sigma(0.8);
        assert!((s - 0.00151).abs() < 0.00002, "σ {s}");
    }
}
