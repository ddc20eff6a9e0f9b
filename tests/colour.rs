//! Colour names from the pixels under another light and other shades: every hue of the library
//! is rendered under the robustness suite's `light` and `object-look` levels 1 and 2, and the
//! name the pixels vote for (`perception::proposals::colour`) is checked against the object's.
//!
//! The copies are drawn here from the committed scenes with seeds of this test, not taken from
//! scenes/suite/; they use the suite's ranges. The pixels are the object's true visible ones,
//! so that the check is of the namer alone, not of the masks that feed it.

use std::collections::BTreeMap;

use langgrasp::objects::{COLOURS, Library, TRANSPARENT};
use langgrasp::perception::proposals::colour::{ACHROMATIC, colour_of_pixels};
use langgrasp::scene::perturb::shifted_scene;
use langgrasp::scene::shift::Factor;
use langgrasp::scene::{SceneFile, scene_world};
use langgrasp::sim::{Camera, RenderQuality};

/// Seeds of this test's shifted copies (two per scene and level).
const SEEDS: [u64; 2] = [7001, 7002];
/// Fewest visible pixels an object needs for its name to be checked.
const MIN_PIXELS: usize = 200;
/// Renders under `object-look` levels 1–2 named right, as measured (of 180): a change that
/// names fewer fails.
const FLOOR_OBJECT_LOOK: usize = 156;

/// (the object's colour name, the name its pixels vote for) for every opaque object of a hue.
fn names(scene: &SceneFile, library: &Library) -> Vec<(String, String)> {
    let lib_dir = Library::default_dir();
    let mut sw = scene_world(scene, library, &lib_dir, RenderQuality::default()).unwrap();
    let mut camera = Camera::new(&sw.world, scene.depth_sensor()).unwrap();
    let seen = camera.observe(&mut sw.world).unwrap();
    let mut out = Vec::new();
    for ((_, body), record) in sw.bodies.iter().zip(scene.records(library)) {
        let name = record.colour.name.as_str();
        if name == TRANSPARENT || ACHROMATIC.contains(&name) {
            continue;
        }
        let pixels: Vec<usize> = (0..seen.truth.instance.len())
            .filter(|&i| usize::from(seen.truth.instance[i]) == *body)
            .collect();
        if pixels.len() < MIN_PIXELS {
            continue;
        }
        let voted = colour_of_pixels(&seen.percept.rgb, pixels).expect("pixels");
        out.push((name.to_string(), COLOURS[voted].0.to_string()));
    }
    out
}

#[test]
fn every_hue_keeps_its_name_under_the_suites_light_and_object_look_levels_1_and_2() {
    let library = Library::load(&Library::default_dir()).unwrap();
    let lib_dir = Library::default_dir();
    let files = langgrasp::scene::scene_files(&langgrasp::scene::default_dir()).unwrap();
    // (factor, level, colour) → (named right, seen)
    let mut tally: BTreeMap<(String, u8, String), (usize, usize)> = BTreeMap::new();
    let mut wrong = Vec::new();
    for path in &files {
        let clean = SceneFile::load(path, &library).unwrap();
        for factor in [Factor::Light, Factor::ObjectLook] {
            for level in 1..=2u8 {
                for seed in SEEDS {
                    let shifted =
                        shifted_scene(&clean, &library, &lib_dir, factor, level, seed).unwrap();
                    for (truth, voted) in names(&shifted, &library) {
                        let cell = tally
                            .entry((factor.name().to_string(), level, truth.clone()))
                            .or_default();
                        cell.1 += 1;
                        if truth == voted {
                            cell.0 += 1;
                        } else {
                            wrong.push(format!(
                                "{} {} {level} seed {seed}: {truth} named {voted}",
                                path.display(),
                                factor.name()
                            ));
                        }
                    }
                }
            }
        }
    }
    for ((factor, level, colour), (right, seen)) in &tally {
        eprintln!("{factor} level {level} {colour}: {right}/{seen}");
    }
    for w in &wrong {
        eprintln!("{w}");
    }
    // Every hue of the library appears under every factor and level.
    let hues: Vec<&str> = COLOURS
        .iter()
        .map(|c| c.0)
        .filter(|c| !ACHROMATIC.contains(c))
        .collect();
    for factor in [Factor::Light, Factor::ObjectLook] {
        for level in 1..=2u8 {
            for hue in &hues {
                let key = (factor.name().to_string(), level, hue.to_string());
                let seen = tally.get(&key).map_or(0, |c| c.1);
                assert!(
                    seen > 0,
                    "no {hue} object rendered under {} level {level}",
                    factor.name()
                );
            }
        }
    }
    // As measured when the CIELAB namer came in (commit 6c99d86): every render under `light`
    // named right, and 156 of 180 under `object-look` (the RGB namer before it: 147). What it still
    // gets wrong is a brown turned toward yellow, named yellow, and an orange turned toward
    // yellow or red, named brown or pink: a dark yellow is brown to a person, so the light's
    // unknown dimming leaves the two apart by the object's brightness alone.
    let count = |factor: Factor| {
        tally
            .iter()
            .filter(|((f, _, _), _)| f == factor.name())
            .fold((0, 0), |(r, s), (_, c)| (r + c.0, s + c.1))
    };
    let (right, seen) = count(Factor::Light);
    assert_eq!(right, seen, "{right} of {seen} named right under light");
    let (right, seen) = count(Factor::ObjectLook);
    assert!(
        right >= FLOOR_OBJECT_LOOK,
        "{right} of {seen} named right under object-look"
    );
}
