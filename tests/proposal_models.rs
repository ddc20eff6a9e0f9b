//! The committed proposal networks (models/proposals.onnx and models/proposal_head.onnx) load
//! through ort and score on a small fixed set of rendered benchmark images, and the model-free
//! depth baseline misses what returns no depth, so that a broken model or a broken metric cannot
//! land.

use langgrasp::dataset::eval_proposals::{ProposalEvaluation, evaluate_proposals};
use langgrasp::dataset::render::observation;
use langgrasp::dataset::render::{load_image, load_rgb, render_image};
use langgrasp::objects::{COLOUR_NAMES, Category};
use langgrasp::objects::{Library, Split};
use langgrasp::perception::pose::net::default_models_dir;
use langgrasp::perception::proposals::head::TwoStageProposals;
use langgrasp::perception::proposals::net::{LearnedProposals, PROPOSALS_FILE};
use langgrasp::perception::proposals::shape::{rules_out, shape_of, with_shape_category};
use langgrasp::perception::proposals::{DepthProposals, ProposalStage};
use langgrasp::perception::stages::Proposal;
use std::path::PathBuf;

/// Images in the fixed set, and its seed (not the evaluation set's, not the training set's).
const IMAGES: usize = 8;
const SEED: u64 = 515151;

/// Floors at what the committed models measure on this deterministic set (29 instances to
/// find), rounded down at the second decimal: a change that loses one instance fails. A change
/// of models that is meant to move them sets them anew. The first stage alone: mask AP50 58.08,
/// recall50 96.55 (28 of 29), category accuracy 71.43.
const FLOOR_MASK_AP50: f64 = 58.07;
const FLOOR_RECALL50: f64 = 96.55;
const FLOOR_CATEGORY_ACC: f64 = 71.42;
/// Both stages: mask AP50, AP75, recall50, category and colour accuracy all 100; mean mask IoU
/// 0.9743 (0.966 before the depth surfaces completed the head's masks).
const TWO_STAGE_FLOORS: Floors = Floors {
    mask_ap50: 100.0,
    mask_ap75: 100.0,
    recall50: 100.0,
    category_acc: 100.0,
    colour_acc: 100.0,
    mean_mask_iou: 0.9743,
};
/// The depth baseline: recall50 93.10 (27 of 29) and colour accuracy 96.29 (the name nearest
/// to the mean RGB, before the pixels' vote, scored 38.9 on seed 1's 60 images).
const FLOOR_DEPTH_RECALL50: f64 = 93.10;
const FLOOR_DEPTH_COLOUR_ACC: f64 = 96.29;

struct Floors {
    mask_ap50: f64,
    mask_ap75: f64,
    recall50: f64,
    category_acc: f64,
    colour_acc: f64,
    mean_mask_iou: f64,
}

/// The fixed set rendered into a folder of its own for the test `name`.
fn fixed_set(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("langgrasp-{name}-{}", std::process::id()));
    let lib_dir = Library::default_dir();
    let library = Library::load(&lib_dir).unwrap();
    for i in 0..IMAGES {
        render_image(&library, &lib_dir, Split::Benchmark, SEED, i, &dir).unwrap();
    }
    dir
}

fn score(stage: &mut ProposalStage, dir: &std::path::Path) -> ProposalEvaluation {
    evaluate_proposals(stage, dir, &Library::default_dir(), None, None, &|| {}).unwrap()
}

/// The two-stage source kept an account of its steps (`eval-proposals --profile`): one network
/// run, one pass over the points above the table and one completion of the masks per frame, at least one head run per
/// frame.
fn assert_profiled(stage: &ProposalStage, frames: usize) {
    let ProposalStage::Perceives(source) = stage else {
        panic!("a perceiving stage")
    };
    let times = source.step_times();
    let runs = |name: &str| {
        times
            .steps()
            .iter()
            .find(|s| s.name == name)
            .map_or(0, |s| s.calls)
    };
    assert_eq!(runs("network: ONNX Runtime"), frames, "{times:?}");
    assert_eq!(runs("depth: points above the table"), frames, "{times:?}");
    assert!(runs("head: ONNX Runtime") >= frames, "{times:?}");
    assert_eq!(
        runs("masks completed by depth outlines"),
        frames,
        "{times:?}"
    );
}

#[test]
fn the_committed_proposal_network_and_the_baselines_score_on_a_fixed_set() {
    let dir = fixed_set("proposals");
    let truth = score(&mut ProposalStage::Truth, &dir);
    let all = &truth.report["all"];
    assert_eq!(all.mask_ap50, Some(100.0), "the truth scores 100: {all:?}");
    assert_eq!(all.recall50, Some(100.0));
    assert!(all.instances >= 20, "only {} instances", all.instances);

    let model = default_models_dir().join(PROPOSALS_FILE);
    let mut learned = ProposalStage::Perceives(Box::new(LearnedProposals::load(&model).unwrap()));
    let learned = score(&mut learned, &dir);
    let l = &learned.report["all"];
    eprintln!("learned on the fixed set: {l:?}");
    assert!(l.mask_ap50.unwrap() >= FLOOR_MASK_AP50, "{l:?}");
    assert!(l.recall50.unwrap() >= FLOOR_RECALL50, "{l:?}");
    assert!(l.category_acc.unwrap() >= FLOOR_CATEGORY_ACC, "{l:?}");

    let mut stage = ProposalStage::Perceives(Box::new(
        TwoStageProposals::in_dir(&default_models_dir()).unwrap(),
    ));
    let two_stage = score(&mut stage, &dir);
    assert_profiled(&stage, two_stage.frame_s.len());
    let t = &two_stage.report["all"];
    eprintln!("both stages on the fixed set: {t:?}");
    let f = TWO_STAGE_FLOORS;
    assert!(t.mask_ap50.unwrap() >= f.mask_ap50, "{t:?}");
    assert!(t.mask_ap75.unwrap() >= f.mask_ap75, "{t:?}");
    assert!(t.recall50.unwrap() >= f.recall50, "{t:?}");
    assert!(t.category_acc.unwrap() >= f.category_acc, "{t:?}");
    assert!(t.colour_acc.unwrap() >= f.colour_acc, "{t:?}");
    assert!(t.mean_mask_iou.unwrap() >= f.mean_mask_iou, "{t:?}");

    let depth = score(
        &mut ProposalStage::Perceives(Box::new(DepthProposals::default())),
        &dir,
    );
    let d = &depth.report["all"];
    eprintln!("depth baseline on the fixed set: {d:?}");
    // Depth alone cannot name a can (it has no such rule) nor see glass.
    assert!(d.recall50.unwrap() >= FLOOR_DEPTH_RECALL50, "{d:?}");
    assert_eq!(depth.report["can"].category_acc, Some(0.0));
    assert!(d.colour_acc.unwrap() >= FLOOR_DEPTH_COLOUR_ACC, "{d:?}");
}

/// A proposal of `mask` labelled `category` with probabilities `probs`, and opaque.
fn labelled(
    mask: Vec<bool>,
    bbox: langgrasp::geometry::PixelRect,
    category: Category,
    probs: [f32; 4],
) -> Proposal {
    let mut colour_probs = [0.0; COLOUR_NAMES.len()];
    colour_probs[0] = 1.0;
    Proposal {
        bbox,
        mask,
        category,
        category_probs: probs,
        score: 1.0,
        colour_probs,
        feature: Vec::new(),
    }
}

#[test]
fn the_depth_shape_keeps_every_true_category_and_corrects_a_can_called_a_bottle() {
    let dir = fixed_set("shape");
    let (mut measured, mut corrected) = (0, 0);
    for i in 0..IMAGES {
        let image = load_image(&dir, i).unwrap();
        let rgb = load_rgb(&dir, i).unwrap();
        let obs = observation(&image.meta, &image, &rgb);
        for (inst, mask, bbox) in image.evaluable() {
            let truth = labelled(mask.clone(), bbox, inst.category, [0.25; 4]);
            let Some(shape) = shape_of(&obs, &truth) else {
                continue;
            };
            measured += 1;
            assert!(
                !rules_out(&shape, inst.category),
                "{}: {shape:?}",
                inst.object
            );
            if inst.category != Category::Can || !rules_out(&shape, Category::Bottle) {
                continue;
            }
            // The head's mistake on a white can: sure it is a bottle.
            let called = labelled(mask, bbox, Category::Bottle, [0.8, 0.0, 0.0, 0.2]);
            let mut glass = called.clone();
            glass.colour_probs = [0.0; COLOUR_NAMES.len()];
            glass.colour_probs[COLOUR_NAMES.len() - 1] = 1.0;
            let checked = with_shape_category(called, &obs);
            assert_eq!(
                checked.category,
                Category::Can,
                "{}: {shape:?}",
                inst.object
            );
            assert_eq!(checked.category_probs, [0.2, 0.0, 0.0, 0.8]);
            // Through glass the depth is what lies behind: left to the head.
            assert_eq!(with_shape_category(glass.clone(), &obs), glass);
            corrected += 1;
        }
    }
    eprintln!("{measured} shapes measured, {corrected} cans called bottles corrected");
    assert!(measured >= 15, "only {measured} shapes measured");
    assert!(corrected >= 1, "no can to correct in the fixed set");
    let _ = std::fs::remove_dir_all(&dir);
}
