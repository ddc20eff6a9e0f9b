//! Straight-line Cartesian paths of the grip site (approach, lift, retreat) and their joint-space
//! solutions, and the time law that plays a joint path back smoothly.

use super::ik::{IkError, IkSolver};
use super::kinematics::{ARM_DOF, ArmChain, ArmJoints};
use crate::geometry::Pose;

/// Waypoint spacing along a Cartesian line, metres.
pub const CARTESIAN_STEP_M: f64 = 0.005;
/// Waypoint spacing in rotation, radians.
pub const CARTESIAN_STEP_RAD: f64 = 0.05;
/// The largest joint change allowed between neighbouring waypoints: more means the solution
/// jumped to another IK branch and the arm would not follow the line.
pub const MAX_JOINT_JUMP_RAD: f64 = 0.2;

/// Why a Cartesian path has no joint-space solution.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PathError {
    /// A waypoint is unreachable.
    #[error("waypoint {index} of {count} on the straight-line path: {error}")]
    Unreachable {
        /// Waypoint index.
        index: usize,
        /// Waypoints in the path.
        count: usize,
        /// Why IK failed there.
        error: IkError,
    },
    /// The solution jumps between branches.
    #[error(
        "the straight-line path leaves the arm's continuous solutions at waypoint {index}: {joint} would jump {jump_deg:.0}°"
    )]
    Discontinuous {
        /// Waypoint index.
        index: usize,
        /// The joint that jumps.
        joint: String,
        /// By how much, degrees.
        jump_deg: f64,
    },
}

/// Poses from `from` to `to` (both included) along a straight line, the rotation slerped, no
/// two neighbours farther apart than [`CARTESIAN_STEP_M`] or [`CARTESIAN_STEP_RAD`].
pub fn straight_line(from: &Pose, to: &Pose) -> Vec<Pose> {
    let distance = (to.translation.vector - from.translation.vector).norm();
    let angle = from.rotation.angle_to(&to.rotation);
    let steps = ((distance / CARTESIAN_STEP_M).max(angle / CARTESIAN_STEP_RAD))
        .ceil()
        .max(1.0) as usize;
    (0..=steps)
        .map(|i| from.lerp_slerp(to, i as f64 / steps as f64))
        .collect()
}

/// Joint angles for every pose of `poses`, each solved from the previous (the first from
/// `start`), refusing branch jumps.
pub fn solve_path(
    chain: &ArmChain,
    solver: &dyn IkSolver,
    start: &ArmJoints,
    poses: &[Pose],
) -> Result<Vec<ArmJoints>, PathError> {
    let mut previous = *start;
    let mut out = Vec::with_capacity(poses.len());
    for (index, pose) in poses.iter().enumerate() {
        let q = solver
            .solve(chain, pose, &previous)
            .map_err(|error| PathError::Unreachable {
                index,
                count: poses.len(),
                error,
            })?;
        if index > 0 {
            check_continuity(chain, &previous, &q, index)?;
        }
        out.push(q);
        previous = q;
    }
    Ok(out)
}

fn check_continuity(
    chain: &ArmChain,
    a: &ArmJoints,
    b: &ArmJoints,
    index: usize,
) -> Result<(), PathError> {
    match (0..ARM_DOF).find(|&i| (a[i] - b[i]).abs() > MAX_JOINT_JUMP_RAD) {
        None => Ok(()),
        Some(i) => Err(PathError::Discontinuous {
            index,
            joint: chain.joint_names()[i].clone(),
            jump_deg: (a[i] - b[i]).abs().to_degrees(),
        }),
    }
}

/// A joint path played back in time: piecewise linear in joint space, traversed with a
/// minimum-jerk time law so that it starts and ends at rest.
#[derive(Clone, Debug, PartialEq)]
pub struct JointTrajectory {
    waypoints: Vec<ArmJoints>,
    /// Cumulative joint-space length at each waypoint (largest joint change per segment).
    arc: Vec<f64>,
    duration: f64,
}

impl JointTrajectory {
    /// Plays `waypoints` so that no joint exceeds `max_speed` rad/s (min-jerk peaks at 1.875×
    /// the mean speed), taking at least `min_duration` seconds.
    pub fn new(waypoints: Vec<ArmJoints>, max_speed: f64, min_duration: f64) -> JointTrajectory {
        assert!(!waypoints.is_empty(), "a trajectory needs a waypoint");
        let mut arc = vec![0.0];
        for w in waypoints.windows(2) {
            let step = (0..ARM_DOF)
                .map(|i| (w[1][i] - w[0][i]).abs())
                .fold(0.0, f64::max);
            arc.push(arc.last().copied().unwrap_or(0.0) + step);
        }
        let length = *arc.last().unwrap_or(&0.0);
        let duration = (1.875 * length / max_speed).max(min_duration);
        JointTrajectory {
            waypoints,
            arc,
            duration,
        }
    }

    /// Total time, seconds.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The last waypoint.
    pub fn end(&self) -> ArmJoints {
        *self.waypoints.last().expect("non-empty")
    }

    /// Joint angles and rates at time `t` (held at the end after `duration`).
    pub fn sample(&self, t: f64) -> (ArmJoints, ArmJoints) {
        let length = *self.arc.last().unwrap_or(&0.0);
        if length == 0.0 || self.duration <= 0.0 {
            return (self.end(), [0.0; ARM_DOF]);
        }
        let tau = (t / self.duration).clamp(0.0, 1.0);
        let s = length * (10.0 * tau.powi(3) - 15.0 * tau.powi(4) + 6.0 * tau.powi(5));
        let ds_dt =
            length * (30.0 * tau.powi(2) - 60.0 * tau.powi(3) + 30.0 * tau.powi(4)) / self.duration;
        let k = match self.arc.iter().position(|&a| a > s) {
            Some(0) => 1,
            Some(k) => k,
            None => return (self.end(), [0.0; ARM_DOF]),
        };
        let (a, b) = (&self.waypoints[k - 1], &self.waypoints[k]);
        let span = self.arc[k] - self.arc[k - 1];
        let f = (s - self.arc[k - 1]) / span;
        let q = std::array::from_fn(|i| a[i] + f * (b[i] - a[i]));
        let qd = std::array::from_fn(|i| (b[i] - a[i]) / span * ds_dt);
        (q, qd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Vector3;

    #[test]
    fn straight_line_spaces_waypoints_by_the_step() {
        let a = Pose::translation(0.5, 0.0, 0.0);
        let b = Pose::translation(0.5, 0.0, -0.1);
        let line = straight_line(&a, &b);
        assert_eq!(line.len(), 21);
        for w in line.windows(2) {
            let d = (w[1].translation.vector - w[0].translation.vector).norm();
            assert!(d <= CARTESIAN_STEP_M + 1e-12);
        }
        assert!((line[20].translation.vector - Vector3::new(0.5, 0.0, -0.1)).norm() < 1e-12);
    }

    #[test]
    fn trajectory_starts_and_ends_at_rest_and_respects_speed() {
        let traj = JointTrajectory::new(
            vec![[0.0; 7], [1.0; 7], [1.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0]],
            0.5,
            0.1,
        );
        assert!((traj.duration() - 1.875 * 2.0 / 0.5).abs() < 1e-12);
        assert_eq!(traj.sample(0.0).1, [0.0; 7]);
        assert_eq!(
            traj.sample(traj.duration()).0,
            [1.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0]
        );
        let peak = (0..100)
            .map(|i| traj.sample(traj.duration() * i as f64 / 100.0).1[1].abs())
            .fold(0.0, f64::max);
        assert!(peak <= 0.5 + 1e-9, "peak speed {peak}");
    }
}
