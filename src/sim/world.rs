//! The simulated world: a MuJoCo model assembled from parts (floor, table, lights, camera,
//! then whatever bodies later stages add), and its changing state.

use super::camera::{CameraRig, D415_CAMERA_NAME};
use super::mjcf::{Element, join};
use crate::geometry::{CameraPose, Intrinsics, Pose, Vector3, mujoco_camera_to_opencv};
use mujoco_rs::prelude::*;
use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion};
use std::path::Path;
use std::sync::Arc;

/// Simulation time step, seconds.
pub const TIMESTEP: f64 = 0.002;

/// The table in front of the robot, in the base frame (metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Table {
    /// Centre of the top surface, x and y.
    pub centre_xy: [f64; 2],
    /// Half extents of the top, x and y.
    pub half_xy: [f64; 2],
    /// Height of the top surface.
    pub top_z: f64,
    /// Thickness of the top slab.
    pub thickness: f64,
}

/// The benchmark table: 0.74 m tall on a floor 0.93 m below Baxter's base, its near edge 0.40 m
/// in front of the base.
pub const TABLE: Table = Table {
    centre_xy: [0.75, 0.0],
    half_xy: [0.35, 0.6],
    top_z: -0.19,
    thickness: 0.04,
};

/// Height of the floor in the base frame (Baxter's base on its pedestal).
pub const FLOOR_Z: f64 = -0.93;

/// Rendering settings that change cost on a software renderer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RenderQuality {
    /// Shadow mapping from the lights that cast shadows.
    pub shadows: bool,
    /// Multisample anti-aliasing samples for the RGB pass (0 = off).
    pub samples: u32,
}

impl Default for RenderQuality {
    /// Shadows off, no multisampling: the settings whose cost on llvmpipe docs/speed.md reports.
    fn default() -> Self {
        RenderQuality {
            shadows: false,
            samples: 0,
        }
    }
}

/// How the scene looks: lights and the table's finish (randomised per scene, DESIGN.md).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Appearance {
    /// Direction the key light shines along (world frame).
    pub key_direction: [f64; 3],
    /// Key light diffuse intensity (grey level).
    pub key_diffuse: f64,
    /// Fill light diffuse intensity.
    pub fill_diffuse: f64,
    /// Headlight ambient level.
    pub ambient: f64,
    /// Table top base colour, RGB.
    pub table_rgb: [f64; 3],
    /// Table top second colour for its checker texture, RGB (equal to `table_rgb` for a plain
    /// top).
    pub table_rgb2: [f64; 3],
    /// Checker squares along the table's width (texture repeat).
    pub table_texrepeat: f64,
    /// The lights' colour, multiplying the key and fill lights' grey levels (white: 1, 1, 1;
    /// warm lamps have more red, cool daylight more blue).
    #[serde(default = "white", skip_serializing_if = "is_white")]
    pub light_tint: [f64; 3],
    /// The key light's specular level (highlights on glossy surfaces).
    #[serde(
        default = "default_key_specular",
        skip_serializing_if = "is_default_key_specular"
    )]
    pub key_specular: f64,
    /// The key light casts shadows in this scene whatever the render quality says.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub key_shadows: bool,
}

/// The key light's specular level unless a scene says otherwise.
pub const KEY_SPECULAR: f64 = 0.1;

fn white() -> [f64; 3] {
    [1.0; 3]
}

fn is_white(tint: &[f64; 3]) -> bool {
    *tint == white()
}

fn default_key_specular() -> f64 {
    KEY_SPECULAR
}

fn is_default_key_specular(s: &f64) -> bool {
    *s == KEY_SPECULAR
}

impl Default for Appearance {
    /// The foundation's look: a plain wooden top, key light from above left.
    fn default() -> Self {
        Appearance {
            key_direction: [0.2, -0.1, -1.0],
            key_diffuse: 0.55,
            fill_diffuse: 0.2,
            ambient: 0.25,
            table_rgb: [0.62, 0.50, 0.38],
            table_rgb2: [0.62, 0.50, 0.38],
            table_texrepeat: 1.0,
            light_tint: white(),
            key_specular: KEY_SPECULAR,
            key_shadows: false,
        }
    }
}

/// Errors while building or stepping a world.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// MuJoCo rejected the assembled model.
    #[error("MuJoCo could not compile the world model: {0}")]
    Compile(String),
    /// A named element is not in the model.
    #[error("the world has no {kind} named `{name}`")]
    UnknownName {
        /// Body, camera, geom…
        kind: &'static str,
        /// The name looked up.
        name: String,
    },
    /// The state became non-finite or MuJoCo reported instability.
    #[error("simulation unstable at t = {time:.3} s ({why})")]
    Unstable {
        /// Simulated time.
        time: f64,
        /// MuJoCo's warning.
        why: String,
    },
}

/// Parts of a world, to be compiled into a [`World`]. Add bodies with [`WorldBuilder::add_body`].
#[derive(Clone, Debug)]
pub struct WorldBuilder {
    quality: RenderQuality,
    table: Table,
    appearance: Appearance,
    camera: CameraRig,
    assets: Vec<Element>,
    bodies: Vec<Element>,
    actuators: Vec<Element>,
    contacts: Vec<Element>,
    equalities: Vec<Element>,
}

impl WorldBuilder {
    /// Floor, table, lights and the D415 camera: the world every episode starts from.
    pub fn tabletop(quality: RenderQuality) -> WorldBuilder {
        let mut builder = WorldBuilder {
            quality,
            table: TABLE,
            appearance: Appearance::default(),
            camera: CameraRig::d415_on_base(),
            assets: Vec::new(),
            bodies: Vec::new(),
            actuators: Vec::new(),
            contacts: Vec::new(),
            equalities: Vec::new(),
        };
        builder.add_asset(
            Element::new("texture")
                .attr("name", "floor_grid")
                .attr("type", "2d")
                .attr("builtin", "checker")
                .attr("rgb1", "0.42 0.42 0.44")
                .attr("rgb2", "0.36 0.36 0.38")
                .attr("width", 256)
                .attr("height", 256),
        );
        builder.add_asset(
            Element::new("material")
                .attr("name", "floor")
                .attr("texture", "floor_grid")
                .attr("texrepeat", "8 8"),
        );
        builder
    }

    /// Puts the table's top at `top_z` (its legs reach the floor), the robot where it is: a
    /// table of another height than the benchmark's [`TABLE`].
    pub fn set_table_top(&mut self, top_z: f64) -> &mut Self {
        self.table = Table { top_z, ..TABLE };
        self
    }

    /// Sets the lights and the table's finish.
    pub fn set_appearance(&mut self, appearance: Appearance) -> &mut Self {
        self.appearance = appearance;
        self
    }

    /// Adds an asset (mesh, texture, material).
    pub fn add_asset(&mut self, asset: Element) -> &mut Self {
        self.assets.push(asset);
        self
    }

    /// Adds a body (with its joints, geoms, sites and child bodies) to the world body.
    pub fn add_body(&mut self, body: Element) -> &mut Self {
        self.bodies.push(body);
        self
    }

    /// Adds an actuator.
    pub fn add_actuator(&mut self, actuator: Element) -> &mut Self {
        self.actuators.push(actuator);
        self
    }

    /// Adds a `<contact>` entry (pair or exclude).
    pub fn add_contact(&mut self, contact: Element) -> &mut Self {
        self.contacts.push(contact);
        self
    }

    /// Adds an `<equality>` constraint (a coupling the real mechanism makes, never a grasp).
    pub fn add_equality(&mut self, equality: Element) -> &mut Self {
        self.equalities.push(equality);
        self
    }

    /// Replaces the camera (true pose for rendering, calibrated pose for perception).
    pub fn set_camera(&mut self, camera: CameraRig) -> &mut Self {
        self.camera = camera;
        self
    }

    /// The camera this world will render from.
    pub fn camera(&self) -> &CameraRig {
        &self.camera
    }

    /// Whether the key light casts shadows: the render quality asks for them, or the scene's
    /// look does.
    fn casts_shadows(&self) -> bool {
        self.quality.shadows || self.appearance.key_shadows
    }

    /// The whole model as MJCF text.
    pub fn to_mjcf(&self) -> String {
        let k = &self.camera.intrinsics;
        let mut root = Element::new("mujoco").attr("model", "langgrasp");
        root.push(
            Element::new("compiler")
                .attr("angle", "radian")
                .attr("autolimits", "true"),
        );
        root.push(solver_options());
        root.push(
            Element::new("visual")
                .child(
                    Element::new("global")
                        .attr("offwidth", k.width)
                        .attr("offheight", k.height),
                )
                .child(
                    Element::new("quality")
                        .attr("shadowsize", if self.casts_shadows() { 2048 } else { 0 })
                        .attr("offsamples", self.quality.samples),
                )
                // near = znear·extent = 0.05 m, far = zfar·extent = 10 m
                .child(Element::new("map").attr("znear", 0.025).attr("zfar", 5.0))
                .child(
                    Element::new("headlight")
                        .attr_vec("ambient", &[self.appearance.ambient; 3])
                        .attr("diffuse", "0.35 0.35 0.35")
                        .attr("specular", "0 0 0"),
                ),
        );
        root.push(
            Element::new("statistic")
                .attr("extent", 2.0)
                .attr("center", "0.6 0 0"),
        );
        let mut asset = Element::new("asset");
        table_materials(&self.appearance)
            .into_iter()
            .for_each(|a| asset.push(a));
        self.assets.iter().cloned().for_each(|a| asset.push(a));
        root.push(asset);
        let mut worldbody = Element::new("worldbody");
        worldbody.push(floor_geom());
        lights(self.casts_shadows(), &self.appearance)
            .into_iter()
            .for_each(|l| worldbody.push(l));
        worldbody.push(self.camera.mjcf_element());
        // The table is the first body, as it always was: body ids stay those of every reference.
        worldbody.push(table_body(&self.table));
        self.bodies.iter().cloned().for_each(|b| worldbody.push(b));
        root.push(worldbody);
        for (tag, items) in [
            ("actuator", &self.actuators),
            ("contact", &self.contacts),
            ("equality", &self.equalities),
        ] {
            if !items.is_empty() {
                let mut section = Element::new(tag);
                items.iter().cloned().for_each(|i| section.push(i));
                root.push(section);
            }
        }
        let mut out = String::new();
        root.write_to(&mut out, 0);
        out
    }

    /// Compiles the model and makes its state, settled to the first step's kinematics.
    pub fn build(&self) -> Result<World, SimError> {
        quiet_mujoco_warnings();
        let xml = self.to_mjcf();
        let model = MjModel::from_xml_string(&xml).map_err(|e| SimError::Compile(e.to_string()))?;
        let model = Arc::new(model);
        let camera_id = model
            .name_to_id(MjtObjBase::mjOBJ_CAMERA, D415_CAMERA_NAME)
            .ok_or_else(|| SimError::UnknownName {
                kind: "camera",
                name: D415_CAMERA_NAME.into(),
            })?;
        let mut data = MjData::new(model.clone());
        data.forward();
        Ok(World {
            model,
            data,
            camera_id,
            camera: self.camera,
            // The renderer turns shadow mapping on where the scene's look casts shadows.
            quality: RenderQuality {
                shadows: self.casts_shadows(),
                ..self.quality
            },
            mjcf: xml,
            recorded: None,
        })
    }
}

/// The kinds of named model element the harness looks up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelElement {
    /// A body.
    Body,
    /// A joint.
    Joint,
    /// An actuator.
    Actuator,
    /// A site.
    Site,
}

/// Where a joint's coordinates live in the state vectors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JointAddress {
    /// Index of its first position coordinate in qpos.
    pub qpos: usize,
    /// Index of its first velocity coordinate in qvel.
    pub dof: usize,
}

/// A saved simulation state (time restarts at zero on restore).
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    qpos: Vec<f64>,
    qvel: Vec<f64>,
    ctrl: Vec<f64>,
    act: Vec<f64>,
}

/// Compiles the MJCF file at `xml` and steps it from `start` with one recorded control vector
/// per step and nothing else (MuJoCo's bare `mj_step` loop, as a user's own script would run
/// it): the wall time of the steps and the final positions.
pub fn replay_bare(
    xml: &Path,
    start: &Snapshot,
    controls: &[Vec<f64>],
) -> Result<(std::time::Duration, Vec<f64>), SimError> {
    let model = Arc::new(
        MjModel::from_xml(xml).map_err(|e| SimError::Compile(format!("{}: {e}", xml.display())))?,
    );
    let mut data = MjData::new(model);
    data.qpos_mut().copy_from_slice(&start.qpos);
    data.qvel_mut().copy_from_slice(&start.qvel);
    data.ctrl_mut().copy_from_slice(&start.ctrl);
    data.act_mut().copy_from_slice(&start.act);
    data.forward();
    let started = std::time::Instant::now();
    for ctrl in controls {
        data.ctrl_mut().copy_from_slice(ctrl);
        data.step();
    }
    Ok((started.elapsed(), data.qpos().to_vec()))
}

/// A compiled world: the constant model and its changing state (MuJoCo's split).
pub struct World {
    model: Arc<MjModel>,
    data: MjData<Arc<MjModel>>,
    camera_id: usize,
    camera: CameraRig,
    quality: RenderQuality,
    mjcf: String,
    /// Every step's controls since [`World::record_controls`], for replaying a run bare.
    recorded: Option<Vec<Vec<f64>>>,
}

impl World {
    /// From now on, keeps each step's controls (for [`World::take_controls`]).
    pub fn record_controls(&mut self) {
        self.recorded = Some(Vec::new());
    }

    /// The controls of every step since recording started, and stops recording.
    pub fn take_controls(&mut self) -> Vec<Vec<f64>> {
        self.recorded.take().unwrap_or_default()
    }

    /// The compiled model.
    pub fn model(&self) -> &Arc<MjModel> {
        &self.model
    }

    /// The current state (raw MuJoCo access for the simulator's own tests; the harness reads
    /// the state through the methods below).
    pub fn data(&self) -> &MjData<Arc<MjModel>> {
        &self.data
    }

    /// The current state, mutable (raw MuJoCo access for the simulator's own tests; the
    /// harness moves the robot only through [`World::set_control`]).
    pub fn data_mut(&mut self) -> &mut MjData<Arc<MjModel>> {
        &mut self.data
    }

    /// The MJCF the model was compiled from.
    pub fn mjcf(&self) -> &str {
        &self.mjcf
    }

    /// Render settings the model was compiled with.
    pub fn quality(&self) -> RenderQuality {
        self.quality
    }

    /// MuJoCo's id of the D415 camera.
    pub fn camera_id(&self) -> usize {
        self.camera_id
    }

    /// The camera's intrinsics.
    pub fn intrinsics(&self) -> Intrinsics {
        self.camera.intrinsics
    }

    /// The pose the camera really has (what it renders from), read back from MuJoCo.
    pub fn true_camera_pose(&self) -> CameraPose {
        let pos = self.data.cam_xpos()[self.camera_id];
        let mat = self.data.cam_xmat()[self.camera_id];
        mujoco_camera_to_opencv(pos, mat)
    }

    /// The pose the robot believes the camera has (its calibration).
    pub fn calibrated_camera_pose(&self) -> CameraPose {
        self.camera.calibrated
    }

    /// MuJoCo's id of the body called `name`.
    pub fn body_id(&self, name: &str) -> Result<usize, SimError> {
        self.id_of(ModelElement::Body, name)
    }

    /// The name of body `id`, if it has one.
    pub fn body_name(&self, id: usize) -> Option<&str> {
        self.model.id_to_name(MjtObjBase::mjOBJ_BODY, id)
    }

    /// Simulated time, seconds.
    pub fn time(&self) -> f64 {
        self.data.time()
    }

    /// Advances the simulation by `steps` time steps; fails if the state blows up.
    pub fn step(&mut self, steps: usize) -> Result<(), SimError> {
        for _ in 0..steps {
            if let Some(r) = &mut self.recorded {
                r.push(self.data.ctrl().to_vec());
            }
            self.data.step();
        }
        self.check_stable()
    }

    /// The state to come back to: positions, velocities, controls and time.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            qpos: self.data.qpos().to_vec(),
            qvel: self.data.qvel().to_vec(),
            ctrl: self.data.ctrl().to_vec(),
            act: self.data.act().to_vec(),
        }
    }

    /// Returns to a snapshot with fresh solver state (warm starts cleared), so that what follows
    /// does not depend on what ran before: the same snapshot always gives the same future.
    pub fn restore(&mut self, snapshot: &Snapshot) {
        self.data = MjData::new(self.model.clone());
        self.data.qpos_mut().copy_from_slice(&snapshot.qpos);
        self.data.qvel_mut().copy_from_slice(&snapshot.qvel);
        self.data.ctrl_mut().copy_from_slice(&snapshot.ctrl);
        self.data.act_mut().copy_from_slice(&snapshot.act);
        self.data.forward();
    }

    /// Recomputes positions and contacts for the current state without advancing time.
    pub fn forward(&mut self) {
        self.data.forward();
    }

    /// Lets physics run for `seconds` (objects come to rest, contacts form).
    pub fn settle(&mut self, seconds: f64) -> Result<(), SimError> {
        self.step((seconds / TIMESTEP).round() as usize)
    }

    /// MuJoCo's id of the element of `kind` called `name`.
    pub fn id_of(&self, kind: ModelElement, name: &str) -> Result<usize, SimError> {
        let (obj, word) = match kind {
            ModelElement::Body => (MjtObjBase::mjOBJ_BODY, "body"),
            ModelElement::Joint => (MjtObjBase::mjOBJ_JOINT, "joint"),
            ModelElement::Actuator => (MjtObjBase::mjOBJ_ACTUATOR, "actuator"),
            ModelElement::Site => (MjtObjBase::mjOBJ_SITE, "site"),
        };
        self.model
            .name_to_id(obj, name)
            .ok_or_else(|| SimError::UnknownName {
                kind: word,
                name: name.into(),
            })
    }

    /// Where joint `name` keeps its position (qpos) and velocity (qvel) coordinates.
    pub fn joint_address(&self, name: &str) -> Result<JointAddress, SimError> {
        let joint = self.id_of(ModelElement::Joint, name)?;
        Ok(JointAddress {
            qpos: self.model.jnt_qposadr()[joint] as usize,
            dof: self.model.jnt_dofadr()[joint] as usize,
        })
    }

    /// The parent of body `id` (the world body is its own parent).
    pub fn body_parent(&self, id: usize) -> usize {
        self.model.body_parentid()[id] as usize
    }

    /// Number of bodies, the world body included.
    pub fn body_count(&self) -> usize {
        self.model.ffi().nbody as usize
    }

    /// Joint positions.
    pub fn qpos(&self) -> &[f64] {
        self.data.qpos()
    }

    /// Joint velocities.
    pub fn qvel(&self) -> &[f64] {
        self.data.qvel()
    }

    /// Sets actuator `id`'s control (the only way anything moves during an episode).
    pub fn set_control(&mut self, id: usize, value: f64) {
        self.data.ctrl_mut()[id] = value;
    }

    /// Writes joint coordinates directly: only for resetting a scene, never during an episode
    /// (DESIGN.md, "Physical honesty"). Call [`World::forward`] once all are written.
    pub fn reset_coordinates(&mut self, qpos: &[(usize, f64)], qvel: &[(usize, f64)]) {
        let q = self.data.qpos_mut();
        qpos.iter().for_each(|&(i, v)| q[i] = v);
        let qd = self.data.qvel_mut();
        qvel.iter().for_each(|&(i, v)| qd[i] = v);
    }

    /// The position of body `id`'s frame in the world.
    pub fn body_position(&self, id: usize) -> Vector3 {
        Vector3::from(self.data.xpos()[id])
    }

    /// The pose of site `id` in the world.
    pub fn site_pose(&self, id: usize) -> Pose {
        let p = self.data.site_xpos()[id];
        let r = Matrix3::from_row_slice(&self.data.site_xmat()[id]);
        Pose::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
        )
    }

    /// The pose a free joint's coordinates (starting at qpos `address`) give its body.
    pub fn free_pose(&self, address: usize) -> Pose {
        let q = &self.data.qpos()[address..address + 7];
        Pose::from(&crate::geometry::PoseRecord {
            position: [q[0], q[1], q[2]],
            quaternion_wxyz: [q[3], q[4], q[5], q[6]],
        })
    }

    /// The pairs of bodies in contact now.
    pub fn contact_bodies(&self) -> Vec<(usize, usize)> {
        let geom_body = self.model.geom_bodyid();
        self.data
            .contact()
            .iter()
            .map(|c| {
                (
                    geom_body[c.geom[0] as usize] as usize,
                    geom_body[c.geom[1] as usize] as usize,
                )
            })
            .collect()
    }

    fn check_stable(&self) -> Result<(), SimError> {
        let unstable = |why: String| SimError::Unstable {
            time: self.time(),
            why,
        };
        // MuJoCo resets the state itself when it diverges, so a finite state alone proves
        // nothing: its warning counters (fresh with every restore) say whether it happened.
        let warnings = &self.data.ffi().warning;
        for (warning, what, info) in DIVERGENCE_WARNINGS {
            let stat = &warnings[warning as usize];
            if stat.number > 0 {
                return Err(unstable(format!(
                    "MuJoCo warning: {what} ({info} {}, {} time(s))",
                    stat.lastinfo, stat.number
                )));
            }
        }
        if self
            .data
            .qpos()
            .iter()
            .chain(self.data.qvel())
            .all(|v| v.is_finite())
        {
            Ok(())
        } else {
            Err(unstable("non-finite state".into()))
        }
    }
}

/// MuJoCo's default warning handler prints to stdout and appends to MUJOCO_LOG.TXT in the
/// working directory; the harness reads the warnings from `mjData.warning` instead and records
/// them with the episode ([`SimError::Unstable`]), so the handler does nothing.
fn quiet_mujoco_warnings() {
    unsafe extern "C" fn ignore(_message: *const std::os::raw::c_char) {}
    static INSTALL: std::sync::Once = std::sync::Once::new();
    INSTALL.call_once(|| {
        // SAFETY: written once, before any world of this process steps, and only here.
        unsafe { mujoco_rs::mujoco_c::mju_user_warning = Some(ignore) };
    });
}

/// MuJoCo's warnings that mean the simulation can no longer be trusted: what each says, and
/// what its `lastinfo` is.
const DIVERGENCE_WARNINGS: [(mujoco_rs::mujoco_c::mjtWarning, &str, &str); 5] = {
    use mujoco_rs::mujoco_c::mjtWarning::*;
    [
        (
            mjWARN_BADQPOS,
            "NaN, Inf or huge value in qpos, state reset",
            "dof",
        ),
        (
            mjWARN_BADQVEL,
            "NaN, Inf or huge value in qvel, state reset",
            "dof",
        ),
        (
            mjWARN_BADQACC,
            "NaN, Inf or huge value in qacc, state reset",
            "dof",
        ),
        (mjWARN_CONTACTFULL, "the contact buffer is full", "contacts"),
        (
            mjWARN_CNSTRFULL,
            "the constraint buffer is full",
            "constraints",
        ),
    ]
};

/// Bodies slower than this (MuJoCo's velocity norm, about m/s) for a while sleep until an awake
/// body touches them: objects at rest cost nothing while the arm moves. MuJoCo's default (1e-3)
/// changed 9 and 39 of about 1700 episodes' outcomes on two untuned scene seeds against no
/// sleeping; its earlier default, this, 0 and 3 (docs/speed.md).
pub const SLEEP_TOLERANCE: f64 = 1e-4;

/// Global solver settings (DESIGN.md "Grasping in MuJoCo"): elliptic friction cones with a
/// raised impratio so that friction-held objects do not creep, noslip iterations, and
/// multi-point convex contacts. The same for every object. Measured (docs/speed.md): without
/// noslip a step costs a quarter less and the oracles' G_Suc holds, but the weaker grasps of
/// `ours-mask-noseg` and `box-centre-oracle` slip 5.6 points more often; without `multiccd` the
/// oracle itself loses 2.6 points. Both stay. Resting bodies sleep ([`SLEEP_TOLERANCE`]).
fn solver_options() -> Element {
    Element::new("option")
        .attr("timestep", TIMESTEP)
        .attr("integrator", "implicitfast")
        .attr("cone", "elliptic")
        .attr("impratio", 10)
        .attr("noslip_iterations", 3)
        .attr("sleep_tolerance", SLEEP_TOLERANCE)
        .child(
            Element::new("flag")
                .attr("multiccd", "enable")
                .attr("sleep", "enable"),
        )
}

fn floor_geom() -> Element {
    Element::new("geom")
        .attr("name", "floor")
        .attr("type", "plane")
        .attr("size", "4 4 0.1")
        .attr_vec("pos", &[0.0, 0.0, FLOOR_Z])
        .attr("material", "floor")
}

fn table_materials(a: &Appearance) -> Vec<Element> {
    vec![
        Element::new("texture")
            .attr("name", "table_grain")
            .attr("type", "2d")
            .attr("builtin", "checker")
            .attr_vec("rgb1", &a.table_rgb)
            .attr_vec("rgb2", &a.table_rgb2)
            .attr("width", 64)
            .attr("height", 64),
        Element::new("material")
            .attr("name", "table_top")
            .attr("texture", "table_grain")
            .attr_vec("texrepeat", &[a.table_texrepeat, a.table_texrepeat])
            .attr("texuniform", "true"),
    ]
}

fn lights(shadows: bool, a: &Appearance) -> Vec<Element> {
    let key = Element::new("light")
        .attr("name", "key")
        .attr("pos", "0.4 0.3 1.6")
        .attr_vec("dir", &a.key_direction)
        .attr("directional", "true")
        .attr("castshadow", shadows)
        .attr_vec("diffuse", &tinted(a.key_diffuse, a.light_tint))
        .attr_vec("specular", &[a.key_specular; 3]);
    let fill = Element::new("light")
        .attr("name", "fill")
        .attr("pos", "1.6 -1.0 1.2")
        .attr("dir", "-0.6 0.5 -0.6")
        .attr("directional", "true")
        .attr("castshadow", "false")
        .attr_vec("diffuse", &tinted(a.fill_diffuse, a.light_tint))
        .attr("specular", "0 0 0");
    vec![key, fill]
}

fn tinted(grey: f64, tint: [f64; 3]) -> [f64; 3] {
    tint.map(|t| grey * t)
}

/// The table as a static body (so that its pixels get their own instance id).
fn table_body(t: &Table) -> Element {
    let leg_h = t.top_z - t.thickness - FLOOR_Z;
    let mut body = Element::new("body")
        .attr("name", "table")
        .attr("pos", join(&[t.centre_xy[0], t.centre_xy[1], 0.0]))
        .child(
            Element::new("geom")
                .attr("name", "table_top")
                .attr("type", "box")
                .attr_vec("size", &[t.half_xy[0], t.half_xy[1], t.thickness / 2.0])
                .attr_vec("pos", &[0.0, 0.0, t.top_z - t.thickness / 2.0])
                .attr("material", "table_top"),
        );
    for (i, (sx, sy)) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
        .into_iter()
        .enumerate()
    {
        body.push(
            Element::new("geom")
                .attr("name", format!("table_leg{i}"))
                .attr("type", "box")
                .attr_vec("size", &[0.025, 0.025, leg_h / 2.0])
                .attr_vec(
                    "pos",
                    &[
                        sx * (t.half_xy[0] - 0.05),
                        sy * (t.half_xy[1] - 0.05),
                        FLOOR_Z + leg_h / 2.0,
                    ],
                )
                .attr("rgba", "0.3 0.3 0.3 1"),
        );
    }
    body
}
