//! A composition built into stage objects (once per worker: models load here, not per scene),
//! and the straight line an episode runs them in: stage 1 → stage 2 → grasp plan.

use super::composition::{
    Composition, GroundingChoice, PlannerChoice, PoseChoice, ProposalsChoice,
};
use crate::grasp::{
    BoxCentrePlanner, Failure, GraspPlan, GraspPlanner, IngressPlanner, PlanError, PlanInput,
    SixDofPlanner,
};
use crate::perception::grounding::IngressGrounder;
use crate::perception::grounding::matt_net::{GROUNDER_FILE, MattGrounder};
use crate::perception::onnx::ModelError;
use crate::perception::oracle::{TruthGrounder, TruthPose};
use crate::perception::pose::net::{LearnedPose, PoseModelFiles};
use crate::perception::proposals::head::{HEAD_FILE, TwoStageProposals};
use crate::perception::proposals::net::PROPOSALS_FILE;
use crate::perception::proposals::{DepthProposals, ProposalStage};
use crate::perception::slots::{Chooser, GroundingStage, PoseStage};
use crate::perception::stages::{Estimate, Grounding, GroundingFailure, Observation, Truth};
use std::path::Path;

/// A method's built stages (what is fixed for a run, as MuJoCo's model is; an episode's state
/// lives elsewhere).
pub struct Stages {
    grounding: GroundingStage,
    pose: PoseStage,
    planner: Box<dyn GraspPlanner>,
}

/// Why the stages gave no plan: the failure as the episode records it, and the stage's words.
#[derive(Clone, Debug, PartialEq)]
pub struct StageFailure {
    /// The failure.
    pub failure: Failure,
    /// What the stage said.
    pub detail: String,
}

/// What the stages gave for one episode.
#[derive(Clone, Debug, PartialEq)]
pub struct StageOutputs {
    /// Stage 1's output (`None` if it gave none).
    pub grounding: Option<Grounding>,
    /// Whether the method has a pose stage (else it is a 2D method).
    pub three_d: bool,
    /// Stage 2's output (`None` for a 2D method, or if it gave none).
    pub estimate: Option<Estimate>,
    /// The grasp, or why there is none.
    pub plan: Result<GraspPlan, StageFailure>,
    /// Wall time of the perceiving stages (grounding and pose), milliseconds; the rest of the
    /// call is the planner's.
    pub perception_ms: f64,
}

impl Stages {
    /// Builds the stages of `composition`; learned stages load their networks from `models_dir`
    /// unless the composition names its own files.
    pub fn build(composition: &Composition, models_dir: &Path) -> Result<Stages, ModelError> {
        let grounding = build_grounding(composition, models_dir)?;
        let pose = match composition.pose {
            PoseChoice::None => PoseStage::None,
            PoseChoice::Oracle => PoseStage::Oracle(Box::new(TruthPose)),
            PoseChoice::Learned => {
                let mut files = PoseModelFiles::in_dir(models_dir);
                if let Some(f) = &composition.segmenter {
                    files.segmenter = f.clone();
                }
                if let Some(f) = &composition.estimator {
                    files.estimator = f.clone();
                }
                let mut pose = LearnedPose::load(&files, composition.crop, composition.segment)?;
                pose.silhouette_for_glass = composition.silhouette_for_glass;
                PoseStage::Perceives(Box::new(pose))
            }
        };
        let planner: Box<dyn GraspPlanner> = match composition.planner {
            PlannerChoice::SixDof => Box::new(SixDofPlanner::default()),
            PlannerChoice::Ingress => Box::new(IngressPlanner::default()),
            PlannerChoice::BoxCentre => Box::new(BoxCentrePlanner::default()),
        };
        Ok(Stages {
            grounding,
            pose,
            planner,
        })
    }

    /// Stage 1, stage 2 and the plan for one episode; `truth` reaches the oracle stages only.
    pub fn run(&mut self, obs: &Observation, truth: &Truth) -> StageOutputs {
        let three_d = !matches!(self.pose, PoseStage::None);
        let started = std::time::Instant::now();
        let elapsed_ms = || started.elapsed().as_secs_f64() * 1e3;
        let stopped =
            |grounding: Option<Grounding>, failure: Failure, detail: String| StageOutputs {
                grounding,
                three_d,
                estimate: None,
                plan: Err(StageFailure { failure, detail }),
                perception_ms: elapsed_ms(),
            };
        if obs.table.is_none() {
            let why = "the depth image shows no table plane to measure (perception::table)";
            return stopped(None, Failure::NoOutput, why.into());
        }
        let grounding = match self.grounding.ground(obs, truth) {
            Ok(g) => g,
            Err(e @ GroundingFailure::NoMatch(_)) => {
                return stopped(None, Failure::NoMatch, e.to_string());
            }
            Err(GroundingFailure::Stage(e)) => {
                return stopped(None, Failure::NoOutput, e.to_string());
            }
        };
        let estimate = match self.pose.estimate(obs, &grounding, truth) {
            Ok(e) => e,
            Err(e) => return stopped(Some(grounding), Failure::NoOutput, e.to_string()),
        };
        let others = self.grounding.others(obs, truth, &grounding);
        let others = crate::perception::pose::neighbours::completed(obs, &others);
        let perception_ms = elapsed_ms();
        let plan = self
            .planner
            .plan(&PlanInput {
                observation: obs,
                grounding: &grounding,
                estimate: estimate.as_ref(),
                others: &others,
            })
            .map_err(|e| StageFailure {
                failure: plan_failure(&e),
                detail: e.to_string(),
            });
        StageOutputs {
            grounding: Some(grounding),
            three_d,
            estimate,
            plan,
            perception_ms,
        }
    }
}

/// Stage 1's proposals of `choice`; the learned ones from the first stage's `network` and the
/// second stage's `head` ONNX files (`eval-proposals` names its own).
pub fn build_proposals(
    choice: ProposalsChoice,
    network: &Path,
    head: &Path,
) -> Result<ProposalStage, ModelError> {
    Ok(match choice {
        ProposalsChoice::Truth => ProposalStage::Truth,
        ProposalsChoice::Learned => {
            ProposalStage::Perceives(Box::new(TwoStageProposals::load(network, head)?))
        }
        ProposalsChoice::Depth => ProposalStage::Perceives(Box::new(DepthProposals::default())),
    })
}

/// Stage 1 of `composition`: the oracle alone, or proposals and a choice among them.
pub fn build_grounding(
    composition: &Composition,
    models_dir: &Path,
) -> Result<GroundingStage, ModelError> {
    let Some(proposals) = composition.proposals else {
        return Ok(GroundingStage::Oracle(Box::new(TruthGrounder)));
    };
    let proposals = build_proposals(
        proposals,
        &models_dir.join(PROPOSALS_FILE),
        &models_dir.join(HEAD_FILE),
    )?;
    let chooser = match composition.grounding {
        GroundingChoice::Oracle => Chooser::Truth,
        GroundingChoice::Ingress => Chooser::Perceives(Box::new(IngressGrounder::load_default()?)),
        GroundingChoice::Learned => Chooser::Perceives(Box::new(MattGrounder::load(
            &models_dir.join(GROUNDER_FILE),
        )?)),
    };
    Ok(GroundingStage::choosing(proposals, chooser))
}

fn plan_failure(e: &PlanError) -> Failure {
    match e {
        PlanError::MissingInput { .. } => Failure::NoOutput,
        PlanError::NoFit(_) => Failure::Unreachable,
        PlanError::NoCandidate { .. } if e.is_unreachable() => Failure::Unreachable,
        PlanError::NoCandidate { .. } => Failure::CollisionOnApproach,
    }
}
