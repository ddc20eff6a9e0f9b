//! The frame's other objects as the grasp planner must avoid them. The depth camera shows only
//! the near side of an opaque object and almost nothing of a glass one, so each is completed to
//! an upright cylinder (the scenes' objects stand upright): a see-through one from its
//! silhouette on the table ([`silhouette::upright_estimate`]), an opaque bottle, can or mug
//! from its depth points (their largest cluster): as wide as they spread across the view, its
//! axis set back from the nearest of them by that half-width, as tall as the highest. Bowls are
//! left to their depth points: the camera looks into them and sees their far rim.

use crate::geometry::Vector3;
use crate::objects::Category;
use crate::perception::pose::crops::object_cluster;
use crate::perception::pose::silhouette;
use crate::perception::stages::{Estimate, Grounding, Observation};
use crate::stats::sorted_quantile;

/// An opaque object is completed from at least this many of its depth points above the table.
pub const MIN_POINTS: usize = 30;
/// The spread across the view is taken between these quantiles of the points (a stray edge
/// pixel does not widen it).
const SPREAD_QUANTILES: (f64, f64) = (0.02, 0.98);
/// A completed radius stays within this range, metres.
const RADIUS_RANGE: (f64, f64) = (0.01, 0.08);

/// Every object of `objects` completed to an upright cylinder, in the world; an object that
/// cannot be completed (a bowl, too few points, a failed silhouette fit) is left out.
pub fn completed(obs: &Observation, objects: &[Grounding]) -> Vec<Estimate> {
    objects
        .iter()
        .filter_map(|g| {
            if silhouette::depth_share(obs, g) < silhouette::SEE_THROUGH_SHARE {
                silhouette::upright_estimate(obs, g).ok()
            } else if g.category != Category::Bowl {
                from_depth(obs, g)
            } else {
                None
            }
        })
        .collect()
}

/// An opaque object's upright cylinder from its depth points above the table.
fn from_depth(obs: &Observation, g: &Grounding) -> Option<Estimate> {
    // A predicted mask that spills onto a neighbour brings the neighbour's points along, apart
    // from the object's own: the largest cluster is the object.
    let points = object_cluster(obs, g.bbox, g.mask.as_deref());
    if points.len() < MIN_POINTS {
        return None;
    }
    let eye = obs.camera.position().coords;
    let mean = points.iter().sum::<Vector3>() / points.len() as f64;
    let away = Vector3::new(mean.x - eye.x, mean.y - eye.y, 0.0).try_normalize(1e-9)?;
    let across = Vector3::new(-away.y, away.x, 0.0);
    let along_view = quantiles(points.iter().map(|p| (p - eye).dot(&away)).collect());
    let across_view = quantiles(points.iter().map(|p| (p - eye).dot(&across)).collect());
    let radius = ((across_view.1 - across_view.0) / 2.0).clamp(RADIUS_RANGE.0, RADIUS_RANGE.1);
    let table_z = obs.table_z();
    let height = points.iter().map(|p| p.z).fold(f64::MIN, f64::max) - table_z;
    let centre =
        eye + away * (along_view.0 + radius) + across * (across_view.0 + across_view.1) / 2.0;
    Some(silhouette::upright_cylinder(
        [centre.x, centre.y, table_z],
        radius,
        height,
        g.category,
    ))
}

/// The [`SPREAD_QUANTILES`] of `values`.
fn quantiles(mut values: Vec<f64>) -> (f64, f64) {
    values.sort_by(f64::total_cmp);
    (
        sorted_quantile(&values, SPREAD_QUANTILES.0),
        sorted_quantile(&values, SPREAD_QUANTILES.1),
    )
}
