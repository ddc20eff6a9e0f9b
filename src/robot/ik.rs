//! Inverse kinematics to a 6-DoF grip-site pose: damped least squares within the joint limits,
//! from the caller's seed first and then from fixed pseudo-random starts.

use super::kinematics::{ARM_DOF, ArmChain, ArmJoints};
use crate::geometry::Pose;
use nalgebra::{SMatrix, SVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A solution may miss the target position by at most this much, metres.
pub const POSITION_TOLERANCE_M: f64 = 1e-5;
/// A solution may miss the target orientation by at most this much, radians.
pub const ANGLE_TOLERANCE_RAD: f64 = 1e-4;
/// Damped-least-squares iterations per start.
pub const ITERATIONS_PER_START: usize = 80;
/// Starts tried (the seed, then pseudo-random ones) before giving up.
pub const DEFAULT_STARTS: usize = 24;
/// Damping of the least-squares step, λ (metres-equivalent).
pub const DAMPING: f64 = 0.02;
/// Largest joint change per iteration, radians (keeps steps inside the linear regime).
pub const MAX_STEP_RAD: f64 = 0.4;
/// The starts' random sequence is fixed, so that a solve is reproducible.
const STARTS_SEED: u64 = 0x1d5_7a27;

/// Why a pose could not be reached.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The target is farther from the shoulder than the arm is long.
    #[error(
        "the grip pose is {distance_m:.3} m from the {arm} shoulder, beyond the arm's reach of {reach_m:.3} m"
    )]
    OutOfReach {
        /// `left` or `right`.
        arm: &'static str,
        /// Shoulder-to-target distance.
        distance_m: f64,
        /// Longest the arm can stretch.
        reach_m: f64,
    },
    /// No start converged within the joint limits.
    #[error(
        "no {arm} arm configuration within the joint limits reaches the grip pose: the closest of {starts} starts misses by {position_mm:.1} mm and {angle_deg:.1}°{limits}"
    )]
    NotConverged {
        /// `left` or `right`.
        arm: &'static str,
        /// Starts tried.
        starts: usize,
        /// Best position error, mm.
        position_mm: f64,
        /// Best orientation error at that start, degrees.
        angle_deg: f64,
        /// The joints held at a limit in the best attempt, as text.
        limits: String,
    },
}

/// One inverse-kinematics algorithm (so that others can be plugged in).
pub trait IkSolver {
    /// Joint angles that put the grip site at `target`, trying `seed` first.
    fn solve(
        &self,
        chain: &ArmChain,
        target: &Pose,
        seed: &ArmJoints,
    ) -> Result<ArmJoints, IkError>;
}

/// Damped least squares with joint-limit clamping and restarts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DampedLeastSquares {
    /// Starts to try, the seed included.
    pub starts: usize,
    /// Iterations per start.
    pub iterations: usize,
}

impl Default for DampedLeastSquares {
    fn default() -> Self {
        DampedLeastSquares {
            starts: DEFAULT_STARTS,
            iterations: ITERATIONS_PER_START,
        }
    }
}

/// How close one descent got.
#[derive(Clone, Copy, Debug)]
struct Attempt {
    q: ArmJoints,
    position_error: f64,
    angle_error: f64,
}

impl Attempt {
    fn converged(&self) -> bool {
        self.position_error <= POSITION_TOLERANCE_M && self.angle_error <= ANGLE_TOLERANCE_RAD
    }

    /// Orders attempts by a weighted error (0.1 m per radian).
    fn cost(&self) -> f64 {
        self.position_error + 0.1 * self.angle_error
    }
}

impl IkSolver for DampedLeastSquares {
    fn solve(
        &self,
        chain: &ArmChain,
        target: &Pose,
        seed: &ArmJoints,
    ) -> Result<ArmJoints, IkError> {
        let distance = (target.translation.vector - chain.shoulder()).norm();
        let reach = chain.reach();
        if distance > reach {
            return Err(IkError::OutOfReach {
                arm: chain.arm().name(),
                distance_m: distance,
                reach_m: reach,
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(STARTS_SEED);
        let mut best: Option<Attempt> = None;
        for start in 0..self.starts {
            let mut q = if start == 0 {
                *seed
            } else {
                std::array::from_fn(|i| rng.random_range(chain.lower()[i]..=chain.upper()[i]))
            };
            chain.clamp(&mut q);
            let attempt = descend(chain, target, q, self.iterations);
            if attempt.converged() {
                return Ok(attempt.q);
            }
            if best.is_none_or(|b| attempt.cost() < b.cost()) {
                best = Some(attempt);
            }
        }
        let best = best.expect("at least one start");
        Err(IkError::NotConverged {
            arm: chain.arm().name(),
            starts: self.starts,
            position_mm: best.position_error * 1e3,
            angle_deg: best.angle_error.to_degrees(),
            limits: joints_at_limits(chain, &best.q),
        })
    }
}

/// Position and rotation error of the grip site at `pose` from `target`, base frame.
fn pose_error(pose: &Pose, target: &Pose) -> SVector<f64, 6> {
    let dp = target.translation.vector - pose.translation.vector;
    let dr = (target.rotation * pose.rotation.inverse()).scaled_axis();
    SVector::<f64, 6>::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

fn descend(chain: &ArmChain, target: &Pose, mut q: ArmJoints, iterations: usize) -> Attempt {
    let damping2 = DAMPING * DAMPING;
    let mut attempt = Attempt {
        q,
        position_error: f64::INFINITY,
        angle_error: f64::INFINITY,
    };
    for _ in 0..=iterations {
        let (pose, j) = chain.grip_jacobian(&q);
        let e = pose_error(&pose, target);
        attempt = Attempt {
            q,
            position_error: e.fixed_rows::<3>(0).norm(),
            angle_error: e.fixed_rows::<3>(3).norm(),
        };
        if attempt.converged() {
            break;
        }
        let jjt = j * j.transpose() + SMatrix::<f64, 6, 6>::identity() * damping2;
        let Some(y) = jjt.cholesky().map(|c| c.solve(&e)) else {
            break;
        };
        let mut dq = j.transpose() * y;
        let largest = dq.amax();
        if largest > MAX_STEP_RAD {
            dq *= MAX_STEP_RAD / largest;
        }
        for i in 0..ARM_DOF {
            q[i] += dq[i];
        }
        chain.clamp(&mut q);
    }
    attempt
}

fn joints_at_limits(chain: &ArmChain, q: &ArmJoints) -> String {
    let at: Vec<&str> = (0..ARM_DOF)
        .filter(|&i| {
            (q[i] - chain.lower()[i]).abs() < 1e-6 || (q[i] - chain.upper()[i]).abs() < 1e-6
        })
        .map(|i| chain.joint_names()[i].as_str())
        .collect();
    if at.is_empty() {
        String::new()
    } else {
        format!(" ({} at a limit)", at.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Arm;
    use crate::robot::kinematics::ArmFrame;

    #[test]
    fn solves_a_pose_from_a_known_configuration() {
        let chain = ArmChain::baxter(Arm::Left);
        let q = [-0.3, -0.6, 0.2, 1.3, 0.1, 0.8, -0.4];
        let target = chain.fk(&q, ArmFrame::Grip);
        let solved = DampedLeastSquares::default()
            .solve(&chain, &target, &chain.mid_range())
            .unwrap();
        let got = chain.fk(&solved, ArmFrame::Grip);
        assert!((got.translation.vector - target.translation.vector).norm() < 1e-4);
        assert!(chain.within_limits(&solved));
    }

    #[test]
    fn a_far_pose_is_out_of_reach() {
        let chain = ArmChain::baxter(Arm::Right);
        let target = Pose::translation(2.5, -0.3, 0.0);
        let err = DampedLeastSquares::default()
            .solve(&chain, &target, &chain.mid_range())
            .unwrap_err();
        assert!(matches!(err, IkError::OutOfReach { .. }), "{err}");
        assert!(err.to_string().contains("beyond the arm's reach"));
    }
}

/// Timings of IK solves to random reachable grip poses.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct IkBenchmark {
    /// Poses solved per arm.
    pub poses_per_arm: usize,
    /// Solves that converged.
    pub solved: usize,
    /// Median time per solve, microseconds.
    pub median_us: f64,
    /// 90th percentile, microseconds.
    pub p90_us: f64,
    /// Slowest, microseconds.
    pub max_us: f64,
}

/// Times [`DampedLeastSquares`] from home to `poses_per_arm` grip poses of random joint angles
/// per arm (on one thread).
pub fn benchmark(poses_per_arm: usize, seed: u64) -> IkBenchmark {
    let solver = DampedLeastSquares::default();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut times = Vec::new();
    let mut solved = 0;
    for arm in [super::Arm::Left, super::Arm::Right] {
        let chain = ArmChain::baxter(arm);
        for _ in 0..poses_per_arm {
            let q: ArmJoints =
                std::array::from_fn(|i| rng.random_range(chain.lower()[i]..=chain.upper()[i]));
            let target = chain.fk(&q, super::ArmFrame::Grip);
            let start = std::time::Instant::now();
            let result = solver.solve(&chain, &target, &super::kinematics::home(arm));
            times.push(start.elapsed().as_secs_f64() * 1e6);
            solved += usize::from(result.is_ok());
        }
    }
    let spread = crate::timing::Spread::of(&times);
    IkBenchmark {
        poses_per_arm,
        solved,
        median_us: spread.median,
        p90_us: spread.p90,
        max_us: spread.max,
    }
}
