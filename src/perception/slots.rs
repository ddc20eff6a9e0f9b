//! The slots a method fills (DESIGN.md's method matrix): stage 1 as the truth or as proposals
//! and a choice among them ([`GroundingStage`]), stage 2 as none, an estimator that perceives,
//! or an oracle ([`PoseStage`]). A slot holds a perceiving stage or an oracle, never both, so a
//! perceiving stage cannot see the truth by construction.

use super::proposals::ProposalStage;
use super::stages::{
    Choice, Estimate, Grounder, Grounding, GroundingFailure, Observation, OracleGrounder,
    OraclePoseEstimator, PoseEstimator, Proposal, StageError, Truth,
};
use crate::geometry::PixelRect;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objects::Category;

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
