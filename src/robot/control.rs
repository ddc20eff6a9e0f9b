//! Driving Baxter in a compiled world: only through its actuators during an episode (DESIGN.md,
//! "Physical honesty"); joint positions are written only when a scene is reset.

use super::kinematics::{ARM_DOF, ArmJoints, home};
use super::mjcf::{ARM_KP, ARM_KV, arm_joint_name, finger_joint_names, grip_site_name};
use super::path::JointTrajectory;
use super::{Arm, finger_joint, opening_range};
use crate::geometry::Pose;
use crate::sim::{ModelElement, SimError, World};

fn arm_index(arm: Arm) -> usize {
    match arm {
        Arm::Left => 0,
        Arm::Right => 1,
    }
}

/// Where one arm's actuators, joints and grip site live in MuJoCo's arrays.
#[derive(Clone, Debug, PartialEq)]
struct ArmHandles {
    actuators: [usize; ARM_DOF],
    qpos: [usize; ARM_DOF],
    qvel: [usize; ARM_DOF],
    finger_actuators: [usize; 2],
    finger_qpos: [usize; 2],
    grip_site: usize,
}

/// Baxter's MuJoCo indices in one compiled world.
#[derive(Clone, Debug, PartialEq)]
pub struct Baxter {
    arms: [ArmHandles; 2],
    first_body: usize,
    last_body: usize,
}

impl Baxter {
    /// Finds Baxter's actuators, joints and sites in `world`.
    pub fn find(world: &World) -> Result<Baxter, SimError> {
        let mut arms = Vec::new();
        for arm in [Arm::Left, Arm::Right] {
            let mut actuators = [0; ARM_DOF];
            let mut qpos = [0; ARM_DOF];
            let mut qvel = [0; ARM_DOF];
            for i in 0..ARM_DOF {
                let name = arm_joint_name(arm, i);
                actuators[i] = world.id_of(ModelElement::Actuator, &name)?;
                let joint = world.joint_address(&name)?;
                qpos[i] = joint.qpos;
                qvel[i] = joint.dof;
            }
            let fingers = finger_joint_names(arm);
            let mut finger_actuators = [0; 2];
            let mut finger_qpos = [0; 2];
            for (k, name) in fingers.iter().enumerate() {
                finger_actuators[k] = world.id_of(ModelElement::Actuator, name)?;
                finger_qpos[k] = world.joint_address(name)?.qpos;
            }
            let grip_site = world.id_of(ModelElement::Site, &grip_site_name(arm))?;
            arms.push(ArmHandles {
                actuators,
                qpos,
                qvel,
                finger_actuators,
                finger_qpos,
                grip_site,
            });
        }
        let base = world.body_id("base")?;
        let last = (base..world.body_count())
            .take_while(|&b| b == base || world.body_parent(b) >= base)
            .last()
            .unwrap_or(base);
        let [left, right]: [ArmHandles; 2] = arms.try_into().expect("two arms");
        Ok(Baxter {
            arms: [left, right],
            first_body: base,
            last_body: last,
        })
    }

    fn handles(&self, arm: Arm) -> &ArmHandles {
        &self.arms[arm_index(arm)]
    }

    /// Whether MuJoCo body `body` is part of the robot.
    pub fn owns_body(&self, body: usize) -> bool {
        (self.first_body..=self.last_body).contains(&body)
    }

    /// The arm's measured joint angles.
    pub fn joints(&self, world: &World, arm: Arm) -> ArmJoints {
        let h = self.handles(arm);
        let qpos = world.qpos();
        std::array::from_fn(|i| qpos[h.qpos[i]])
    }

    /// The arm's measured joint rates.
    pub fn joint_rates(&self, world: &World, arm: Arm) -> ArmJoints {
        let h = self.handles(arm);
        let qvel = world.qvel();
        std::array::from_fn(|i| qvel[h.qvel[i]])
    }

    /// Commands the arm's servos to track `q` moving at `qd`: the velocity enters as a
    /// feed-forward on the position target, which cancels the servo damping's lag.
    pub fn command_arm(&self, world: &mut World, arm: Arm, q: &ArmJoints, qd: &ArmJoints) {
        let h = self.handles(arm);
        for i in 0..ARM_DOF {
            world.set_control(h.actuators[i], q[i] + ARM_KV[i] / ARM_KP[i] * qd[i]);
        }
    }

    /// Commands the fingers to the pad-to-pad `opening`, metres (clamped to the gripper's
    /// range; commanding the closed end squeezes whatever is between the pads with the
    /// fingers' full effort).
    pub fn command_gripper(&self, world: &mut World, arm: Arm, opening: f64) {
        let range = opening_range(arm);
        let finger = finger_joint(arm);
        let offset = finger.origin.translation.vector.y.abs();
        let target =
            (opening.clamp(range.min, range.max) / 2.0 - offset).clamp(finger.lower, finger.upper);
        for a in self.handles(arm).finger_actuators {
            world.set_control(a, target);
        }
    }

    /// The measured pad-to-pad opening, metres.
    pub fn gripper_opening(&self, world: &World, arm: Arm) -> f64 {
        let h = self.handles(arm);
        let offset = finger_joint(arm).origin.translation.vector.y.abs();
        let qpos = world.qpos();
        h.finger_qpos.iter().map(|&a| qpos[a] + offset).sum()
    }

    /// The grip site's pose in the world (base) frame, as MuJoCo has it.
    pub fn grip_pose(&self, world: &World, arm: Arm) -> Pose {
        world.site_pose(self.handles(arm).grip_site)
    }

    /// Puts the arm at `q` at rest, fingers at `opening`, with the servos holding there. For
    /// resetting a scene only: during an episode the arm moves through its actuators.
    pub fn reset_arm(&self, world: &mut World, arm: Arm, q: &ArmJoints, opening: f64) {
        let h = self.handles(arm).clone();
        let finger = finger_joint(arm);
        let offset = finger.origin.translation.vector.y.abs();
        let f = (opening / 2.0 - offset).clamp(finger.lower, finger.upper);
        let mut qpos: Vec<(usize, f64)> = (0..ARM_DOF).map(|i| (h.qpos[i], q[i])).collect();
        qpos.extend(h.finger_qpos.map(|a| (a, f)));
        let qvel: Vec<(usize, f64)> = h.qvel.iter().map(|&i| (i, 0.0)).collect();
        world.reset_coordinates(&qpos, &qvel);
        self.command_arm(world, arm, q, &[0.0; ARM_DOF]);
        self.command_gripper(world, arm, opening);
        world.forward();
    }

    /// Both arms at home, grippers open.
    pub fn reset_home(&self, world: &mut World) {
        for arm in [Arm::Left, Arm::Right] {
            self.reset_arm(world, arm, &home(arm), opening_range(arm).max);
        }
    }

    /// Plays `trajectory` on `arm`'s servos, then holds its end for `settle` seconds, calling
    /// `watch` after every step (for judging, recording or stopping: return `false` to stop).
    pub fn follow(
        &self,
        world: &mut World,
        arm: Arm,
        trajectory: &JointTrajectory,
        settle: f64,
        mut watch: impl FnMut(&World) -> bool,
    ) -> Result<(), SimError> {
        let dt = crate::sim::TIMESTEP;
        let steps = ((trajectory.duration() + settle) / dt).ceil() as usize;
        for k in 0..steps {
            let (q, qd) = trajectory.sample((k + 1) as f64 * dt);
            self.command_arm(world, arm, &q, &qd);
            world.step(1)?;
            if !watch(world) {
                break;
            }
        }
        Ok(())
    }

    /// Holds the arms where they are commanded and steps for `seconds`.
    pub fn wait(
        &self,
        world: &mut World,
        seconds: f64,
        mut watch: impl FnMut(&World) -> bool,
    ) -> Result<(), SimError> {
        let dt = crate::sim::TIMESTEP;
        for _ in 0..(seconds / dt).ceil() as usize {
            world.step(1)?;
            if !watch(world) {
                break;
            }
        }
        Ok(())
    }
}
