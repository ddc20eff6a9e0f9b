//! The robot as its URDF describes it: links, joints, shapes and inertias, read once with
//! urdf-rs and checked. Kinematics and the MuJoCo model are both built from this one
//! description.

use crate::geometry::{Pose, Vector3};
use nalgebra::{Rotation3, Translation3, UnitQuaternion};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The committed Baxter URDF, compiled in so that kinematics never depend on the working folder.
const BAXTER_URDF: &str = include_str!("../../robots/baxter/baxter.urdf");
/// Where the committed Baxter URDF lives in the repository (for messages).
pub const BAXTER_URDF_PATH: &str = "robots/baxter/baxter.urdf";

/// How a joint moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rigidly attached.
    Fixed,
    /// Rotates about its axis.
    Revolute,
    /// Slides along its axis.
    Prismatic,
}

/// One URDF joint.
#[derive(Clone, Debug, PartialEq)]
pub struct JointSpec {
    /// Joint name.
    pub name: String,
    /// Fixed, revolute or prismatic.
    pub kind: JointKind,
    /// Parent link name.
    pub parent: String,
    /// Child link name.
    pub child: String,
    /// Child frame in the parent frame at zero joint position.
    pub origin: Pose,
    /// Unit axis in the child (= joint) frame.
    pub axis: Vector3,
    /// Lower position limit (rad or m).
    pub lower: f64,
    /// Upper position limit.
    pub upper: f64,
    /// Effort limit (N·m or N).
    pub effort: f64,
    /// Velocity limit (rad/s or m/s).
    pub velocity: f64,
    /// The joint this one copies: position = multiplier · that joint's + offset.
    pub mimic: Option<Mimic>,
}

/// A URDF `<mimic>`: one joint driven by another through a linear coupling.
#[derive(Clone, Debug, PartialEq)]
pub struct Mimic {
    /// The leading joint.
    pub joint: String,
    /// Gain.
    pub multiplier: f64,
    /// Offset.
    pub offset: f64,
}

/// A primitive shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Primitive {
    /// Full extents x, y, z.
    Box([f64; 3]),
    /// Radius and full length along z.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Full length.
        length: f64,
    },
    /// Radius.
    Sphere(f64),
}

/// A visual or collision shape of a link.
#[derive(Clone, Debug, PartialEq)]
pub struct Shape {
    /// Shape frame in the link frame.
    pub origin: Pose,
    /// The primitive.
    pub primitive: Primitive,
    /// Colour (visual shapes with a material).
    pub rgba: Option<[f64; 4]>,
}

/// Mass properties of a link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertial {
    /// Mass, kg.
    pub mass: f64,
    /// Centre-of-mass frame in the link frame.
    pub origin: Pose,
    /// ixx, ixy, ixz, iyy, iyz, izz about the centre of mass, kg·m².
    pub inertia: [f64; 6],
}

/// One URDF link.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkSpec {
    /// Link name.
    pub name: String,
    /// Mass properties; `None` for massless frames.
    pub inertial: Option<Inertial>,
    /// What the camera sees.
    pub visuals: Vec<Shape>,
    /// What collides.
    pub collisions: Vec<Shape>,
}

/// What is wrong with a URDF.
#[derive(Debug, thiserror::Error)]
pub enum DescriptionError {
    /// The file could not be read.
    #[error("cannot read the robot description {path}: {error}")]
    Read {
        /// File.
        path: PathBuf,
        /// The OS error.
        error: std::io::Error,
    },
    /// urdf-rs could not parse it.
    #[error("{path} is not valid URDF: {why}")]
    Parse {
        /// File.
        path: String,
        /// urdf-rs's message.
        why: String,
    },
    /// It parsed but does not describe a tree of supported parts.
    #[error("{path}: {what}")]
    Invalid {
        /// File.
        path: String,
        /// What is wrong, naming the link or joint.
        what: String,
    },
}

/// A robot as a tree of links joined by joints.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotDescription {
    /// Robot name.
    pub name: String,
    /// Links in file order.
    pub links: Vec<LinkSpec>,
    /// Joints in file order.
    pub joints: Vec<JointSpec>,
    /// The link that is no joint's child (the world frame).
    pub root: String,
}

impl RobotDescription {
    /// The committed Baxter, parsed once per process.
    pub fn baxter() -> &'static RobotDescription {
        static BAXTER: OnceLock<RobotDescription> = OnceLock::new();
        BAXTER.get_or_init(|| {
            RobotDescription::parse(BAXTER_URDF, BAXTER_URDF_PATH)
                .expect("the committed Baxter URDF is checked by the test suite")
        })
    }

    /// Reads and checks a URDF file.
    pub fn load(path: &Path) -> Result<RobotDescription, DescriptionError> {
        let text = std::fs::read_to_string(path).map_err(|error| DescriptionError::Read {
            path: path.to_path_buf(),
            error,
        })?;
        RobotDescription::parse(&text, &path.display().to_string())
    }

    /// Parses and checks URDF text; `path` names it in errors.
    pub fn parse(text: &str, path: &str) -> Result<RobotDescription, DescriptionError> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| DescriptionError::Parse {
            path: path.into(),
            why: e.to_string(),
        })?;
        let invalid = |what: String| DescriptionError::Invalid {
            path: path.into(),
            what,
        };
        let materials: Vec<(String, [f64; 4])> = robot
            .materials
            .iter()
            .filter_map(|m| m.color.as_ref().map(|c| (m.name.clone(), c.rgba.0)))
            .collect();
        let links = robot
            .links
            .iter()
            .map(|l| link_spec(l, &materials).map_err(&invalid))
            .collect::<Result<Vec<_>, _>>()?;
        let joints = robot
            .joints
            .iter()
            .map(|j| joint_spec(j).map_err(&invalid))
            .collect::<Result<Vec<_>, _>>()?;
        let root = find_root(&links, &joints).map_err(invalid)?;
        Ok(RobotDescription {
            name: robot.name,
            links,
            joints,
            root,
        })
    }

    /// The link called `name`.
    pub fn link(&self, name: &str) -> Option<&LinkSpec> {
        self.links.iter().find(|l| l.name == name)
    }

    /// The joint called `name`.
    pub fn joint(&self, name: &str) -> Option<&JointSpec> {
        self.joints.iter().find(|j| j.name == name)
    }

    /// The joints whose parent is `link`, in file order.
    pub fn child_joints<'a>(&'a self, link: &'a str) -> impl Iterator<Item = &'a JointSpec> {
        self.joints.iter().filter(move |j| j.parent == link)
    }

    /// The joints from the root to `tip`, root first; `None` if `tip` is not a link.
    pub fn chain_to(&self, tip: &str) -> Option<Vec<&JointSpec>> {
        self.link(tip)?;
        let mut chain = Vec::new();
        let mut link = tip;
        while link != self.root {
            let joint = self.joints.iter().find(|j| j.child == link)?;
            chain.push(joint);
            link = &joint.parent;
        }
        chain.reverse();
        Some(chain)
    }
}

/// A URDF origin (xyz, rpy with R = Rz(yaw)·Ry(pitch)·Rx(roll)) as a pose.
pub fn origin_pose(xyz: [f64; 3], rpy: [f64; 3]) -> Pose {
    let rotation = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
    Pose::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_rotation_matrix(&rotation),
    )
}

fn pose_of(p: &urdf_rs::Pose) -> Pose {
    origin_pose(p.xyz.0, p.rpy.0)
}

fn link_spec(l: &urdf_rs::Link, materials: &[(String, [f64; 4])]) -> Result<LinkSpec, String> {
    let primitive = |g: &urdf_rs::Geometry| match g {
        urdf_rs::Geometry::Box { size } => Ok(Primitive::Box(size.0)),
        urdf_rs::Geometry::Cylinder { radius, length } => Ok(Primitive::Cylinder {
            radius: *radius,
            length: *length,
        }),
        urdf_rs::Geometry::Sphere { radius } => Ok(Primitive::Sphere(*radius)),
        other => Err(format!(
            "link `{}` uses {other:?}: only box, cylinder and sphere shapes are supported",
            l.name
        )),
    };
    let colour = |m: &Option<urdf_rs::Material>| {
        m.as_ref().and_then(|m| {
            m.color.as_ref().map(|c| c.rgba.0).or_else(|| {
                materials
                    .iter()
                    .find(|(name, _)| *name == m.name)
                    .map(|(_, rgba)| *rgba)
            })
        })
    };
    let visuals = l
        .visual
        .iter()
        .map(|v| {
            Ok(Shape {
                origin: pose_of(&v.origin),
                primitive: primitive(&v.geometry)?,
                rgba: colour(&v.material),
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    let collisions = l
        .collision
        .iter()
        .map(|c| {
            Ok(Shape {
                origin: pose_of(&c.origin),
                primitive: primitive(&c.geometry)?,
                rgba: None,
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    let i = &l.inertial.inertia;
    let inertial = (l.inertial.mass.value > 0.0).then(|| Inertial {
        mass: l.inertial.mass.value,
        origin: pose_of(&l.inertial.origin),
        inertia: [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz],
    });
    Ok(LinkSpec {
        name: l.name.clone(),
        inertial,
        visuals,
        collisions,
    })
}

fn joint_spec(j: &urdf_rs::Joint) -> Result<JointSpec, String> {
    let kind = match j.joint_type {
        urdf_rs::JointType::Fixed => JointKind::Fixed,
        urdf_rs::JointType::Revolute => JointKind::Revolute,
        urdf_rs::JointType::Prismatic => JointKind::Prismatic,
        ref other => {
            return Err(format!(
                "joint `{}` is {other:?}: only fixed, revolute and prismatic joints are supported",
                j.name
            ));
        }
    };
    let axis = Vector3::from(j.axis.xyz.0);
    if kind != JointKind::Fixed && (axis.norm() - 1.0).abs() > 1e-6 {
        return Err(format!(
            "joint `{}` has axis {:?}: the axis must be a unit vector",
            j.name, j.axis.xyz.0
        ));
    }
    if kind != JointKind::Fixed && j.limit.lower > j.limit.upper {
        return Err(format!(
            "joint `{}` has lower limit {} above its upper limit {}",
            j.name, j.limit.lower, j.limit.upper
        ));
    }
    Ok(JointSpec {
        name: j.name.clone(),
        kind,
        parent: j.parent.link.clone(),
        child: j.child.link.clone(),
        origin: pose_of(&j.origin),
        axis,
        lower: j.limit.lower,
        upper: j.limit.upper,
        effort: j.limit.effort,
        velocity: j.limit.velocity,
        mimic: j.mimic.as_ref().map(|m| Mimic {
            joint: m.joint.clone(),
            multiplier: m.multiplier.unwrap_or(1.0),
            offset: m.offset.unwrap_or(0.0),
        }),
    })
}

fn find_root(links: &[LinkSpec], joints: &[JointSpec]) -> Result<String, String> {
    for j in joints {
        for end in [&j.parent, &j.child] {
            if !links.iter().any(|l| &l.name == end) {
                return Err(format!("joint `{}` names an unknown link `{end}`", j.name));
            }
        }
    }
    for j in joints {
        if let Some(m) = &j.mimic
            && !joints.iter().any(|k| k.name == m.joint)
        {
            return Err(format!(
                "joint `{}` mimics an unknown joint `{}`",
                j.name, m.joint
            ));
        }
    }
    for l in links {
        let parents = joints.iter().filter(|j| j.child == l.name).count();
        if parents > 1 {
            return Err(format!(
                "link `{}` is the child of {parents} joints",
                l.name
            ));
        }
    }
    let roots: Vec<&str> = links
        .iter()
        .filter(|l| !joints.iter().any(|j| j.child == l.name))
        .map(|l| l.name.as_str())
        .collect();
    match roots.as_slice() {
        [root] => Ok(root.to_string()),
        [] => Err("every link is some joint's child: the joints form a loop".into()),
        many => Err(format!(
            "links {many:?} are all roots: a robot must be one tree"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn committed_baxter_parses_with_base_as_root() {
        let b = RobotDescription::baxter();
        assert_eq!(b.root, "base");
        for arm in ["left", "right"] {
            let chain = b.chain_to(&format!("{arm}_grip")).unwrap();
            let moving = chain.iter().filter(|j| j.kind != JointKind::Fixed).count();
            assert_eq!(moving, 7, "{arm} arm");
        }
    }

    #[test]
    fn rpy_composes_yaw_pitch_roll() {
        let p = origin_pose(
            [0.0; 3],
            [
                std::f64::consts::FRAC_PI_2,
                0.0,
                std::f64::consts::FRAC_PI_2,
            ],
        );
        // Rz(90°)·Rx(90°) maps x → y and y → z.
        let x = p.rotation * Vector3::x();
        let y = p.rotation * Vector3::y();
        assert!((x - Vector3::y()).norm() < 1e-12);
        assert!((y - Vector3::z()).norm() < 1e-12);
    }

    #[test]
    fn mesh_shapes_are_refused_with_the_link_name() {
        let urdf = r#"<robot name="r"><link name="a"><visual><geometry><mesh filename="x.stl"/></geometry></visual></link></robot>"#;
        let err = RobotDescription::parse(urdf, "r.urdf")
            .unwrap_err()
            .to_string();
        assert!(err.contains("r.urdf") && err.contains("link `a`"), "{err}");
    }

    #[test]
    fn a_joint_to_an_unknown_link_is_named() {
        let urdf = r#"<robot name="r"><link name="a"/><joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint></robot>"#;
        let err = RobotDescription::parse(urdf, "r.urdf")
            .unwrap_err()
            .to_string();
        assert!(err.contains("unknown link `b`"), "{err}");
    }
}
