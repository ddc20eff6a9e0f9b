//! The grasp-success rule (DESIGN.md), in one place: the target at least 10 cm above its rest
//! height for the whole hold, and no other object lifted.

use serde::{Deserialize, Serialize};

/// The target must be at least this far above its rest height throughout the hold, metres.
pub const SUCCESS_RISE_M: f64 = 0.10;
/// Another object this far above its rest height counts as lifted, metres.
pub const NEIGHBOUR_RISE_M: f64 = 0.05;
/// A target that rose this much at some point was held, however briefly, metres.
pub const HELD_RISE_M: f64 = 0.03;

/// Why an episode failed (DESIGN.md's list).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Failure {
    /// Grounding chose another object.
    WrongObject,
    /// Grounding found nothing in view that the instruction describes.
    NoMatch,
    /// The estimate was too far off to grasp.
    PoseOff,
    /// No grasp could be reached (IK).
    Unreachable,
    /// The planner found only blocked approaches, or the arm touched something on the way.
    CollisionOnApproach,
    /// The fingers closed on nothing, or the target stayed down.
    Missed,
    /// The target was lifted but fell out of the grip.
    Slipped,
    /// A stage gave no output.
    NoOutput,
    /// MuJoCo's state blew up.
    UnstableSimulation,
    /// The episode ran out of simulated time.
    TimedOut,
}

impl Failure {
    /// The name used in tables.
    pub fn name(self) -> &'static str {
        match self {
            Failure::WrongObject => "wrong_object",
            Failure::NoMatch => "no_match",
            Failure::PoseOff => "pose_off",
            Failure::Unreachable => "unreachable",
            Failure::CollisionOnApproach => "collision_on_approach",
            Failure::Missed => "missed",
            Failure::Slipped => "slipped",
            Failure::NoOutput => "no_output",
            Failure::UnstableSimulation => "unstable_simulation",
            Failure::TimedOut => "timed_out",
        }
    }
}

/// Watches object heights through the lift and the hold and gives the verdict.
#[derive(Clone, Debug, PartialEq)]
pub struct LiftJudge {
    rest_z: Vec<f64>,
    target: usize,
    highest_target_rise: f64,
    lowest_hold_rise: f64,
    highest_other_rise: f64,
    held_seen: bool,
}

impl LiftJudge {
    /// A judge for object `target` of objects resting at heights `rest_z`.
    pub fn new(rest_z: Vec<f64>, target: usize) -> LiftJudge {
        LiftJudge {
            rest_z,
            target,
            highest_target_rise: f64::MIN,
            lowest_hold_rise: f64::MAX,
            highest_other_rise: f64::MIN,
            held_seen: false,
        }
    }

    fn observe(&mut self, z: &[f64]) {
        for (i, (&now, &rest)) in z.iter().zip(&self.rest_z).enumerate() {
            let rise = now - rest;
            if i == self.target {
                self.highest_target_rise = self.highest_target_rise.max(rise);
            } else {
                self.highest_other_rise = self.highest_other_rise.max(rise);
            }
        }
    }

    /// Heights of all objects at a step before the hold (closing, lifting).
    pub fn observe_lift(&mut self, z: &[f64]) {
        self.observe(z);
    }

    /// Heights of all objects at a step of the hold.
    pub fn observe_hold(&mut self, z: &[f64]) {
        self.observe(z);
        self.held_seen = true;
        self.lowest_hold_rise = self
            .lowest_hold_rise
            .min(z[self.target] - self.rest_z[self.target]);
    }

    /// `None` for success, else why it failed.
    pub fn verdict(&self) -> Option<Failure> {
        if self.highest_other_rise >= NEIGHBOUR_RISE_M {
            return Some(Failure::WrongObject);
        }
        if self.held_seen && self.lowest_hold_rise >= SUCCESS_RISE_M {
            return None;
        }
        if self.highest_target_rise >= HELD_RISE_M {
            Some(Failure::Slipped)
        } else {
            Some(Failure::Missed)
        }
    }

    /// How high the target got above its rest height, metres.
    pub fn highest_target_rise(&self) -> f64 {
        self.highest_target_rise
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn judge_of(lift: &[[f64; 2]], hold: &[[f64; 2]]) -> Option<Failure> {
        let mut j = LiftJudge::new(vec![0.0, 0.0], 0);
        lift.iter().for_each(|z| j.observe_lift(z));
        hold.iter().for_each(|z| j.observe_hold(z));
        j.verdict()
    }

    #[test]
    fn a_target_held_high_for_the_whole_hold_succeeds() {
        assert_eq!(
            judge_of(&[[0.05, 0.0], [0.15, 0.0]], &[[0.15, 0.0], [0.149, 0.0]]),
            None
        );
    }

    #[test]
    fn a_lifted_neighbour_is_a_failure() {
        assert_eq!(
            judge_of(&[[0.15, 0.12]], &[[0.15, 0.12]]),
            Some(Failure::WrongObject)
        );
        assert_eq!(
            judge_of(&[[0.0, 0.15]], &[[0.0, 0.15]]),
            Some(Failure::WrongObject)
        );
    }

    #[test]
    fn a_target_that_slips_during_the_hold_is_a_failure() {
        assert_eq!(
            judge_of(&[[0.15, 0.0]], &[[0.15, 0.0], [0.09, 0.0], [0.0, 0.0]]),
            Some(Failure::Slipped)
        );
    }

    #[test]
    fn a_target_that_never_rose_was_missed() {
        assert_eq!(
            judge_of(&[[0.0, 0.0]], &[[0.001, 0.0]]),
            Some(Failure::Missed)
        );
    }
}
