//! The benchmark scenes: reproducible from their seeds, instructions of all five types with the
//! paper's six prefixes, each meaning its target alone, and broken files refused clearly.

use langgrasp::objects::{Category, Library, Split};
use langgrasp::scene::wording::PREFIXES;
use langgrasp::scene::{InstructionType, SceneFile, SceneView, generate_scene, scene_files};
use std::collections::BTreeSet;
use std::path::PathBuf;

fn library() -> Library {
    Library::load(&Library::default_dir()).expect("the committed library loads")
}

fn committed() -> Vec<(PathBuf, SceneFile)> {
    let library = library();
    scene_files(&langgrasp::scene::default_dir())
        .unwrap()
        .into_iter()
        .map(|f| {
            let s = SceneFile::load(&f, &library).unwrap();
            (f, s)
        })
        .collect()
}

#[test]
fn committed_scenes_equal_a_fresh_generation_from_their_seeds() {
    let library = library();
    let scenes = committed();
    assert_eq!(scenes.len(), 10);
    for (path, scene) in scenes {
        let fresh = generate_scene(scene.seed, &library, &Library::default_dir()).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            serde_json::to_string_pretty(&fresh).unwrap() + "\n",
            text,
            "{} differs from a fresh generation",
            path.display()
        );
    }
}

#[test]
fn scenes_hold_five_benchmark_bottles_bowls_and_mugs() {
    let library = library();
    for (path, scene) in committed() {
        let records = scene.records(&library);
        assert_eq!(records.len(), 5, "{}", path.display());
        for r in records {
            assert_eq!(r.split, Split::Benchmark);
            assert!(matches!(
                r.category,
                Category::Bottle | Category::Bowl | Category::Mug
            ));
        }
    }
}

#[test]
fn every_type_and_prefix_occurs_and_every_instruction_means_its_target_alone() {
    let library = library();
    let mut types = BTreeSet::new();
    let mut prefixes = BTreeSet::new();
    for (path, scene) in committed() {
        let view = SceneView::of_scene(&scene, &library);
        for ins in &scene.instructions {
            assert_eq!(
                view.resolve(&ins.parts),
                [ins.target.as_str()],
                "{} {}: {:?}",
                path.display(),
                ins.id,
                ins.text
            );
            types.insert(ins.kind);
            let p = PREFIXES
                .iter()
                .position(|(start, end)| ins.text.starts_with(start) && ins.text.ends_with(end))
                .unwrap_or_else(|| panic!("{:?} has none of the paper's prefixes", ins.text));
            prefixes.insert(p);
        }
        // Every object is asked for at least once.
        for o in &scene.objects {
            assert!(
                scene.instructions.iter().any(|i| i.target == o.id),
                "{} {}",
                path.display(),
                o.id
            );
        }
    }
    assert_eq!(types, InstructionType::ALL.into_iter().collect());
    assert_eq!(prefixes.len(), PREFIXES.len());
}

/// Writes a variant of scene 1 with `edit` applied to its JSON, loads it, and returns the error.
fn broken(name: &str, edit: impl Fn(&mut serde_json::Value)) -> String {
    let text =
        std::fs::read_to_string(langgrasp::scene::default_dir().join("scene_01.json")).unwrap();
    let mut value: serde_json::Value = serde_json::from_str(&text).unwrap();
    edit(&mut value);
    write_and_load(name, &serde_json::to_string_pretty(&value).unwrap())
}

fn write_and_load(name: &str, text: &str) -> String {
    let dir = std::env::temp_dir().join(format!("langgrasp-scenes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    let err = SceneFile::load(&path, &library()).unwrap_err().to_string();
    assert!(
        err.contains(&*path.to_string_lossy()),
        "the error names the file: {err}"
    );
    err
}

#[test]
fn broken_scene_files_fail_with_the_file_and_field() {
    let err = write_and_load("bad.json", "{\"version\": 1, \"seed\": ");
    assert!(err.contains("line"), "{err}");
    let err = broken("unknown.json", |v| {
        v["objects"][2]["object"] = "mug_bench_99".into()
    });
    assert!(
        err.contains("objects[2].object") && err.contains("mug_bench_99"),
        "{err}"
    );
    let err = broken("overlap.json", |v| {
        for axis in 0..2 {
            v["objects"][1]["pose"]["position"][axis] =
                v["objects"][0]["pose"]["position"][axis].clone();
        }
    });
    assert!(
        err.contains("objects[1].pose") && err.contains("overlaps"),
        "{err}"
    );
    let err = broken("missing.json", |v| {
        v["objects"][0].as_object_mut().unwrap().remove("pose");
    });
    assert!(err.contains("missing field `pose`"), "{err}");
    let err = broken("target.json", |v| {
        v["instructions"][0]["target"] = "o9".into()
    });
    assert!(err.contains("instructions[0].target"), "{err}");
    let err = broken("type.json", |v| v["instructions"][0]["type"] = "f".into());
    assert!(err.contains("unknown variant `f`"), "{err}");
}

#[test]
fn the_bottle_beside_the_purple_cup_in_scene_10_is_not_behind_it() {
    use langgrasp::scene::{Anchor, Attribute, Parts, Relation, RelationWord};
    // The old radial rule called o3 "the water bottle behind the purple cup": it stands 19 cm to
    // the cup's right and 1 cm nearer along the table.
    let library = library();
    let path = langgrasp::scene::default_dir().join("scene_10.json");
    let scene = SceneFile::load(&path, &library).unwrap();
    let view = SceneView::of_scene(&scene, &library);
    let parts = Parts {
        relation: Some(Relation {
            word: RelationWord::Behind,
            anchors: vec![Anchor {
                category: Category::Mug,
                attribute: Some(Attribute::Colour("purple".into())),
            }],
        }),
        ..Parts::category(Category::Bottle)
    };
    let behind = view.resolve(&parts);
    assert!(!behind.contains(&"o3"), "{behind:?}");
}

#[test]
fn an_audit_picture_rings_the_target_and_names_a_missing_instruction() {
    let library = library();
    let path = langgrasp::scene::default_dir().join("scene_03.json");
    let scene = SceneFile::load(&path, &library).unwrap();
    let with_anchor = scene
        .instructions
        .iter()
        .find(|i| i.parts.relation.is_some())
        .expect("scene 3 has relations");
    let picture = langgrasp::scene::show::instruction_picture(
        &scene,
        &library,
        &Library::default_dir(),
        &with_anchor.id,
    )
    .unwrap();
    let count = |rgb: [u8; 3]| picture.rgb.chunks(3).filter(|p| *p == rgb).count();
    assert!(count([40, 220, 60]) > 200, "the target's ring");
    assert!(count([255, 150, 20]) > 200, "the anchor's ring");
    let err = langgrasp::scene::show::instruction_picture(
        &scene,
        &library,
        &Library::default_dir(),
        "i99",
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("i99"), "{err}");
}
