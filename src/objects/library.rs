//! The object library on disk: `objects.json` (one record per instance) beside each instance's
//! visual mesh and collision pieces, and the MuJoCo bodies made from them.

use super::appearance::{Colour, Label, Material, ObjectLook, Pattern};
use super::category::{Category, Symmetry};
use super::collision::CollisionPiece;
use super::mesh::revolve;
use crate::geometry::Pose;
use crate::robot::{Arm, opening_range};
use crate::sim::mjcf::{Element, join};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Version of the `objects.json` layout.
pub const LIBRARY_VERSION: u32 = 1;

/// Which use an instance is for. Benchmark instances never appear in training data.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// The evaluation instances ("category known, instance unseen").
    Benchmark,
    /// Instances for rendering training data.
    Train,
}

impl Split {
    /// The split's name (also its folder under objects/).
    pub fn name(self) -> &'static str {
        match self {
            Split::Benchmark => "benchmark",
            Split::Train => "train",
        }
    }
}

/// A way to hold the object with one of the grippers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GraspOption {
    /// rim, body, neck or handle.
    pub feature: String,
    /// Width the fingers close on, metres.
    pub width: f64,
    /// The arm whose gripper fits it.
    pub arm: Arm,
}

/// Dimensions the grasp planner and the tests use.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GraspFeatures {
    /// Wall thickness at the rim (bowls, mugs).
    pub rim_thickness: Option<f64>,
    /// Widest body diameter.
    pub body_diameter: f64,
    /// Neck diameter (bottles).
    pub neck_diameter: Option<f64>,
    /// Handle bar diameter (mugs).
    pub handle_bar_thickness: Option<f64>,
    /// Clear gap inside the handle (mugs).
    pub handle_opening: Option<f64>,
    /// Every (feature, gripper) pair whose width fits the gripper's opening range.
    pub options: Vec<GraspOption>,
}

/// Inertia of the rigid object in its canonical frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Inertial {
    /// Centre of mass, canonical frame.
    pub centre_of_mass: [f64; 3],
    /// Principal moments about the canonical axes, kg·m².
    pub diagonal: [f64; 3],
}

/// One instance of the library.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectRecord {
    /// Unique id, e.g. `mug_bench_03`.
    pub id: String,
    /// Category.
    pub category: Category,
    /// Split.
    pub split: Split,
    /// Extents of the tight box in the canonical frame (x, y, z), metres.
    pub size: [f64; 3],
    /// Diagonal of that box, metres (NOCS's scale).
    pub scale: f64,
    /// Shape symmetry.
    pub symmetry: Symmetry,
    /// Main colour.
    pub colour: Colour,
    /// How colour is laid on.
    pub pattern: Pattern,
    /// Material.
    pub material: Material,
    /// Mass, kg.
    pub mass: f64,
    /// Sliding friction (from the material).
    pub friction: f64,
    /// Centre of mass and inertia.
    pub inertial: Inertial,
    /// Grasp-relevant dimensions.
    pub grasp: GraspFeatures,
    /// Visual meshes (OBJ, canonical frame) relative to the library folder; the first in the
    /// main colour, the rest in the pattern's second colour.
    pub visual: Vec<String>,
    /// Collision pieces file (JSON) relative to the library folder.
    pub collision: String,
    /// The seed this instance was drawn from.
    pub seed: u64,
}

/// `objects.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Library {
    /// Layout version.
    pub version: u32,
    /// Master seed of the generation.
    pub seed: u64,
    /// Every instance.
    pub objects: Vec<ObjectRecord>,
}

/// Errors while reading the library.
#[derive(Debug, thiserror::Error)]
pub enum LibraryError {
    /// A file could not be read.
    #[error("cannot read {path}: {reason}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// A file is not valid JSON of the expected shape.
    #[error("{path}: {reason}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// serde's message, with line and column.
        reason: String,
    },
    /// An id was asked for that the library does not have.
    #[error("object `{id}` is not in {path} (run `langgrasp objects generate` or check the id)")]
    UnknownId {
        /// The id.
        id: String,
        /// The library file.
        path: PathBuf,
    },
}

impl Library {
    /// The default library folder of this checkout.
    pub fn default_dir() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("objects")
    }

    /// Reads `dir/objects.json`.
    pub fn load(dir: &Path) -> Result<Library, LibraryError> {
        read_json(&dir.join("objects.json"))
    }

    /// The record with `id`.
    pub fn get(&self, id: &str, dir: &Path) -> Result<&ObjectRecord, LibraryError> {
        self.objects
            .iter()
            .find(|o| o.id == id)
            .ok_or_else(|| LibraryError::UnknownId {
                id: id.into(),
                path: dir.join("objects.json"),
            })
    }

    /// The instances of one split and category, in id order.
    pub fn instances(
        &self,
        split: Split,
        category: Category,
    ) -> impl Iterator<Item = &ObjectRecord> {
        self.objects
            .iter()
            .filter(move |o| o.split == split && o.category == category)
    }
}

/// Reads an instance's collision pieces.
pub fn load_collision(
    dir: &Path,
    record: &ObjectRecord,
) -> Result<Vec<CollisionPiece>, LibraryError> {
    read_json(&dir.join(&record.collision)).map_err(|e| match e {
        // The training split's meshes are not committed: `objects generate` makes them.
        LibraryError::Read { path, reason } if record.split == Split::Train => LibraryError::Read {
            path,
            reason: format!(
                "{reason} (the training split is generated, not committed: run `langgrasp \
                 objects generate --no-sheet` first, as `make train` does)"
            ),
        },
        other => other,
    })
}

/// Reads and parses a JSON file, naming the file (and serde's line and column) on failure.
fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, LibraryError> {
    let text = std::fs::read_to_string(path).map_err(|e| LibraryError::Read {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    serde_json::from_str(&text).map_err(|e| LibraryError::Parse {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// The grasp options a set of feature widths gives with Baxter's two grippers.
pub fn grasp_options(features: &[(&str, Option<f64>)]) -> Vec<GraspOption> {
    let mut options = Vec::new();
    for &(feature, width) in features {
        let Some(width) = width else { continue };
        for arm in [Arm::Left, Arm::Right] {
            if opening_range(arm).fits(width) {
                options.push(GraspOption {
                    feature: feature.to_string(),
                    width,
                    arm,
                });
            }
        }
    }
    options
}

/// MuJoCo geom group of collision pieces: not drawn (the renderer shows groups 0–2).
pub const COLLISION_GROUP: u32 = 3;

/// The assets and the free body of one instance placed at `pose` (the canonical frame's pose in
/// the world), named `name` in the model.
pub fn object_body(
    dir: &Path,
    record: &ObjectRecord,
    name: &str,
    pose: &Pose,
    look: Option<&ObjectLook>,
) -> Result<(Vec<Element>, Element), LibraryError> {
    let pieces = load_collision(dir, record)?;
    let mut assets = Vec::new();
    let t = pose.translation.vector;
    let q = pose.rotation;
    let i = &record.inertial;
    let mut body = Element::new("body")
        .attr("name", name)
        .attr_vec("pos", &[t.x, t.y, t.z])
        .attr_vec("quat", &[q.w, q.i, q.j, q.k])
        .child(Element::new("freejoint").attr("name", format!("{name}_free")))
        .child(
            Element::new("inertial")
                .attr_vec("pos", &i.centre_of_mass)
                .attr("mass", record.mass)
                .attr_vec("diaginertia", &i.diagonal),
        );
    for (k, file) in record.visual.iter().enumerate() {
        let mesh = format!("{name}_vis{k}");
        assets.push(
            Element::new("mesh")
                .attr("name", &mesh)
                .attr("file", dir.join(file).display()),
        );
        let second = match (&record.pattern, k) {
            (Pattern::TwoTone { second, .. } | Pattern::Striped { second, .. }, k) if k > 0 => {
                Some(&second.rgba)
            }
            _ => None,
        };
        let colour = second.unwrap_or(&record.colour.rgba);
        let geom = Element::new("geom")
            .attr("name", format!("{name}_visual{k}"))
            .attr("type", "mesh")
            .attr("mesh", &mesh);
        let geom = match look {
            None => geom.attr_vec("rgba", colour),
            Some(look) => {
                let rgba = match second {
                    Some(rgba) => *rgba,
                    None => [look.rgb[0], look.rgb[1], look.rgb[2], colour[3]],
                };
                let material = format!("{name}_look{k}");
                assets.push(
                    Element::new("material")
                        .attr("name", &material)
                        .attr_vec("rgba", &rgba)
                        .attr("specular", look.specular)
                        .attr("shininess", look.shininess),
                );
                geom.attr("material", material)
            }
        };
        body.push(
            geom.attr("contype", 0)
                .attr("conaffinity", 0)
                .attr("group", 1),
        );
    }
    if let Some(label) = look.and_then(|l| l.label.as_ref()) {
        let (mesh, geom) = label_geom(name, record, label);
        assets.push(mesh);
        body.push(geom);
    }
    let friction = format!("{} 0.005 0.0001", record.friction);
    for (k, piece) in pieces.iter().enumerate() {
        let geom = Element::new("geom")
            .attr("name", format!("{name}_c{k}"))
            .attr("group", COLLISION_GROUP)
            .attr("friction", &friction)
            .attr("rgba", "0.5 0.5 0.5 0.3");
        body.push(match piece {
            CollisionPiece::Hull { vertices } => {
                let mesh = format!("{name}_hull{k}");
                let flat: Vec<f64> = vertices.iter().flatten().copied().collect();
                assets.push(
                    Element::new("mesh")
                        .attr("name", &mesh)
                        .attr("vertex", join(&flat)),
                );
                geom.attr("type", "mesh").attr("mesh", &mesh)
            }
            CollisionPiece::Capsule { from, to, radius } => geom
                .attr("type", "capsule")
                .attr("size", radius)
                .attr_vec("fromto", &[from[0], from[1], from[2], to[0], to[1], to[2]]),
        });
    }
    Ok((assets, body))
}

/// How far a label stands off the body, and how thick it is, metres.
const LABEL_OFFSET_M: (f64, f64) = (0.0015, 0.0005);

/// A label's mesh and its geom: a thin ring round the canonical y axis (a can's or a bottle's
/// axis), drawn only.
fn label_geom(name: &str, record: &ObjectRecord, label: &Label) -> (Element, Element) {
    let h = record.size[1];
    let outer = record.size[2] / 2.0 + LABEL_OFFSET_M.0;
    let inner = outer - LABEL_OFFSET_M.1;
    let (y0, y1) = (
        h * (label.centre - label.height / 2.0) - h / 2.0,
        h * (label.centre + label.height / 2.0) - h / 2.0,
    );
    let ring = revolve(
        &[
            [inner, y0],
            [outer, y0],
            [outer, y1],
            [inner, y1],
            [inner, y0],
        ],
        LABEL_SEGMENTS,
    );
    let vertices: Vec<f64> = ring.vertices.iter().flatten().copied().collect();
    let faces: Vec<f64> = ring.faces.iter().flatten().map(|&i| f64::from(i)).collect();
    let mesh = format!("{name}_label");
    let rgba = [label.rgb[0], label.rgb[1], label.rgb[2], 1.0];
    (
        Element::new("mesh")
            .attr("name", &mesh)
            .attr("vertex", join(&vertices))
            .attr("face", join(&faces))
            .attr("inertia", "shell"),
        Element::new("geom")
            .attr("name", format!("{name}_label"))
            .attr("type", "mesh")
            .attr("mesh", &mesh)
            .attr_vec("rgba", &rgba)
            .attr("contype", 0)
            .attr("conaffinity", 0)
            .attr("group", 1),
    )
}

/// Segments round a label's ring.
const LABEL_SEGMENTS: usize = 48;

/// The pose of an instance standing upright on a surface at height `surface_z`, its canonical
/// centre above (x, y), turned by `yaw` about the world's z axis.
///
/// The canonical y axis (up) maps to the world's z; at yaw 0 a mug's handle (+x) points along
/// the world's +x.
pub fn upright_pose(record: &ObjectRecord, x: f64, y: f64, surface_z: f64, yaw: f64) -> Pose {
    use nalgebra::{Translation3, UnitQuaternion, Vector3};
    let stand = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
    Pose::from_parts(
        Translation3::new(x, y, surface_z + record.size[1] / 2.0),
        turn * stand,
    )
}
