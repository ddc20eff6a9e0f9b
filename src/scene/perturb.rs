//! The robustness suite's shifts (DESIGN.md, "Robustness suite"): a clean scene copied with
//! one factor changed at one level (or, for `clutter`, a new scene), the factor, level and every
//! changed value written in the scene's `perturbation` block.
//!
//! The suite is a test set: nothing here is used by training renders (`dataset`, which
//! `tests/layers.rs` keeps from reaching this file), whose looks come from
//! [`super::generate::random_appearance`], the D415 model and the library's colours. The levels'
//! values lie outside what training draws: no table finish, tint, shadow, key-light elevation,
//! depth sensor, object shade or gloss here is one training renders have.
//!
//! Factors built so far, levels 1–3 (each level's numbers are the constants below):
//! - `table`: tops outside the four training finishes: muted plain colours, saturated plain
//!   colours, high-contrast checks;
//! - `light`: every light's intensity scaled down or up, warmer or cooler, the key light lowered
//!   and its highlights harder;
//! - `viewpoint`: the camera turned about the vertical through the point it looks at and
//!   raised or lowered, the robot told where (calibrated and true pose move together);
//! - `calibration`: the camera off where the robot believes, by a fixed distance and angle;
//! - `depth`: the depth sensor noisier than the D415, more returns lost at edges and on dark
//!   surfaces, depths coarsely quantised;
//! - `object-look`: each object's colour shifted in hue, saturation and brightness while it
//!   stays nearest its own name's colour, and its surface glossier;
//! - `clutter`: new scenes of the suite's seed with more objects, closer together (the only
//!   factor that is not a copy of a clean scene);
//! - `table-height`: the table top and everything on it higher or lower, the robot and its
//!   camera where they are;
//! - `wording`: every instruction said in a sentence shape the generator never makes, and from
//!   level 2 on in held-out colour words, from level 3 on held-out nouns and size words
//!   ([`super::reword`]); the images are the clean scene's;
//! - `distractors` and `occlusion`: props added to the clean scene ([`super::distract`]).

use super::distract::{with_distractors, with_occluder};
use super::file::{DepthSettings, SceneFile};
use super::generate::{GenerateError, Layout, generate_scene_with};
use super::lexicon::Lexicon;
use super::resolve::SceneView;
use super::reword::{Reworded, reword};
use super::shift::{Factor, LEVELS, Perturbation};
use crate::geometry::{Pose, PoseRecord, Vector3};
use crate::objects::{
    COLOURS, Category, Label, Library, ObjectLook, ObjectRecord, TRANSPARENT, delta_e, to_lab,
};
use nalgebra::{Translation3, Unit, UnitQuaternion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::path::Path;

/// `table`'s tops per level: (colour, second colour of the checker) pairs, RGB. Level 1 muted
/// plain colours, level 2 saturated plain colours, level 3 high-contrast checks.
pub const TABLE_TOPS: [[([f64; 3], [f64; 3]); 3]; 3] = [
    [
        ([0.42, 0.48, 0.56], [0.42, 0.48, 0.56]),
        ([0.50, 0.56, 0.44], [0.50, 0.56, 0.44]),
        ([0.70, 0.55, 0.55], [0.70, 0.55, 0.55]),
    ],
    [
        ([0.18, 0.50, 0.22], [0.18, 0.50, 0.22]),
        ([0.14, 0.26, 0.62], [0.14, 0.26, 0.62]),
        ([0.62, 0.14, 0.12], [0.62, 0.14, 0.12]),
    ],
    [
        ([0.08, 0.08, 0.08], [0.92, 0.92, 0.92]),
        ([0.70, 0.10, 0.10], [0.92, 0.92, 0.90]),
        ([0.12, 0.20, 0.60], [0.90, 0.80, 0.15]),
    ],
];
/// `table`'s checks at level 3: squares along the table's width.
pub const TABLE_CHECKS: (f64, f64) = (6.0, 10.0);
/// `light`'s intensity scale per level, dimmer or brighter (one of the two, drawn).
pub const LIGHT_SCALES: [(f64, f64); 3] = [(0.6, 1.5), (0.4, 2.0), (0.25, 2.8)];
/// `light`'s key-light elevation above the horizontal per level, degrees (training's key light
/// stays above about 55°).
pub const LIGHT_ELEVATION_DEG: [f64; 3] = [45.0, 30.0, 15.0];
/// `light`'s tints per level: (warm, cool), one of the two drawn; they multiply the lights'
/// grey levels (training renders light white).
pub const LIGHT_TINTS: [([f64; 3], [f64; 3]); 3] = [
    ([1.0, 0.93, 0.85], [0.88, 0.94, 1.0]),
    ([1.0, 0.85, 0.68], [0.78, 0.88, 1.0]),
    ([1.0, 0.75, 0.50], [0.65, 0.80, 1.0]),
];
/// `light`'s key-light specular level per level (training's is [`crate::sim::KEY_SPECULAR`]).
pub const LIGHT_SPECULAR: [f64; 3] = [0.2, 0.4, 0.7];
/// From this level on the key light casts shadows (training renders have none).
pub const LIGHT_SHADOWS_FROM: u8 = 2;
/// `viewpoint`'s turn about the vertical through the viewed point per level, degrees (either
/// way).
pub const VIEW_YAW_DEG: [f64; 3] = [4.0, 8.0, 12.0];
/// `viewpoint`'s change of the camera's height per level, metres (up or down).
pub const VIEW_HEIGHT_M: [f64; 3] = [0.03, 0.06, 0.10];
/// `calibration`'s error of the true pose from the believed one per level: distance (metres)
/// and angle (degrees), in a random direction and about a random axis. It replaces the clean
/// scene's own error (σ 2 mm and 0.1° per axis, 1–5 mm in the committed scenes), so level 1 is
/// a little worse than a clean scene, about what good hand–eye calibration leaves, and level 3
/// is a bumped camera.
pub const CALIBRATION_ERROR: [(f64, f64); 3] = [(0.005, 0.2), (0.010, 0.5), (0.020, 1.0)];

/// `depth`'s sensor per level (the D415 model: noise ×1, edge dropout 0.6, no dark dropout, no
/// quantisation).
pub const DEPTH_SENSORS: [DepthSettings; 3] = [
    DepthSettings {
        noise_scale: 2.0,
        edge_dropout: 0.75,
        dark_dropout: 0.25,
        quantisation_m: 0.002,
    },
    DepthSettings {
        noise_scale: 4.0,
        edge_dropout: 0.9,
        dark_dropout: 0.5,
        quantisation_m: 0.004,
    },
    DepthSettings {
        noise_scale: 6.0,
        edge_dropout: 1.0,
        dark_dropout: 0.8,
        quantisation_m: 0.008,
    },
];

/// `object-look`'s hue shift per level, degrees (either way, drawn per object).
pub const OBJECT_HUE_DEG: [f64; 3] = [8.0, 15.0, 22.0];
/// `object-look`'s saturation scale per level.
pub const OBJECT_SATURATION: [f64; 3] = [0.9, 0.8, 0.7];
/// `object-look`'s brightness change per level, a fraction (up or down, drawn per object).
pub const OBJECT_BRIGHTNESS: [f64; 3] = [0.06, 0.12, 0.18];
/// From this level on `object-look` prints a label round every can and bottle, in a colour
/// other than its own.
pub const LABELS_FROM: u8 = 2;
/// `object-look`'s label height per level from [`LABELS_FROM`], a fraction of the object's
/// height (centred at [`LABEL_CENTRE`]).
pub const LABEL_HEIGHT: [f64; 2] = [0.2, 0.32];
/// Where a label's middle sits on a can and on a bottle, a fraction of its height from the
/// bottom (a bottle's below its shoulder).
pub const LABEL_CENTRE: [(Category, f64); 2] = [(Category::Can, 0.5), (Category::Bottle, 0.35)];
/// `object-look`'s (specular, shininess) per level (MuJoCo's default, every training render's,
/// is 0.5, 0.5).
pub const OBJECT_GLOSS: [(f64, f64); 3] = [(0.6, 0.6), (0.8, 0.8), (1.0, 0.95)];

/// `table-height`'s change of the table top's height per level, metres (up or down, drawn).
pub const TABLE_HEIGHT_M: [f64; 3] = [0.03, 0.06, 0.10];

/// `clutter`'s layouts per level: 7, 9 and 12 objects, 15, 8 and 0 mm apart (touching at level
/// 3), each at least 50, 45 and 40% visible (the benchmark's: 5 objects, 20 mm, 60%).
pub const CLUTTER_LAYOUTS: [Layout; 3] = [
    Layout {
        objects: 7,
        clearance_m: 0.015,
        min_visible: 0.5,
    },
    Layout {
        objects: 9,
        clearance_m: 0.008,
        min_visible: 0.45,
    },
    Layout {
        objects: 12,
        clearance_m: 0.0,
        min_visible: 0.4,
    },
];

/// The suite's scene of `factor` at `level` (1–[`LEVELS`]) for the clean scene `clean`, drawn
/// from `seed`: a shifted copy of it ([`perturb`]), or for `clutter` a new scene of that seed.
pub fn shifted_scene(
    clean: &SceneFile,
    library: &Library,
    lib_dir: &Path,
    factor: Factor,
    level: u8,
    seed: u64,
) -> Result<SceneFile, GenerateError> {
    assert!((1..=LEVELS).contains(&level), "level {level}");
    let added = match factor {
        Factor::Distractors => Some(with_distractors(clean, library, lib_dir, level, seed)?),
        Factor::Occlusion => Some(with_occluder(clean, library, lib_dir, level, seed)?),
        _ => None,
    };
    if let Some((out, values)) = added {
        return Ok(finish(out, library, factor, level, values));
    }
    if factor != Factor::Clutter {
        return Ok(perturb(clean, library, factor, level, seed));
    }
    let layout = CLUTTER_LAYOUTS[usize::from(level - 1)];
    let mut out = generate_scene_with(seed, library, lib_dir, layout)?;
    let values = BTreeMap::from([
        ("objects".to_string(), layout.objects as f64),
        ("clearance_m".to_string(), layout.clearance_m),
        ("min_visible".to_string(), layout.min_visible),
        ("instructions_dropped".to_string(), 0.0),
    ]);
    out.version = super::file::PERTURBED_SCENE_VERSION;
    out.perturbation = Some(Perturbation {
        factor,
        level,
        values,
    });
    Ok(out)
}

/// `scene` with `factor` at `level` (1–[`LEVELS`]), the values drawn from `seed`. An
/// instruction is kept only while its words still mean its target alone in the shifted image
/// (a turned camera can swap left and right); `instructions_dropped` counts the others.
fn perturb(
    scene: &SceneFile,
    library: &Library,
    factor: Factor,
    level: u8,
    seed: u64,
) -> SceneFile {
    assert!((1..=LEVELS).contains(&level), "level {level}");
    let at = usize::from(level - 1);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = scene.clone();
    let mut values = BTreeMap::new();
    match factor {
        Factor::Table => {
            let (a, b) = TABLE_TOPS[at][rng.random_range(0..3)];
            out.appearance.table_rgb = a;
            out.appearance.table_rgb2 = b;
            if level == LEVELS {
                out.appearance.table_texrepeat = rng.random_range(TABLE_CHECKS.0..TABLE_CHECKS.1);
            }
            for (i, c) in ["r", "g", "b"].iter().enumerate() {
                values.insert(format!("table_{c}"), a[i]);
                values.insert(format!("table2_{c}"), b[i]);
            }
            values.insert("table_checks".into(), out.appearance.table_texrepeat);
        }
        Factor::Light => {
            let (dim, bright) = LIGHT_SCALES[at];
            let scale = if rng.random_bool(0.5) { dim } else { bright };
            let look = &mut out.appearance;
            look.key_diffuse *= scale;
            look.fill_diffuse *= scale;
            look.ambient *= scale;
            let elevation = LIGHT_ELEVATION_DEG[at].to_radians();
            let azimuth = rng.random_range(0.0..std::f64::consts::TAU);
            look.key_direction = [
                elevation.cos() * azimuth.cos(),
                elevation.cos() * azimuth.sin(),
                -elevation.sin(),
            ];
            let (warm, cool) = LIGHT_TINTS[at];
            let is_warm = rng.random_bool(0.5);
            look.light_tint = if is_warm { warm } else { cool };
            look.key_specular = LIGHT_SPECULAR[at];
            look.key_shadows = level >= LIGHT_SHADOWS_FROM;
            values.insert("key_shadows".into(), f64::from(u8::from(look.key_shadows)));
            for (i, c) in ["r", "g", "b"].iter().enumerate() {
                values.insert(format!("tint_{c}"), look.light_tint[i]);
            }
            values.insert("key_specular".into(), look.key_specular);
            values.insert("intensity_scale".into(), scale);
            values.insert("key_elevation_deg".into(), LIGHT_ELEVATION_DEG[at]);
            values.insert("key_azimuth_deg".into(), azimuth.to_degrees());
        }
        Factor::Viewpoint => {
            let yaw = VIEW_YAW_DEG[at] * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let dz = VIEW_HEIGHT_M[at] * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let pivot = viewed_point(&Pose::from(&scene.camera.calibrated), scene.table_top());
            let turn = Translation3::from(pivot)
                * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw.to_radians())
                * Translation3::from(-pivot);
            let moved = Translation3::new(0.0, 0.0, dz) * turn;
            let shift = |p: &PoseRecord| PoseRecord::from(&(moved * Pose::from(p)));
            out.camera.calibrated = shift(&scene.camera.calibrated);
            out.camera.actual = shift(&scene.camera.actual);
            values.insert("yaw_deg".into(), yaw);
            values.insert("height_change_m".into(), dz);
        }
        Factor::Calibration => {
            let (distance, angle_deg) = CALIBRATION_ERROR[at];
            let direction = random_unit(&mut rng);
            let axis = Unit::new_normalize(random_unit(&mut rng));
            let error = Pose::from_parts(
                Translation3::from(direction * distance),
                UnitQuaternion::from_axis_angle(&axis, angle_deg.to_radians()),
            );
            let believed = Pose::from(&scene.camera.calibrated);
            out.camera.actual = PoseRecord::from(&(believed * error));
            values.insert("offset_m".into(), distance);
            values.insert("rotation_deg".into(), angle_deg);
            for (i, c) in ["x", "y", "z"].iter().enumerate() {
                values.insert(format!("offset_{c}_m"), direction[i] * distance);
                values.insert(format!("axis_{c}"), axis[i]);
            }
        }
        Factor::ObjectLook => {
            let (specular, shininess) = OBJECT_GLOSS[at];
            values.insert("specular".into(), specular);
            values.insert("shininess".into(), shininess);
            for (o, record) in out.objects.iter_mut().zip(scene.records(library)) {
                if record.colour.name == TRANSPARENT {
                    continue;
                }
                let hue = OBJECT_HUE_DEG[at] * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                let brightness =
                    1.0 + OBJECT_BRIGHTNESS[at] * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                let base = [
                    record.colour.rgba[0],
                    record.colour.rgba[1],
                    record.colour.rgba[2],
                ];
                let (rgb, kept) = shift_within_name(
                    base,
                    &record.colour.name,
                    hue,
                    OBJECT_SATURATION[at],
                    brightness,
                );
                let label = label_for(record, level, &mut rng);
                if let Some(l) = &label {
                    values.insert(format!("{}_label_height", o.id), l.height);
                    for (i, c) in ["r", "g", "b"].iter().enumerate() {
                        values.insert(format!("{}_label_{c}", o.id), l.rgb[i]);
                    }
                }
                o.look = Some(ObjectLook {
                    rgb,
                    specular,
                    shininess,
                    label,
                });
                values.insert(format!("{}_hue_deg", o.id), hue * kept);
                values.insert(
                    format!("{}_saturation_scale", o.id),
                    1.0 + (OBJECT_SATURATION[at] - 1.0) * kept,
                );
                values.insert(
                    format!("{}_brightness_scale", o.id),
                    1.0 + (brightness - 1.0) * kept,
                );
            }
        }
        Factor::Clutter | Factor::Distractors | Factor::Occlusion => {
            unreachable!("{} scenes are made in shifted_scene", factor.name())
        }
        Factor::TableHeight => {
            let dz = TABLE_HEIGHT_M[at] * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            out.table_top_z = Some(scene.table_top() + dz);
            for o in &mut out.objects {
                o.pose.position[2] += dz;
            }
            values.insert("height_change_m".into(), dz);
        }
        Factor::Wording => {
            let lexicon = Lexicon::committed();
            let mut count = Reworded::default();
            for i in &mut out.instructions {
                i.text = reword(i, level, &lexicon, &mut rng, &mut count);
            }
            values.insert("colour_words_replaced".into(), count.colours as f64);
            values.insert("nouns_replaced".into(), count.nouns as f64);
            values.insert("size_words_replaced".into(), count.sizes as f64);
        }
        Factor::Depth => {
            let sensor = DEPTH_SENSORS[at];
            out.camera.depth = Some(sensor);
            values.insert("noise_scale".into(), sensor.noise_scale);
            values.insert("edge_dropout".into(), sensor.edge_dropout);
            values.insert("dark_dropout".into(), sensor.dark_dropout);
            values.insert("quantisation_m".into(), sensor.quantisation_m);
        }
    }
    finish(out, library, factor, level, values)
}

/// From [`LABELS_FROM`] on, a label for a can or a bottle in a colour other than its own.
fn label_for(record: &ObjectRecord, level: u8, rng: &mut ChaCha8Rng) -> Option<Label> {
    let (_, centre) = LABEL_CENTRE.iter().find(|(c, _)| *c == record.category)?;
    if level < LABELS_FROM {
        return None;
    }
    let others: Vec<[f64; 3]> = COLOURS
        .iter()
        .filter(|(name, _)| *name != record.colour.name)
        .map(|(_, rgb)| *rgb)
        .collect();
    Some(Label {
        rgb: others[rng.random_range(0..others.len())],
        centre: *centre,
        height: LABEL_HEIGHT[usize::from(level - LABELS_FROM)],
    })
}

/// `out` as a suite scene of `factor` at `level`: an instruction is kept only while its words
/// still mean its target alone (a turned camera can swap left and right), `instructions_dropped`
/// counting the others, and the values recorded.
fn finish(
    mut out: SceneFile,
    library: &Library,
    factor: Factor,
    level: u8,
    mut values: BTreeMap<String, f64>,
) -> SceneFile {
    let view = SceneView::of_scene(&out, library);
    let before = out.instructions.len();
    out.instructions
        .retain(|i| view.resolve(&i.parts) == [i.target.as_str()]);
    values.insert(
        "instructions_dropped".into(),
        (before - out.instructions.len()) as f64,
    );
    out.version = super::file::PERTURBED_SCENE_VERSION;
    out.perturbation = Some(Perturbation {
        factor,
        level,
        values,
    });
    out
}

/// `rgb` shifted by `hue_deg`, its saturation scaled by `saturation` and its value by
/// `brightness`, as far as a person would still call it `name`: the full shift, or half, a
/// quarter, an eighth of it, the first that stays clearly nearest `name`'s palette colour
/// ([`clearly_named`]). Gives the colour and the share of the shift kept (0 keeps the
/// palette's).
fn shift_within_name(
    rgb: [f64; 3],
    name: &str,
    hue_deg: f64,
    saturation: f64,
    brightness: f64,
) -> ([f64; 3], f64) {
    let (h, s, v) = to_hsv(rgb);
    for kept in [1.0, 0.5, 0.25, 0.125] {
        let shifted = from_hsv(
            (h + hue_deg * kept).rem_euclid(360.0),
            (s * (1.0 + (saturation - 1.0) * kept)).clamp(0.0, 1.0),
            (v * (1.0 + (brightness - 1.0) * kept)).clamp(0.0, 1.0),
        );
        if clearly_named(shifted, name) {
            return (shifted, kept);
        }
    }
    (rgb, 0.0)
}

/// A shifted colour keeps its name while its CIELAB distance to that name's palette colour is
/// at most this share of its distance to any other name's.
pub const NAME_MARGIN: f64 = 0.6;

/// Whether `rgb` is nearest the palette colour of `name` by a clear margin ([`NAME_MARGIN`]),
/// distances in CIELAB (ΔE 1976), which follows what people see better than RGB does.
fn clearly_named(rgb: [f64; 3], name: &str) -> bool {
    let lab = to_lab(rgb);
    let distance = |c: [f64; 3]| delta_e(&lab, &to_lab(c));
    let own = COLOURS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, c)| distance(*c));
    let others = COLOURS
        .iter()
        .filter(|(n, _)| *n != name)
        .map(|(_, c)| distance(*c))
        .fold(f64::INFINITY, f64::min);
    own.is_some_and(|d| d <= NAME_MARGIN * others)
}

/// Hue (degrees), saturation and value of an RGB colour.
fn to_hsv([r, g, b]: [f64; 3]) -> (f64, f64, f64) {
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let d = max - min;
    let h = if d == 0.0 {
        0.0
    } else if max == r {
        60.0 * ((g - b) / d).rem_euclid(6.0)
    } else if max == g {
        60.0 * ((b - r) / d + 2.0)
    } else {
        60.0 * ((r - g) / d + 4.0)
    };
    (h, if max == 0.0 { 0.0 } else { d / max }, max)
}

/// The RGB colour of hue `h` (degrees), saturation `s` and value `v`.
fn from_hsv(h: f64, s: f64, v: f64) -> [f64; 3] {
    let c = v * s;
    let x = c * (1.0 - ((h / 60.0).rem_euclid(2.0) - 1.0).abs());
    let m = v - c;
    let (r, g, b) = match (h / 60.0) as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    [r + m, g + m, b + m]
}

/// Where the optical axis of a camera at `pose` (OpenCV frame) meets a table top at `top_z`.
fn viewed_point(pose: &Pose, top_z: f64) -> Vector3 {
    let eye = pose.translation.vector;
    let forward = pose.rotation * Vector3::z();
    let along = (top_z - eye.z) / forward.z.min(-1e-6);
    eye + forward * along
}

/// A direction drawn uniformly on the sphere.
fn random_unit(rng: &mut ChaCha8Rng) -> Vector3 {
    loop {
        let v = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let n = v.norm();
        if n > 1e-3 && n <= 1.0 {
            return v / n;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::reword::HELD_OUT_SHAPES;

    fn library() -> Library {
        Library::load(&Library::default_dir()).unwrap()
    }

    fn scene() -> SceneFile {
        SceneFile::load(
            &super::super::default_dir().join("scene_01.json"),
            &library(),
        )
        .unwrap()
    }

    #[test]
    fn each_factor_changes_only_its_fields_and_records_its_values() {
        let (clean, lib) = (scene(), library());
        let made_elsewhere = [Factor::Clutter, Factor::Distractors, Factor::Occlusion];
        for factor in Factor::ALL
            .into_iter()
            .filter(|f| !made_elsewhere.contains(f))
        {
            for level in 1..=LEVELS {
                let p = perturb(&clean, &lib, factor, level, 7);
                assert_eq!(p, perturb(&clean, &lib, factor, level, 7), "deterministic");
                let record = p.perturbation.as_ref().unwrap();
                assert_eq!((record.factor, record.level), (factor, level));
                assert!(!record.values.is_empty());
                let dropped = record.values["instructions_dropped"] as usize;
                assert_eq!(p.instructions.len() + dropped, clean.instructions.len());
                let unsaid = |s: &SceneFile| {
                    let mut s = s.instructions.clone();
                    s.iter_mut().for_each(|i| i.text.clear());
                    s
                };
                assert!(unsaid(&p).iter().all(|i| unsaid(&clean).contains(i)));
                let texts_changed = p
                    .instructions
                    .iter()
                    .any(|i| !clean.instructions.contains(i));
                assert_eq!(texts_changed, factor == Factor::Wording);
                let looks_changed = p.objects.iter().any(|o| o.look.is_some());
                let strip = |s: &SceneFile| {
                    let mut s = s.clone();
                    s.objects.iter_mut().for_each(|o| o.look = None);
                    s.objects
                };
                if factor != Factor::TableHeight {
                    assert_eq!(strip(&p), clean.objects, "objects stay where they are");
                }
                assert_eq!(looks_changed, factor == Factor::ObjectLook);
                let camera_moved = p.camera != clean.camera;
                let look_changed = p.appearance != clean.appearance;
                let poses_moved = (p.camera.calibrated, p.camera.actual)
                    != (clean.camera.calibrated, clean.camera.actual);
                match factor {
                    Factor::Table | Factor::Light => assert!(look_changed && !camera_moved),
                    Factor::Viewpoint | Factor::Calibration => {
                        assert!(poses_moved && !look_changed)
                    }
                    Factor::Depth | Factor::ObjectLook => {
                        assert_eq!(camera_moved, factor == Factor::Depth);
                        assert!(!poses_moved && !look_changed);
                        assert_eq!(p.instructions, clean.instructions);
                    }
                    Factor::TableHeight => {
                        assert!(!camera_moved && !look_changed);
                        let dz = p.table_top() - clean.table_top();
                        assert!((dz.abs() - TABLE_HEIGHT_M[usize::from(level - 1)]).abs() < 1e-12);
                        for (a, b) in p.objects.iter().zip(&clean.objects) {
                            assert!((a.pose.position[2] - b.pose.position[2] - dz).abs() < 1e-12);
                        }
                        p.validate(&lib).unwrap();
                    }
                    Factor::Wording => {
                        assert!(!camera_moved && !look_changed);
                        assert_eq!(p.instructions.len(), clean.instructions.len());
                        assert!(p.instructions.iter().all(|i| {
                            HELD_OUT_SHAPES
                                .iter()
                                .any(|(a, b)| i.text.starts_with(a) && i.text.ends_with(b))
                        }));
                    }
                    Factor::Clutter | Factor::Distractors | Factor::Occlusion => {
                        unreachable!("filtered out above")
                    }
                }
            }
        }
    }

    #[test]
    fn object_look_prints_labels_on_cans_and_bottles_from_level_2() {
        let (clean, lib) = (scene(), library());
        let records = clean.records(&lib);
        assert!(records.iter().any(|r| r.category == Category::Bottle));
        for level in 1..=LEVELS {
            let p = perturb(&clean, &lib, Factor::ObjectLook, level, 4);
            p.validate(&lib).unwrap();
            for (o, r) in p.objects.iter().zip(&records) {
                let label = o.look.and_then(|l| l.label);
                let printable = matches!(r.category, Category::Can | Category::Bottle)
                    && r.colour.name != TRANSPARENT;
                assert_eq!(
                    label.is_some(),
                    printable && level >= LABELS_FROM,
                    "{}",
                    o.id
                );
                if let (Some(mut l), Some(mut look)) = (label, o.look) {
                    assert_ne!(l.rgb[..], r.colour.rgba[..3], "another colour");
                    l.height = 0.9;
                    look.label = Some(l);
                    assert_eq!(look.check().unwrap_err().0, "label.height");
                }
            }
        }
    }

    #[test]
    fn distractors_and_occluders_stand_on_the_table_and_hide_what_their_level_says() {
        let (clean, lib) = (scene(), library());
        let dir = Library::default_dir();
        for level in 1..=LEVELS {
            let at = usize::from(level - 1);
            let d = shifted_scene(&clean, &lib, &dir, Factor::Distractors, level, 11).unwrap();
            d.validate(&lib).unwrap();
            assert_eq!(d.props.len(), super::super::distract::DISTRACTORS[at].0);
            assert_eq!(d.objects, clean.objects);
            assert_eq!(d.instructions, clean.instructions);
            let o = shifted_scene(&clean, &lib, &dir, Factor::Occlusion, level, 11).unwrap();
            o.validate(&lib).unwrap();
            let values = &o.perturbation.as_ref().unwrap().values;
            let hidden = values["objects_hidden"] as usize;
            assert!(
                (1..=2).contains(&hidden) && o.props.len() == hidden,
                "{values:?}"
            );
            let (low, high) = super::super::distract::OCCLUDED_VISIBLE[at];
            for i in &o.instructions {
                let v = values[&format!("{}_visible", i.target)];
                assert!((low..=high).contains(&v), "{}: {values:?}", i.target);
            }
        }
    }

    #[test]
    fn calibration_is_off_by_its_level_and_viewpoint_moves_both_poses_alike() {
        let (clean, lib) = (scene(), library());
        for level in 1..=LEVELS {
            let p = perturb(&clean, &lib, Factor::Calibration, level, 3);
            let believed = Pose::from(&p.camera.calibrated);
            let actual = Pose::from(&p.camera.actual);
            let error = believed.inverse() * actual;
            let (distance, angle) = CALIBRATION_ERROR[usize::from(level - 1)];
            assert!((error.translation.vector.norm() - distance).abs() < 1e-9);
            assert!((error.rotation.angle().to_degrees() - angle).abs() < 1e-9);
            assert_eq!(
                p.camera.calibrated, clean.camera.calibrated,
                "the robot's belief stays"
            );

            let v = perturb(&clean, &lib, Factor::Viewpoint, level, 3);
            let before =
                Pose::from(&clean.camera.calibrated).inverse() * Pose::from(&clean.camera.actual);
            let after = Pose::from(&v.camera.calibrated).inverse() * Pose::from(&v.camera.actual);
            assert!((before.translation.vector - after.translation.vector).norm() < 1e-9);
            let dz = v.camera.calibrated.position[2] - clean.camera.calibrated.position[2];
            assert!((dz.abs() - VIEW_HEIGHT_M[usize::from(level - 1)]).abs() < 1e-9);
        }
    }

    #[test]
    fn the_suite_s_looks_are_none_that_training_renders_draw() {
        // Training's finishes (generate::random_appearance) and its light ranges.
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let training: Vec<_> = (0..2000)
            .map(|_| super::super::generate::random_appearance(&mut rng))
            .collect();
        for level in TABLE_TOPS {
            for (a, b) in level {
                assert!(
                    training
                        .iter()
                        .all(|t| t.table_rgb != a && t.table_rgb2 != b)
                );
            }
        }
        let steepest_training = training
            .iter()
            .map(|t| {
                let d = Vector3::from(t.key_direction).normalize();
                (-d.z).asin().to_degrees()
            })
            .fold(f64::INFINITY, f64::min);
        assert!(
            LIGHT_ELEVATION_DEG
                .iter()
                .all(|e| *e < steepest_training - 5.0)
        );
        assert!(training.iter().all(|t| t.light_tint == [1.0; 3]
            && t.key_specular == crate::sim::KEY_SPECULAR
            && !t.key_shadows));
    }

    #[test]
    fn clutter_is_a_new_scene_of_more_objects_that_validates() {
        let lib = library();
        let dir = Library::default_dir();
        let clean = scene();
        for level in 1..=LEVELS {
            let s = shifted_scene(
                &clean,
                &lib,
                &dir,
                Factor::Clutter,
                level,
                40 + u64::from(level),
            )
            .unwrap();
            let layout = CLUTTER_LAYOUTS[usize::from(level - 1)];
            assert_eq!(s.objects.len(), layout.objects);
            assert_eq!(s.version, super::super::file::PERTURBED_SCENE_VERSION);
            s.validate(&lib).unwrap();
            let record = s.perturbation.as_ref().unwrap();
            assert_eq!(record.values["objects"], layout.objects as f64);
            assert!(!s.instructions.is_empty());
        }
    }

    #[test]
    fn every_shifted_colour_keeps_its_name_and_the_strongest_level_shifts_most() {
        for (name, rgb) in COLOURS {
            assert!(clearly_named(rgb, name), "the palette names itself");
            let (h, sat, v) = to_hsv(rgb);
            let back = from_hsv(h, sat, v);
            assert!((0..3).all(|i| (back[i] - rgb[i]).abs() < 1e-12), "{name}");
            for at in 0..3 {
                for sign in [-1.0, 1.0] {
                    let (shifted, kept) = shift_within_name(
                        rgb,
                        name,
                        sign * OBJECT_HUE_DEG[at],
                        OBJECT_SATURATION[at],
                        1.0 + sign * OBJECT_BRIGHTNESS[at],
                    );
                    assert!(clearly_named(shifted, name), "{name} {shifted:?}");
                    assert!((0.0..=1.0).contains(&kept));
                }
            }
        }
        let (clean, lib) = (scene(), library());
        let strongest = perturb(&clean, &lib, Factor::ObjectLook, LEVELS, 2);
        let moved = |p: &SceneFile| {
            p.objects
                .iter()
                .zip(clean.records(&lib))
                .filter_map(|(o, r)| {
                    o.look.map(|l| {
                        (0..3)
                            .map(|i| (l.rgb[i] - r.colour.rgba[i]).abs())
                            .sum::<f64>()
                    })
                })
                .sum::<f64>()
        };
        let mildest = perturb(&clean, &lib, Factor::ObjectLook, 1, 2);
        assert!(
            moved(&strongest) > moved(&mildest),
            "level 3 shifts more than level 1"
        );
    }

    #[test]
    fn a_level_outside_one_to_three_or_a_value_not_finite_is_named() {
        let mut p = perturb(&scene(), &library(), Factor::Light, 1, 1)
            .perturbation
            .unwrap();
        p.level = 4;
        assert_eq!(p.validate().unwrap_err().0, "perturbation.level");
        p.level = 2;
        p.values.insert("intensity_scale".into(), f64::NAN);
        assert_eq!(
            p.validate().unwrap_err().0,
            "perturbation.values.intensity_scale"
        );
    }
}
