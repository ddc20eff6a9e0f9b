//! Grasping: planners that turn what perception gives (a box and depth, or a category-level
//! pose and size) into a grasp for one of Baxter's arms, and the execution and judging of it in
//! MuJoCo.
//!
//! - [`GraspPlanner`]: the planner stage; [`SixDofPlanner`] (category-aware, from an estimate),
//!   [`IngressPlanner`] (model-free top-down antipodal grasps on the box's point cluster) and
//!   [`BoxCentrePlanner`] (top-down at the box centre, naive);
//! - [`clearance`]: the approach checked against the table and the depth cloud;
//! - [`execute`]: pre-grasp → approach → close → lift → hold, through the actuators only;
//! - [`judge`]: the success rule of DESIGN.md, in one place;
//! - [`rim`]: a mug's rim as the depth camera shows it, for the 6-DoF planner's pinches.

pub mod box_centre;
pub mod clearance;
pub mod execute;
pub mod ingress;
pub mod judge;
pub mod rim;
pub mod six_dof;

pub use box_centre::BoxCentrePlanner;
pub use execute::{Execution, execute};
pub use ingress::IngressPlanner;
pub use judge::{Failure, LiftJudge};
pub use six_dof::SixDofPlanner;

use crate::geometry::Pose;
use crate::perception::stages::{Estimate, Grounding, Observation};
use crate::robot::{Arm, ArmJoints};

/// Pre-grasps stand this far back along the approach, metres.
pub const PRE_GRASP_M: f64 = 0.10;
/// The lift after closing, metres (DESIGN.md: the judge wants 10 cm of it held).
pub const LIFT_M: f64 = 0.15;
/// A top-down grip site never goes lower than this above the table (the 2D planners), metres.
pub const MIN_GRIP_HEIGHT_M: f64 = 0.02;
/// The arm comes from home to this far above the pre-grasp, then descends straight to it.
pub const ABOVE_M: f64 = 0.15;
/// The point above the pre-grasp is at least this high above the table top (the tallest
/// library object is 31 cm), so that the arm comes from home over the objects and only its
/// straight descent passes near them: the depth camera does not see glass, and a low transit
/// can hit what no check knows of.
pub const TRANSIT_HEIGHT_M: f64 = 0.40;
/// The preferred transit first raises the hand straight above its home place to this height
/// above the table top, metres.
pub const OVER_HOME_HEIGHT_M: f64 = 0.45;

/// The part of an object a grasp holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Feature {
    /// A bottle's or can's body, from the side.
    Body,
    /// A bottle's neck, from the side or from above.
    Neck,
    /// A bowl's or mug's rim, pinched from above.
    Rim,
    /// A mug's handle.
    Handle,
    /// Whatever is at a 2D box's centre (the INGRESS-style grasp).
    Centre,
}

impl Feature {
    /// The name used in tables.
    pub fn name(self) -> &'static str {
        match self {
            Feature::Body => "body",
            Feature::Neck => "neck",
            Feature::Rim => "rim",
            Feature::Handle => "handle",
            Feature::Centre => "centre",
        }
    }
}

/// A grasp ready to execute: where the grip site goes, how it gets there, and how far the
/// fingers open.
#[derive(Clone, Debug, PartialEq)]
pub struct GraspPlan {
    /// The arm (and so the gripper).
    pub arm: Arm,
    /// What is grasped.
    pub feature: Feature,
    /// Grip-site pose at the grasp.
    pub grasp: Pose,
    /// Joint angles at the pre-grasp.
    pub pre_grasp: ArmJoints,
    /// Joint path of the straight descent from above the pre-grasp to it.
    pub descent: Vec<ArmJoints>,
    /// Joint path of the straight approach, pre-grasp to grasp.
    pub approach: Vec<ArmJoints>,
    /// Joint path of the straight lift.
    pub lift: Vec<ArmJoints>,
    /// The joint waypoints from home (not included) to above the pre-grasp (the last).
    pub transit: Vec<ArmJoints>,
    /// Pad-to-pad opening while approaching, metres.
    pub opening: f64,
}

/// Why no grasp was planned.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The planner needs an input the method does not provide.
    #[error("the {planner} planner needs {what}")]
    MissingInput {
        /// Planner name.
        planner: &'static str,
        /// What is missing.
        what: &'static str,
    },
    /// No gripper fits any grasp feature.
    #[error("no gripper fits: {0}")]
    NoFit(String),
    /// Every candidate failed; the reasons of the first few.
    #[error("no candidate works ({tried} tried): {reasons}")]
    NoCandidate {
        /// Candidates tried.
        tried: usize,
        /// Whether every candidate failed for reach (IK), not for collisions.
        unreachable: bool,
        /// Reasons, `;`-separated.
        reasons: String,
    },
}

impl PlanError {
    /// Whether the failure is one of reach (IK), as opposed to collision or fit.
    pub fn is_unreachable(&self) -> bool {
        matches!(
            self,
            PlanError::NoCandidate {
                unreachable: true,
                ..
            }
        )
    }
}

/// What a planner may use: the observation, the grounding, and the estimate when the method has
/// a pose stage.
#[derive(Clone, Copy, Debug)]
pub struct PlanInput<'a> {
    /// The sensor frame and calibrated camera.
    pub observation: &'a Observation<'a>,
    /// Stage 1's output.
    pub grounding: &'a Grounding,
    /// Stage 2's output, if the method has one.
    pub estimate: Option<&'a Estimate>,
    /// The frame's other objects completed to upright cylinders
    /// ([`crate::perception::pose::neighbours`]): what no depth point shows of them (a glass object's
    /// body, an opaque one's far side).
    pub others: &'a [Estimate],
}

/// The grasp-planning stage.
pub trait GraspPlanner: Send {
    /// A grasp for the grounded target.
    fn plan(&self, input: &PlanInput) -> Result<GraspPlan, PlanError>;
}
