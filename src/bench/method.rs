//! Methods as named compositions of stages (DESIGN.md): adding a method is adding a row here,
//! not copying a pipeline.

/// How the target is found in the image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GroundingStage {
    /// The target's true visible mask.
    Oracle,
}

/// How the target's pose and size are estimated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PoseStage {
    /// No 3D estimate (2D methods).
    None,
    /// The true pose and size, seen through the calibrated camera.
    Oracle,
    /// The learned segmenter and estimator (models/) on the grounding's mask crop.
    LearnedMask,
}

/// How the grasp is planned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlannerStage {
    /// Category-aware 6-DoF grasps from the estimate.
    SixDof,
    /// Top-down at the 2D box centre.
    Ingress,
}

/// A method: a name and its stages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Method {
    /// Name on the command line and in tables.
    pub name: &'static str,
    /// Stage 1.
    pub grounding: GroundingStage,
    /// Stage 2.
    pub pose: PoseStage,
    /// Grasp planning.
    pub planner: PlannerStage,
    /// One line for `--help` and the README.
    pub summary: &'static str,
}

/// Every method the benchmark knows, in table order.
pub const METHODS: [Method; 3] = [
    Method {
        name: "oracle",
        grounding: GroundingStage::Oracle,
        pose: PoseStage::Oracle,
        planner: PlannerStage::SixDof,
        summary: "ground-truth grounding and pose → the 6-DoF planner",
    },
    Method {
        name: "ingress-oracle",
        grounding: GroundingStage::Oracle,
        pose: PoseStage::None,
        planner: PlannerStage::Ingress,
        summary: "ground-truth 2D box → the INGRESS-style top-down planner",
    },
    Method {
        name: "oracle-grounding",
        grounding: GroundingStage::Oracle,
        pose: PoseStage::LearnedMask,
        planner: PlannerStage::SixDof,
        summary: "ground-truth mask → crop → learned segmenter → learned estimator → the 6-DoF planner",
    },
];

/// The method called `name`, or an error listing the known ones.
pub fn method(name: &str) -> Result<Method, String> {
    METHODS
        .iter()
        .copied()
        .find(|m| m.name == name)
        .ok_or_else(|| {
            let known: Vec<&str> = METHODS.iter().map(|m| m.name).collect();
            format!(
                "unknown method `{name}`: known methods are {}",
                known.join(", ")
            )
        })
}
