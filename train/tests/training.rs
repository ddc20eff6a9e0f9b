//! A tiny training run lowers the loss, the exported ONNX computes what burn computes (through
//! ort) to 1e-4, and the same seed trains the same network bit for bit. Run with
//! `cargo test --release -p langgrasp-train` (burn takes about twelve minutes to compile on two
//! cores, so CI's `make test` leaves these out; `make train` runs the same parity check on every
//! export).

use langgrasp::geometry::{CameraPose, Intrinsics, Point3};
use langgrasp::objects::Category;
use langgrasp::perception::pose::crops::{POSE_POINTS, SEG_POINTS};
use langgrasp::perception::pose::net::category_code;
use langgrasp::perception::proposals::head::{HEAD_CHANNELS, HEAD_SIZE, ProposalHead};
use langgrasp::perception::proposals::net::{LearnedProposals, input_size, network_input};
use langgrasp::perception::stages::Observation;
use langgrasp_train::head::{HeadSample, export_head, head_burn, train_head};
use langgrasp_train::proposals::{FrameSample, export_proposals, proposals_burn, train_proposals};
use langgrasp_train::{
    PoseSample, SegSample, TrainConfig, export, max_abs_difference, ort_gap, run_burn, train_pose,
    train_segmenter,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Points in a cube; the object is everything above a tilted plane.
fn synthetic_seg(n: usize, seed: u64) -> Vec<SegSample> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let mut points = Vec::new();
            let mut labels = Vec::new();
            for _ in 0..SEG_POINTS {
                let p: [f32; 3] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                labels.push(f32::from(u8::from(p[2] > 0.3 * p[0])));
                points.extend(p);
            }
            SegSample {
                points,
                category: category_code(Category::Bowl),
                labels,
            }
        })
        .collect()
}

/// Points of a shifted cloud; the target is its shift.
fn synthetic_pose(n: usize, seed: u64) -> Vec<PoseSample> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let shift: [f32; 3] = std::array::from_fn(|_| rng.random_range(-0.5..0.5));
            let points = (0..POSE_POINTS)
                .flat_map(|_| {
                    std::array::from_fn::<f32, 3, _>(|i| rng.random_range(-0.5..0.5) + shift[i])
                })
                .collect();
            let mut target = [0.0; 12];
            target[6..9].copy_from_slice(&shift);
            PoseSample {
                points,
                category: category_code(Category::Mug),
                target,
                weight: [1.0; 12],
            }
        })
        .collect()
}

/// burn's CPU random source is global: tests that train take turns, so that each run's
/// initial weights come from its own seed.
static TRAINING: std::sync::Mutex<()> = std::sync::Mutex::new(());

const TINY: TrainConfig = TrainConfig {
    epochs: 4,
    batch: 16,
    learning_rate: 3e-3,
    seed: 3,
};

#[test]
fn a_tiny_segmenter_run_lowers_the_loss_and_exports_faithfully() {
    let samples = synthetic_seg(64, 1);
    let (model, losses) = {
        let _turn = TRAINING.lock().unwrap();
        train_segmenter(&samples, TINY, |_, _| {})
    };
    assert!(
        losses.last().unwrap() < &(losses[0] * 0.9),
        "losses {losses:?}"
    );
    let path = std::env::temp_dir().join(format!("langgrasp-seg-{}.onnx", std::process::id()));
    export(&model, SEG_POINTS, |m, (p, c)| m.forward(p, c), &path).unwrap();
    let gap = ort_gap(
        &path,
        SEG_POINTS,
        &samples[0].points,
        Category::Bowl,
        |p, c| model.forward(p, c),
    )
    .unwrap();
    assert!(gap <= 1e-4, "ONNX differs from burn by {gap}");
}

#[test]
fn a_tiny_estimator_run_lowers_the_loss_and_exports_faithfully() {
    let samples = synthetic_pose(64, 2);
    let (model, losses) = {
        let _turn = TRAINING.lock().unwrap();
        train_pose(&samples, TINY, |_, _| {})
    };
    assert!(
        losses.last().unwrap() < &(losses[0] * 0.9),
        "losses {losses:?}"
    );
    let path = std::env::temp_dir().join(format!("langgrasp-pose-{}.onnx", std::process::id()));
    export(&model, POSE_POINTS, |m, (p, c)| m.forward(p, c), &path).unwrap();
    let gap = ort_gap(
        &path,
        POSE_POINTS,
        &samples[0].points,
        Category::Mug,
        |p, c| model.forward(p, c),
    )
    .unwrap();
    assert!(gap <= 1e-4, "ONNX differs from burn by {gap}");
}

#[test]
fn the_same_seed_trains_the_same_network_bit_for_bit() {
    let samples = synthetic_pose(32, 4);
    let run = |seed| {
        let _turn = TRAINING.lock().unwrap();
        let config = TrainConfig { seed, ..TINY };
        let (model, losses) = train_pose(&samples, config, |_, _| {});
        let out = run_burn(
            |p, c| model.forward(p, c),
            &samples[0].points,
            POSE_POINTS,
            Category::Mug,
        );
        (losses, out)
    };
    let (a, b, other) = (run(11), run(11), run(12));
    assert_eq!(a, b);
    assert_ne!(a.0, other.0, "another seed trains another network");
}

/// A 640 × 480 frame: a grey table 1 m away with one red 80 × 80-pixel block 5 cm proud of it,
/// and its training sample (the block a mug).
fn synthetic_frame() -> (Vec<u8>, Vec<f32>, FrameSample) {
    let k = Intrinsics::D415_640X480;
    let (w, h) = (k.width as usize, k.height as usize);
    let mut rgb = vec![128u8; w * h * 3];
    let mut depth = vec![1.0f32; w * h];
    let mut instances = vec![0u16; w * h];
    for v in 160..240 {
        for u in 240..320 {
            let i = v * w + u;
            rgb[3 * i..3 * i + 3].copy_from_slice(&[200, 30, 25]);
            depth[i] = 0.95;
            instances[i] = 1;
        }
    }
    let (sw, sh) = input_size(&k);
    let input = network_input(&k, &rgb, &depth);
    let at = |x: usize, y: usize| instances[(y * 4 + 2) * w + x * 4 + 2];
    let mut class = vec![0u8; sw * sh];
    let mut centre = vec![0.0f32; sw * sh];
    let mut offset = vec![0.0f32; 2 * sw * sh];
    for y in 0..sh {
        for x in 0..sw {
            let i = y * sw + x;
            let (dx, dy) = (70.0 - x as f32, 50.0 - y as f32);
            centre[i] = (-(dx * dx + dy * dy) / 8.0).exp();
            if at(x, y) == 1 {
                class[i] = 3;
                offset[i] = dx;
                offset[sw * sh + i] = dy;
            }
        }
    }
    let sample = FrameSample {
        size: (sw, sh),
        input,
        class,
        centre,
        offset,
        colour: vec![0u8; sw * sh],
    };
    (rgb, depth, sample)
}

#[test]
fn a_tiny_proposal_run_lowers_the_loss_and_exports_faithfully() {
    let (rgb, depth, sample) = synthetic_frame();
    let samples = vec![sample.clone(), sample];
    let config = TrainConfig {
        epochs: 6,
        batch: 2,
        learning_rate: 3e-3,
        seed: 5,
    };
    let (model, losses) = {
        let _turn = TRAINING.lock().unwrap();
        train_proposals(&samples, config, |_, _| {})
    };
    assert!(
        losses.last().unwrap() < &(losses[0] * 0.9),
        "losses {losses:?}"
    );
    let path = std::env::temp_dir().join(format!("langgrasp-props-{}.onnx", std::process::id()));
    export_proposals(&model, &path).unwrap();
    // The network's input is the frame alone; the table the observation measures (none in this
    // frame, which faces a wall) plays no part in it.
    let obs = Observation::of_frame(
        &rgb,
        &depth,
        Intrinsics::D415_640X480,
        CameraPose::looking_at(Point3::origin(), Point3::new(0.0, 0.0, 1.0)),
        "",
    );
    let theirs = LearnedProposals::load(&path).unwrap().heads(&obs).unwrap();
    let ours = proposals_burn(&model, &samples[0].input);
    assert_eq!(ours.len(), theirs.len());
    let gap = max_abs_difference(&ours, &theirs);
    assert!(gap <= 1e-3, "ONNX differs from burn by {gap}");
}

/// Crops of a bright square on a dark ground (an object, its mask the square) and of the dark
/// ground alone (background).
fn synthetic_head_samples() -> Vec<HeadSample> {
    let n = HEAD_SIZE;
    let plane = n * n;
    let crop = |object: bool| {
        let mut input = vec![0.1f32; HEAD_CHANNELS * plane];
        let mut mask = vec![0.0f32; plane];
        if object {
            for y in 12..36 {
                for x in 16..32 {
                    let i = y * n + x;
                    input[i] = 0.9;
                    input[5 * plane + i] = 1.0;
                    mask[i] = 1.0;
                }
            }
        }
        HeadSample {
            input,
            class: if object { 3 } else { 0 },
            colour: 2,
            mask,
        }
    };
    vec![crop(true), crop(false), crop(true), crop(false)]
}

#[test]
fn a_tiny_head_run_lowers_the_loss_and_exports_faithfully() {
    let samples = synthetic_head_samples();
    let config = TrainConfig {
        epochs: 8,
        batch: 4,
        learning_rate: 3e-3,
        seed: 5,
    };
    let (model, losses) = {
        let _turn = TRAINING.lock().unwrap();
        train_head(&samples, config, |_, _| {})
    };
    assert!(
        losses.last().unwrap() < &(losses[0] * 0.9),
        "losses {losses:?}"
    );
    let path = std::env::temp_dir().join(format!("langgrasp-head-{}.onnx", std::process::id()));
    export_head(&model, &path).unwrap();
    let theirs = ProposalHead::load(&path)
        .unwrap()
        .run(samples[0].input.clone())
        .unwrap();
    let ours = head_burn(&model, &samples[0].input);
    assert_eq!(ours.len(), theirs.len());
    let gap = max_abs_difference(&ours, &theirs);
    assert!(gap <= 1e-3, "ONNX differs from burn by {gap}");
}

/// Three objects per frame, each with random inputs; each text's first word feature says which
/// slot it means, so that the grounder has something to learn.
fn synthetic_grounding() -> langgrasp_train::grounder::GroundingData {
    use langgrasp::perception::grounding::matt_inputs::{
        CONTEXT, LOCATION, MAX_OBJECTS, MAX_WORDS, NEIGHBOURS, ObjectInputs, VISUAL, WordInputs,
    };
    use langgrasp::perception::language::TOKEN_FEATURE_DIM;
    use langgrasp_train::grounder::{Frame, GroundingData, Sample};
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut random =
        |n: usize| -> Vec<f32> { (0..n).map(|_| rng.random_range(-1.0..1.0)).collect() };
    let frames: Vec<Frame> = (0..2)
        .map(|_| Frame {
            objects: ObjectInputs {
                slots: vec![0, 1, 2],
                visual: random(MAX_OBJECTS * VISUAL),
                location: random(MAX_OBJECTS * LOCATION),
                context: random(MAX_OBJECTS * NEIGHBOURS * CONTEXT),
                context_mask: (0..MAX_OBJECTS * NEIGHBOURS)
                    .map(|i| f32::from(u8::from(i % NEIGHBOURS < 2)))
                    .collect(),
            },
        })
        .collect();
    let texts: Vec<WordInputs> = (0..3)
        .map(|slot| {
            let mut words = vec![0.0f32; MAX_WORDS * TOKEN_FEATURE_DIM];
            for t in 0..6 {
                words[t * TOKEN_FEATURE_DIM + slot] = 1.0;
            }
            WordInputs {
                words,
                mask: (0..MAX_WORDS).map(|t| f32::from(u8::from(t < 6))).collect(),
                cut_from: None,
            }
        })
        .collect();
    let samples: Vec<Sample> = (0..12)
        .map(|i| Sample {
            frame: i % 2,
            text: i % 3,
            target: i % 3,
        })
        .collect();
    let others = (0..samples.len())
        .map(|i| {
            (0..samples.len())
                .filter(|&j| {
                    samples[j].frame == samples[i].frame && samples[j].target != samples[i].target
                })
                .collect()
        })
        .collect();
    GroundingData {
        frames,
        strings: (0..3).map(|i| format!("text {i}")).collect(),
        texts,
        samples,
        others,
    }
}

#[test]
fn a_tiny_grounder_run_lowers_the_loss_and_exports_faithfully() {
    use langgrasp::perception::grounding::matt_net::GrounderNet;
    use langgrasp_train::grounder::{export_grounder, grounder_burn, train_grounder};
    let data = synthetic_grounding();
    let config = TrainConfig {
        epochs: 30,
        batch: 4,
        learning_rate: 3e-3,
        seed: 5,
    };
    let (model, losses) = {
        let _turn = TRAINING.lock().unwrap();
        train_grounder(&data, config, |_, _| {})
    };
    assert!(
        losses.last().unwrap() < &(losses[0] * 0.5),
        "losses {losses:?}"
    );
    let path = std::env::temp_dir().join(format!("langgrasp-grounder-{}.onnx", std::process::id()));
    export_grounder(&model, &path).unwrap();
    let mut net = GrounderNet::load(&path).unwrap();
    for i in 0..3 {
        let (ours, inputs) = grounder_burn(&model, &data, i);
        let theirs = net.run(inputs).unwrap();
        let mut both = theirs.scores;
        both.extend(theirs.weights);
        let gap = max_abs_difference(&ours, &both);
        assert!(gap <= 1e-4, "ONNX differs from burn by {gap}");
    }
}
