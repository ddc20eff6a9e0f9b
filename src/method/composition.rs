//! One choice per stage, and the text form users write them in:
//! `grounding=oracle,crop=bbox,seg=off,pose=learned,planner=six-dof`, optionally with
//! `segmenter=FILE` and `estimator=FILE` to bring one's own ONNX networks.

use crate::perception::pose::crops::CropKind;
use std::fmt;
use std::path::PathBuf;

/// How stage 1 finds the target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum GroundingChoice {
    /// The target's true visible mask and box; with proposals, the proposal that covers it best.
    Oracle,
    /// The INGRESS-style caption matcher.
    Ingress,
    /// The learned MAttNet-style grounder.
    Learned,
}

/// Where stage 1's proposals come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ProposalsChoice {
    /// The instance image and the labels (the paper's "ground-truth proposals" setting).
    Truth,
    /// The learned two-stage proposals (network + depth candidates → head).
    Learned,
    /// The model-free depth surfaces.
    Depth,
}

impl ProposalsChoice {
    /// The name in the `--compose` syntax.
    pub fn name(self) -> &'static str {
        match self {
            ProposalsChoice::Truth => "truth",
            ProposalsChoice::Learned => "learned",
            ProposalsChoice::Depth => "depth",
        }
    }
}

/// How stage 2 estimates the target's pose and size.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PoseChoice {
    /// No 3D estimate (2D methods).
    None,
    /// The true pose and size, seen through the calibrated camera.
    Oracle,
    /// The learned segmenter (with `seg=on`) and estimator on the grounding's crop.
    Learned,
}

/// How the grasp is planned.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PlannerChoice {
    /// Category-aware 6-DoF grasps from the estimate.
    SixDof,
    /// INGRESS-style: model-free top-down antipodal grasps on the 2D box's point cluster.
    Ingress,
    /// Top-down at the 2D box centre, unchecked (naive).
    BoxCentre,
}

/// A method's stages: one choice each (DESIGN.md's method matrix).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Composition {
    /// Stage 1's proposals (`None`: the oracle grounds without any).
    pub proposals: Option<ProposalsChoice>,
    /// Stage 1's choice of the target.
    pub grounding: GroundingChoice,
    /// What stage 2 cuts its points by: the grounding's box or its mask.
    pub crop: CropKind,
    /// Whether the learned point segmenter removes background points first.
    pub segment: bool,
    /// Stage 2.
    pub pose: PoseChoice,
    /// Grasp planning.
    pub planner: PlannerChoice,
    /// The segmenter's ONNX file, instead of the run's models folder's.
    pub segmenter: Option<PathBuf>,
    /// The estimator's ONNX file, instead of the run's models folder's.
    pub estimator: Option<PathBuf>,
    /// With `pose=learned`: a see-through target (glass) is estimated from its silhouette on
    /// the table (`glass=silhouette`) rather than from the few depth points it returns, which
    /// are the surface behind it (`glass=points`, the paper's pipeline).
    pub silhouette_for_glass: bool,
}

/// Why a composition is not valid.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ComposeError {
    /// A part is not `key=value`.
    #[error("`{0}` is not key=value (keys: {KEYS})")]
    NotKeyValue(String),
    /// An unknown key.
    #[error("unknown key `{0}` (keys: {KEYS})")]
    UnknownKey(String),
    /// A key given twice.
    #[error("`{0}` is given twice")]
    Repeated(String),
    /// An unknown value.
    #[error("`{key}={value}`: choose {choices}")]
    UnknownValue {
        /// The key.
        key: String,
        /// What was given.
        value: String,
        /// What may be given.
        choices: &'static str,
    },
    /// Choices that do not go together.
    #[error("{0}")]
    Conflict(String),
}

const KEYS: &str = "proposals, grounding, crop, seg, pose, glass, planner, segmenter, estimator";

/// Parses `key=value,...`; keys left out take their defaults (grounding=oracle, proposals none
/// for the oracle and learned for a grounder that reads the instruction, crop=mask,
/// pose=learned, seg=on and glass=silhouette with a learned pose and off and points otherwise,
impl Composition {
    /// Stage 1 alone (`eval-grounding`, `ground`): `proposals` chosen among by `grounding`, no
    /// pose, planned as a 2D method would be; what `parse_composition` makes of
    /// `proposals=…,grounding=…,pose=none`.
    pub fn stage_one(proposals: ProposalsChoice, grounding: GroundingChoice) -> Composition {
        Composition {
            proposals: Some(proposals),
            grounding,
            crop: CropKind::Mask,
            segment: false,
            pose: PoseChoice::None,
            planner: PlannerChoice::Ingress,
            segmenter: None,
            estimator: None,
            silhouette_for_glass: false,
        }
    }
}

/// planner=six-dof with a pose stage and ingress without), and the result is checked.
pub fn parse_composition(spec: &str) -> Result<Composition, ComposeError> {
    let mut given: Vec<(&str, &str)> = Vec::new();
    for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (key, value) = part
            .split_once('=')
            .map(|(k, v)| (k.trim(), v.trim()))
            .ok_or_else(|| ComposeError::NotKeyValue(part.to_string()))?;
        if !KEYS.split(", ").any(|k| k == key) {
            return Err(ComposeError::UnknownKey(key.to_string()));
        }
        if given.iter().any(|(k, _)| *k == key) {
            return Err(ComposeError::Repeated(key.to_string()));
        }
        given.push((key, value));
    }
    let value = |key: &str| given.iter().find(|(k, _)| *k == key).map(|(_, v)| *v);
    let unknown = |key: &str, value: &str, choices: &'static str| ComposeError::UnknownValue {
        key: key.to_string(),
        value: value.to_string(),
        choices,
    };
    let grounding = match value("grounding").unwrap_or("oracle") {
        "oracle" => GroundingChoice::Oracle,
        "ingress" => GroundingChoice::Ingress,
        "learned" => GroundingChoice::Learned,
        v => return Err(unknown("grounding", v, "oracle, ingress or learned")),
    };
    let proposals = match value("proposals") {
        None if grounding == GroundingChoice::Oracle => None,
        None | Some("learned") => Some(ProposalsChoice::Learned),
        Some("truth") => Some(ProposalsChoice::Truth),
        Some("depth") => Some(ProposalsChoice::Depth),
        Some(v) => return Err(unknown("proposals", v, "learned, truth or depth")),
    };
    let crop = match value("crop").unwrap_or("mask") {
        "mask" => CropKind::Mask,
        "bbox" | "box" => CropKind::Bbox,
        v => return Err(unknown("crop", v, "mask or bbox")),
    };
    let pose = match value("pose").unwrap_or("learned") {
        "none" => PoseChoice::None,
        "oracle" => PoseChoice::Oracle,
        "learned" => PoseChoice::Learned,
        v => return Err(unknown("pose", v, "none, oracle or learned")),
    };
    let segment = match value("seg") {
        None => pose == PoseChoice::Learned,
        Some("on") => true,
        Some("off") => false,
        Some(v) => return Err(unknown("seg", v, "on or off")),
    };
    let silhouette_for_glass = match value("glass") {
        None => pose == PoseChoice::Learned,
        Some("silhouette") => true,
        Some("points") => false,
        Some(v) => return Err(unknown("glass", v, "silhouette or points")),
    };
    let planner = match value("planner") {
        None if pose == PoseChoice::None => PlannerChoice::Ingress,
        None | Some("six-dof") => PlannerChoice::SixDof,
        Some("ingress") => PlannerChoice::Ingress,
        Some("box-centre") => PlannerChoice::BoxCentre,
        Some(v) => return Err(unknown("planner", v, "six-dof, ingress or box-centre")),
    };
    let composition = Composition {
        proposals,
        grounding,
        crop,
        segment,
        pose,
        planner,
        segmenter: value("segmenter").map(PathBuf::from),
        estimator: value("estimator").map(PathBuf::from),
        silhouette_for_glass,
    };
    composition.check()?;
    Ok(composition)
}

impl Composition {
    /// Whether the choices go together.
    pub fn check(&self) -> Result<(), ComposeError> {
        let conflict = |why: &str| Err(ComposeError::Conflict(why.to_string()));
        if self.planner == PlannerChoice::SixDof && self.pose == PoseChoice::None {
            return conflict("planner=six-dof needs a pose stage: set pose=learned or pose=oracle");
        }
        if self.segment && self.pose != PoseChoice::Learned {
            return conflict(
                "seg=on needs pose=learned (segmentation feeds the learned estimator)",
            );
        }
        if (self.segmenter.is_some() || self.estimator.is_some())
            && self.pose != PoseChoice::Learned
        {
            return conflict("segmenter= and estimator= need pose=learned");
        }
        if self.silhouette_for_glass && self.pose != PoseChoice::Learned {
            return conflict(
                "glass=silhouette needs pose=learned (it stands in for the estimator)",
            );
        }
        if self.segmenter.is_some() && !self.segment {
            return conflict("segmenter= needs seg=on");
        }
        Ok(())
    }
}

impl fmt::Display for Composition {
    /// The composition in the `--compose` syntax (every key written).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let grounding = match self.grounding {
            GroundingChoice::Oracle => "oracle",
            GroundingChoice::Ingress => "ingress",
            GroundingChoice::Learned => "learned",
        };
        if let Some(p) = self.proposals {
            write!(f, "proposals={},", p.name())?;
        }
        let pose = match self.pose {
            PoseChoice::None => "none",
            PoseChoice::Oracle => "oracle",
            PoseChoice::Learned => "learned",
        };
        let planner = match self.planner {
            PlannerChoice::SixDof => "six-dof",
            PlannerChoice::Ingress => "ingress",
            PlannerChoice::BoxCentre => "box-centre",
        };
        write!(
            f,
            "grounding={grounding},crop={},seg={},pose={pose},",
            self.crop.name(),
            if self.segment { "on" } else { "off" }
        )?;
        if self.pose == PoseChoice::Learned {
            let glass = if self.silhouette_for_glass {
                "silhouette"
            } else {
                "points"
            };
            write!(f, "glass={glass},")?;
        }
        write!(f, "planner={planner}")?;
        if let Some(p) = &self.segmenter {
            write!(f, ",segmenter={}", p.display())?;
        }
        if let Some(p) = &self.estimator {
            write!(f, ",estimator={}", p.display())?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stage_one_composition_is_what_its_spec_parses_to() {
        for (p, pn) in [
            (ProposalsChoice::Learned, "learned"),
            (ProposalsChoice::Truth, "truth"),
            (ProposalsChoice::Depth, "depth"),
        ] {
            for (g, gn) in [
                (GroundingChoice::Learned, "learned"),
                (GroundingChoice::Ingress, "ingress"),
                (GroundingChoice::Oracle, "oracle"),
            ] {
                let spec = format!("proposals={pn},grounding={gn},pose=none");
                assert_eq!(
                    Composition::stage_one(p, g),
                    parse_composition(&spec).unwrap()
                );
            }
        }
    }

    #[test]
    fn a_composition_reads_back_from_its_text() {
        let c = parse_composition("crop=bbox,seg=off,pose=learned,estimator=my.onnx").unwrap();
        assert_eq!(parse_composition(&c.to_string()).unwrap(), c);
        assert_eq!(c.planner, PlannerChoice::SixDof);
        assert_eq!(c.proposals, None);
        let g = parse_composition("grounding=ingress,pose=none").unwrap();
        assert_eq!(g.proposals, Some(ProposalsChoice::Learned));
        assert_eq!(parse_composition(&g.to_string()).unwrap(), g);
        let t = parse_composition("proposals=depth,grounding=oracle").unwrap();
        assert_eq!(t.proposals, Some(ProposalsChoice::Depth));
        assert_eq!(parse_composition(&t.to_string()).unwrap(), t);
        assert!(c.silhouette_for_glass);
        let paper = parse_composition("glass=points").unwrap();
        assert!(!paper.silhouette_for_glass);
        assert_eq!(parse_composition(&paper.to_string()).unwrap(), paper);
        let two_d = parse_composition("pose=none").unwrap();
        assert_eq!(
            (two_d.planner, two_d.segment),
            (PlannerChoice::Ingress, false)
        );
    }

    #[test]
    fn bad_compositions_name_the_key_or_the_conflict() {
        let err = |s: &str| parse_composition(s).unwrap_err().to_string();
        assert!(
            err("grounding=magic").contains("`grounding=magic`: choose oracle, ingress or learned")
        );
        assert!(err("proposals=magic").contains("choose learned, truth or depth"));
        assert!(err("colour=red").contains("unknown key `colour`"));
        assert!(err("pose").contains("not key=value"));
        assert!(err("pose=none,planner=six-dof").contains("needs a pose stage"));
        assert!(err("pose=oracle,seg=on").contains("seg=on needs pose=learned"));
        assert!(err("crop=bbox,crop=mask").contains("given twice"));
        assert!(
            err("pose=oracle,glass=silhouette").contains("glass=silhouette needs pose=learned")
        );
        assert!(err("glass=magic").contains("choose silhouette or points"));
    }
}
