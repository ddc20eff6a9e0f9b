//! The perception stages of DESIGN.md's data flow, each behind a small trait so that methods are
//! compositions: grounding (image + instruction → every object proposed → the target's box and
//! mask) and pose (the grounded crop → category, R, t, size).
//!
//! A stage that perceives implements [`ProposalSource`], [`Grounder`] or [`PoseEstimator`] and
//! is given the [`Observation`] alone. A stage that stands in for perception with the ground
//! truth implements [`OracleGrounder`] or [`OraclePoseEstimator`] and is also given the
//! episode's [`Truth`]. The slots [`GroundingStage`] and [`PoseStage`] hold one of either, so a
//! perceiving stage cannot see the truth by construction.

#[cfg(doc)]
use super::proposals::ProposalSource;
use super::proposals::{LabelledInstance, Proposal, ProposalStage};
use crate::geometry::{CameraPose, Intrinsics, PixelRect, Pose, Vector3, backproject};
use crate::objects::Category;
use crate::sim::Percept;

/// What the robot perceives in one episode: the sensor's RGB-D frame, the calibrated camera,
/// and the instruction.
#[derive(Clone, Copy, Debug)]
pub struct Observation<'a> {
    /// Row-major RGB8.
    pub rgb: &'a [u8],
    /// Row-major z-depth from the sensor model, metres (0 = no return).
    pub depth_m: &'a [f32],
    /// Intrinsics.
    pub intrinsics: Intrinsics,
    /// The camera pose the robot's calibration gives.
    pub camera: CameraPose,
    /// What the person said.
    pub instruction: &'a str,
}

impl<'a> Observation<'a> {
    /// The observation of `percept` with the instruction `instruction`.
    pub fn new(percept: &'a Percept, instruction: &'a str) -> Observation<'a> {
        Observation {
            rgb: &percept.rgb,
            depth_m: &percept.depth_m,
            intrinsics: percept.intrinsics,
            camera: percept.camera,
            instruction,
        }
    }
}

/// The target as stage 1 finds it in the image.
#[derive(Clone, Debug, PartialEq)]
pub struct Grounding {
    /// Bounding box.
    pub bbox: PixelRect,
    /// Per-pixel mask (row-major, whole image), when the grounder gives one.
    pub mask: Option<Vec<bool>>,
    /// Category of the chosen object.
    pub category: Category,
    /// The grounder's score for it (1 for the truth).
    pub score: f64,
    /// What the grounder noted on the way (the instruction cut to the encoder's window…).
    pub note: Option<String>,
}

/// The target's category-level pose and size as stage 2 estimates it, in the world frame
/// (through the calibrated camera).
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// Category.
    pub category: Category,
    /// World from the object's canonical (NOCS) frame.
    pub pose: Pose,
    /// Extents of the canonical box, metres.
    pub size: [f64; 3],
}

impl Estimate {
    /// The centre of the estimated 3D box in the world.
    pub fn centre(&self) -> Vector3 {
        self.pose.translation.vector
    }
}

/// Why a stage produced nothing.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{stage}: {why}")]
pub struct StageError {
    /// Which stage.
    pub stage: &'static str,
    /// What happened.
    pub why: String,
}

/// The instruction's target as the simulator knows it.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetTruth {
    /// MuJoCo body id of the target (its value in the instance image).
    pub body: usize,
    /// Category.
    pub category: Category,
    /// True pose of its canonical frame in the world.
    pub pose: Pose,
    /// True size.
    pub size: [f64; 3],
}

/// The ground truth of one episode, built by the benchmark from the world and handed to oracle
/// stages (and the metrics) only.
#[derive(Clone, Copy, Debug)]
pub struct Truth<'a> {
    /// The target.
    pub target: &'a TargetTruth,
    /// Row-major MuJoCo body id per pixel of the frame.
    pub instance: &'a [u16],
    /// The pose the camera really rendered from.
    pub camera_actual: CameraPose,
    /// Every object of the scene as the instance image labels it (ground-truth proposals).
    pub labels: &'a [LabelledInstance],
}

impl Truth<'_> {
    /// The target's visible pixels.
    pub fn target_mask(&self) -> Vec<bool> {
        self.instance
            .iter()
            .map(|&b| b as usize == self.target.body)
            .collect()
    }
}

/// What a grounder made of the instruction: a score per proposal (higher is a better match),
/// and the proposal chosen, or why none matches.
#[derive(Clone, Debug, PartialEq)]
pub struct Choice {
    /// One score per proposal, in the proposals' order.
    pub scores: Vec<f32>,
    /// The index of the chosen proposal, or why nothing matches.
    pub chosen: Result<usize, String>,
    /// What the grounder noted on the way (the instruction cut to the encoder's window…).
    pub note: Option<String>,
}

/// Stage 1's second half from what the camera sees: the instruction's target among the
/// proposals of `obs`.
pub trait Grounder: Send {
    /// Scores every proposal against `obs.instruction` and chooses one, or none.
    fn choose(&mut self, obs: &Observation, proposals: &[Proposal]) -> Result<Choice, StageError>;

    /// Called before the first instruction on a new frame's proposals: a grounder that keeps
    /// what it derives from a frame's proposals (for its later instructions) drops it here.
    fn new_frame(&mut self) {}
}

/// Stage 1 from the ground truth.
pub trait OracleGrounder: Send {
    /// The target as the truth has it.
    fn ground(&mut self, obs: &Observation, truth: &Truth) -> Result<Grounding, StageError>;
}

/// Stage 2 from what the camera sees: the grounded object's pose and size.
pub trait PoseEstimator: Send {
    /// The pose and size of the grounded object.
    fn estimate(
        &mut self,
        obs: &Observation,
        grounding: &Grounding,
    ) -> Result<Estimate, StageError>;
}

/// Stage 2 from the ground truth.
pub trait OraclePoseEstimator: Send {
    /// The target's pose and size as the truth has it.
    fn estimate(
        &mut self,
        obs: &Observation,
        grounding: &Grounding,
        truth: &Truth,
    ) -> Result<Estimate, StageError>;
}

/// Why stage 1 gave no target.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GroundingFailure {
    /// The grounder found nothing that the instruction describes.
    #[error("no match: {0}")]
    NoMatch(String),
    /// A stage failed.
    #[error(transparent)]
    Stage(#[from] StageError),
}

/// How stage 1 chooses among the proposals: a grounder that reads the instruction, or the
/// proposal that covers the target's true mask best (isolates the proposals' error).
pub enum Chooser {
    /// Sees the observation and the proposals only.
    Perceives(Box<dyn Grounder>),
    /// The proposal of largest mask IoU with the target's visible mask.
    Truth,
}

/// A method's stage 1: the target straight from the truth, or proposals and a choice among
/// them.
pub enum GroundingStage {
    /// The oracle: the target's true box and mask, no proposals.
    Oracle(Box<dyn OracleGrounder>),
    /// Proposals, then a choice among them.
    Chooses {
        /// Every object in the frame.
        proposals: ProposalStage,
        /// The choice.
        chooser: Chooser,
        /// The last frame's proposals, by the frame's fingerprint: one look serves every
        /// instruction of a scene, as on a robot that perceives once and is asked many times.
        last: Option<(u64, Vec<Proposal>)>,
    },
}

impl GroundingStage {
    /// Proposals from `proposals`, chosen among by `chooser`.
    pub fn choosing(proposals: ProposalStage, chooser: Chooser) -> GroundingStage {
        GroundingStage::Chooses {
            proposals,
            chooser,
            last: None,
        }
    }

    /// Runs the stage; only an oracle (and ground-truth proposals) read `truth`.
    pub fn ground(
        &mut self,
        obs: &Observation,
        truth: &Truth,
    ) -> Result<Grounding, GroundingFailure> {
        match self {
            GroundingStage::Oracle(g) => Ok(g.ground(obs, truth)?),
            GroundingStage::Chooses {
                proposals,
                chooser,
                last,
            } => {
                let key = frame_fingerprint(obs);
                if last.as_ref().is_none_or(|(k, _)| *k != key) {
                    if let Chooser::Perceives(g) = chooser {
                        g.new_frame();
                    }
                    *last = Some((key, proposals.propose(obs, truth.instance, truth.labels)?));
                }
                let found = &last.as_ref().expect("set above").1;
                let choice = match chooser {
                    Chooser::Perceives(g) => g.choose(obs, found)?,
                    Chooser::Truth => best_covering(found, &truth.target_mask()),
                };
                let chosen = choice.chosen.map_err(GroundingFailure::NoMatch)?;
                let p = &found[chosen];
                Ok(Grounding {
                    bbox: p.bbox,
                    mask: Some(p.mask.clone()),
                    category: p.category,
                    score: choice.scores[chosen] as f64,
                    note: choice.note,
                })
            }
        }
    }

    /// The frame's objects other than `chosen`, as groundings of their own: the last frame's
    /// proposals but the chosen one and its pieces or doubles ([`SAME_OBJECT_SHARE`]), or, for
    /// the oracle, the truth's other labelled instances (what the planner must not hit,
    /// including what the depth camera does not see).
    pub fn others(&self, obs: &Observation, truth: &Truth, chosen: &Grounding) -> Vec<Grounding> {
        let as_grounding = |p: Proposal| Grounding {
            bbox: p.bbox,
            mask: Some(p.mask),
            category: p.category,
            score: f64::from(p.score),
            note: None,
        };
        match self {
            GroundingStage::Oracle(_) => truth
                .labels
                .iter()
                .filter(|l| l.index as usize != truth.target.body)
                .filter_map(|l| {
                    let mask: Vec<bool> = truth.instance.iter().map(|&v| v == l.index).collect();
                    Some(Grounding {
                        bbox: PixelRect::of_mask(&mask, &obs.intrinsics)?,
                        mask: Some(mask),
                        category: l.category,
                        score: 1.0,
                        note: None,
                    })
                })
                .collect(),
            GroundingStage::Chooses { last, .. } => last
                .iter()
                .flat_map(|(_, found)| found.iter())
                .filter(|p| !part_of(p, chosen, obs.intrinsics.width as usize))
                .cloned()
                .map(as_grounding)
                .collect(),
        }
    }
}

/// A proposal whose mask lies this much (share of its pixels) on the chosen one's is a piece
/// or a double of it, not another object.
pub const SAME_OBJECT_SHARE: f64 = 0.2;

/// Whether `p` is the chosen object itself, or a piece or a double of it.
fn part_of(p: &Proposal, chosen: &Grounding, width: usize) -> bool {
    let Some(theirs) = chosen.mask.as_deref() else {
        return false;
    };
    let (mut own, mut shared) = (0usize, 0usize);
    for y in p.bbox.y0 as usize..p.bbox.y1 as usize {
        let row = y * width + p.bbox.x0 as usize..y * width + p.bbox.x1 as usize;
        for (&a, &b) in p.mask[row.clone()].iter().zip(&theirs[row]) {
            own += usize::from(a);
            shared += usize::from(a && b);
        }
    }
    shared as f64 > SAME_OBJECT_SHARE * own as f64
}

/// The proposal of largest mask IoU with `target` (the ground-truth choice), scored by that IoU.
pub fn best_covering(proposals: &[Proposal], target: &[bool]) -> Choice {
    let scores: Vec<f32> = proposals
        .iter()
        .map(|p| crate::metrics::mask_iou(&p.mask, target) as f32)
        .collect();
    let best = (0..scores.len()).max_by(|&a, &b| scores[a].total_cmp(&scores[b]).then(b.cmp(&a)));
    let chosen = match best {
        Some(i) if scores[i] > 0.0 => Ok(i),
        _ => Err("no proposal covers the target".to_string()),
    };
    Choice {
        scores,
        chosen,
        note: None,
    }
}

/// A 64-bit fingerprint of a frame's depth and colour (FNV-1a over 8-byte words), to know
/// the same look again.
fn frame_fingerprint(obs: &Observation) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut mix = |w: u64| {
        h ^= w;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    };
    for pair in obs.depth_m.chunks(2) {
        let lo = pair[0].to_bits() as u64;
        let hi = pair.get(1).map_or(0, |v| v.to_bits() as u64);
        mix(lo | hi << 32);
    }
    for chunk in obs.rgb.chunks(8) {
        let mut w = [0u8; 8];
        w[..chunk.len()].copy_from_slice(chunk);
        mix(u64::from_le_bytes(w));
    }
    h
}

/// A method's stage 2: none (2D methods), an estimator that perceives, or an oracle.
pub enum PoseStage {
    /// No 3D estimate.
    None,
    /// Sees the observation and the grounding only.
    Perceives(Box<dyn PoseEstimator>),
    /// Also sees the truth.
    Oracle(Box<dyn OraclePoseEstimator>),
}

impl PoseStage {
    /// Runs the stage (`None` for a method without one); only an oracle reads `truth`.
    pub fn estimate(
        &mut self,
        obs: &Observation,
        grounding: &Grounding,
        truth: &Truth,
    ) -> Result<Option<Estimate>, StageError> {
        match self {
            PoseStage::None => Ok(None),
            PoseStage::Perceives(p) => p.estimate(obs, grounding).map(Some),
            PoseStage::Oracle(p) => p.estimate(obs, grounding, truth).map(Some),
        }
    }
}

/// Where the ray through pixel (u, v) meets the table top, in the world (`None` when it does
/// not head down toward it).
pub fn pixel_on_table(obs: &Observation, u: f64, v: f64) -> Option<Vector3> {
    let eye = obs.camera.position().coords;
    let ray = obs.camera.world_from_camera.rotation * obs.intrinsics.ray(u, v);
    (ray.z < -1e-6).then(|| eye + ray * ((crate::sim::TABLE.top_z - eye.z) / ray.z))
}

/// The 3D point a 2D method takes for its target: the centre pixel of the box back-projected
/// at the median depth of the valid pixels in the box's central fifth (the one definition,
/// shared by the INGRESS-style planner and the localization metric).
pub fn box_centre_point(obs: &Observation, bbox: &PixelRect) -> Option<Vector3> {
    let k = &obs.intrinsics;
    let (cx, cy) = (
        (bbox.x0 + bbox.x1) as f64 / 2.0,
        (bbox.y0 + bbox.y1) as f64 / 2.0,
    );
    let (hw, hh) = (
        ((bbox.x1 - bbox.x0) as f64 / 10.0).max(1.0),
        ((bbox.y1 - bbox.y0) as f64 / 10.0).max(1.0),
    );
    let centre = PixelRect {
        x0: (cx - hw).max(0.0) as u32,
        y0: (cy - hh).max(0.0) as u32,
        x1: (cx + hw) as u32,
        y1: (cy + hh) as u32,
    };
    let mut depths: Vec<f64> = backproject(k, obs.depth_m, centre, |_| true)
        .iter()
        .map(|p| p.z)
        .collect();
    if depths.is_empty() {
        return None;
    }
    depths.sort_by(f64::total_cmp);
    let z = depths[depths.len() / 2];
    let p = k.unproject(cx - 0.5, cy - 0.5, z);
    Some(obs.camera.to_world(&p).coords)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn proposal(x0: u32, x1: u32, width: u32) -> Proposal {
        let mut mask = vec![false; (width * 10) as usize];
        for y in 0..10 {
            for x in x0..x1 {
                mask[(y * width + x) as usize] = true;
            }
        }
        Proposal {
            bbox: PixelRect {
                x0,
                y0: 0,
                x1,
                y1: 10,
            },
            mask,
            category: Category::Mug,
            category_probs: [0.0; 4],
            score: 1.0,
            colour_probs: [0.0; crate::objects::COLOUR_NAMES.len()],
            feature: Vec::new(),
        }
    }

    #[test]
    fn a_piece_of_the_chosen_object_is_not_another_object_and_a_touching_neighbour_is() {
        let chosen = proposal(0, 20, 40);
        let chosen = Grounding {
            bbox: chosen.bbox,
            mask: Some(chosen.mask),
            category: Category::Mug,
            score: 1.0,
            note: None,
        };
        // Half of it on the chosen mask: a piece or a double.
        assert!(part_of(&proposal(10, 30, 40), &chosen, 40));
        // A tenth of it spilt onto the chosen mask: a neighbour.
        assert!(!part_of(&proposal(19, 29, 40), &chosen, 40));
        assert!(!part_of(&proposal(25, 35, 40), &chosen, 40));
    }
}
