//! The scene file: five library objects at their settled poses, the camera (calibrated and
//! true), the look of the table and lights, and the instructions with their parts. Checked
//! when loaded, so that a broken file fails with one error naming the file and the field.

use super::parts::Parts;
use crate::geometry::{Pose, PoseRecord};
use crate::metrics::pose::{Box3, corners};
use crate::objects::{Library, ObjectLook, ObjectRecord};
use crate::sim::Appearance;
use crate::sim::TABLE;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A scene's table top may be this far above or below the benchmark table's, metres.
pub const MAX_TABLE_SHIFT_M: f64 = 0.15;
/// Scene file format version of a clean scene.
pub const SCENE_VERSION: u32 = 2;
/// The format version of a perturbed scene: a clean one's fields and its `perturbation`.
pub const PERTURBED_SCENE_VERSION: u32 = 3;
/// Two objects' footprints (circles) may not overlap by more than this, metres (settled
/// objects can touch).
pub const OVERLAP_TOLERANCE_M: f64 = 0.002;
/// A settled object's lowest box corner is within this of the table top, metres (settled scenes
/// put it within 0.3 mm; more is an object floating above the table or sunk into it).
pub const RESTING_TOLERANCE_M: f64 = 0.01;

/// One benchmark scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Format version, [`SCENE_VERSION`].
    pub version: u32,
    /// The seed this scene was generated from (regenerates it exactly).
    pub seed: u64,
    /// The objects on the table.
    pub objects: Vec<SceneObject>,
    /// Where the camera is, and where the robot believes it is.
    pub camera: SceneCamera,
    /// Lights and table finish.
    pub appearance: Appearance,
    /// Instructions, each naming its target.
    pub instructions: Vec<Instruction>,
    /// Things on the table that no instruction names (the robustness suite's `distractors` and
    /// `occlusion`); absent, none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub props: Vec<super::props::SceneProp>,
    /// The table top's height where it is not the benchmark's (the robustness suite's
    /// `table-height`), metres in the base frame; absent, [`TABLE`]'s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table_top_z: Option<f64>,
    /// For a robustness-suite scene (version [`PERTURBED_SCENE_VERSION`]): the factor, level
    /// and values it was shifted by.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub perturbation: Option<super::shift::Perturbation>,
}

/// An object placed in a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneObject {
    /// Id within the scene (`o1` …), also its MuJoCo body name.
    pub id: String,
    /// Library id of the instance.
    pub object: String,
    /// Settled pose of its canonical frame in the world.
    pub pose: PoseRecord,
    /// Its colour and gloss where the scene changes them (the robustness suite's `object-look`);
    /// absent, the library's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub look: Option<ObjectLook>,
}

/// The camera of a scene.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneCamera {
    /// The pose the robot's calibration gives (world from OpenCV camera frame).
    pub calibrated: PoseRecord,
    /// The pose the camera really has (what it renders from).
    pub actual: PoseRecord,
    /// The depth sensor where it is worse than the D415 model (the robustness suite's `depth`
    /// factor); absent, the D415's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth: Option<DepthSettings>,
}

/// A depth sensor's settings that differ from the D415 model ([`crate::sim::DepthSensor`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DepthSettings {
    /// The axial noise's σ as a multiple of the D415's (1–20).
    pub noise_scale: f64,
    /// Probability that a pixel on a depth edge returns nothing (0–1; the D415's is 0.6).
    pub edge_dropout: f64,
    /// Probability that a dark pixel returns nothing (0–1).
    pub dark_dropout: f64,
    /// Reported depths are multiples of this, metres (0–0.05; 0: as measured).
    pub quantisation_m: f64,
}

impl DepthSettings {
    fn check(&self) -> Result<(), (String, String)> {
        let fields = [
            ("noise_scale", self.noise_scale, 1.0, 20.0),
            ("edge_dropout", self.edge_dropout, 0.0, 1.0),
            ("dark_dropout", self.dark_dropout, 0.0, 1.0),
            ("quantisation_m", self.quantisation_m, 0.0, 0.05),
        ];
        match fields.iter().find(|(_, v, lo, hi)| !(v >= lo && v <= hi)) {
            Some((name, v, lo, hi)) => Err((
                format!("camera.depth.{name}"),
                format!("{v} is outside {lo} to {hi}"),
            )),
            None => Ok(()),
        }
    }
}

/// The paper's five description types.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InstructionType {
    /// Category only, when unique.
    A,
    /// Category + attribute.
    B,
    /// Category + absolute location.
    C,
    /// Category + relation to other objects.
    D,
    /// Category + attribute + relation or location.
    E,
}

impl InstructionType {
    /// All five, in order.
    pub const ALL: [InstructionType; 5] = [
        InstructionType::A,
        InstructionType::B,
        InstructionType::C,
        InstructionType::D,
        InstructionType::E,
    ];

    /// The letter.
    pub fn letter(self) -> &'static str {
        match self {
            InstructionType::A => "a",
            InstructionType::B => "b",
            InstructionType::C => "c",
            InstructionType::D => "d",
            InstructionType::E => "e",
        }
    }
}

/// One instruction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Instruction {
    /// Id within the scene (`i01` …).
    pub id: String,
    /// What the person says.
    pub text: String,
    /// The scene object id it refers to.
    pub target: String,
    /// Description type.
    #[serde(rename = "type")]
    pub kind: InstructionType,
    /// What it says, as parts the resolver reads.
    pub parts: Parts,
}

/// What is wrong with a scene file.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read scene {path}: {reason}")]
    Read {
        /// File.
        path: PathBuf,
        /// The OS error.
        reason: String,
    },
    /// Not JSON of the scene's shape (serde names the field, line and column).
    #[error("{path}: {reason}")]
    Parse {
        /// File.
        path: PathBuf,
        /// serde's message.
        reason: String,
    },
    /// JSON of the right shape with wrong content.
    #[error("{path}: field `{field}`: {reason}")]
    Invalid {
        /// File.
        path: PathBuf,
        /// The field, as a path (`objects[2].object`).
        field: String,
        /// What is wrong and how to fix it.
        reason: String,
    },
}

/// A message quoting a file's text stays one line: control characters (a newline in a key or
/// an id) are written as escapes.
fn one_line(message: &str) -> String {
    message
        .chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// The seed a scene file records, whatever its version (what regenerating it needs).
pub fn recorded_seed(path: &Path) -> Result<u64, SceneError> {
    #[derive(Deserialize)]
    struct Seed {
        seed: u64,
    }
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::Read {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    serde_json::from_str::<Seed>(&text)
        .map(|s| s.seed)
        .map_err(|e| SceneError::Parse {
            path: path.to_path_buf(),
            reason: one_line(&e.to_string()),
        })
}

impl SceneFile {
    /// Reads and checks a scene against the object library.
    pub fn load(path: &Path, library: &Library) -> Result<SceneFile, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError::Read {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        let scene: SceneFile = serde_json::from_str(&text).map_err(|e| SceneError::Parse {
            path: path.to_path_buf(),
            reason: one_line(&e.to_string()),
        })?;
        scene
            .validate(library)
            .map_err(|(field, reason)| SceneError::Invalid {
                path: path.to_path_buf(),
                field: one_line(&field),
                reason: one_line(&reason),
            })?;
        Ok(scene)
    }

    /// Checks ids, library references, overlaps and instruction targets; on failure returns
    /// the field and the reason.
    pub fn validate(&self, library: &Library) -> Result<(), (String, String)> {
        match (self.version, &self.perturbation) {
            (SCENE_VERSION, None) => {}
            (PERTURBED_SCENE_VERSION, Some(p)) => p.validate()?,
            (PERTURBED_SCENE_VERSION, None) => {
                return Err((
                    "perturbation".into(),
                    format!(
                        "a version {PERTURBED_SCENE_VERSION} scene records its perturbation: regenerate the suite with `langgrasp suite generate`"
                    ),
                ));
            }
            (SCENE_VERSION, Some(_)) => {
                return Err((
                    "version".into(),
                    format!(
                        "a scene with a perturbation is version {PERTURBED_SCENE_VERSION}, not {SCENE_VERSION}"
                    ),
                ));
            }
            (v, _) => {
                return Err((
                    "version".into(),
                    format!(
                        "version {v} is not {SCENE_VERSION} (or {PERTURBED_SCENE_VERSION} with a perturbation): regenerate with `langgrasp scenes generate`"
                    ),
                ));
            }
        }
        if let Some(z) = self.table_top_z
            && !(z - TABLE.top_z).abs().le(&MAX_TABLE_SHIFT_M)
        {
            return Err((
                "table_top_z".into(),
                format!(
                    "{z} m is more than {MAX_TABLE_SHIFT_M} m from the benchmark table's {} m: give a table top within that",
                    TABLE.top_z
                ),
            ));
        }
        if self.objects.is_empty() {
            return Err(("objects".into(), "a scene needs at least one object".into()));
        }
        for (i, p) in self.props.iter().enumerate() {
            p.check(i, &TABLE)?;
            let taken = self.objects.iter().map(|o| &o.id);
            if taken
                .chain(self.props[..i].iter().map(|q| &q.id))
                .any(|id| *id == p.id)
            {
                return Err((
                    format!("props[{i}].id"),
                    format!(
                        "`{}` is used twice: give each object and prop its own id",
                        p.id
                    ),
                ));
            }
        }
        let mut records = Vec::new();
        for (i, o) in self.objects.iter().enumerate() {
            if self.objects[..i].iter().any(|p| p.id == o.id) {
                return Err((
                    format!("objects[{i}].id"),
                    format!("`{}` is used twice", o.id),
                ));
            }
            let record = library
                .objects
                .iter()
                .find(|r| r.id == o.object)
                .ok_or_else(|| {
                    (
                        format!("objects[{i}].object"),
                        format!(
                            "`{}` is not in the object library (see objects/objects.json)",
                            o.object
                        ),
                    )
                })?;
            check_pose(&o.pose)
                .and_then(|()| {
                    check_on_table(&o.id, &Pose::from(&o.pose), record, self.table_top())
                })
                .map_err(|r| (format!("objects[{i}].pose"), r))?;
            if let Some(look) = &o.look {
                look.check()
                    .map_err(|(field, why)| (format!("objects[{i}].look.{field}"), why))?;
            }
            records.push(record);
        }
        check_overlaps(&self.objects, &records)?;
        check_pose(&self.camera.calibrated).map_err(|r| ("camera.calibrated".to_string(), r))?;
        check_pose(&self.camera.actual).map_err(|r| ("camera.actual".to_string(), r))?;
        if let Some(depth) = &self.camera.depth {
            depth.check()?;
        }
        for (i, ins) in self.instructions.iter().enumerate() {
            if !self.objects.iter().any(|o| o.id == ins.target) {
                return Err((
                    format!("instructions[{i}].target"),
                    format!("`{}` is not one of the scene's object ids", ins.target),
                ));
            }
            if self.instructions[..i].iter().any(|p| p.id == ins.id) {
                return Err((
                    format!("instructions[{i}].id"),
                    format!("`{}` is used twice", ins.id),
                ));
            }
            ins.parts
                .check()
                .map_err(|r| (format!("instructions[{i}].parts"), r))?;
        }
        Ok(())
    }

    /// The library records of the objects, in scene order.
    pub fn records<'a>(&self, library: &'a Library) -> Vec<&'a ObjectRecord> {
        self.objects
            .iter()
            .map(|o| {
                library
                    .objects
                    .iter()
                    .find(|r| r.id == o.object)
                    .expect("validated scenes name library objects")
            })
            .collect()
    }

    /// The height of the scene's table top, metres in the base frame.
    pub fn table_top(&self) -> f64 {
        self.table_top_z.unwrap_or(TABLE.top_z)
    }

    /// The scene's depth sensor: the D415 model seeded by the scene, with the file's
    /// `camera.depth` settings where it has them.
    pub fn depth_sensor(&self) -> crate::sim::DepthSensor {
        let d415 = crate::sim::DepthSensor::d415(self.seed);
        match self.camera.depth {
            None => d415,
            Some(d) => crate::sim::DepthSensor {
                noise_scale: d.noise_scale,
                edge_dropout: d.edge_dropout,
                dark_dropout: d.dark_dropout,
                quantisation_m: d.quantisation_m,
                ..d415
            },
        }
    }

    /// The object with scene id `id`.
    pub fn object(&self, id: &str) -> Option<&SceneObject> {
        self.objects.iter().find(|o| o.id == id)
    }
}

fn check_pose(p: &PoseRecord) -> Result<(), String> {
    if !p
        .position
        .iter()
        .chain(&p.quaternion_wxyz)
        .all(|v| v.is_finite())
    {
        return Err("has a non-finite number".into());
    }
    let norm = p.quaternion_wxyz.iter().map(|v| v * v).sum::<f64>().sqrt();
    if (norm - 1.0).abs() > 1e-6 {
        return Err(format!(
            "quaternion_wxyz has norm {norm}: it must be a unit quaternion"
        ));
    }
    Ok(())
}

/// A settled object stands on the table top: its centre over the top and its lowest box corner
/// at the top's height.
fn check_on_table(id: &str, pose: &Pose, record: &ObjectRecord, top_z: f64) -> Result<(), String> {
    let c = pose.translation.vector;
    let [cx, cy] = TABLE.centre_xy;
    let [hx, hy] = TABLE.half_xy;
    if (c.x - cx).abs() > hx || (c.y - cy).abs() > hy {
        return Err(format!(
            "`{id}` at ({:.2}, {:.2}) is off the table top (x {:.2} to {:.2}, y {:.2} to {:.2} m): \
             place it on the table",
            c.x,
            c.y,
            cx - hx,
            cx + hx,
            cy - hy,
            cy + hy
        ));
    }
    let lowest = corners(&Box3 {
        pose: *pose,
        size: record.size,
    })
    .iter()
    .map(|p| p.z)
    .fold(f64::INFINITY, f64::min);
    let above = lowest - top_z;
    if above.abs() > RESTING_TOLERANCE_M {
        let (how, way) = if above > 0.0 {
            ("above", "lower it onto")
        } else {
            ("into", "raise it onto")
        };
        return Err(format!(
            "`{id}`'s lowest point is {:.1} cm {how} the table top: a scene holds settled poses \
             ({way} the table, or write the scene with `langgrasp scenes generate`)",
            above.abs() * 100.0
        ));
    }
    Ok(())
}

/// The radius of the circle an object covers on the table (its larger horizontal extent).
pub fn footprint_radius(record: &ObjectRecord) -> f64 {
    0.5 * record.size[0].max(record.size[2])
}

fn check_overlaps(
    objects: &[SceneObject],
    records: &[&ObjectRecord],
) -> Result<(), (String, String)> {
    for i in 0..objects.len() {
        for j in 0..i {
            let pi = Pose::from(&objects[i].pose).translation.vector;
            let pj = Pose::from(&objects[j].pose).translation.vector;
            let gap = (pi.xy() - pj.xy()).norm()
                - footprint_radius(records[i])
                - footprint_radius(records[j]);
            if gap < -OVERLAP_TOLERANCE_M && footprint_overlap_is_real(records[i], records[j], gap)
            {
                return Err((
                    format!("objects[{i}].pose"),
                    format!(
                        "`{}` overlaps `{}` by {:.1} cm on the table: move one of them",
                        objects[i].id,
                        objects[j].id,
                        -gap * 100.0
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Footprints are bounding circles; a mug's handle makes its circle larger than the mug, so
/// only an overlap deeper than the handle's reach counts for mugs.
fn footprint_overlap_is_real(a: &ObjectRecord, b: &ObjectRecord, gap: f64) -> bool {
    let slack = |r: &ObjectRecord| 0.5 * (r.size[0] - r.size[2]).max(0.0);
    -gap > slack(a) + slack(b) + OVERLAP_TOLERANCE_M
}
