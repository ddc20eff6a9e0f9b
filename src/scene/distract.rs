//! The robustness suite's `distractors` and `occlusion` factors: props ([`super::props`]) added
//! to a clean scene, checked in MuJoCo (everything stays where it stands) and in the camera (how
//! much of each object still shows).
//!
//! - `distractors`: boxes, fruit and camera- and laptop-like shapes, none of a category the
//!   pipeline grasps; level 1 two of them in colours no object of the scene has, level 2 four,
//!   half in the colours of the scene's objects, level 3 six, all in those colours, closer;
//! - `occlusion`: a box stood between the camera and an object so that about 70, 50 or 30% of
//!   it shows, for up to two objects; only their instructions are kept.

use super::file::{SceneFile, footprint_radius};
use super::generate::{Alone, GenerateError, PLACE_X, PLACE_Y, visible_fractions};
use super::props::{PROP_SIZE_M, PropKind, SceneProp};
use super::world::scene_world;
use crate::geometry::Pose;
use crate::objects::{COLOURS, Library};
use crate::sim::{RenderQuality, Renderer};
use rand::seq::{IndexedRandom, SliceRandom};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::path::Path;

/// `distractors`' (props, share in the scene's object colours, gap to anything else in metres)
/// per level.
pub const DISTRACTORS: [(usize, f64, f64); 3] = [(2, 0.0, 0.03), (4, 0.5, 0.02), (6, 1.0, 0.01)];
/// After the props are added every object still shows at least this fraction of itself.
pub const DISTRACTED_MIN_VISIBLE: f64 = 0.3;
/// `occlusion`'s band of the hidden object's visible fraction per level.
pub const OCCLUDED_VISIBLE: [(f64, f64); 3] = [(0.62, 0.78), (0.42, 0.58), (0.22, 0.38)];
/// Where props may stand, x and y ranges in the base frame, metres: the objects' area and more
/// of the table around it (beyond the arms' reach is fine for them).
const PROP_AREA: ((f64, f64), (f64, f64)) = (
    (PLACE_X.0 - 0.03, PLACE_X.1 + 0.15),
    (PLACE_Y.0 - 0.08, PLACE_Y.1 + 0.08),
);
/// How far a prop may move while the world settles before the scene is refused, metres.
const SETTLE_DRIFT_M: f64 = 0.005;
const SETTLE_S: f64 = 0.5;
const TRIES: usize = 40;
/// `occlusion`'s hidden objects per scene, at most (each behind its own box).
pub const OCCLUDED_OBJECTS: usize = 2;
/// `occlusion`'s box depth along the line of sight, metres.
const OCCLUDER_DEPTH_M: f64 = 0.05;
/// `occlusion`'s box heights tried, as multiples of the object's height, lowest first.
const OCCLUDER_HEIGHTS: [f64; 4] = [1.1, 1.4, 1.8, 2.4];
/// `occlusion`'s positions tried across the line of sight.
const SLIDE_STEPS: u32 = 40;

/// Each kind's (length, width, height) ranges, metres.
fn size_ranges(kind: PropKind) -> [(f64, f64); 3] {
    match kind {
        PropKind::Box => [(0.08, 0.16), (0.05, 0.10), (0.08, 0.20)],
        PropKind::Fruit => [(0.06, 0.09), (0.06, 0.09), (0.055, 0.085)],
        PropKind::Camera => [(0.10, 0.14), (0.06, 0.08), (0.07, 0.09)],
        PropKind::Laptop => [(0.16, 0.20), (0.20, 0.24), (0.14, 0.16)],
    }
}

/// `scene` with `distractors`' props at `level`, and the values recorded.
pub fn with_distractors(
    scene: &SceneFile,
    library: &Library,
    lib_dir: &Path,
    level: u8,
    seed: u64,
) -> Result<(SceneFile, BTreeMap<String, f64>), GenerateError> {
    let (count, shared, gap) = DISTRACTORS[usize::from(level - 1)];
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let records = scene.records(library);
    let scene_colours: Vec<[f64; 3]> = records
        .iter()
        .map(|r| [r.colour.rgba[0], r.colour.rgba[1], r.colour.rgba[2]])
        .collect();
    let other_colours: Vec<[f64; 3]> = COLOURS
        .iter()
        .filter(|(name, _)| records.iter().all(|r| r.colour.name != *name))
        .map(|(_, rgb)| *rgb)
        .collect();
    let kinds = [
        PropKind::Box,
        PropKind::Fruit,
        PropKind::Camera,
        PropKind::Laptop,
    ];
    let mut why = String::new();
    for _ in 0..TRIES {
        let mut out = scene.clone();
        let shared_count = (shared * count as f64).round() as usize;
        for k in 0..count {
            let kind = if level == 1 {
                kinds[k % 2]
            } else {
                kinds[k % kinds.len()]
            };
            let palette = if k < shared_count {
                &scene_colours
            } else {
                &other_colours
            };
            let rgb = *palette.choose(&mut rng).unwrap_or(&COLOURS[0].1);
            let Some(prop) = place_prop(&out, library, kind, rgb, gap, &mut rng) else {
                break;
            };
            out.props.push(prop);
        }
        if out.props.len() < count {
            why = format!("only {} of {count} props found room", out.props.len());
            continue;
        }
        if !settles(&out, library, lib_dir)? {
            why = "a prop moved while settling".into();
            continue;
        }
        match visibility(&out, library, lib_dir)? {
            v if v.iter().all(|&f| f >= DISTRACTED_MIN_VISIBLE) => {
                let values = BTreeMap::from([
                    ("props".to_string(), count as f64),
                    ("props_in_scene_colours".to_string(), shared_count as f64),
                    ("gap_m".to_string(), gap),
                    (
                        "least_visible".to_string(),
                        v.iter().copied().fold(1.0, f64::min),
                    ),
                ]);
                return Ok((out, values));
            }
            _ => why = "a prop hides an object".into(),
        }
    }
    Err(GenerateError::NoArrangement {
        seed,
        tries: TRIES,
        why,
    })
}

/// A prop of `kind` on free table, `gap` from every object and prop; `None` if none fits.
fn place_prop(
    scene: &SceneFile,
    library: &Library,
    kind: PropKind,
    rgb: [f64; 3],
    gap: f64,
    rng: &mut ChaCha8Rng,
) -> Option<SceneProp> {
    let ranges = size_ranges(kind);
    let size_m = ranges.map(|(lo, hi)| rng.random_range(lo..hi));
    let mut prop = SceneProp {
        id: format!("p{}", scene.props.len() + 1),
        kind,
        size_m,
        xy: [0.0, 0.0],
        yaw_deg: rng.random_range(-180.0..180.0),
        rgb,
    };
    let r = prop.footprint_radius();
    for _ in 0..200 {
        let x = rng.random_range(PROP_AREA.0.0..PROP_AREA.0.1);
        let y = rng.random_range(PROP_AREA.1.0..PROP_AREA.1.1);
        if is_free(scene, library, [x, y], r + gap) {
            prop.xy = [x, y];
            return Some(prop);
        }
    }
    None
}

/// Whether a circle of `radius` about `xy` stays clear of every object's and prop's footprint.
fn is_free(scene: &SceneFile, library: &Library, xy: [f64; 2], radius: f64) -> bool {
    let apart = |c: [f64; 2], r: f64| (xy[0] - c[0]).hypot(xy[1] - c[1]) >= radius + r;
    let objects = scene.objects.iter().zip(scene.records(library));
    objects
        .map(|(o, r)| {
            (
                [o.pose.position[0], o.pose.position[1]],
                footprint_radius(r),
            )
        })
        .chain(scene.props.iter().map(|p| (p.xy, p.footprint_radius())))
        .all(|(c, r)| apart(c, r))
}

/// Whether every object and prop stays within [`SETTLE_DRIFT_M`] of where it stands while the
/// world settles.
fn settles(scene: &SceneFile, library: &Library, lib_dir: &Path) -> Result<bool, GenerateError> {
    let mut sw = scene_world(scene, library, lib_dir, RenderQuality::default())?;
    let start: Vec<Pose> = (0..sw.free_qpos.len()).map(|i| sw.object_pose(i)).collect();
    let props_at: Vec<Pose> = sw
        .prop_qpos
        .iter()
        .map(|&a| sw.world.free_pose(a))
        .collect();
    sw.world
        .step((SETTLE_S / crate::sim::TIMESTEP).round() as usize)?;
    let moved = |a: &Pose, b: &Pose| (a.translation.vector - b.translation.vector).norm();
    let objects_moved = start
        .iter()
        .enumerate()
        .any(|(i, p)| moved(p, &sw.object_pose(i)) > SETTLE_DRIFT_M);
    // A prop stands where its file says: its centre may sink into contact, not wander.
    let props_moved = props_at.iter().zip(&sw.prop_qpos).any(|(p, &a)| {
        let now = sw.world.free_pose(a);
        (p.translation.vector.xy() - now.translation.vector.xy()).norm() > SETTLE_DRIFT_M
    });
    Ok(!objects_moved && !props_moved)
}

/// Each object's visible fraction, the robot in view (the scenes' rule).
fn visibility(
    scene: &SceneFile,
    library: &Library,
    lib_dir: &Path,
) -> Result<Vec<f64>, GenerateError> {
    let mut sw = scene_world(scene, library, lib_dir, RenderQuality::default())?;
    let mut renderer = Renderer::new(&sw.world)?;
    Ok(visible_fractions(&mut sw, &mut renderer, &[Alone::WithRobot])?.remove(0))
}

/// `scene` with up to [`OCCLUDED_OBJECTS`] objects partly hidden, each behind its own box, at
/// `level`: those objects' instructions only, and the values recorded.
pub fn with_occluder(
    scene: &SceneFile,
    library: &Library,
    lib_dir: &Path,
    level: u8,
    seed: u64,
) -> Result<(SceneFile, BTreeMap<String, f64>), GenerateError> {
    let band = OCCLUDED_VISIBLE[usize::from(level - 1)];
    let in_band = |v: f64| v >= band.0 && v <= band.1;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut targets: Vec<usize> = (0..scene.objects.len())
        .filter(|&i| {
            scene
                .instructions
                .iter()
                .any(|ins| ins.target == scene.objects[i].id)
        })
        .collect();
    targets.shuffle(&mut rng);
    let mut out = scene.clone();
    let mut hidden: Vec<usize> = Vec::new();
    let mut values = BTreeMap::new();
    for &t in &targets {
        if hidden.len() == OCCLUDED_OBJECTS {
            break;
        }
        let Some((prop, sideways)) = occluder_for(&out, t, band, library, lib_dir, &mut rng)?
        else {
            continue;
        };
        let mut next = out.clone();
        let height = prop.size_m[2];
        next.props.push(prop);
        let visible = visibility(&next, library, lib_dir)?;
        let kept = hidden.iter().chain([&t]).all(|&h| in_band(visible[h]));
        if !kept || !settles(&next, library, lib_dir)? {
            continue;
        }
        let id = &scene.objects[t].id;
        values.insert(format!("{id}_occluder_height_m"), height);
        values.insert(format!("{id}_sideways_m"), sideways);
        hidden.push(t);
        for &h in &hidden {
            values.insert(format!("{}_visible", scene.objects[h].id), visible[h]);
        }
        out = next;
    }
    if hidden.is_empty() {
        return Err(GenerateError::NoArrangement {
            seed,
            tries: targets.len(),
            why: format!(
                "no box hid {:.0}–{:.0}% of any object",
                100.0 * (1.0 - band.1),
                100.0 * (1.0 - band.0)
            ),
        });
    }
    let before = out.instructions.len();
    let ids: Vec<&String> = hidden.iter().map(|&h| &scene.objects[h].id).collect();
    out.instructions.retain(|i| ids.contains(&&i.target));
    values.insert("objects_hidden".into(), hidden.len() as f64);
    values.insert("band_low".into(), band.0);
    values.insert("band_high".into(), band.1);
    values.insert(
        "instructions_of_other_objects".into(),
        (before - out.instructions.len()) as f64,
    );
    Ok((out, values))
}

/// A box in front of object `t` of `scene` that leaves `band` of it visible, and how far across
/// the line of sight it stands; `None` if no height and offset tried does.
fn occluder_for(
    scene: &SceneFile,
    t: usize,
    band: (f64, f64),
    library: &Library,
    lib_dir: &Path,
    rng: &mut ChaCha8Rng,
) -> Result<Option<(SceneProp, f64)>, GenerateError> {
    let camera = Pose::from(&scene.camera.actual).translation.vector;
    let record = scene.records(library)[t];
    let centre = nalgebra::Vector2::new(
        scene.objects[t].pose.position[0],
        scene.objects[t].pose.position[1],
    );
    let toward = (nalgebra::Vector2::new(camera.x, camera.y) - centre).normalize();
    let across = nalgebra::Vector2::new(-toward.y, toward.x);
    let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    let width = rng.random_range(0.10..0.14);
    let colour = COLOURS.choose(rng).expect("colours").1;
    let r_target = footprint_radius(record);
    let ahead = r_target + OCCLUDER_DEPTH_M / 2.0 + 0.012;
    let yaw_deg = toward.y.atan2(toward.x).to_degrees();
    let reach = r_target + width / 2.0 + 0.01;
    let mut others = scene.clone();
    others.objects.remove(t);
    for scale in OCCLUDER_HEIGHTS {
        let height = (record.size[1] * scale).min(PROP_SIZE_M.1);
        // Slide the box across the line of sight, from covering the object to clear of it.
        for k in 0..=SLIDE_STEPS {
            let sideways = side * reach * f64::from(k) / f64::from(SLIDE_STEPS);
            let at = centre + toward * ahead + across * sideways;
            let prop = SceneProp {
                id: format!("p{}", scene.props.len() + 1),
                kind: PropKind::Box,
                size_m: [OCCLUDER_DEPTH_M, width, height],
                xy: [at.x, at.y],
                yaw_deg,
                rgb: colour,
            };
            if !is_free(&others, library, prop.xy, prop.footprint_radius() + 0.005)
                || prop.check(0, &crate::sim::TABLE).is_err()
            {
                continue;
            }
            let mut trial = scene.clone();
            trial.props.push(prop.clone());
            let v = visibility(&trial, library, lib_dir)?[t];
            if v > band.1 {
                break;
            }
            if v >= band.0 {
                return Ok(Some((prop, sideways)));
            }
        }
    }
    Ok(None)
}
