//! Stage 1 end to end on rendered scenes: the committed grounder and the INGRESS-style matcher
//! hold their accuracy on a fixed set of generated scenes, any free-form text is grounded or a
//! recorded no-match, and the paraphrase set fits the committed scenes.

use langgrasp::bench::grounding::{
    Accuracy, Grounded, GroundingEvaluation, evaluate_grounding, ground_texts, read_paraphrases,
};
use langgrasp::bench::run::{generate_scene_set, load_scenes};
use langgrasp::method::parse_composition;
use langgrasp::objects::Library;
use langgrasp::perception::pose::net::default_models_dir;
use langgrasp::perception::stages::GroundingFailure;
use std::path::PathBuf;
use std::sync::OnceLock;

/// The fixed set: scenes of this master seed (not the committed scenes' seeds, nor the tuning
/// or report seeds).
const SEED: u64 = 616161;
const SCENES: usize = 4;

fn fixed_scenes() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("langgrasp-grounding-{}", std::process::id()));
        let library = Library::load(&Library::default_dir()).unwrap();
        generate_scene_set(
            &library,
            &Library::default_dir(),
            SEED,
            SCENES,
            &dir,
            2,
            &|| {},
        )
        .unwrap()
    })
}

fn evaluate(stage: &str) -> GroundingEvaluation {
    evaluate_each(stage).0
}

fn evaluate_each(stage: &str) -> (GroundingEvaluation, Vec<Grounded>) {
    let composition = parse_composition(stage).unwrap();
    evaluate_grounding(
        &composition,
        fixed_scenes(),
        &Library::default_dir(),
        &default_models_dir(),
        None,
        &|| {},
    )
    .unwrap()
}

#[test]
fn the_learned_grounder_holds_its_floor_with_true_and_learned_proposals() {
    let (truth, each) = evaluate_each("proposals=truth,grounding=learned,pose=none");
    let learned = evaluate("proposals=learned,grounding=learned,pose=none");
    // The dump names what was chosen: with true proposals a hit chose its target and a miss
    // some other object.
    for g in &each {
        assert!(
            !g.instruction.is_empty() && g.chosen.is_some() && g.why.is_none(),
            "{g:?}"
        );
        assert_eq!(
            g.hit,
            g.chosen.as_deref() == Some(g.target.as_str()),
            "{g:?}"
        );
    }
    assert!(truth.scenes.all.instructions > 50, "{truth:?}");
    assert!(hits(&truth.scenes.all) >= FLOOR_LEARNED_TRUTH, "{truth:?}");
    assert!(
        hits(&learned.scenes.all) >= FLOOR_LEARNED_LEARNED,
        "{learned:?}"
    );
    assert_eq!(
        truth.scenes.all.no_match, 0,
        "no generated instruction is a no-match"
    );
}

#[test]
fn the_ingress_matcher_holds_its_floor_and_is_weakest_on_relations() {
    let r = evaluate("proposals=truth,grounding=ingress,pose=none");
    assert!(hits(&r.scenes.all) >= FLOOR_INGRESS_TRUTH, "{r:?}");
    assert!(r.scenes.by_type["a"] > r.scenes.by_type["d"], "{r:?}");
}

/// Floors, in instructions grounded of the fixed set's 78, at what the committed models measure
/// (the harness is deterministic, so one more miss fails): the learned grounder 77 (98.7%) with
/// true and 76 (97.4%) with learned proposals, the INGRESS-style matcher 53 (67.9%) with true
/// ones. A change of models that is meant to move them sets them anew.
const FLOOR_LEARNED_TRUTH: usize = 77;
const FLOOR_LEARNED_LEARNED: usize = 76;
const FLOOR_INGRESS_TRUTH: usize = 53;

/// Instructions grounded: accuracy is their share in percent, rounded at two decimals.
fn hits(a: &Accuracy) -> usize {
    (a.accuracy * a.instructions as f64 / 100.0).round() as usize
}

#[test]
fn free_form_text_is_grounded_or_a_recorded_no_match() {
    let long = "please hand me the mug ".repeat(450);
    let texts: Vec<String> = [
        "",
        "   ",
        "🍎🍎🍎",
        "Give me the laptop",
        // Its anchor is in view, its subject is not: the subject alone passes the gate.
        "Pass me the stapler next to the bowl",
        "Gib mir bitte die Tasse",
        "the MUG!!",
        long.as_str(),
        // A subject that names no thing is left to the whole expression.
        "the one next to the bowl",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for stage in ["grounding=learned,pose=none", "grounding=ingress,pose=none"] {
        let asked = ground_texts(
            &parse_composition(stage).unwrap(),
            &langgrasp::scene::default_dir().join("scene_01.json"),
            &Library::default_dir(),
            &default_models_dir(),
            &texts,
        )
        .unwrap();
        let no_match = |i: usize| matches!(asked[i].outcome, Err(GroundingFailure::NoMatch(_)));
        for i in 0..5 {
            assert!(
                no_match(i),
                "{stage}: {:?} → {:?}",
                texts[i],
                asked[i].outcome
            );
        }
        // What each grounder makes of the rest, as measured (the harness is deterministic): the
        // German request reads as no object in view; shouted, very long or subject-less text
        // grounds to one object. Scene 1 has two mugs, which the grounders tell apart differently.
        let expected: [Option<&str>; 4] = if stage.contains("learned") {
            [None, Some("o2"), Some("o2"), Some("o5")]
        } else {
            [None, Some("o2"), Some("o2"), Some("o3")]
        };
        for ((text, a), want) in texts.iter().zip(&asked).skip(5).zip(expected) {
            let got = match &a.outcome {
                Ok((_, chosen)) => chosen.as_deref(),
                Err(GroundingFailure::NoMatch(_)) => None,
                Err(e) => panic!("{stage}: {text:?} failed: {e}"),
            };
            assert_eq!(got, want, "{stage}: {:?}", &text[..text.len().min(40)]);
        }
        if let Err(GroundingFailure::NoMatch(why)) = &asked[5].outcome {
            assert!(why.contains("Gib mir bitte die Tasse"), "{why}");
        }
        assert!(asked[8].outcome.is_ok(), "{stage}: {:?}", asked[8].outcome);
        let Ok((g, _)) = &asked[7].outcome else {
            panic!("{stage}: the long request for a mug is grounded");
        };
        let note = g.note.as_deref().unwrap_or_default();
        assert!(note.contains("tokens long"), "{stage}: {note}");
        if let Err(GroundingFailure::NoMatch(why)) = &asked[3].outcome {
            assert!(why.contains("laptop"), "{why}");
        }
        if let Err(GroundingFailure::NoMatch(why)) = &asked[4].outcome {
            assert!(why.contains("stapler"), "{why}");
        }
    }
}

/// The generator's own words for a scene with clear bottles pass the gate: against the plain
/// nouns, "glass" alone once drew "Hand the brown bowl … the glass bottle" to "a wine glass".
#[test]
fn a_request_naming_glass_is_not_taken_for_a_wine_glass() {
    let texts: Vec<String> = [
        "Hand the brown bowl on the right of the glass bottle to me",
        "Please give me a glass bottle in front of the brown bowl",
        "Grasp the yellow cup to the right of the glass bottle",
        "Hand me the red glass vase",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let asked = ground_texts(
        &parse_composition("grounding=learned,pose=none").unwrap(),
        &langgrasp::scene::default_dir().join("scene_06.json"),
        &Library::default_dir(),
        &default_models_dir(),
        &texts,
    )
    .unwrap();
    for (t, a) in texts.iter().zip(&asked).take(3) {
        assert!(a.outcome.is_ok(), "{t:?} → {:?}", a.outcome);
    }
    assert!(
        matches!(&asked[3].outcome, Err(GroundingFailure::NoMatch(why)) if why.contains("vase")),
        "{:?}",
        asked[3].outcome
    );
}

#[test]
fn the_paraphrases_fit_the_committed_scenes_and_are_not_the_generators_words() {
    let library = Library::load(&Library::default_dir()).unwrap();
    let dir = langgrasp::scene::default_dir();
    let scenes = load_scenes(&dir, &library).unwrap();
    let paraphrases = read_paraphrases(&dir.join("paraphrases.json"), &scenes).unwrap();
    assert!(paraphrases.len() >= 80);
    assert_not_generators_words(&paraphrases, &scenes);
}

/// The held-out sets are written for the ten scenes of seeds 3, 4 and 5 (make eval-grounding),
/// the tuning set for seed 2's.
#[test]
fn the_seeded_paraphrases_fit_their_scenes_and_are_not_the_generators_words() {
    for seed in [2, 3, 4, 5] {
        let library = Library::load(&Library::default_dir()).unwrap();
        let dir = std::env::temp_dir().join(format!("langgrasp-seed{seed}-{}", std::process::id()));
        let made = generate_scene_set(&library, &Library::default_dir(), seed, 10, &dir, 2, &|| {})
            .unwrap();
        let scenes = load_scenes(&made, &library).unwrap();
        let file = langgrasp::scene::default_dir().join(format!("paraphrases_seed{seed}.json"));
        let paraphrases = read_paraphrases(&file, &scenes).unwrap();
        assert!(paraphrases.len() >= 60, "{}", file.display());
        assert_not_generators_words(&paraphrases, &scenes);
        std::fs::remove_dir_all(&dir).ok();
    }
}

fn assert_not_generators_words(
    paraphrases: &[langgrasp::bench::grounding::Paraphrase],
    scenes: &[(String, langgrasp::scene::SceneFile)],
) {
    for p in paraphrases {
        for (_, s) in scenes {
            assert!(
                s.instructions
                    .iter()
                    .all(|i| !i.text.eq_ignore_ascii_case(&p.text)),
                "{}",
                p.text
            );
        }
    }
}

#[test]
fn the_generators_words_are_read_as_written_and_typos_and_a_persons_words_are_not() {
    use langgrasp::perception::grounding::sentences::Sentences;
    let sentences = Sentences::load_default().unwrap();
    let library = Library::load(&Library::default_dir()).unwrap();
    let scenes = load_scenes(&langgrasp::scene::default_dir(), &library).unwrap();
    for (_, s) in &scenes {
        for i in &s.instructions {
            assert_eq!(sentences.as_read(&i.text), (i.text.clone(), None));
        }
    }
    let (text, note) = sentences.as_read("Could you bring me the botle and the mgu?");
    assert_eq!(text, "Could you bring me the bottle and the mug?");
    assert_eq!(
        note.as_deref(),
        Some("read \"botle\" as \"bottle\", \"mgu\" as \"mug\"")
    );
    let (text, note) = sentences.as_read("The pink dsih on the right-hand side of the flask");
    assert_eq!(text, "The pink bowl on the right of the bottle");
    assert_eq!(
        note.as_deref(),
        Some(
            "read \"dsih\" as \"dish\", \"dish\" as \"bowl\", \"right-hand side\" as \"right\", \"flask\" as \"bottle\""
        )
    );
}

/// Requests whose anchor is in view but whose subject is not ("the stapler next to the bowl")
/// are refused, and requests for a library category or for no named thing ("the one by the
/// bowl") are not. Measured on the committed list: 90 of its 116 absent subjects refused
/// (7 before the subject had a gate of its own), none of the 80 others.
/// The gate names a category by the generator's nouns and by those taught nouns (the lexicon's
/// training half) that the language model itself reads as the category; a taught word it does
/// not know would draw every text it does not know toward the things in view.
#[test]
fn the_gate_names_a_category_by_the_taught_nouns_the_language_model_reads_as_it() {
    use langgrasp::objects::Category;
    use langgrasp::perception::grounding::sentences::Sentences;
    use langgrasp::perception::grounding::vocabulary::taught_nouns;
    use langgrasp::scene::wording::nouns;
    let mut sentences = Sentences::load_default().unwrap();
    let bottles = sentences.category_names(Category::Bottle).unwrap().to_vec();
    assert!(bottles.iter().any(|n| n == "flask"), "{bottles:?}");
    assert!(!bottles.iter().any(|n| n == "cruet"), "{bottles:?}");
    for c in Category::ALL {
        let names = sentences.category_names(c).unwrap().to_vec();
        for n in &names {
            let generator = nouns(c).contains(&n.as_str());
            assert!(generator || taught_nouns(c).contains(n), "{c:?}: {n}");
        }
    }
}

#[test]
fn a_request_for_something_absent_beside_something_present_is_refused() {
    use langgrasp::objects::Category;
    use langgrasp::perception::grounding::sentences::Sentences;
    let list = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/gate_requests.tsv"),
    )
    .unwrap();
    let mut sentences = Sentences::load_default().unwrap();
    let (mut absent, mut refused) = (0, 0);
    for line in list.lines().filter(|l| !l.starts_with('#')) {
        let (kind, text) = line.split_once('\t').unwrap();
        let why = sentences.no_match(text, &Category::ALL).unwrap();
        match kind {
            "absent" => {
                absent += 1;
                refused += usize::from(why.is_some());
            }
            _ => assert_eq!(why, None, "{kind}: {text:?}"),
        }
    }
    assert!(absent >= 100, "{absent}");
    assert!(
        refused as f64 >= 0.7 * absent as f64,
        "{refused} of {absent}"
    );
}
