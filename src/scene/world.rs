//! A scene made into a MuJoCo world: the table with the scene's look, Baxter at home, the
//! camera at its true pose, and the objects at their poses.

use super::file::{SceneCamera, SceneFile};
use super::props::SceneProp;
use crate::geometry::{CameraPose, Intrinsics, Pose};
use crate::objects::{Library, LibraryError, ObjectLook, ObjectRecord, object_body};
use crate::robot::{Baxter, add_baxter};
use crate::sim::{Appearance, CameraRig, RenderQuality, SimError, TABLE, World, WorldBuilder};
use std::path::Path;

/// Why a scene could not be made into a world.
#[derive(Debug, thiserror::Error)]
pub enum SceneWorldError {
    /// An object's files could not be read.
    #[error(transparent)]
    Library(#[from] LibraryError),
    /// MuJoCo refused the model or a name is missing.
    #[error(transparent)]
    Sim(#[from] SimError),
}

/// A scene's world and where its parts are in MuJoCo.
pub struct SceneWorld {
    /// The world.
    pub world: World,
    /// Baxter's handles.
    pub baxter: Baxter,
    /// Scene object ids and their MuJoCo body ids, in scene order.
    pub bodies: Vec<(String, usize)>,
    /// qpos address of each object's free joint, in scene order.
    pub free_qpos: Vec<usize>,
    /// qpos address of each prop's free joint, in scene order.
    pub prop_qpos: Vec<usize>,
}

impl SceneWorld {
    /// The MuJoCo body id of scene object `id`.
    pub fn body(&self, id: &str) -> Option<usize> {
        self.bodies.iter().find(|(i, _)| i == id).map(|&(_, b)| b)
    }

    /// The pose of scene object `index` now.
    pub fn object_pose(&self, index: usize) -> Pose {
        self.world.free_pose(self.free_qpos[index])
    }
}

/// The camera rig of a scene.
pub fn scene_camera(camera: &SceneCamera) -> CameraRig {
    CameraRig {
        intrinsics: Intrinsics::D415_640X480,
        actual: CameraPose {
            world_from_camera: Pose::from(&camera.actual),
        },
        calibrated: CameraPose {
            world_from_camera: Pose::from(&camera.calibrated),
        },
    }
}

/// Placed objects with the body names scenes and datasets give them: `o1`, `o2`, … in order.
pub fn numbered<'a>(placed: &[(&'a ObjectRecord, Pose)]) -> Vec<(String, &'a ObjectRecord, Pose)> {
    placed
        .iter()
        .enumerate()
        .map(|(i, (r, p))| (format!("o{}", i + 1), *r, *p))
        .collect()
}

/// The table's height and what stands on it besides the objects.
#[derive(Clone, Copy, Debug)]
pub struct Tabletop<'a> {
    /// The top's height in the base frame, metres.
    pub top_z: f64,
    /// Props on it.
    pub props: &'a [SceneProp],
}

impl Tabletop<'static> {
    /// The benchmark table, bare.
    pub const BENCHMARK: Tabletop<'static> = Tabletop {
        top_z: TABLE.top_z,
        props: &[],
    };
}

/// Builds the world of `objects` (scene id, record, pose) and `props` with `camera` and
/// `appearance`, Baxter at home.
pub fn assemble(
    lib_dir: &Path,
    objects: &[(String, &ObjectRecord, Pose)],
    looks: &[Option<ObjectLook>],
    camera: CameraRig,
    appearance: Appearance,
    tabletop: Tabletop,
    quality: RenderQuality,
) -> Result<SceneWorld, SceneWorldError> {
    let Tabletop { top_z, props } = tabletop;
    let mut builder = WorldBuilder::tabletop(quality);
    builder
        .set_camera(camera)
        .set_appearance(appearance)
        .set_table_top(top_z);
    add_baxter(&mut builder);
    for (k, (id, record, pose)) in objects.iter().enumerate() {
        let look = looks.get(k).and_then(Option::as_ref);
        let (assets, body) = object_body(lib_dir, record, id, pose, look)?;
        assets.into_iter().for_each(|a| {
            builder.add_asset(a);
        });
        builder.add_body(body);
    }
    for p in props {
        builder.add_body(p.body(top_z));
    }
    let mut world = builder.build()?;
    let baxter = Baxter::find(&world)?;
    baxter.reset_home(&mut world);
    let mut bodies = Vec::new();
    let mut free_qpos = Vec::new();
    for (id, _, _) in objects {
        bodies.push((id.clone(), world.body_id(id)?));
        free_qpos.push(world.joint_address(&format!("{id}_free"))?.qpos);
    }
    let prop_qpos = props
        .iter()
        .map(|p| Ok(world.joint_address(&format!("{}_free", p.id))?.qpos))
        .collect::<Result<_, SimError>>()?;
    Ok(SceneWorld {
        world,
        baxter,
        bodies,
        free_qpos,
        prop_qpos,
    })
}

/// The world of a loaded scene, objects at their settled poses.
pub fn scene_world(
    scene: &SceneFile,
    library: &Library,
    lib_dir: &Path,
    quality: RenderQuality,
) -> Result<SceneWorld, SceneWorldError> {
    let records = scene.records(library);
    let objects: Vec<(String, &ObjectRecord, Pose)> = scene
        .objects
        .iter()
        .zip(records)
        .map(|(o, r)| (o.id.clone(), r, Pose::from(&o.pose)))
        .collect();
    let looks: Vec<Option<ObjectLook>> = scene.objects.iter().map(|o| o.look).collect();
    assemble(
        lib_dir,
        &objects,
        &looks,
        scene_camera(&scene.camera),
        scene.appearance,
        Tabletop {
            top_z: scene.table_top(),
            props: &scene.props,
        },
        quality,
    )
}

/// Seconds of physics that let the default world's props come to rest before a capture.
pub const PROPS_SETTLE_S: f64 = 0.5;

/// The default world: table, camera, Baxter at home and the primitive props, settled by
/// physics (what `langgrasp render` and the speed profile look at).
pub fn default_world(quality: RenderQuality) -> Result<World, SimError> {
    let mut builder = WorldBuilder::tabletop(quality);
    add_baxter(&mut builder);
    crate::sim::props::add_default_props(&mut builder);
    let mut world = builder.build()?;
    Baxter::find(&world)?.reset_home(&mut world);
    world.settle(PROPS_SETTLE_S)?;
    Ok(world)
}
