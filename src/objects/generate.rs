//! Drawing the library: shapes, appearance and physical properties of every instance, from one
//! seed, written as meshes, collision pieces and `objects.json`.

use super::appearance::{COLOURS, Colour, Material, Pattern, TRANSPARENT};
use super::category::Category;
use super::collision::{collision_pieces, floor_top};
use super::library::{
    GraspFeatures, Inertial, LIBRARY_VERSION, Library, ObjectRecord, Split, grasp_options,
};
use super::mesh::{TriMesh, revolve, round_to_file as round5, tube};
use super::shape::{Shape, sample_shape};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

/// The seed the committed library was generated from.
pub const DEFAULT_SEED: u64 = 2022;
/// Benchmark instances per category (the paper's 33 robot objects are 11 each of three).
pub const BENCHMARK_PER_CATEGORY: usize = 11;
/// Training instances per category.
pub const TRAIN_PER_CATEGORY: usize = 100;
/// Angular resolution of the visual meshes.
const VISUAL_SEGMENTS: usize = 40;

/// One generated instance: its record and the files it needs.
#[derive(Clone, Debug)]
pub struct GeneratedObject {
    /// The record for `objects.json`.
    pub record: ObjectRecord,
    /// The meshes, in the order of `record.visual`.
    pub meshes: Vec<TriMesh>,
    /// The collision pieces file's JSON text.
    pub collision_json: String,
}

/// Errors while writing the library.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {path}: {reason}")]
pub struct WriteError {
    /// The file.
    pub path: PathBuf,
    /// Why.
    pub reason: String,
}

/// A seed for one instance: disjoint streams per split, category and index.
fn instance_seed(master: u64, split: Split, category: Category, index: usize) -> u64 {
    // SplitMix64 over the packed coordinates: any change of split, category or index gives an
    // unrelated stream, so no benchmark instance can coincide with a training one.
    let packed = (split as u64) << 40 | (category as u64) << 32 | index as u64;
    let mut z = master ^ packed.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn colour(name: &str) -> Colour {
    let rgb = COLOURS
        .iter()
        .find(|c| c.0 == name)
        .map(|c| c.1)
        .unwrap_or([0.5; 3]);
    Colour {
        name: name.into(),
        rgba: [rgb[0], rgb[1], rgb[2], 1.0],
    }
}

fn glass() -> Colour {
    Colour {
        name: TRANSPARENT.into(),
        rgba: [0.82, 0.9, 0.95, 0.28],
    }
}

fn material_for(category: Category, rng: &mut ChaCha8Rng) -> Material {
    match category {
        Category::Bottle if rng.random::<f64>() < 0.25 => Material::Glass,
        Category::Bottle => Material::Plastic,
        Category::Bowl if rng.random::<f64>() < 0.3 => Material::Plastic,
        Category::Bowl | Category::Mug => Material::Ceramic,
        Category::Can => Material::Metal,
    }
}

fn pattern_for(main: &Colour, rng: &mut ChaCha8Rng) -> Pattern {
    let draw = rng.random::<f64>();
    let mut second = || loop {
        let c = COLOURS[rng.random_range(0..COLOURS.len())].0;
        if c != main.name {
            return colour(c);
        }
    };
    if draw < 0.12 {
        Pattern::TwoTone {
            second: second(),
            split: 0.55,
        }
    } else if draw < 0.22 {
        Pattern::Striped {
            second: second(),
            stripes: 3,
        }
    } else {
        Pattern::Plain
    }
}

/// The visual mesh of a shape (body of revolution + handle), before centring.
fn visual_mesh(shape: &Shape) -> TriMesh {
    let mut mesh = revolve(&shape.profile, VISUAL_SEGMENTS);
    if let Some(h) = shape.handle {
        mesh.append(&tube(&shape.handle_path(24), h.bar / 2.0, 12));
    }
    mesh
}

/// A thin sleeve just outside the body between heights y0 and y1: a band of the second colour.
fn sleeve(shape: &Shape, y0: f64, y1: f64) -> TriMesh {
    let steps = 8;
    let at = |i: usize| y0 + (y1 - y0) * i as f64 / steps as f64;
    let mut outline: Vec<[f64; 2]> = (0..=steps)
        .map(|i| [shape.outer_radius_at(at(i)) + 0.0006, at(i)])
        .collect();
    outline.extend(
        (0..=steps)
            .rev()
            .map(|i| [shape.outer_radius_at(at(i)) + 0.0002, at(i)]),
    );
    outline.push(outline[0]);
    revolve(&outline, VISUAL_SEGMENTS)
}

fn pattern_meshes(shape: &Shape, pattern: &Pattern) -> Vec<TriMesh> {
    let top = shape.height - shape.wall.max(0.004) - 0.004;
    let bottom = 0.006;
    match pattern {
        Pattern::Plain => Vec::new(),
        Pattern::TwoTone { split, .. } => vec![sleeve(shape, bottom + (top - bottom) * split, top)],
        Pattern::Striped { stripes, .. } => {
            let n = *stripes as usize;
            let band = (top - bottom) / (2 * n + 1) as f64;
            let mut m = TriMesh::default();
            for k in 0..n {
                let y0 = bottom + band * (2 * k + 1) as f64;
                m.append(&sleeve(shape, y0, y0 + band));
            }
            vec![m]
        }
    }
}

fn mass_for(shape: &Shape, rng: &mut ChaCha8Rng) -> f64 {
    let (lo, hi, h_lo, h_hi) = match shape.category {
        Category::Bottle => (0.15, 0.45, 0.14, 0.33),
        Category::Bowl => (0.12, 0.55, 0.04, 0.11),
        Category::Mug => (0.22, 0.42, 0.075, 0.125),
        Category::Can => (0.18, 0.42, 0.08, 0.17),
    };
    let s = ((shape.height - h_lo) / (h_hi - h_lo)).clamp(0.0, 1.0);
    round5(lo + (hi - lo) * (0.8 * s + 0.2 * rng.random::<f64>()))
}

fn grasp_features(shape: &Shape) -> GraspFeatures {
    let hollow = matches!(shape.category, Category::Bowl | Category::Mug);
    let rim = hollow.then(|| round5(shape.wall));
    let body = round5(2.0 * shape.body_radius);
    let neck = shape.neck.map(|n| round5(2.0 * n[0]));
    let bar = shape.handle.map(|h| round5(h.bar));
    let opening = shape.handle.map(|h| round5(h.opening));
    let options = grasp_options(&[
        ("rim", rim),
        ("neck", neck),
        ("handle", bar),
        ("body", Some(body)),
    ]);
    GraspFeatures {
        rim_thickness: rim,
        body_diameter: body,
        neck_diameter: neck,
        handle_bar_thickness: bar,
        handle_opening: opening,
        options,
    }
}

/// Generates one instance. Benchmark instances are redrawn until one of Baxter's grippers fits.
pub fn generate_instance(
    master: u64,
    split: Split,
    category: Category,
    index: usize,
    colour_name: Option<&str>,
) -> GeneratedObject {
    let seed = instance_seed(master, split, category, index);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let shape = loop {
        let s = sample_shape(category, &mut rng);
        if split == Split::Train || !grasp_features(&s).options.is_empty() {
            break s;
        }
    };
    let material = material_for(category, &mut rng);
    let main = match (material, colour_name) {
        (Material::Glass, _) => glass(),
        (_, Some(name)) => colour(name),
        _ => colour(COLOURS[rng.random_range(0..COLOURS.len())].0),
    };
    let pattern = if material == Material::Glass {
        Pattern::Plain
    } else {
        pattern_for(&main, &mut rng)
    };
    let mut meshes = vec![visual_mesh(&shape)];
    meshes.extend(pattern_meshes(&shape, &pattern));
    // Canonical frame: origin at the centre of the tight box of the main mesh.
    let (lo, hi) = meshes[0].bounds();
    let centre = [
        (lo[0] + hi[0]) / 2.0,
        (lo[1] + hi[1]) / 2.0,
        (lo[2] + hi[2]) / 2.0,
    ];
    for m in &mut meshes {
        m.translate([-centre[0], -centre[1], -centre[2]]);
        m.vertices
            .iter_mut()
            .for_each(|v| *v = [round5(v[0]), round5(v[1]), round5(v[2])]);
    }
    let (lo, hi) = meshes[0].bounds();
    let size = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]].map(round5);
    let pieces: Vec<_> = collision_pieces(&shape)
        .iter()
        .map(|p| p.translated([-centre[0], -centre[1], -centre[2]]).rounded())
        .collect();
    let id = format!(
        "{}_{}_{:0width$}",
        category.name(),
        if split == Split::Benchmark {
            "bench"
        } else {
            "train"
        },
        index + 1,
        width = if split == Split::Benchmark { 2 } else { 3 }
    );
    let dir = split.name();
    let mut visual = vec![format!("{dir}/{id}.obj")];
    if meshes.len() > 1 {
        visual.push(format!("{dir}/{id}.pattern.obj"));
    }
    let mass = mass_for(&shape, &mut rng);
    let r = shape.body_radius;
    let h = shape.height;
    let com_y = match category {
        Category::Bowl => floor_top(&shape) - centre[1] + 0.25 * (h - floor_top(&shape)),
        Category::Mug => -0.1 * h,
        _ => -0.05 * h,
    };
    let com_x = if category == Category::Mug {
        -centre[0] + 0.1 * r
    } else {
        0.0
    };
    let ixx = mass * (3.0 * r * r + h * h) / 12.0;
    let record = ObjectRecord {
        id: id.clone(),
        category,
        split,
        size,
        scale: round5((size[0] * size[0] + size[1] * size[1] + size[2] * size[2]).sqrt()),
        symmetry: category.symmetry(),
        colour: main,
        pattern,
        material,
        mass,
        friction: material.friction(),
        inertial: Inertial {
            centre_of_mass: [round5(com_x), round5(com_y), 0.0],
            diagonal: [ixx, mass * r * r / 2.0, ixx].map(|x| (x * 1e8).round() / 1e8),
        },
        grasp: grasp_features(&shape),
        visual,
        collision: format!("{dir}/{id}.collision.json"),
        seed,
    };
    let collision_json = serde_json::to_string(&pieces).expect("collision pieces serialise") + "\n";
    GeneratedObject {
        record,
        meshes,
        collision_json,
    }
}

/// Colours of the benchmark split: drawn per instance, except that the first two instances of
/// bottle, bowl and mug share one, so that colour alone can be ambiguous (the paper's failure case).
fn benchmark_colour(master: u64, category: Category, index: usize) -> Option<&'static str> {
    let mut rng =
        ChaCha8Rng::seed_from_u64(instance_seed(master, Split::Benchmark, category, 1000));
    let shared = COLOURS[rng.random_range(0..COLOURS.len())].0;
    (index < 2 && category != Category::Can).then_some(shared)
}

/// Every instance of the library, in a fixed order.
pub fn generate_library(master: u64, train_per_category: usize) -> Vec<GeneratedObject> {
    let mut out = Vec::new();
    for category in Category::ALL {
        for i in 0..BENCHMARK_PER_CATEGORY {
            out.push(generate_instance(
                master,
                Split::Benchmark,
                category,
                i,
                benchmark_colour(master, category, i),
            ));
        }
    }
    for category in Category::ALL {
        for i in 0..train_per_category {
            out.push(generate_instance(master, Split::Train, category, i, None));
        }
    }
    out
}

fn write_file(path: &Path, text: &str) -> Result<(), WriteError> {
    crate::files::write_atomically(path, text.as_bytes()).map_err(|e| WriteError {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// Writes every instance's files and `objects.json` into `dir`.
pub fn write_library(
    dir: &Path,
    master: u64,
    objects: &[GeneratedObject],
) -> Result<Library, WriteError> {
    for o in objects {
        for (mesh, file) in o.meshes.iter().zip(&o.record.visual) {
            write_file(
                &dir.join(file),
                &mesh.to_obj(&format!(
                    "langgrasp object {} (canonical frame: y up, metres)",
                    o.record.id
                )),
            )?;
        }
        write_file(&dir.join(&o.record.collision), &o.collision_json)?;
    }
    let library = Library {
        version: LIBRARY_VERSION,
        seed: master,
        objects: objects.iter().map(|o| o.record.clone()).collect(),
    };
    let json = serde_json::to_string_pretty(&library).expect("library serialises") + "\n";
    write_file(&dir.join("objects.json"), &json)?;
    Ok(library)
}
