//! `langgrasp eval-grounding`: stage 1 alone on the benchmark scenes — each scene rendered
//! once as the benchmark renders it, every instruction grounded, and the grounding hit
//! (DESIGN.md: the chosen mask's IoU with the target's visible mask ≥ 0.5) counted overall,
//! per description type, per category and per prefix; optionally the same on a file of
//! hand-written paraphrases of the scenes' instructions.

use super::episode::SceneRun;
use super::run::{BenchError, load_scenes, prepare_scene};
use crate::method::Composition;
use crate::method::stages::build_grounding;
use crate::metrics::{GROUNDING_IOU, mask_iou};
use crate::objects::{Category, Library};
use crate::perception::stages::{GroundingFailure, Observation};
use crate::scene::wording::PREFIXES;
use crate::scene::{InstructionType, SceneFile};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One hand-written rewording of a scene's instruction (scenes/paraphrases.json).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Paraphrase {
    /// Scene file stem.
    pub scene: String,
    /// The id of the instruction it rewords.
    pub of: String,
    /// The target object id (the reworded instruction's).
    pub target: String,
    /// Description type (the reworded instruction's).
    #[serde(rename = "type")]
    pub kind: InstructionType,
    /// What the person says.
    pub text: String,
}

/// A paraphrase file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParaphraseFile {
    /// Format version.
    pub version: u32,
    /// What the file is.
    pub note: String,
    /// The paraphrases.
    pub paraphrases: Vec<Paraphrase>,
}

/// Accuracy of one group of instructions.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Accuracy {
    /// Instructions grounded.
    pub instructions: usize,
    /// Grounding hits, percent.
    pub accuracy: f64,
    /// Of them, grounded to nothing (`no_match`).
    pub no_match: usize,
}

/// Grounding accuracy of one set of instructions.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GroundingReport {
    /// Every instruction.
    pub all: Accuracy,
    /// Per description type a–e (percent).
    pub by_type: BTreeMap<String, f64>,
    /// Per target category (percent).
    pub by_category: BTreeMap<String, f64>,
    /// Per prefix of the paper's six (`other` for any other sentence frame), percent.
    pub by_prefix: BTreeMap<String, f64>,
}

/// What `eval-grounding` measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GroundingEvaluation {
    /// The stage-1 composition, in the `--compose` syntax.
    pub stage: String,
    /// The scenes' instructions.
    #[serde(flatten)]
    pub scenes: GroundingReport,
    /// The paraphrases, when a file was given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub paraphrases: Option<GroundingReport>,
    /// Stage-1 time per instruction, milliseconds (mean; proposals run once per scene).
    pub ms_per_instruction: f64,
}

/// One grounded instruction.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Grounded {
    /// Scene.
    pub scene: String,
    /// The scene instruction's id (a paraphrase's: the one it rewords).
    pub instruction: String,
    /// Text.
    pub text: String,
    /// Type.
    pub kind: InstructionType,
    /// Target category.
    pub category: Category,
    /// The target's object id.
    pub target: String,
    /// The object id of the scene object the grounding covers most (None: nothing grounded, or
    /// a grounding on no object).
    pub chosen: Option<String>,
    /// Hit.
    pub hit: bool,
    /// Grounded to nothing.
    pub no_match: bool,
    /// Why nothing was grounded.
    pub why: Option<String>,
    /// A paraphrase's (else the scene's own instruction).
    pub paraphrase: bool,
}

/// Grounds every instruction of the scenes in `scenes_dir` (and of `paraphrases`, when given)
/// with stage 1 of `composition`; `on_scene` is called after each scene.
pub fn evaluate_grounding(
    composition: &Composition,
    scenes_dir: &Path,
    objects_dir: &Path,
    models_dir: &Path,
    paraphrases: Option<&Path>,
    on_scene: &dyn Fn(),
) -> Result<(GroundingEvaluation, Vec<Grounded>), BenchError> {
    let library = Library::load(objects_dir)?;
    let scenes = load_scenes(scenes_dir, &library)?;
    let extra = match paraphrases {
        Some(p) => read_paraphrases(p, &scenes)?,
        None => Vec::new(),
    };
    let mut stage =
        build_grounding(composition, models_dir).map_err(|error| BenchError::Stage {
            method: "eval-grounding".into(),
            error,
        })?;
    let (mut own, mut reworded) = (Vec::new(), Vec::new());
    let mut elapsed_s = 0.0;
    for (name, scene) in &scenes {
        let (run, _) = prepare_scene(&library, objects_dir, name, scene).map_err(|why| {
            BenchError::SceneRun {
                scene: name.clone(),
                why,
            }
        })?;
        let asked = scene.instructions.iter().map(|i| Request {
            id: &i.id,
            text: &i.text,
            target: &i.target,
            kind: i.kind,
            paraphrase: false,
        });
        let asked_again = extra.iter().filter(|p| p.scene == *name).map(|p| Request {
            id: &p.of,
            text: &p.text,
            target: &p.target,
            kind: p.kind,
            paraphrase: true,
        });
        for request in asked.chain(asked_again) {
            let started = Instant::now();
            let g = ground_one(&mut stage, &run, scene, &request);
            elapsed_s += started.elapsed().as_secs_f64();
            if request.paraphrase {
                reworded.push(g);
            } else {
                own.push(g);
            }
        }
        on_scene();
    }
    let count = own.len() + reworded.len();
    let evaluation = GroundingEvaluation {
        stage: composition.to_string(),
        scenes: report(&own),
        paraphrases: paraphrases.map(|_| report(&reworded)),
        ms_per_instruction: elapsed_s * 1e3 / count.max(1) as f64,
    };
    own.extend(reworded);
    Ok((evaluation, own))
}

/// One instruction to ground: a scene's own, or a paraphrase of one (`id` is the instruction
/// it rewords).
struct Request<'a> {
    id: &'a str,
    text: &'a str,
    target: &'a str,
    kind: InstructionType,
    paraphrase: bool,
}

/// Grounds one instruction on a prepared scene and judges the hit.
fn ground_one(
    stage: &mut crate::perception::slots::GroundingStage,
    run: &SceneRun,
    scene: &SceneFile,
    request: &Request,
) -> Grounded {
    let &Request {
        id,
        text,
        target,
        kind,
        paraphrase,
    } = request;
    let index = scene
        .objects
        .iter()
        .position(|o| o.id == target)
        .expect("targets are checked when scenes and paraphrases load");
    let truth = run.truth(index);
    let obs = Observation::new(&run.observed.percept, text);
    let outcome = stage.ground(&obs, &truth);
    let target_mask = truth.target_mask();
    let hit = outcome
        .as_ref()
        .ok()
        .and_then(|g| g.mask.as_ref())
        .is_some_and(|m| mask_iou(m, &target_mask) >= GROUNDING_IOU);
    let chosen = outcome
        .as_ref()
        .ok()
        .and_then(|g| super::episode::chosen_object(run, g))
        .map(|i| scene.objects[i].id.clone());
    Grounded {
        scene: run.name.clone(),
        instruction: id.to_string(),
        text: text.to_string(),
        kind,
        category: run.truths[index].category,
        target: target.to_string(),
        chosen,
        hit,
        no_match: matches!(outcome, Err(GroundingFailure::NoMatch(_))),
        why: outcome.as_ref().err().map(ToString::to_string),
        paraphrase,
    }
}

/// What stage 1 made of one free-form instruction on a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Asked {
    /// The instruction.
    pub text: String,
    /// The grounding and the scene object it covers most, or why there is none.
    pub outcome: Result<(crate::perception::stages::Grounding, Option<String>), GroundingFailure>,
}

/// Grounds each of `texts` on the scene in `scene_file` with stage 1 of `composition` (the
/// scene rendered once, as the benchmark renders it).
pub fn ground_texts(
    composition: &Composition,
    scene_file: &Path,
    objects_dir: &Path,
    models_dir: &Path,
    texts: &[String],
) -> Result<Vec<Asked>, BenchError> {
    let library = Library::load(objects_dir)?;
    let scene = SceneFile::load(scene_file, &library)?;
    let name = scene_file
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    let mut stage =
        build_grounding(composition, models_dir).map_err(|error| BenchError::Stage {
            method: "ground".into(),
            error,
        })?;
    let (run, _) = prepare_scene(&library, objects_dir, &name, &scene)
        .map_err(|why| BenchError::SceneRun { scene: name, why })?;
    Ok(texts
        .iter()
        .map(|text| {
            // Stage 1 reads the truth only for an oracle or ground-truth proposals; the first
            // object stands in as the target for those.
            let truth = run.truth(0);
            let obs = Observation::new(&run.observed.percept, text);
            let outcome = stage.ground(&obs, &truth).map(|g| {
                let object =
                    super::episode::chosen_object(&run, &g).map(|i| scene.objects[i].id.clone());
                (g, object)
            });
            Asked {
                text: text.clone(),
                outcome,
            }
        })
        .collect())
}

/// Reads a paraphrase file and checks each entry against the scenes.
pub fn read_paraphrases(
    path: &Path,
    scenes: &[(String, SceneFile)],
) -> Result<Vec<Paraphrase>, BenchError> {
    let bad = |why: String| BenchError::Paraphrases {
        path: path.to_path_buf(),
        why,
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    let file: ParaphraseFile = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    for (i, p) in file.paraphrases.iter().enumerate() {
        let at = format!("paraphrases[{i}] (\"{}\")", p.text);
        let (_, scene) = scenes
            .iter()
            .find(|(name, _)| *name == p.scene)
            .ok_or_else(|| bad(format!("{at}: no scene `{}` in the scenes folder", p.scene)))?;
        let original = scene
            .instructions
            .iter()
            .find(|ins| ins.id == p.of)
            .ok_or_else(|| bad(format!("{at}: {} has no instruction `{}`", p.scene, p.of)))?;
        if original.target != p.target || original.kind != p.kind {
            return Err(bad(format!(
                "{at}: target {} / type {} differ from {}'s {} / {}",
                p.target,
                p.kind.letter(),
                p.of,
                original.target,
                original.kind.letter()
            )));
        }
    }
    Ok(file.paraphrases)
}

/// The accuracy of `grounded`, overall and per group.
pub fn report(grounded: &[Grounded]) -> GroundingReport {
    let pct =
        |g: &[&Grounded]| 100.0 * g.iter().filter(|x| x.hit).count() as f64 / g.len().max(1) as f64;
    let all: Vec<&Grounded> = grounded.iter().collect();
    let group = |key: &dyn Fn(&Grounded) -> String| {
        let mut groups: BTreeMap<String, Vec<&Grounded>> = BTreeMap::new();
        for g in grounded {
            groups.entry(key(g)).or_default().push(g);
        }
        groups
            .into_iter()
            .map(|(k, v)| (k, round2(pct(&v))))
            .collect()
    };
    GroundingReport {
        all: Accuracy {
            instructions: grounded.len(),
            accuracy: round2(pct(&all)),
            no_match: grounded.iter().filter(|g| g.no_match).count(),
        },
        by_type: group(&|g| g.kind.letter().to_string()),
        by_category: group(&|g| g.category.name().to_string()),
        by_prefix: group(&|g| prefix_of(&g.text)),
    }
}

/// Which of the paper's six prefixes `text` starts with (`other` for none).
pub fn prefix_of(text: &str) -> String {
    PREFIXES
        .iter()
        .find(|(start, end)| text.starts_with(start) && text.ends_with(end))
        .map(|(start, end)| {
            if end.is_empty() {
                start.trim().to_string()
            } else {
                format!("{start}___{end}")
            }
        })
        .unwrap_or_else(|| "other".into())
}

/// The report as a short text table (what `eval-grounding` prints).
pub fn table(e: &GroundingEvaluation) -> String {
    let mut out = format!("stage 1: {}\n", e.stage);
    let mut section = |title: &str, r: &GroundingReport| {
        out += &format!(
            "{title}: {} instructions, accuracy {:.1}% ({} no_match)\n",
            r.all.instructions, r.all.accuracy, r.all.no_match
        );
        let line = |m: &BTreeMap<String, f64>| {
            m.iter()
                .map(|(k, v)| format!("{k} {v:.1}"))
                .collect::<Vec<_>>()
                .join(" | ")
        };
        out += &format!("  by type:     {}\n", line(&r.by_type));
        out += &format!("  by category: {}\n", line(&r.by_category));
        out += &format!("  by prefix:   {}\n", line(&r.by_prefix));
    };
    section("scenes", &e.scenes);
    if let Some(p) = &e.paraphrases {
        section("paraphrases", p);
    }
    out += &format!("{:.1} ms per instruction\n", e.ms_per_instruction);
    out
}

fn round2(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

/// The default paraphrase file of a scenes folder.
pub fn default_paraphrases(scenes_dir: &Path) -> PathBuf {
    scenes_dir.join("paraphrases.json")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixes_are_named_as_the_paper_writes_them() {
        assert_eq!(prefix_of("Hand the mug to me"), "Hand ___ to me");
        assert_eq!(prefix_of("Pass me the mug"), "Pass me");
        assert_eq!(prefix_of("Could you get the mug"), "other");
    }
}
