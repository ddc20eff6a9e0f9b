//! `langgrasp dataset`: the images of each split hold only that split's instances, meta.json
//! agrees with the images, the same seed renders the same bytes (in fresh GL contexts or in a
//! worker's reused ones), and a rerun keeps what is done.

use langgrasp::dataset::render::{
    DATASET_VERSION, already_rendered, image_dir, load_image, render_image,
};
use langgrasp::geometry::Pose;
use langgrasp::objects::{DEFAULT_SEED, Library, Split, generate_library, write_library};
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("langgrasp-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A library like the committed one but with two training instances per category, written to
/// a temporary folder: the training split's meshes are not committed (`objects generate` makes
/// them), and a clean clone must pass.
fn small_library(name: &str) -> (PathBuf, Library) {
    let dir = temp_dir(name);
    let library = write_library(&dir, DEFAULT_SEED, &generate_library(DEFAULT_SEED, 2)).unwrap();
    (dir, library)
}

fn bytes(dir: &Path, index: usize, file: &str) -> Vec<u8> {
    std::fs::read(image_dir(dir, index).join(file)).unwrap()
}

#[test]
fn images_hold_their_split_and_meta_matches_the_pixels() {
    let (lib_dir, library) = small_library("dataset-lib-split");
    let dir = temp_dir("dataset-split");
    for split in [Split::Train, Split::Benchmark] {
        let out = dir.join(format!("{split:?}"));
        render_image(&library, &lib_dir, split, 3, 0, &out).unwrap();
        let image = load_image(&out, 0).unwrap();
        let k = image.meta.intrinsics;
        assert_eq!(image.meta.split, split);
        assert!((3..=6).contains(&image.meta.instances.len()));
        for inst in &image.meta.instances {
            let record = library.get(&inst.object, &lib_dir).unwrap();
            assert_eq!(record.split, split, "{} in a {split:?} image", inst.object);
            assert_eq!(record.category, inst.category);
            let pixels = image.instances.iter().filter(|&&v| v == inst.index).count();
            assert_eq!(pixels > 0, inst.bbox.is_some(), "{}", inst.object);
            if let Some([x0, y0, x1, y1]) = inst.bbox {
                assert!(x0 < x1 && x1 <= k.width && y0 < y1 && y1 <= k.height);
            }
            assert!((0.0..=1.0).contains(&inst.visible_fraction));
            // Hiding the robot from the render alone and cutting off what lies outside the
            // frame only ever lowers the fraction (the robot is drawn in both renders).
            assert!(
                inst.seen_fraction <= inst.visible_fraction + 1e-9,
                "{}: seen {} visible {}",
                inst.object,
                inst.seen_fraction,
                inst.visible_fraction
            );
            // The object stands in front of the camera.
            let pose = Pose::from(&inst.pose_in_camera);
            assert!(pose.translation.z > 0.2, "{}", inst.object);
        }
        // Depth comes back in metres at the sensor's millimetre step, with gaps where it
        // misses (edges, glass).
        let returns = image.depth_m.iter().filter(|&&z| z > 0.0).count();
        assert!(returns > image.depth_m.len() / 2);
        assert!(
            image
                .depth_m
                .iter()
                .all(|&z| z == 0.0 || (0.1..10.0).contains(&z))
        );
        assert!(
            image
                .depth_m
                .iter()
                .all(|&z| (z as f64 * 1e3 - (z as f64 * 1e3).round()).abs() < 1e-3)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&lib_dir);
}

#[test]
fn the_same_seed_renders_the_same_bytes_and_reruns_keep_done_images() {
    let (lib_dir, library) = small_library("dataset-lib-rerun");
    let (a, b) = (temp_dir("dataset-a"), temp_dir("dataset-b"));
    render_image(&library, &lib_dir, Split::Train, 5, 1, &a).unwrap();
    render_image(&library, &lib_dir, Split::Train, 5, 1, &b).unwrap();
    for file in ["rgb.png", "depth.png", "instances.png", "meta.json"] {
        assert!(bytes(&a, 1, file) == bytes(&b, 1, file), "{file} differs");
    }
    assert!(already_rendered(&a, Split::Train, 5, 1));
    assert!(!already_rendered(&a, Split::Train, 6, 1), "another seed");
    assert!(
        !already_rendered(&a, Split::Benchmark, 5, 1),
        "another split"
    );
    assert!(!already_rendered(&a, Split::Train, 5, 0), "not rendered");
    // The command renders image 0 only; image 1 is kept as it is.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_langgrasp"))
        .args([
            "dataset", "--split", "train", "--images", "2", "--seed", "5",
        ])
        .arg("--out")
        .arg(&a)
        .arg("--objects")
        .arg(&lib_dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("wrote 1 train images"), "{stdout}");
    assert!(stdout.contains("(1 were already there)"), "{stdout}");
    assert!(already_rendered(&a, Split::Train, 5, 0));
    // An image of an older dataset version is out of date: reading it says how to bring it up
    // to date, and a rerun renders it again.
    let meta = image_dir(&a, 1).join("meta.json");
    let text = std::fs::read_to_string(&meta).unwrap();
    let old = text.replacen(
        &format!("\"version\": {DATASET_VERSION}"),
        "\"version\": 1",
        1,
    );
    assert_ne!(old, text);
    std::fs::write(&meta, old).unwrap();
    assert!(!already_rendered(&a, Split::Train, 5, 1));
    let Err(why) = load_image(&a, 1) else {
        panic!("an image of dataset version 1 loaded");
    };
    let why = why.to_string();
    assert!(why.contains("000001/meta.json"), "{why}");
    assert!(why.contains("dataset version 1"), "{why}");
    assert!(why.contains("langgrasp dataset"), "{why}");
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
    let _ = std::fs::remove_dir_all(&lib_dir);
}

#[test]
fn a_worker_reusing_its_gl_contexts_renders_what_fresh_contexts_render() {
    use langgrasp::dataset::render::{DatasetSpec, render_dataset};
    let (lib_dir, library) = small_library("dataset-lib-reuse");
    let (shared, fresh) = (temp_dir("dataset-shared"), temp_dir("dataset-fresh"));
    let spec = DatasetSpec {
        split: Split::Train,
        seed: 8,
        images: 3,
    };
    // One worker draws all three images in the same two GL contexts.
    assert_eq!(
        render_dataset(&library, &lib_dir, spec, &shared, 1, &|| {}).unwrap(),
        3
    );
    for index in 0..3 {
        render_image(&library, &lib_dir, Split::Train, 8, index, &fresh).unwrap();
        for file in ["rgb.png", "depth.png", "instances.png", "meta.json"] {
            assert!(
                bytes(&shared, index, file) == bytes(&fresh, index, file),
                "image {index}: {file} differs"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&shared);
    let _ = std::fs::remove_dir_all(&fresh);
    let _ = std::fs::remove_dir_all(&lib_dir);
}
