//! Property tests of the readers a user's files go through: scene files (reader and validator)
//! and the dataset's meta.json, fed truncated, corrupted and re-valued versions of real files.
//! No input may panic, and a file that is accepted must round-trip: saved and read again, it
//! is the same, each number to within one unit in the last place (serde_json's default float
//! reader, which this project keeps so that committed scenes and training data read exactly as
//! they did when the models were trained, can be one ulp off on some decimals; fuzzing found
//! it). `make test` runs 256 cases each; `make fuzz` (PROPTEST_CASES) runs many more.

use langgrasp::dataset::render::{ImageMeta, read_meta, render_image};
use langgrasp::objects::{Library, Split};
use langgrasp::scene::SceneFile;
use proptest::prelude::*;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("langgrasp-fuzz-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn library() -> &'static Library {
    static LIBRARY: OnceLock<Library> = OnceLock::new();
    LIBRARY.get_or_init(|| Library::load(&Library::default_dir()).unwrap())
}

fn scene_text() -> String {
    std::fs::read_to_string(langgrasp::scene::default_dir().join("scene_01.json")).unwrap()
}

/// One way to break a file: cut it, put a character somewhere, or give a leaf another value.
#[derive(Clone, Debug)]
enum Mutation {
    Truncate(usize),
    Insert(usize, char),
    Leaf(usize, Value),
}

fn leaf_value() -> impl Strategy<Value = Value> {
    prop_oneof![
        any::<f64>()
            .prop_map(|v| serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number)),
        any::<i64>().prop_map(Value::from),
        (-2.0f64..2.0).prop_map(Value::from),
        ".{0,12}".prop_map(Value::from),
        Just(Value::Null),
        Just(Value::Bool(true)),
        Just(serde_json::json!([])),
        Just(serde_json::json!({})),
    ]
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), any::<char>()).prop_map(|(i, c)| Mutation::Insert(i, c)),
        (any::<usize>(), leaf_value()).prop_map(|(i, v)| Mutation::Leaf(i, v)),
    ]
}

fn leaves(v: &mut Value) -> Vec<&mut Value> {
    match v {
        Value::Array(items) => items.iter_mut().flat_map(leaves).collect(),
        Value::Object(fields) => fields.values_mut().flat_map(leaves).collect(),
        leaf => vec![leaf],
    }
}

fn apply(text: &str, m: &Mutation) -> String {
    let boundary = |i: usize| {
        let mut i = i % (text.len() + 1);
        while !text.is_char_boundary(i) {
            i -= 1;
        }
        i
    };
    match m {
        Mutation::Truncate(i) => text[..boundary(*i)].to_string(),
        Mutation::Insert(i, c) => {
            let i = boundary(*i);
            format!("{}{c}{}", &text[..i], &text[i..])
        }
        Mutation::Leaf(i, value) => {
            let mut v: Value = serde_json::from_str(text).unwrap();
            let mut all = leaves(&mut v);
            let n = all.len();
            *all[i % n] = value.clone();
            serde_json::to_string_pretty(&v).unwrap()
        }
    }
}

/// Whether two JSON trees are the same, numbers to within one ulp.
fn same_within_an_ulp(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => match (x.as_f64(), y.as_f64()) {
            (Some(x), Some(y)) => x == y || x.to_bits().abs_diff(y.to_bits()) <= 1,
            _ => x == y,
        },
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(x, y)| same_within_an_ulp(x, y))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len()
                && x.iter()
                    .all(|(k, v)| y.get(k).is_some_and(|w| same_within_an_ulp(v, w)))
        }
        _ => a == b,
    }
}

fn tree<T: serde::Serialize>(v: &T) -> Value {
    serde_json::to_value(v).unwrap()
}

fn load_scene(dir: &Path, text: &str) -> Result<SceneFile, String> {
    let path = dir.join("scene.json");
    std::fs::write(&path, text).unwrap();
    SceneFile::load(&path, library()).map_err(|e| e.to_string())
}

proptest! {
    #[test]
    fn fuzz_scene_files_never_panic_and_accepted_ones_round_trip(
        mutations in proptest::collection::vec(mutation(), 1..4)
    ) {
        let dir = scratch("scene");
        let mut text = scene_text();
        for m in &mutations {
            if serde_json::from_str::<Value>(&text).is_err() && matches!(m, Mutation::Leaf(..)) {
                continue;
            }
            text = apply(&text, m);
        }
        match load_scene(&dir, &text) {
            Ok(scene) => {
                let saved = serde_json::to_string_pretty(&scene).unwrap();
                let again = load_scene(&dir, &saved);
                prop_assert!(again.is_ok(), "a saved scene is accepted again: {:?}", again);
                let again = again.unwrap();
                prop_assert!(
                    same_within_an_ulp(&tree(&again), &tree(&scene)),
                    "a saved scene reads back: {:?} vs {:?}", again, scene
                );
            }
            Err(e) => {
                prop_assert!(e.contains("scene.json"), "the error names the file: {}", e);
                prop_assert_eq!(e.lines().count(), 1, "one line: {}", e);
            }
        }
    }
}

fn meta_text() -> &'static str {
    static META: OnceLock<String> = OnceLock::new();
    META.get_or_init(|| {
        let dir = scratch("meta-source");
        render_image(
            library(),
            &Library::default_dir(),
            Split::Benchmark,
            9,
            0,
            &dir,
        )
        .unwrap();
        std::fs::read_to_string(dir.join("000000/meta.json")).unwrap()
    })
}

proptest! {
    #[test]
    fn fuzz_meta_files_never_panic_and_accepted_ones_round_trip(m in mutation()) {
        let text = apply(meta_text(), &m);
        let dir = scratch("meta");
        std::fs::create_dir_all(dir.join("000000")).unwrap();
        std::fs::write(dir.join("000000/meta.json"), &text).unwrap();
        if let Ok(meta) = read_meta(&dir, 0) {
            let saved = serde_json::to_string_pretty(&meta).unwrap();
            let again: ImageMeta = serde_json::from_str(&saved).unwrap();
            prop_assert!(same_within_an_ulp(&tree(&again), &tree(&meta)), "{:?} vs {:?}", again, meta);
        }
    }
}
