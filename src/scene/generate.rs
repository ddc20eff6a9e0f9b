//! Seeded benchmark scenes: five benchmark-split bottles, bowls and mugs placed apart on the
//! table where an arm with a fitting gripper reaches them, settled by physics, at least 60%
//! visible to the camera; a random look and a small camera calibration error; instructions for
//! every object.

use super::file::{SCENE_VERSION, SceneCamera, SceneFile, SceneObject, footprint_radius};
use super::instructions::generate_instructions;
use super::resolve::SceneView;
use super::world::{SceneWorld, SceneWorldError, Tabletop, assemble};
use crate::geometry::{CameraPose, Pose, PoseRecord, Vector3};
use crate::objects::{Category, Library, ObjectRecord, Split, upright_pose};
use crate::robot::Arm;
use crate::robot::reach::{GraspStyle, reaches};
use crate::sim::{Appearance, CameraRig, RenderError, RenderQuality, Renderer, SimError, TABLE};
use nalgebra::{Translation3, UnitQuaternion};
use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::path::Path;

/// Objects per scene (the paper's protocol).
pub const OBJECTS_PER_SCENE: usize = 5;
/// The categories scenes draw from (the paper's robot evaluation).
pub const SCENE_CATEGORIES: [Category; 3] = [Category::Bottle, Category::Bowl, Category::Mug];
/// The seed of the committed scenes: scene k (1-based) has seed `DEFAULT_SEED * 100 + k`.
pub const DEFAULT_SEED: u64 = 2022;
/// Scenes committed under scenes/.
pub const DEFAULT_COUNT: usize = 10;
/// Where object centres may go: x range (metres from the base).
pub const PLACE_X: (f64, f64) = (0.45, 0.78);
/// Where object centres may go: y range.
pub const PLACE_Y: (f64, f64) = (-0.40, 0.40);
/// Gap kept between footprints when placing, metres.
pub const PLACE_CLEARANCE_M: f64 = 0.02;
/// Physics time that settles the placed objects, seconds.
pub const SETTLE_S: f64 = 1.0;
/// Every object must show at least this fraction of its unoccluded pixels.
pub const MIN_VISIBLE: f64 = 0.6;
/// A settled object may lean at most this much, radians.
pub const MAX_TILT_RAD: f64 = 0.087;
/// Calibration error of the camera: σ of the position per axis, metres (a good hand-eye
/// calibration; together with the rotation, about 4 mm at the table).
pub const CAMERA_POSITION_SIGMA_M: f64 = 0.002;
/// Calibration error of the camera: σ of the rotation per axis, radians (0.1°).
pub const CAMERA_ROTATION_SIGMA_RAD: f64 = 0.001_745;
const PLACEMENT_TRIES: usize = 400;
const SCENE_TRIES: usize = 40;

/// Why a scene could not be generated.
#[derive(Debug, thiserror::Error)]
pub enum GenerateError {
    /// Building the world failed.
    #[error(transparent)]
    World(#[from] SceneWorldError),
    /// Physics failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// Rendering failed.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// The library lacks objects to draw from.
    #[error("the object library has no benchmark {0}s: run `langgrasp objects generate`")]
    NoObjects(&'static str),
    /// A scene file could not be read or written.
    #[error(transparent)]
    File(#[from] super::SceneError),
    /// Nothing to regenerate.
    #[error("{0} has no scene_*.json to regenerate: give --count and --seed")]
    NothingToRegenerate(std::path::PathBuf),
    /// Writing a scene failed.
    #[error("writing {path}: {error}")]
    Write {
        /// The file.
        path: std::path::PathBuf,
        /// The OS error.
        error: std::io::Error,
    },
    /// No valid arrangement was found.
    #[error(
        "scene seed {seed}: no arrangement of the drawn objects passed the checks after {tries} tries ({why})"
    )]
    NoArrangement {
        /// Scene seed.
        seed: u64,
        /// Arrangements tried.
        tries: usize,
        /// The last failed check.
        why: String,
    },
}

/// The seed of scene `k` (1-based) of a set generated from `master`.
pub fn scene_seed(master: u64, k: usize) -> u64 {
    master * 100 + k as u64
}

/// The scene files to write into `dir` and their seeds: with neither `count` nor `seed`, every
/// scene_*.json already there, from the seed recorded in it (whatever its version); otherwise `count` scenes of master
/// seed `seed` (defaults [`DEFAULT_COUNT`], [`DEFAULT_SEED`]), scene k with seed
/// [`scene_seed`]`(seed, k)`.
pub fn planned_scenes(
    dir: &Path,
    count: Option<usize>,
    seed: Option<u64>,
) -> Result<Vec<(std::path::PathBuf, u64)>, GenerateError> {
    if count.is_none() && seed.is_none() {
        let files = super::scene_files(dir)?;
        if files.is_empty() {
            return Err(GenerateError::NothingToRegenerate(dir.to_path_buf()));
        }
        return files
            .into_iter()
            .map(|f| {
                let seed = super::file::recorded_seed(&f)?;
                Ok((f, seed))
            })
            .collect();
    }
    let master = seed.unwrap_or(DEFAULT_SEED);
    Ok((1..=count.unwrap_or(DEFAULT_COUNT))
        .map(|k| (dir.join(super::scene_file_name(k)), scene_seed(master, k)))
        .collect())
}

/// Writes each planned `(path, seed)` scene on `jobs` threads; `on_scene` hears each one. The
/// first failure in plan order is the one reported, whatever the number of workers.
pub fn write_scenes(
    planned: &[(std::path::PathBuf, u64)],
    library: &Library,
    lib_dir: &Path,
    jobs: usize,
    on_scene: &(dyn Fn() + Sync),
) -> Result<(), GenerateError> {
    let written = crate::parallel::map_in_order(planned, jobs, &|(path, seed)| {
        let written = write_scene(path, *seed, library, lib_dir);
        on_scene();
        written
    });
    written.into_iter().collect()
}

/// Generates the scene of `seed` and writes it whole to `path`.
pub fn write_scene(
    path: &Path,
    seed: u64,
    library: &Library,
    lib_dir: &Path,
) -> Result<(), GenerateError> {
    let scene = generate_scene(seed, library, lib_dir)?;
    let text = serde_json::to_string_pretty(&scene).expect("scenes serialise") + "\n";
    crate::files::write_atomically(path, text.as_bytes()).map_err(|error| GenerateError::Write {
        path: path.to_path_buf(),
        error,
    })
}

/// How many objects a scene holds and how close together: the benchmark's, or the robustness
/// suite's clutter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layout {
    /// Objects in the scene.
    pub objects: usize,
    /// Gap kept between footprints when placing, metres (0: they may touch).
    pub clearance_m: f64,
    /// Every object must show at least this fraction of its unoccluded pixels.
    pub min_visible: f64,
}

impl Layout {
    /// The benchmark's: five objects, 2 cm apart, each at least 60% visible.
    pub const BENCHMARK: Layout = Layout {
        objects: OBJECTS_PER_SCENE,
        clearance_m: PLACE_CLEARANCE_M,
        min_visible: MIN_VISIBLE,
    };
}

/// Generates the scene of `seed`. The same seed gives the same file, bit for bit.
pub fn generate_scene(
    seed: u64,
    library: &Library,
    lib_dir: &Path,
) -> Result<SceneFile, GenerateError> {
    generate_scene_with(seed, library, lib_dir, Layout::BENCHMARK)
}

/// Generates the scene of `seed` with `layout`'s objects.
pub fn generate_scene_with(
    seed: u64,
    library: &Library,
    lib_dir: &Path,
    layout: Layout,
) -> Result<SceneFile, GenerateError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let records = draw_objects(library, layout.objects, &mut rng)?;
    let appearance = random_appearance(&mut rng);
    let camera = miscalibrated_camera(&mut rng);
    let mut why = String::new();
    for _ in 0..SCENE_TRIES {
        let Some(placed) = place(&records, layout.clearance_m, &mut rng) else {
            why = "no placement keeps the objects apart and within reach".into();
            continue;
        };
        let objects = super::world::numbered(&placed);
        let mut sw = assemble(
            lib_dir,
            &objects,
            &[],
            camera,
            appearance,
            Tabletop::BENCHMARK,
            RenderQuality::default(),
        )?;
        sw.world
            .step((SETTLE_S / crate::sim::TIMESTEP).round() as usize)?;
        let settled: Vec<Pose> = (0..objects.len()).map(|i| sw.object_pose(i)).collect();
        if let Some(i) = settled.iter().position(|p| tilt(p) > MAX_TILT_RAD) {
            why = format!("{} fell over while settling", records[i].id);
            continue;
        }
        let mut renderer = Renderer::new(&sw.world)?;
        let visible = visible_fractions(&mut sw, &mut renderer, &[Alone::WithRobot])?.remove(0);
        if let Some(i) = visible.iter().position(|&v| v < layout.min_visible) {
            why = format!("{} is {:.0}% visible", records[i].id, visible[i] * 100.0);
            continue;
        }
        let named: Vec<(String, &ObjectRecord, Pose)> = objects
            .iter()
            .zip(&settled)
            .map(|((id, r, _), p)| (id.clone(), *r, *p))
            .collect();
        let view = SceneView::new(&named, &camera.actual, &camera.intrinsics);
        let instructions = generate_instructions(&view, &mut rng);
        return Ok(SceneFile {
            version: SCENE_VERSION,
            seed,
            objects: named
                .iter()
                .map(|(id, r, p)| SceneObject {
                    id: id.clone(),
                    object: r.id.clone(),
                    pose: PoseRecord::from(p),
                    look: None,
                })
                .collect(),
            camera: SceneCamera {
                calibrated: PoseRecord::from(&camera.calibrated.world_from_camera),
                actual: PoseRecord::from(&camera.actual.world_from_camera),
                depth: None,
            },
            appearance,
            instructions,
            props: Vec::new(),
            table_top_z: None,
            perturbation: None,
        });
    }
    Err(GenerateError::NoArrangement {
        seed,
        tries: SCENE_TRIES,
        why,
    })
}

/// `count` distinct benchmark instances, categories drawn uniformly (so categories repeat, and
/// the library's repeated colours make colours repeat too).
fn draw_objects<'a>(
    library: &'a Library,
    count: usize,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<&'a ObjectRecord>, GenerateError> {
    let mut chosen: Vec<&ObjectRecord> = Vec::new();
    while chosen.len() < count {
        let category = *SCENE_CATEGORIES.choose(rng).expect("categories");
        let pool: Vec<&ObjectRecord> = library
            .instances(Split::Benchmark, category)
            .filter(|r| !chosen.iter().any(|c| c.id == r.id))
            .collect();
        if library
            .instances(Split::Benchmark, category)
            .next()
            .is_none()
        {
            return Err(GenerateError::NoObjects(category.name()));
        }
        if let Some(r) = pool.choose(rng) {
            chosen.push(r);
        }
    }
    Ok(chosen)
}

/// A random look: one of four table finishes, plain or checked, and random key, fill and ambient
/// light.
pub fn random_appearance(rng: &mut ChaCha8Rng) -> Appearance {
    // Table finishes: light wood, dark wood, grey laminate, white laminate.
    const TOPS: [[f64; 3]; 4] = [
        [0.66, 0.53, 0.40],
        [0.42, 0.30, 0.20],
        [0.55, 0.56, 0.58],
        [0.82, 0.81, 0.78],
    ];
    let top = *TOPS.choose(rng).expect("tops");
    let shade = rng.random_range(0.88..0.97);
    let textured = rng.random_bool(0.5);
    let dx = rng.random_range(-0.5..0.5);
    let dy = rng.random_range(-0.5..0.5);
    Appearance {
        key_direction: [dx, dy, -1.0],
        key_diffuse: rng.random_range(0.4..0.7),
        fill_diffuse: rng.random_range(0.1..0.3),
        ambient: rng.random_range(0.18..0.32),
        table_rgb: top,
        table_rgb2: if textured {
            top.map(|c| c * shade)
        } else {
            top
        },
        table_texrepeat: rng.random_range(4.0..12.0),
        ..Appearance::default()
    }
}

/// The D415 rig with a calibration error: the camera really sits a little off the pose the
/// robot believes.
fn miscalibrated_camera(rng: &mut ChaCha8Rng) -> CameraRig {
    let nominal = CameraRig::d415_on_base();
    let position = Normal::new(0.0, CAMERA_POSITION_SIGMA_M).expect("σ > 0");
    let rotation = Normal::new(0.0, CAMERA_ROTATION_SIGMA_RAD).expect("σ > 0");
    let dt = Vector3::new(
        position.sample(rng),
        position.sample(rng),
        position.sample(rng),
    );
    let dr = Vector3::new(
        rotation.sample(rng),
        rotation.sample(rng),
        rotation.sample(rng),
    );
    let error = Pose::from_parts(Translation3::from(dt), UnitQuaternion::from_scaled_axis(dr));
    CameraRig {
        actual: CameraPose {
            world_from_camera: nominal.calibrated.world_from_camera * error,
        },
        ..nominal
    }
}

/// The arm and grasp style that would take an object of `category` (its gripper fits: narrow
/// left for rims and handles, wide right for bottle bodies and necks).
fn reach_test(category: Category) -> (Arm, GraspStyle) {
    match category {
        Category::Bottle | Category::Can => (Arm::Right, GraspStyle::Side),
        Category::Bowl | Category::Mug => (Arm::Left, GraspStyle::TopDown),
    }
}

/// Random upright poses, apart and within reach; `None` if the tries run out.
fn place<'a>(
    records: &[&'a ObjectRecord],
    clearance_m: f64,
    rng: &mut ChaCha8Rng,
) -> Option<Vec<(&'a ObjectRecord, Pose)>> {
    let mut placed: Vec<(&ObjectRecord, Pose, (f64, f64))> = Vec::new();
    for record in records {
        let (arm, style) = reach_test(record.category);
        let r = footprint_radius(record);
        let spot = (0..PLACEMENT_TRIES).find_map(|_| {
            let x = rng.random_range(PLACE_X.0..PLACE_X.1);
            let y = rng.random_range(PLACE_Y.0..PLACE_Y.1);
            let apart = placed.iter().all(|(other, _, (ox, oy))| {
                ((x - ox).powi(2) + (y - oy).powi(2)).sqrt()
                    >= r + footprint_radius(other) + clearance_m
            });
            (apart && reaches(&TABLE, arm, style, x, y)).then_some((x, y))
        })?;
        let yaw = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        // 1 mm above the table so that nothing starts in contact.
        let pose = upright_pose(record, spot.0, spot.1, TABLE.top_z + 0.001, yaw);
        placed.push((record, pose, spot));
    }
    Some(placed.into_iter().map(|(r, p, _)| (r, p)).collect())
}

fn tilt(pose: &Pose) -> f64 {
    // The canonical y axis (up) against the world's z.
    let up = pose.rotation * Vector3::y();
    up.z.clamp(-1.0, 1.0).acos()
}

/// What the render of an object alone keeps besides it and the table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Alone {
    /// The robot stays: what it hides counts as out of reach of the view (the scenes' rule).
    WithRobot,
    /// The robot goes too: what it hides counts as hidden (the evaluations' rule).
    WithoutRobot,
}

/// For each kind of render alone in `alones`, each object's fraction of its pixels visible in
/// the full scene, against a render with the other objects moved out of view (and the robot
/// hidden too, for [`Alone::WithoutRobot`]): `result[a][object]`. The full scene is rendered
/// once, and the others are moved away once per object for every kind.
pub fn visible_fractions(
    sw: &mut SceneWorld,
    renderer: &mut Renderer,
    alones: &[Alone],
) -> Result<Vec<Vec<f64>>, GenerateError> {
    let (full, _) = renderer.render_instances(&mut sw.world)?;
    let saved: Vec<(usize, f64)> = sw.world.qpos().iter().copied().enumerate().collect();
    let mut fractions = vec![Vec::new(); alones.len()];
    for (i, &(_, body)) in sw.bodies.iter().enumerate() {
        // The others and the props behind the robot, out of the camera's view.
        let away: Vec<(usize, f64)> = sw
            .free_qpos
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != i)
            .map(|(j, &adr)| (adr, -10.0 - j as f64))
            .chain((sw.prop_qpos.iter().enumerate()).map(|(k, &adr)| (adr, -30.0 - k as f64)))
            .collect();
        sw.world.reset_coordinates(&away, &[]);
        sw.world.forward();
        let count = |img: &[u16]| img.iter().filter(|&&b| b as usize == body).count();
        for (&alone, out) in alones.iter().zip(&mut fractions) {
            renderer.show_robot_instances(alone == Alone::WithRobot);
            let rendered = renderer.render_instances(&mut sw.world);
            renderer.show_robot_instances(true);
            let unoccluded = count(&rendered?.0);
            out.push(if unoccluded == 0 {
                0.0
            } else {
                count(&full) as f64 / unoccluded as f64
            });
        }
        sw.world.reset_coordinates(&saved, &[]);
        sw.world.forward();
    }
    Ok(fractions)
}
