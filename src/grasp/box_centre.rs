//! The naive 2D baseline: a top-down grasp at the back-projected centre of the 2D box, the
//! fingers closing across the box's short image axis, the arm chosen by the box's width in
//! metres, and no check of anything. It shows what a box alone is worth; the fair INGRESS-style
//! planner is [`super::ingress`].

use super::six_dof::{Candidate, plan_motion};
use super::{Feature, GraspPlan, GraspPlanner, MIN_GRIP_HEIGHT_M, PlanError, PlanInput};
use crate::geometry::Vector3;
use crate::perception::stages::box_centre_point;
use crate::robot::grip::top_down;
use crate::robot::{Arm, DampedLeastSquares, opening_range};

/// The grip site goes this far below the visible surface at the box centre, so that the pads
/// close around what is seen there (metres).
pub const BELOW_SURFACE_M: f64 = 0.015;

/// The box-centre top-down baseline.
#[derive(Clone, Debug, Default)]
pub struct BoxCentrePlanner {
    solver: DampedLeastSquares,
}

impl GraspPlanner for BoxCentrePlanner {
    fn plan(&self, input: &PlanInput) -> Result<GraspPlan, PlanError> {
        let obs = input.observation;
        let bbox = &input.grounding.bbox;
        let centre = box_centre_point(obs, bbox).ok_or(PlanError::MissingInput {
            planner: "box-centre",
            what: "depth inside the box centre",
        })?;
        let depth = obs.camera.to_camera(&centre.into()).z;
        let (w, h) = ((bbox.x1 - bbox.x0) as f64, (bbox.y1 - bbox.y0) as f64);
        let short_px = w.min(h);
        let width_m = short_px * depth / obs.intrinsics.fx;
        let arm = if opening_range(Arm::Left).fits(width_m) {
            Arm::Left
        } else {
            Arm::Right
        };
        // The short image axis, as a direction on the table.
        let (du, dv) = if w <= h { (1.0, 0.0) } else { (0.0, 1.0) };
        let k = &obs.intrinsics;
        let a = obs.camera.to_world(&k.unproject(k.cx, k.cy, depth)).coords;
        let b = obs
            .camera
            .to_world(&k.unproject(k.cx + du * 10.0, k.cy + dv * 10.0, depth))
            .coords;
        let across = Vector3::new(b.x - a.x, b.y - a.y, 0.0);
        let yaw = (-across.x).atan2(across.y);
        let z = (centre.z - BELOW_SURFACE_M).max(obs.table_z() + MIN_GRIP_HEIGHT_M);
        let candidate = Candidate {
            feature: Feature::Centre,
            arm,
            grasp: top_down(Vector3::new(centre.x, centre.y, z), yaw),
            opening: opening_range(arm).max,
        };
        plan_motion(&self.solver, &candidate, obs.table_z()).map_err(|why| PlanError::NoCandidate {
            tried: 1,
            unreachable: true,
            reasons: format!("top-down at the box centre ({arm:?} arm): {why}"),
        })
    }
}
