//! A mug's rim as the depth camera sees it. The estimate gives a mug's box, whose width is the
//! body at its widest; a barrel-shaped or tapered mug's rim lies up to 6 mm inside that, and a
//! pinch placed from the box alone then lands a finger on the rim's top. The camera, looking
//! down, sees the rim's whole ring: a circle fitted to the highest points is where the wall is.

use crate::geometry::Vector3;
use crate::perception::pose::crops::object_cluster;
use crate::perception::stages::{Estimate, Grounding, Observation};
use crate::stats::sorted_quantile;

/// Points within this of the highest one belong to the rim, metres.
pub const RIM_BAND_M: f64 = 0.006;
/// The highest point is this quantile of the heights (one noisy pixel does not set it).
const TOP_QUANTILE: f64 = 0.98;
/// The circle is fitted to at least this many rim points.
pub const MIN_RIM_POINTS: usize = 40;
/// Only points within this of the estimate's outer radius from its axis are the mug's, metres
/// (a learned estimate's axis may be 3 cm off).
const NEAR_AXIS_M: f64 = 0.03;
/// After a first fit, points farther than this from the circle (the handle, a neighbour's
/// edge) are dropped and the circle fitted again, metres.
const RESIDUAL_M: f64 = 0.004;
/// The fit is believed only when its centre lies this close to the estimate's axis, metres…
const MAX_SHIFT_M: f64 = 0.035;
/// …and its radius is within this share of the estimate's outer radius (a learned estimate's
/// size may be 15% short).
const RADIUS_SHARE: (f64, f64) = (0.6, 1.2);
/// The estimate's axis must be this close to vertical (cosine) for its rim to be a level ring.
const UPRIGHT_COS: f64 = 0.97;

/// The circle through the middle of a rim's wall, level, in the world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RimCircle {
    /// Centre (x, y); z is the estimate's.
    pub centre: [f64; 2],
    /// Radius, metres.
    pub radius: f64,
}

/// The rim of the grounded mug `g`, estimated as `e` whose body axis passes through `axis` (a
/// world point) with outer radius `outer`, from the depth points of its crop; `None` when the
/// points do not show a ring that agrees with the estimate.
pub fn seen_rim(
    obs: &Observation,
    g: &Grounding,
    e: &Estimate,
    axis: Vector3,
    outer: f64,
) -> Option<RimCircle> {
    let up = e.pose.rotation * Vector3::y();
    if up.z < UPRIGHT_COS {
        return None;
    }
    let near: Vec<Vector3> = object_cluster(obs, g.bbox, g.mask.as_deref())
        .into_iter()
        .filter(|p| (p.xy() - axis.xy()).norm() < outer + NEAR_AXIS_M)
        .collect();
    let ring = top_band(&near)?;
    let first = fit_circle(&ring)?;
    let kept: Vec<[f64; 2]> = ring
        .iter()
        .copied()
        .filter(|p| (distance(p, &first.centre) - first.radius).abs() < RESIDUAL_M)
        .collect();
    if kept.len() < MIN_RIM_POINTS {
        return None;
    }
    let circle = fit_circle(&kept)?;
    let shift = distance(&circle.centre, &[axis.x, axis.y]);
    let share = circle.radius / outer;
    (shift < MAX_SHIFT_M && (RADIUS_SHARE.0..=RADIUS_SHARE.1).contains(&share)).then_some(circle)
}

/// The (x, y) of the points within [`RIM_BAND_M`] of the highest, if there are enough.
fn top_band(points: &[Vector3]) -> Option<Vec<[f64; 2]>> {
    if points.len() < MIN_RIM_POINTS {
        return None;
    }
    let mut heights: Vec<f64> = points.iter().map(|p| p.z).collect();
    heights.sort_by(f64::total_cmp);
    let top = sorted_quantile(&heights, TOP_QUANTILE);
    let ring: Vec<[f64; 2]> = points
        .iter()
        .filter(|p| p.z > top - RIM_BAND_M)
        .map(|p| [p.x, p.y])
        .collect();
    (ring.len() >= MIN_RIM_POINTS).then_some(ring)
}

fn distance(a: &[f64; 2], b: &[f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The least-squares circle through `points` (Kåsa's algebraic fit: x² + y² + Dx + Ey + F = 0
/// solved linearly, about the points' mean for conditioning).
pub fn fit_circle(points: &[[f64; 2]]) -> Option<RimCircle> {
    let n = points.len() as f64;
    let mean = points
        .iter()
        .fold([0.0, 0.0], |m, p| [m[0] + p[0] / n, m[1] + p[1] / n]);
    let mut a = nalgebra::Matrix3::<f64>::zeros();
    let mut b = nalgebra::Vector3::<f64>::zeros();
    for p in points {
        let (x, y) = (p[0] - mean[0], p[1] - mean[1]);
        let row = nalgebra::Vector3::new(x, y, 1.0);
        a += row * row.transpose();
        b -= row * (x * x + y * y);
    }
    let s = a.lu().solve(&b)?;
    let (cx, cy) = (-s[0] / 2.0, -s[1] / 2.0);
    let r2 = cx * cx + cy * cy - s[2];
    (r2 > 0.0 && r2.is_finite()).then(|| RimCircle {
        centre: [cx + mean[0], cy + mean[1]],
        radius: r2.sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_circle_is_recovered_from_a_noisy_arc() {
        let mut rng = 12345u64;
        let mut noise = || {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((rng >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 0.002
        };
        let points: Vec<[f64; 2]> = (0..200)
            .map(|i| {
                let t = i as f64 / 200.0 * 4.0;
                [
                    0.6 + 0.04 * t.cos() + noise(),
                    -0.2 + 0.04 * t.sin() + noise(),
                ]
            })
            .collect();
        let c = fit_circle(&points).unwrap();
        assert!(distance(&c.centre, &[0.6, -0.2]) < 0.002, "{c:?}");
        assert!((c.radius - 0.04).abs() < 0.002, "{c:?}");
    }

    #[test]
    fn points_on_a_line_give_no_circle_or_a_huge_one() {
        let points: Vec<[f64; 2]> = (0..50).map(|i| [i as f64 * 0.001, 0.0]).collect();
        assert!(fit_circle(&points).is_none_or(|c| c.radius > 1.0));
    }
}
