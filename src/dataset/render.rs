//! Rendered training and evaluation images: randomised tabletop scenes of 3–6 library objects
//! of all four categories, seen from random camera poses around the table, with random looks
//! and the D415 depth model. Per image a folder with `rgb.png`, `depth.png` (16-bit mm),
//! `instances.png` (16-bit: 0 background, k for the k-th instance of meta.json) and
//! `meta.json`.

use super::augment::MIN_CROP_VISIBLE;
use crate::geometry::{CameraPose, Intrinsics, PixelRect, Point3, Pose, PoseRecord, Vector3};
use crate::imaging::{depth_to_millimetres, write_gray16_png, write_rgb_png};
use crate::metrics::handle_visible;
use crate::objects::{Category, Library, ObjectRecord, Split, upright_pose};
use crate::scene::file::footprint_radius;
use crate::scene::generate::{Alone, random_appearance, visible_fractions};
use crate::scene::world::{Tabletop, assemble, numbered};
use crate::sim::{Camera, CameraRig, DepthSensor, Observed, RenderContexts, RenderQuality, TABLE};
use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Dataset format version.
pub const DATASET_VERSION: u32 = 2;
/// Objects per image: at least…
pub const MIN_OBJECTS: usize = 3;
/// …and at most.
pub const MAX_OBJECTS: usize = 6;
/// Where object centres go on the table, x range.
const PLACE_X: (f64, f64) = (0.45, 0.95);
/// Where object centres go on the table, y range.
const PLACE_Y: (f64, f64) = (-0.40, 0.40);
/// Camera distance from the point it looks at, metres.
const CAMERA_DISTANCE: (f64, f64) = (0.55, 1.0);
/// Camera elevation above the table, radians (25°–65°).
const CAMERA_ELEVATION: (f64, f64) = (0.44, 1.13);
/// Camera azimuth about the robot's forward axis, radians (±45°).
const CAMERA_AZIMUTH: f64 = 0.785;

/// One object in an image, as meta.json records it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InstanceMeta {
    /// Its value in instances.png (1-based).
    pub index: u16,
    /// Library id.
    pub object: String,
    /// Category.
    pub category: Category,
    /// Camera (OpenCV) from canonical frame.
    pub pose_in_camera: PoseRecord,
    /// Canonical box extents, metres.
    pub size: [f64; 3],
    /// 2D box [x0, y0, x1, y1) in pixels, if visible.
    pub bbox: Option<[u32; 4]>,
    /// Visible pixels over the pixels it would cover alone with the robot (the scenes' rule;
    /// it decides which instances training crops are cut from).
    pub visible_fraction: f64,
    /// How much of it the camera sees: visible pixels over the pixels it would cover alone
    /// without the robot, times [`InstanceMeta::in_frame_fraction`] (the evaluations' rule).
    pub seen_fraction: f64,
    /// For mugs: whether the handle shows (decides its symmetry in evaluation).
    pub handle_visible: bool,
}

/// Samples per box axis for [`InstanceMeta::in_frame_fraction`].
const IN_FRAME_SAMPLES: usize = 8;

impl InstanceMeta {
    /// Share of its 3D box's volume that projects into the frame (`k`; see
    /// [`box_in_frame_fraction`]).
    pub fn in_frame_fraction(&self, k: &Intrinsics) -> f64 {
        box_in_frame_fraction(&Pose::from(&self.pose_in_camera), &self.size, k)
    }
}

/// Share of the volume of a box (camera from canonical `pose`, extents `size`) that projects
/// into the frame `k`: the part the frame's border cuts off, which a render of the object alone
/// in the same frame cannot count as hidden.
pub fn box_in_frame_fraction(pose: &Pose, size: &[f64; 3], k: &Intrinsics) -> f64 {
    let n = IN_FRAME_SAMPLES;
    let at = |i: usize, axis: usize| ((i as f64 + 0.5) / n as f64 - 0.5) * size[axis];
    let mut inside = 0;
    for ix in 0..n {
        for iy in 0..n {
            for iz in 0..n {
                let p = pose.transform_point(&Point3::new(at(ix, 0), at(iy, 1), at(iz, 2)));
                let seen = k.project(&p).is_some_and(|(u, v)| {
                    (-0.5..k.width as f64 - 0.5).contains(&u)
                        && (-0.5..k.height as f64 - 0.5).contains(&v)
                });
                inside += usize::from(seen);
            }
        }
    }
    inside as f64 / (n * n * n) as f64
}

/// meta.json of one image.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImageMeta {
    /// Format version.
    pub version: u32,
    /// The image's seed.
    pub seed: u64,
    /// Split the objects come from.
    pub split: Split,
    /// fx, fy, cx, cy, width, height.
    pub intrinsics: Intrinsics,
    /// World from camera (OpenCV).
    pub camera: PoseRecord,
    /// Depth scale of depth.png: metres per unit.
    pub depth_scale: f64,
    /// The objects.
    pub instances: Vec<InstanceMeta>,
}

/// Why an image could not be made.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// The library lacks a split.
    #[error("the object library has no {0} instances: run `langgrasp objects generate`")]
    NoObjects(&'static str),
    /// Something failed building, simulating or rendering.
    #[error("image {index}: {why}")]
    Image {
        /// Image index.
        index: usize,
        /// What failed.
        why: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {why}")]
    File {
        /// File.
        path: PathBuf,
        /// What failed.
        why: String,
    },
}

/// The seed of image `index` of a dataset with master seed `seed` and split `split`.
pub fn image_seed(seed: u64, split: Split, index: usize) -> u64 {
    let salt = match split {
        Split::Train => 0x7a1u64,
        Split::Benchmark => 0xbe0,
    };
    seed.wrapping_mul(1_000_003)
        .wrapping_add(salt << 32)
        .wrapping_add(index as u64)
}

/// The folder of image `index` in `dir`.
pub fn image_dir(dir: &Path, index: usize) -> PathBuf {
    dir.join(format!("{index:06}"))
}

/// Whether image `index` of this dataset is already complete in `dir` (its meta.json, written
/// last, records the same version, split and seed), so that a killed or grown run can go on.
pub fn already_rendered(dir: &Path, split: Split, seed: u64, index: usize) -> bool {
    read_meta(dir, index).is_ok_and(|m| {
        m.version == DATASET_VERSION && m.split == split && m.seed == image_seed(seed, split, index)
    })
}

/// Which images a dataset has: the split its objects come from, its master seed, and how many.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DatasetSpec {
    /// The objects' split.
    pub split: Split,
    /// Master seed (image k's seed is [`image_seed`]).
    pub seed: u64,
    /// Images `0..images`.
    pub images: usize,
}

/// Renders the images of `spec` into `dir` on `jobs` threads, keeping those already complete
/// there; `on_image` is called after each rendered image. Returns how many were rendered (the
/// rest were already there).
pub fn render_dataset(
    library: &Library,
    lib_dir: &Path,
    spec: DatasetSpec,
    dir: &Path,
    jobs: usize,
    on_image: &(dyn Fn() + Sync),
) -> Result<usize, DatasetError> {
    let DatasetSpec {
        split,
        seed,
        images,
    } = spec;
    let todo: Vec<usize> = (0..images)
        .filter(|&i| !already_rendered(dir, split, seed, i))
        .collect();
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    // Each worker keeps its GL contexts for all its images; which worker renders an image does
    // not change it.
    let worker = || -> Result<(), DatasetError> {
        let mut contexts: Option<RenderContexts> = None;
        while !failed.load(Ordering::Relaxed) {
            let Some(&index) = todo.get(next.fetch_add(1, Ordering::Relaxed)) else {
                break;
            };
            let made = render_image_in(library, lib_dir, split, seed, index, dir, &mut contexts);
            if made.is_err() {
                failed.store(true, Ordering::Relaxed);
            }
            made?;
            on_image();
        }
        Ok(())
    };
    let outcomes: Vec<Result<(), DatasetError>> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..jobs.clamp(1, todo.len().max(1)))
            .map(|_| scope.spawn(worker))
            .collect();
        workers
            .into_iter()
            .map(|w| {
                w.join().unwrap_or_else(|_| {
                    Err(DatasetError::Image {
                        index: 0,
                        why: "a rendering worker panicked".into(),
                    })
                })
            })
            .collect()
    });
    outcomes.into_iter().collect::<Result<(), _>>()?;
    Ok(todo.len())
}

/// Renders image `index` into `dir` (in fresh GL contexts).
pub fn render_image(
    library: &Library,
    lib_dir: &Path,
    split: Split,
    seed: u64,
    index: usize,
    dir: &Path,
) -> Result<ImageMeta, DatasetError> {
    render_image_in(library, lib_dir, split, seed, index, dir, &mut None)
}

/// Renders image `index` into `dir`, in `contexts` (made on first use).
fn render_image_in(
    library: &Library,
    lib_dir: &Path,
    split: Split,
    seed: u64,
    index: usize,
    dir: &Path,
    contexts: &mut Option<RenderContexts>,
) -> Result<ImageMeta, DatasetError> {
    let fail = |why: String| DatasetError::Image { index, why };
    let image_seed = image_seed(seed, split, index);
    let mut rng = ChaCha8Rng::seed_from_u64(image_seed);
    let records = draw(library, split, &mut rng)?;
    let placed = place(&records, &mut rng);
    let objects = numbered(&placed);
    let camera = random_camera(&placed, &mut rng);
    let appearance = random_appearance(&mut rng);
    // Training renders show every instance in its library colours.
    let mut sw = assemble(
        lib_dir,
        &objects,
        &[],
        camera,
        appearance,
        Tabletop::BENCHMARK,
        RenderQuality::default(),
    )
    .map_err(|e| fail(e.to_string()))?;
    // One renderer for the visibility passes and the frame.
    let contexts = match contexts {
        Some(c) => c,
        None => contexts
            .insert(RenderContexts::new(&sw.world.intrinsics()).map_err(|e| fail(e.to_string()))?),
    };
    let mut camera = Camera::in_contexts(&sw.world, DepthSensor::d415(image_seed), contexts)
        .map_err(|e| fail(e.to_string()))?;
    let alones = [Alone::WithRobot, Alone::WithoutRobot];
    let [visible, unhidden]: [Vec<f64>; 2] =
        visible_fractions(&mut sw, camera.renderer_mut(), &alones)
            .map_err(|e| fail(e.to_string()))?
            .try_into()
            .expect("one list per kind of render alone");
    let Observed { percept, truth } = camera
        .observe(&mut sw.world)
        .map_err(|e| fail(e.to_string()))?;
    let k = percept.intrinsics;
    let mut index_image = vec![0u16; truth.instance.len()];
    let mut instances = Vec::new();
    for (i, (id, record, pose)) in objects.iter().enumerate() {
        let body = sw.body(id).expect("assembled bodies");
        let mask: Vec<bool> = truth.instance.iter().map(|&b| b as usize == body).collect();
        for (slot, &m) in index_image.iter_mut().zip(&mask) {
            if m {
                *slot = (i + 1) as u16;
            }
        }
        let bbox = PixelRect::of_mask(&mask, &k).map(|b| [b.x0, b.y0, b.x1, b.y1]);
        let in_camera = truth.camera_actual.world_from_camera.inverse() * pose;
        let handle_visible = handle_visible(
            &k,
            &truth.depth_m,
            &mask,
            &truth.camera_actual,
            pose,
            record,
        );
        instances.push(InstanceMeta {
            index: (i + 1) as u16,
            object: record.id.clone(),
            category: record.category,
            pose_in_camera: PoseRecord::from(&in_camera),
            size: record.size,
            bbox,
            visible_fraction: visible[i],
            seen_fraction: unhidden[i] * box_in_frame_fraction(&in_camera, &record.size, &k),
            handle_visible,
        });
    }
    let meta = ImageMeta {
        version: DATASET_VERSION,
        seed: image_seed,
        split,
        intrinsics: k,
        camera: PoseRecord::from(&truth.camera_actual.world_from_camera),
        depth_scale: 0.001,
        instances,
    };
    let folder = image_dir(dir, index);
    let file_error = |path: &Path, why: String| DatasetError::File {
        path: path.to_path_buf(),
        why,
    };
    write_rgb_png(&folder.join("rgb.png"), k.width, k.height, &percept.rgb)
        .map_err(|e| file_error(&folder, e.to_string()))?;
    write_gray16_png(
        &folder.join("depth.png"),
        k.width,
        k.height,
        &depth_to_millimetres(&percept.depth_m),
    )
    .map_err(|e| file_error(&folder, e.to_string()))?;
    write_gray16_png(
        &folder.join("instances.png"),
        k.width,
        k.height,
        &index_image,
    )
    .map_err(|e| file_error(&folder, e.to_string()))?;
    let text = serde_json::to_string_pretty(&meta).expect("meta serialises") + "\n";
    let meta_path = folder.join("meta.json");
    crate::files::write_atomically(&meta_path, text.as_bytes())
        .map_err(|e| file_error(&meta_path, e.to_string()))?;
    Ok(meta)
}

fn draw<'a>(
    library: &'a Library,
    split: Split,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<&'a ObjectRecord>, DatasetError> {
    let pool: Vec<&ObjectRecord> = library
        .objects
        .iter()
        .filter(|o| o.split == split)
        .collect();
    if pool.is_empty() {
        return Err(DatasetError::NoObjects(split.name()));
    }
    let n = rng.random_range(MIN_OBJECTS..=MAX_OBJECTS).min(pool.len());
    let mut chosen: Vec<&ObjectRecord> = Vec::new();
    while chosen.len() < n {
        let category = *Category::ALL.choose(rng).expect("categories");
        let of: Vec<&&ObjectRecord> = pool
            .iter()
            .filter(|o| o.category == category && !chosen.iter().any(|c| c.id == o.id))
            .collect();
        if let Some(o) = of.choose(rng) {
            chosen.push(o);
        }
    }
    Ok(chosen)
}

/// Upright, apart, random yaw; objects that find no room are left out.
fn place<'a>(records: &[&'a ObjectRecord], rng: &mut ChaCha8Rng) -> Vec<(&'a ObjectRecord, Pose)> {
    let mut placed: Vec<(&ObjectRecord, Pose)> = Vec::new();
    for record in records {
        let r = footprint_radius(record);
        for _ in 0..200 {
            let (x, y) = (
                rng.random_range(PLACE_X.0..PLACE_X.1),
                rng.random_range(PLACE_Y.0..PLACE_Y.1),
            );
            let apart = placed.iter().all(|(o, p)| {
                let t = p.translation.vector;
                ((x - t.x).powi(2) + (y - t.y).powi(2)).sqrt() >= r + footprint_radius(o) + 0.01
            });
            if apart {
                let yaw = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
                placed.push((record, upright_pose(record, x, y, TABLE.top_z, yaw)));
                break;
            }
        }
    }
    placed
}

/// A camera looking at the objects' centre from a random distance, elevation and azimuth on
/// the robot's side of the table (true and calibrated poses equal: training data is exact).
fn random_camera(placed: &[(&ObjectRecord, Pose)], rng: &mut ChaCha8Rng) -> CameraRig {
    let n = placed.len().max(1) as f64;
    let centre = placed
        .iter()
        .map(|(_, p)| p.translation.vector)
        .sum::<Vector3>()
        / n;
    let target = Vector3::new(
        centre.x + rng.random_range(-0.05..0.05),
        centre.y + rng.random_range(-0.05..0.05),
        TABLE.top_z + 0.05,
    );
    let d = rng.random_range(CAMERA_DISTANCE.0..CAMERA_DISTANCE.1);
    let el = rng.random_range(CAMERA_ELEVATION.0..CAMERA_ELEVATION.1);
    let az = rng.random_range(-CAMERA_AZIMUTH..CAMERA_AZIMUTH);
    let eye = target + Vector3::new(-el.cos() * az.cos(), -el.cos() * az.sin(), el.sin()) * d;
    let pose = CameraPose::looking_at(Point3::from(eye), Point3::from(target));
    CameraRig {
        intrinsics: Intrinsics::D415_640X480,
        actual: pose,
        calibrated: pose,
    }
}

/// Reads an image's meta.json.
pub fn read_meta(dir: &Path, index: usize) -> Result<ImageMeta, DatasetError> {
    let path = image_dir(dir, index).join("meta.json");
    let text = std::fs::read_to_string(&path).map_err(|e| DatasetError::File {
        path: path.clone(),
        why: e.to_string(),
    })?;
    #[derive(Deserialize)]
    struct Versioned {
        version: u32,
    }
    let file_error = |why: String| DatasetError::File {
        path: path.clone(),
        why,
    };
    let version = serde_json::from_str::<Versioned>(&text)
        .map_err(|e| file_error(e.to_string()))?
        .version;
    if version != DATASET_VERSION {
        return Err(file_error(format!(
            "dataset version {version}, and this build reads version {DATASET_VERSION}: render \
             the folder again with `langgrasp dataset` (the same --split, --seed and --images; \
             it re-renders only the images that are out of date)"
        )));
    }
    serde_json::from_str(&text).map_err(|e| file_error(e.to_string()))
}

/// One rendered image read back: its meta, the sensor depth in metres and the instance image.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedImage {
    /// meta.json.
    pub meta: ImageMeta,
    /// Depth, metres (0 = no return).
    pub depth_m: Vec<f32>,
    /// Instance index per pixel (0 = none).
    pub instances: Vec<u16>,
}

impl LoadedImage {
    /// The instances training crops are cut from (in view and at least [`MIN_CROP_VISIBLE`]
    /// visible), each with its mask and 2D box.
    pub fn croppable(&self) -> impl Iterator<Item = (&InstanceMeta, Vec<bool>, PixelRect)> + '_ {
        self.crops_where(|inst| inst.visible_fraction >= MIN_CROP_VISIBLE)
    }

    /// The instances evaluation crops are cut from: in view and at least [`MIN_CROP_VISIBLE`]
    /// seen (`seen_fraction`: what the robot hides or the frame cuts off is not seen).
    pub fn evaluable(&self) -> impl Iterator<Item = (&InstanceMeta, Vec<bool>, PixelRect)> + '_ {
        self.crops_where(|inst| inst.seen_fraction >= MIN_CROP_VISIBLE)
    }

    fn crops_where(
        &self,
        keep: fn(&InstanceMeta) -> bool,
    ) -> impl Iterator<Item = (&InstanceMeta, Vec<bool>, PixelRect)> + '_ {
        self.meta.instances.iter().filter_map(move |inst| {
            let [x0, y0, x1, y1] = inst.bbox?;
            if !keep(inst) {
                return None;
            }
            let mask = self.instances.iter().map(|&v| v == inst.index).collect();
            Some((inst, mask, PixelRect { x0, y0, x1, y1 }))
        })
    }
}

/// Reads image `index` of the dataset in `dir`.
pub fn load_image(dir: &Path, index: usize) -> Result<LoadedImage, DatasetError> {
    let meta = read_meta(dir, index)?;
    let folder = image_dir(dir, index);
    let read = |name: &str| {
        let path = folder.join(name);
        crate::imaging::read_gray16_png(&path)
            .map(|(_, _, v)| v)
            .map_err(|e| DatasetError::File {
                path,
                why: e.to_string(),
            })
    };
    let depth_m = read("depth.png")?
        .into_iter()
        .map(|mm| (mm as f64 * meta.depth_scale) as f32)
        .collect();
    let instances = read("instances.png")?;
    Ok(LoadedImage {
        meta,
        depth_m,
        instances,
    })
}

/// The RGB8 frame of image `index` of the dataset in `dir`.
pub fn load_rgb(dir: &Path, index: usize) -> Result<Vec<u8>, DatasetError> {
    let path = image_dir(dir, index).join("rgb.png");
    crate::imaging::read_rgb_png(&path)
        .map(|(_, _, v)| v)
        .map_err(|e| DatasetError::File {
            path,
            why: e.to_string(),
        })
}

/// How many consecutive images `dir` holds (000000, 000001, …).
pub fn image_count(dir: &Path) -> usize {
    (0..)
        .take_while(|&i| image_dir(dir, i).join("meta.json").exists())
        .count()
}

/// The robot's view of a dataset image (no instruction).
pub fn observation<'a>(
    meta: &ImageMeta,
    image: &'a LoadedImage,
    rgb: &'a [u8],
) -> crate::perception::stages::Observation<'a> {
    let camera = CameraPose {
        world_from_camera: Pose::from(&meta.camera),
    };
    crate::perception::stages::Observation::of_frame(
        rgb,
        &image.depth_m,
        meta.intrinsics,
        camera,
        "",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn can_at(x: f64, z: f64) -> InstanceMeta {
        InstanceMeta {
            index: 1,
            object: "can_bench_01".into(),
            category: Category::Can,
            pose_in_camera: PoseRecord {
                position: [x, 0.0, z],
                quaternion_wxyz: [1.0, 0.0, 0.0, 0.0],
            },
            size: [0.06, 0.12, 0.06],
            bbox: Some([0, 0, 1, 1]),
            visible_fraction: 1.0,
            seen_fraction: 1.0,
            handle_visible: false,
        }
    }

    #[test]
    fn the_frame_border_hides_what_it_cuts_off() {
        let k = Intrinsics::D415_640X480;
        assert_eq!(can_at(0.0, 0.7).in_frame_fraction(&k), 1.0);
        // The frame's right edge at 0.7 m is x = 319.5 / 615 × 0.7 ≈ 0.364 m: a can centred
        // there is half in the frame.
        let edge = 320.0 / 615.0 * 0.7;
        assert!((can_at(edge, 0.7).in_frame_fraction(&k) - 0.5).abs() < 0.01);
        assert_eq!(can_at(edge + 0.1, 0.7).in_frame_fraction(&k), 0.0);
        assert_eq!(can_at(0.0, -0.7).in_frame_fraction(&k), 0.0);
    }
}
