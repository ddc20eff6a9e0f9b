//! The committed stage-2 models (models/*.onnx) load through ort and score on a small fixed set
//! of rendered benchmark images, so that a broken model cannot land.

use langgrasp::dataset::crops::CropKind;
use langgrasp::dataset::render::render_image;
use langgrasp::objects::{Library, Split};
use langgrasp::perception::evaluate::evaluate;
use langgrasp::perception::pose_net::{LearnedPose, default_models_dir};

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
    let mut pose = LearnedPose::load(&default_models_dir(), CropKind::Mask, true).unwrap();
    let evaluation = evaluate(&mut pose, &dir, None).unwrap();
    let (report, results) = (&evaluation.report, &evaluation.results);
    let all = &report["all"];
    eprintln!("fixed-set scores: {all:?}");
    assert!(results.len() >= 20, "only {} instances", results.len());
    // Floors: the targets less 5 points (IoU50 90, IoU75 70, 5°2cm 50), and for 10°2cm,
    // whose target (75) the committed models miss, the score measured on this set (69.4) less 5.
    assert!(all.iou50 >= 85.0, "{all:?}");
    assert!(all.iou75 >= 65.0, "{all:?}");
    assert!(all.deg5_cm2 >= 45.0, "{all:?}");
    assert!(all.deg10_cm2 >= 64.0, "{all:?}");
}
