//! Baxter as the paper set it up. For now its two grippers' opening ranges; the arms, their
//! kinematics and the MuJoCo model come with the robot issue.

/// Which of Baxter's arms (and so which gripper).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Arm {
    /// Left arm: the narrow gripper.
    Left,
    /// Right arm: the wide gripper.
    Right,
}

/// Range of distances between the finger pads a gripper can close on, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OpeningRange {
    /// Fully closed.
    pub min: f64,
    /// Fully open.
    pub max: f64,
}

impl OpeningRange {
    /// Whether a feature `width` metres wide fits between the open fingers and is pinched when
    /// they close (it must be wider than the closed opening).
    pub fn fits(&self, width: f64) -> bool {
        width > self.min + GRIP_SQUEEZE_M && width < self.max - GRIP_CLEARANCE_M
    }
}

/// The fingers must close at least this far past the feature to squeeze it.
pub const GRIP_SQUEEZE_M: f64 = 0.002;
/// The open fingers must clear the feature by this much to slide over it.
pub const GRIP_CLEARANCE_M: f64 = 0.004;

/// The opening range of each gripper in the paper's set-up: left 0–2.5 cm, right 2–6 cm.
pub fn opening_range(arm: Arm) -> OpeningRange {
    match arm {
        Arm::Left => OpeningRange {
            min: 0.0,
            max: 0.025,
        },
        Arm::Right => OpeningRange {
            min: 0.02,
            max: 0.06,
        },
    }
}
