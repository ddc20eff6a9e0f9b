//! The benchmark run: the same episodes whatever the number of jobs, the tables written whole,
//! and every method's episodes on two committed scenes equal to the committed reference's.

use langgrasp::bench::csv_rows::{EpisodeRow, read_rows};
use langgrasp::bench::{BenchOptions, run_bench};
use langgrasp::objects::Library;
use std::path::{Path, PathBuf};

fn two_scenes() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("langgrasp-bench-scenes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for name in ["scene_03.json", "scene_07.json"] {
        std::fs::copy(langgrasp::scene::default_dir().join(name), dir.join(name)).unwrap();
    }
    dir
}

fn options(scenes: &Path, out: &str, jobs: usize) -> BenchOptions {
    BenchOptions {
        scenes_dir: scenes.to_path_buf(),
        objects_dir: Library::default_dir(),
        models_dir: langgrasp::perception::pose::net::default_models_dir(),
        methods: langgrasp::method::named_methods(),
        out: std::env::temp_dir().join(format!("langgrasp-bench-{}-{out}", std::process::id())),
        jobs,
        images: false,
        command: "test".into(),
        scene_seed: None,
        shard: None,
    }
}

/// The reference ran with two jobs; one job gives its episodes, so the episodes do not depend
/// on how scenes are spread over workers.
#[test]
fn one_job_gives_the_reference_episodes_and_every_table_is_written() {
    let scenes = two_scenes();
    let serial = options(&scenes, "serial", 1);
    let result = run_bench(&serial, &|| {}).unwrap();
    let read = |f: &str| std::fs::read_to_string(serial.out.join(f)).unwrap();
    let summary = read("summary.csv");
    assert!(summary.starts_with("method,category,episodes,localized,grasped,l_auc,g_suc\n"));
    for file in ["table.md", "table.csv", "timings.csv", "run.json"] {
        assert!(serial.out.join(file).exists(), "{file}");
    }
    assert_eq!(
        result.episodes.len(),
        reference_rows(&["scene_03", "scene_07"]).len()
    );
    let written: Vec<EpisodeRow> = read_rows(&read("episodes.csv")).unwrap();
    assert_matches_reference(&written, &["scene_03", "scene_07"]);
}

/// The committed reference run's episodes.csv rows of `scenes`.
fn reference_rows(scenes: &[&str]) -> Vec<EpisodeRow> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/reference/episodes.csv");
    let rows: Vec<EpisodeRow> = read_rows(&std::fs::read_to_string(&path).unwrap()).unwrap();
    rows.into_iter()
        .filter(|r| scenes.contains(&r.scene.as_str()))
        .collect()
}

/// The simulation is deterministic: every method's episodes on `scenes`, learned ones included,
/// are the reference's, field for field (a change meant to change them regenerates it).
fn assert_matches_reference(rows: &[EpisodeRow], scenes: &[&str]) {
    let reference = reference_rows(scenes);
    let key = |r: &EpisodeRow| (r.scene.clone(), r.instruction.clone(), r.method.clone());
    let mut got: Vec<&EpisodeRow> = rows.iter().collect();
    got.sort_by_key(|r| key(r));
    let mut want: Vec<&EpisodeRow> = reference.iter().collect();
    want.sort_by_key(|r| key(r));
    assert_eq!(
        got.len(),
        want.len(),
        "episodes in the run and the reference"
    );
    for (g, w) in got.iter().zip(&want) {
        assert_eq!(g, w, "episode {:?} differs from results/reference", key(w));
    }
    for method in ["ours-mask", "oracle", "ingress"] {
        assert!(got.iter().any(|r| r.method == method), "{method} ran");
    }
}

#[test]
fn two_learned_variants_in_one_run_each_keep_their_own_configuration() {
    use langgrasp::method::{composed_method, method};
    let dir = std::env::temp_dir().join(format!("langgrasp-bench-variants-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(
        langgrasp::scene::default_dir().join("scene_07.json"),
        dir.join("scene_07.json"),
    )
    .unwrap();
    let run = |methods: Vec<langgrasp::method::Method>, out: &str| {
        let mut o = options(&dir, out, 1);
        o.methods = methods;
        run_bench(&o, &|| {}).unwrap().episodes
    };
    let mask_seg = method("oracle-grounding").unwrap();
    let box_noseg = composed_method("box-noseg", "crop=bbox,seg=off,pose=learned").unwrap();
    let both = run(vec![mask_seg.clone(), box_noseg.clone()], "both");
    let alone_mask = run(vec![mask_seg], "mask");
    let alone_box = run(vec![box_noseg], "box");
    let of = |name: &str| -> Vec<_> { both.iter().filter(|e| e.method == name).cloned().collect() };
    let strip_timing = |v: Vec<langgrasp::bench::episode::EpisodeRecord>| -> Vec<_> {
        v.into_iter()
            .map(|mut e| {
                (e.plan_ms, e.perception_ms, e.physics_ms, e.render_ms) = (0.0, 0.0, 0.0, 0.0);
                e
            })
            .collect()
    };
    assert_eq!(
        strip_timing(of("oracle-grounding")),
        strip_timing(alone_mask)
    );
    assert_eq!(strip_timing(of("box-noseg")), strip_timing(alone_box));
    let errors =
        |name: &str| -> Vec<Option<f64>> { of(name).iter().map(|e| e.position_error_cm).collect() };
    assert_ne!(
        errors("oracle-grounding"),
        errors("box-noseg"),
        "a box crop without segmentation estimates differently from a mask crop with it"
    );
}

#[test]
fn a_fresh_scene_seed_gives_the_same_scenes_and_results_twice() {
    let run = |name: &str| {
        let out =
            std::env::temp_dir().join(format!("langgrasp-seed-{}-{name}", std::process::id()));
        let status = std::process::Command::new(env!("CARGO_BIN_EXE_langgrasp"))
            .args([
                "bench",
                "--scene-seed",
                "5",
                "--count",
                "1",
                "--method",
                "oracle",
            ])
            .arg("--out")
            .arg(&out)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        assert!(
            status.status.success(),
            "{}",
            String::from_utf8_lossy(&status.stderr)
        );
        let read = |f: &str| std::fs::read(out.join(f)).unwrap();
        let run_json: serde_json::Value = serde_json::from_slice(&read("run.json")).unwrap();
        assert_eq!(run_json["scene_seed"], 5);
        (read("scenes/scene_01.json"), read("episodes.csv"))
    };
    let (scene_a, episodes_a) = run("a");
    let (scene_b, episodes_b) = run("b");
    assert_eq!(scene_a, scene_b);
    assert_eq!(episodes_a, episodes_b);
    let scene: serde_json::Value = serde_json::from_slice(&scene_a).unwrap();
    assert_eq!(scene["seed"], 501, "scene 1 of master seed 5");
}

/// Runs `oracle` on scene `index` of master seed `seed` and asserts that every episode whose
/// target is `target` ends in a grasp.
fn oracle_grasps(seed: u64, index: usize, target: &str) {
    let library = Library::load(&Library::default_dir()).unwrap();
    let scene = langgrasp::scene::generate_scene(
        langgrasp::scene::scene_seed(seed, index),
        &library,
        &Library::default_dir(),
    )
    .unwrap();
    let name = format!("transit-{seed}-{index}");
    let dir = std::env::temp_dir().join(format!("langgrasp-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join(format!("scene_{index:02}.json")),
        serde_json::to_string_pretty(&scene).unwrap(),
    )
    .unwrap();
    let mut o = options(&dir, &name, 1);
    o.methods = vec![langgrasp::method::method("oracle").unwrap()];
    let episodes = run_bench(&o, &|| {}).unwrap().episodes;
    let targeted: Vec<_> = episodes.iter().filter(|e| e.target == target).collect();
    assert!(!targeted.is_empty());
    for e in targeted {
        assert!(e.grasped, "{}: {:?} {}", e.instruction, e.failure, e.detail);
    }
}

#[test]
fn a_grasp_whose_direct_transit_hits_a_neighbour_is_routed_clear() {
    // Scene 6 of master seed 31: the oracle's preferred rim grasp of the bowl o3 came down from
    // home with its open fingers through the mug o2 (recorded as `transit: touched object o2`)
    // before the transit was checked with the fingers.
    oracle_grasps(31, 6, "o3");
}

#[test]
fn the_transit_goes_over_a_glass_bottle_that_the_depth_camera_cannot_see() {
    // Scene 2 of master seed 7: the right arm's direct path from home to the purple bottle o1
    // swept through the glass bottle o5, which leaves no depth (`transit: touched object o5`).
    oracle_grasps(7, 2, "o1");
}

#[test]
fn the_transit_is_checked_against_the_target_too() {
    // Committed scene 6 (seed 202206): rising above home first, the right arm swung through
    // the white bottle o5 it was sent for and knocked it over while the transit was checked
    // only against the other objects' points.
    oracle_grasps(2022, 6, "o5");
}

#[test]
fn a_glass_bottle_cut_by_the_frame_is_placed_from_its_silhouette() {
    // Scene 9 of master seed 3: the glass bottle o4 stands at the frame's right border. Its few
    // depth returns are the table behind it, so the estimator on its points placed it 6.7 cm
    // off and the fingers closed on nothing; its silhouette on the table places it within
    // 2.5 cm (2.02 cm since the table is measured in the depth, with the scene's calibration
    // error in it; under 2 cm on the true table).
    use langgrasp::method::{composed_method, method};
    let library = Library::load(&Library::default_dir()).unwrap();
    let scene = langgrasp::scene::generate_scene(
        langgrasp::scene::scene_seed(3, 9),
        &library,
        &Library::default_dir(),
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("langgrasp-glass-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("scene_09.json"),
        serde_json::to_string_pretty(&scene).unwrap(),
    )
    .unwrap();
    let mut o = options(&dir, "glass", 1);
    o.methods = vec![
        method("oracle-grounding").unwrap(),
        composed_method("points", "grounding=oracle,glass=points").unwrap(),
    ];
    let episodes = run_bench(&o, &|| {}).unwrap().episodes;
    let of = |name: &str| -> Vec<_> {
        episodes
            .iter()
            .filter(|e| e.method == name && e.target == "o4")
            .collect()
    };
    assert!(!of("points").is_empty());
    for (silhouette, points) in of("oracle-grounding").iter().zip(of("points")) {
        let (s, p) = (silhouette.position_error_cm, points.position_error_cm);
        assert!(s.is_some_and(|s| s < 2.5), "silhouette {s:?}");
        assert!(p.is_some_and(|p| p > 4.0), "points {p:?}");
        assert!(
            silhouette.localized && silhouette.grasped,
            "{}",
            silhouette.detail
        );
    }
}
