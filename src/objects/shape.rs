//! Category-level shape variation: each category's parameters, drawn from real-world ranges,
//! and the revolution profile (radius over height) they give.
//!
//! Profiles are in the canonical frame before centring: y up from the base at y = 0, radius r
//! from the axis. They start and end on the axis, so that revolving them gives a closed surface.

use super::category::Category;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// A mug handle: a C-shaped bar on the +x side of the body.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Handle {
    /// Height of the upper attachment above the base.
    pub top_y: f64,
    /// Height of the lower attachment above the base.
    pub bottom_y: f64,
    /// Clear gap between the body and the inside of the bar, at its widest.
    pub opening: f64,
    /// Diameter of the bar.
    pub bar: f64,
    /// 0 = round C, 1 = squarer D shape.
    pub squareness: f64,
}

/// One instance's shape.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Shape {
    /// The category.
    pub category: Category,
    /// Total height.
    pub height: f64,
    /// Radius of the widest part of the body.
    pub body_radius: f64,
    /// Radius at the opening (bowls, mugs) or of the neck (bottles); the body radius for cans.
    pub top_radius: f64,
    /// Wall thickness of hollow shapes (0 for solid ones).
    pub wall: f64,
    /// Closed outline from the base centre round to the top centre: (r, y) points.
    pub profile: Vec<[f64; 2]>,
    /// Heights where the outline is the inner wall rather than the outer (hollow shapes).
    pub inner_from: Option<usize>,
    /// Mug handle.
    pub handle: Option<Handle>,
    /// Bottle neck: (radius, start height), for grasping.
    pub neck: Option<[f64; 2]>,
}

fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

/// Draws a shape of `category` from real-world size ranges.
pub fn sample_shape(category: Category, rng: &mut ChaCha8Rng) -> Shape {
    match category {
        Category::Bottle => bottle(rng),
        Category::Bowl => bowl(rng),
        Category::Mug => mug(rng),
        Category::Can => can(rng),
    }
}

/// Smooth step from 0 to 1.
fn ease(t: f64) -> f64 {
    t * t * (3.0 - 2.0 * t)
}

fn bottle(rng: &mut ChaCha8Rng) -> Shape {
    let height = uniform(rng, 0.14, 0.33);
    // Slim bottles (≤ 6 cm) take a body grasp; the rest are held by the neck.
    let body_radius = uniform(rng, 0.024, 0.045).min(0.18 * height + 0.01);
    let neck_radius = uniform(rng, 0.0105, 0.016).min(0.6 * body_radius);
    let neck_len = uniform(rng, 0.12, 0.22) * height;
    let shoulder_len = uniform(rng, 0.12, 0.28) * height;
    let lip = uniform(rng, 0.0015, 0.004);
    let fillet = uniform(rng, 0.003, 0.008);
    let taper = uniform(rng, 0.0, 0.12);
    let body_top = height - neck_len - shoulder_len;
    let mut p = vec![[0.0, 0.0], [body_radius - fillet, 0.0]];
    for i in 1..=3 {
        let a = i as f64 / 3.0 * std::f64::consts::FRAC_PI_2;
        p.push([
            body_radius - fillet * (1.0 - a.sin()),
            fillet * (1.0 - a.cos()),
        ]);
    }
    for i in 1..=4 {
        let t = i as f64 / 4.0;
        let r = body_radius * (1.0 - taper * t * t);
        p.push([r, fillet + (body_top - fillet) * t]);
    }
    let shoulder_start = *p.last().unwrap();
    for i in 1..=8 {
        let t = i as f64 / 8.0;
        p.push([
            shoulder_start[0] + (neck_radius - shoulder_start[0]) * ease(t),
            body_top + shoulder_len * t,
        ]);
    }
    let neck_start = body_top + shoulder_len;
    p.push([neck_radius, height - 0.012]);
    p.push([neck_radius + lip, height - 0.010]);
    p.push([neck_radius + lip, height - 0.002]);
    p.push([neck_radius + lip - 0.002, height]);
    p.push([0.0, height]);
    Shape {
        category: Category::Bottle,
        height,
        body_radius: p.iter().map(|q| q[0]).fold(0.0, f64::max),
        top_radius: neck_radius,
        wall: 0.0,
        profile: p,
        inner_from: None,
        handle: None,
        neck: Some([neck_radius, neck_start]),
    }
}

fn can(rng: &mut ChaCha8Rng) -> Shape {
    let height = uniform(rng, 0.08, 0.17);
    let radius = uniform(rng, 0.025, 0.038);
    let bevel = uniform(rng, 0.003, 0.007);
    let p = vec![
        [0.0, 0.0],
        [radius - bevel, 0.0],
        [radius, bevel],
        [radius, height - bevel],
        [radius - bevel * 0.6, height],
        [0.0, height],
    ];
    Shape {
        category: Category::Can,
        height,
        body_radius: radius,
        top_radius: radius,
        wall: 0.0,
        profile: p,
        inner_from: None,
        handle: None,
        neck: None,
    }
}

/// A hollow outline: outer wall from the foot to the rim, a rounded lip, the inner wall down to
/// the floor. `outer(t)` gives (r, y) for t in 0..1 along the outer wall.
fn hollow_profile(
    outer: impl Fn(f64) -> [f64; 2],
    wall: f64,
    floor: f64,
    steps: usize,
) -> (Vec<[f64; 2]>, usize) {
    let mut p = vec![[0.0, 0.0]];
    let outer_pts: Vec<[f64; 2]> = (0..=steps)
        .map(|i| outer(i as f64 / steps as f64))
        .collect();
    p.extend(&outer_pts);
    let rim = *outer_pts.last().unwrap();
    // The lip: a half round over the wall's thickness.
    for i in 1..4 {
        let a = i as f64 / 4.0 * std::f64::consts::PI;
        p.push([
            rim[0] - wall / 2.0 * (1.0 - a.cos()),
            rim[1] + wall / 2.0 * a.sin(),
        ]);
    }
    let inner_from = p.len();
    for q in outer_pts.iter().rev() {
        if q[1] <= floor + wall {
            break;
        }
        p.push([(q[0] - wall).max(0.0), q[1]]);
    }
    p.push([(outer_pts[0][0] - wall).max(wall), floor]);
    p.push([0.0, floor]);
    (p, inner_from)
}

fn bowl(rng: &mut ChaCha8Rng) -> Shape {
    let rim_radius = uniform(rng, 0.05, 0.12);
    let height = (rim_radius * uniform(rng, 0.38, 0.62)).clamp(0.04, 0.11);
    let foot_radius = rim_radius * uniform(rng, 0.35, 0.55);
    let foot_h = uniform(rng, 0.004, 0.01);
    let wall = uniform(rng, 0.0035, 0.006);
    let flare = uniform(rng, 0.5, 0.9);
    let outer = |t: f64| {
        if t < 0.1 {
            [foot_radius, foot_h * t / 0.1]
        } else {
            let s = (t - 0.1) / 0.9;
            let r = foot_radius
                + (rim_radius - foot_radius) * (s * std::f64::consts::FRAC_PI_2).sin().powf(flare);
            [r, foot_h + (height - wall / 2.0 - foot_h) * s]
        }
    };
    let (profile, inner_from) = hollow_profile(outer, wall, foot_h + wall, 14);
    Shape {
        category: Category::Bowl,
        height,
        body_radius: rim_radius,
        top_radius: rim_radius,
        wall,
        profile,
        inner_from: Some(inner_from),
        handle: None,
        neck: None,
    }
}

fn mug(rng: &mut ChaCha8Rng) -> Shape {
    let height = uniform(rng, 0.075, 0.125);
    let top_radius = uniform(rng, 0.035, 0.05);
    let bottom_radius = top_radius * uniform(rng, 0.85, 1.05);
    let belly = uniform(rng, 0.0, 0.006);
    let wall = uniform(rng, 0.003, 0.006);
    let base = uniform(rng, 0.006, 0.012);
    let outer = |t: f64| {
        let r = bottom_radius
            + (top_radius - bottom_radius) * t
            + belly * (std::f64::consts::PI * t).sin();
        [r, (height - wall / 2.0) * t]
    };
    let (profile, inner_from) = hollow_profile(outer, wall, base, 8);
    let span = uniform(rng, 0.55, 0.75) * height;
    let mid = 0.52 * height;
    let handle = Handle {
        top_y: (mid + span / 2.0).min(height - 0.012),
        bottom_y: (mid - span / 2.0).max(0.012),
        opening: uniform(rng, 0.016, 0.03),
        bar: uniform(rng, 0.008, 0.013),
        squareness: uniform(rng, 0.0, 1.0),
    };
    Shape {
        category: Category::Mug,
        height,
        body_radius: profile.iter().map(|q| q[0]).fold(0.0, f64::max),
        top_radius,
        wall,
        profile,
        inner_from: Some(inner_from),
        handle: Some(handle),
        neck: None,
    }
}

impl Shape {
    /// Outer radius of the body at height `y` (interpolated on the outer outline).
    pub fn outer_radius_at(&self, y: f64) -> f64 {
        let end = self.inner_from.unwrap_or(self.profile.len());
        let outer = &self.profile[..end];
        for w in outer.windows(2) {
            let (a, b) = (w[0], w[1]);
            if (a[1] <= y && y <= b[1]) && b[1] > a[1] {
                return a[0] + (b[0] - a[0]) * (y - a[1]) / (b[1] - a[1]);
            }
        }
        self.body_radius
    }

    /// Centre line of the handle bar in the (x, y) plane, from the top attachment to the bottom.
    pub fn handle_path(&self, samples: usize) -> Vec<[f64; 2]> {
        let Some(h) = self.handle else {
            return Vec::new();
        };
        let yc = (h.top_y + h.bottom_y) / 2.0;
        let b = (h.top_y - h.bottom_y) / 2.0;
        // Body surface at mid-height, the bar's centre line is `opening + bar/2` beyond it.
        let reach = h.opening + h.bar / 2.0;
        (0..=samples)
            .map(|i| {
                let th = std::f64::consts::PI * i as f64 / samples as f64;
                // Superellipse: squareness flattens the C towards a D.
                let e = 2.0 / (1.0 + h.squareness);
                let s = th.sin().signum() * th.sin().abs().powf(e);
                let c = th.cos().signum() * th.cos().abs().powf(e);
                let y = yc + b * c;
                // Start slightly inside the wall so the bar joins it.
                let root = self.outer_radius_at(y) - h.bar * 0.3;
                [root + (reach + h.bar * 0.3) * s, y]
            })
            .collect()
    }
}
