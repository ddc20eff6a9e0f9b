//! The committed stage-2 models (models/*.onnx) load through ort and score on a small fixed set
//! of rendered benchmark images, so that a broken model cannot land.

use langgrasp::dataset::evaluate::{CropSource, evaluate};
use langgrasp::dataset::render::render_image;
use langgrasp::objects::{Library, Split};
use langgrasp::perception::pose::crops::CropKind;
use langgrasp::perception::pose::net::{LearnedPose, PoseModelFiles, default_models_dir};

fn committed() -> PoseModelFiles {
    PoseModelFiles::in_dir(&default_models_dir())
}

/// Images in the fixed set, and its seed.
const IMAGES: usize = 8;
const SEED: u64 = 424242;

#[test]
fn committed_models_score_on_a_fixed_benchmark_set() {
    let dir = std::env::temp_dir().join(format!("langgrasp-eval-{}", std::process::id()));
    let lib_dir = Library::default_dir();
    let library = Library::load(&lib_dir).unwrap();
    for i in 0..IMAGES {
        render_image(&library, &lib_dir, Split::Benchmark, SEED, i, &dir).unwrap();
    }
    let mut pose = LearnedPose::load(&committed(), CropKind::Mask, true).unwrap();
    let evaluation = evaluate(&mut pose, &dir, None, &mut CropSource::Truth).unwrap();
    let (report, results) = (&evaluation.report, &evaluation.results);
    let all = &report["all"];
    eprintln!("fixed-set scores: {all:?}");
    assert!(results.len() >= 20, "only {} instances", results.len());
    assert_eq!(all.missed, 0, "instances without an estimate");
    // Floors: the targets less 5 points (IoU50 90, IoU75 70, 5°2cm 50, 10°2cm 75). The
    // committed models score 94.4, 86.1, 83.3 and 88.9 on this set.
    assert!(all.iou50 >= 85.0, "{all:?}");
    assert!(all.iou75 >= 65.0, "{all:?}");
    assert!(all.deg5_cm2 >= 45.0, "{all:?}");
    assert!(all.deg10_cm2 >= 70.0, "{all:?}");
    // The paper's finding, with the same 5-point slack: segmentation lifts a box crop's 5°2cm by
    // at least 20 points, and box + segmentation comes within 10 points of mask + segmentation.
    let box_score = |segment| {
        let mut pose = LearnedPose::load(&committed(), CropKind::Bbox, segment).unwrap();
        evaluate(&mut pose, &dir, None, &mut CropSource::Truth)
            .unwrap()
            .report["all"]
            .clone()
    };
    let (bare, segmented) = (box_score(false), box_score(true));
    eprintln!("box crop: without segmentation {bare:?}, with {segmented:?}");
    assert!(segmented.deg5_cm2 - bare.deg5_cm2 >= 15.0);
    for (b, m) in [
        (segmented.iou50, all.iou50),
        (segmented.iou75, all.iou75),
        (segmented.deg5_cm2, all.deg5_cm2),
        (segmented.deg10_cm2, all.deg10_cm2),
    ] {
        assert!(m - b <= 15.0, "box {segmented:?} against mask {all:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
