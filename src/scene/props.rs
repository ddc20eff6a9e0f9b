//! Things on the table that no instruction names and no method should grasp: the robustness
//! suite's distractors (boxes, fruit, camera- and laptop-like shapes) and occluders. A scene
//! file lists them in `props`; each is a free MuJoCo body of primitive geoms resting on the
//! table, seen by the cameras and felt by the gripper like any object.

use crate::sim::Table;
use crate::sim::mjcf::Element;
use crate::sim::props::size_len;
use serde::{Deserialize, Serialize};

/// The sizes a prop may have along each axis, metres.
pub const PROP_SIZE_M: (f64, f64) = (0.02, 0.40);
/// How far a laptop's screen leans back from the vertical, degrees.
const SCREEN_LEAN_DEG: f64 = 15.0;
/// A laptop's base slab and screen thickness, metres.
const LAPTOP_SLABS_M: (f64, f64) = (0.02, 0.006);

/// What a prop looks like.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PropKind {
    /// A closed box (a cereal or tea box).
    Box,
    /// An ellipsoid (an apple, an orange, a lemon).
    Fruit,
    /// A box with a lens (NOCS's camera category, as a shape).
    Camera,
    /// A base and an open screen (NOCS's laptop category, as a shape).
    Laptop,
}

/// One prop in a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneProp {
    /// Id within the scene (`p1` …), also its MuJoCo body name.
    pub id: String,
    /// Its shape.
    pub kind: PropKind,
    /// Length, width and height, metres (a laptop's: its base's length and width and its
    /// screen's height; a camera's: its body's, the lens added in front).
    pub size_m: [f64; 3],
    /// Where its centre stands on the table, x and y in the base frame, metres.
    pub xy: [f64; 2],
    /// Its turn about the vertical, degrees.
    pub yaw_deg: f64,
    /// Its colour, sRGB 0–1.
    pub rgb: [f64; 3],
}

/// One primitive of a prop, in the prop's frame (origin on the table under its centre).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PropGeom {
    /// MuJoCo geom type.
    pub shape: &'static str,
    /// MuJoCo `size`.
    pub size: [f64; 3],
    /// Centre in the prop's frame.
    pub pos: [f64; 3],
    /// Turn about the prop's y axis, radians (a lens along x, a leaning screen).
    pub pitch: f64,
}

impl SceneProp {
    /// Its primitives.
    pub fn geoms(&self) -> Vec<PropGeom> {
        let [l, w, h] = self.size_m;
        let upright = |shape, size: [f64; 3], pos| PropGeom {
            shape,
            size,
            pos,
            pitch: 0.0,
        };
        match self.kind {
            PropKind::Box => vec![upright(
                "box",
                [l / 2.0, w / 2.0, h / 2.0],
                [0.0, 0.0, h / 2.0],
            )],
            PropKind::Fruit => vec![upright(
                "ellipsoid",
                [l / 2.0, w / 2.0, h / 2.0],
                [0.0, 0.0, h / 2.0],
            )],
            PropKind::Camera => {
                let lens = (0.3 * h.min(w), 0.15 * l);
                vec![
                    upright("box", [l / 2.0, w / 2.0, h / 2.0], [0.0, 0.0, h / 2.0]),
                    PropGeom {
                        shape: "cylinder",
                        size: [lens.0, lens.1, 0.0],
                        pos: [l / 2.0 + lens.1, 0.0, h / 2.0],
                        pitch: std::f64::consts::FRAC_PI_2,
                    },
                ]
            }
            PropKind::Laptop => {
                let (base, screen) = LAPTOP_SLABS_M;
                let lean = SCREEN_LEAN_DEG.to_radians();
                vec![
                    upright(
                        "box",
                        [l / 2.0, w / 2.0, base / 2.0],
                        [0.0, 0.0, base / 2.0],
                    ),
                    PropGeom {
                        shape: "box",
                        size: [screen / 2.0, w / 2.0, h / 2.0],
                        pos: [
                            -l / 2.0 - lean.sin() * h / 2.0,
                            0.0,
                            base + lean.cos() * h / 2.0,
                        ],
                        pitch: -lean,
                    },
                ]
            }
        }
    }

    /// The radius of the circle about its centre that holds its footprint, metres.
    pub fn footprint_radius(&self) -> f64 {
        let [l, w, h] = self.size_m;
        let reach = match self.kind {
            PropKind::Camera => l / 2.0 + 0.3 * l,
            PropKind::Laptop => l / 2.0 + SCREEN_LEAN_DEG.to_radians().sin() * h + LAPTOP_SLABS_M.1,
            PropKind::Box | PropKind::Fruit => l / 2.0,
        };
        reach.hypot(w / 2.0)
    }

    /// Its free body resting on a table top at `top_z`.
    pub fn body(&self, top_z: f64) -> Element {
        let half_yaw = self.yaw_deg.to_radians() / 2.0;
        let mut body = Element::new("body")
            .attr("name", &self.id)
            .attr_vec("pos", &[self.xy[0], self.xy[1], top_z])
            .attr_vec("quat", &[half_yaw.cos(), 0.0, 0.0, half_yaw.sin()])
            .child(Element::new("freejoint").attr("name", format!("{}_free", self.id)));
        for (k, g) in self.geoms().iter().enumerate() {
            let half = g.pitch / 2.0;
            body.push(
                Element::new("geom")
                    .attr("name", format!("{}_g{k}", self.id))
                    .attr("type", g.shape)
                    .attr_vec("size", &g.size[..size_len(g.shape)])
                    .attr_vec("pos", &g.pos)
                    .attr_vec("quat", &[half.cos(), 0.0, half.sin(), 0.0])
                    .attr_vec("rgba", &[self.rgb[0], self.rgb[1], self.rgb[2], 1.0])
                    .attr("friction", "0.8 0.005 0.0001")
                    .attr("density", 300.0)
                    .attr("group", 1),
            );
        }
        body
    }

    /// Checks the prop against the table; on failure the field (under `props[i]`) and why.
    pub fn check(&self, i: usize, table: &Table) -> Result<(), (String, String)> {
        let field = |f: &str| format!("props[{i}].{f}");
        let (lo, hi) = PROP_SIZE_M;
        if let Some(s) = self.size_m.iter().find(|s| !(**s >= lo && **s <= hi)) {
            return Err((field("size_m"), format!("{s} m is outside {lo} to {hi} m")));
        }
        if let Some(c) = self.rgb.iter().find(|c| !(**c >= 0.0 && **c <= 1.0)) {
            return Err((field("rgb"), format!("{c} is outside 0 to 1")));
        }
        if !self.yaw_deg.is_finite() {
            return Err((field("yaw_deg"), "it is not finite".into()));
        }
        let on_table = (0..2).all(|k| (self.xy[k] - table.centre_xy[k]).abs() <= table.half_xy[k]);
        if !on_table {
            return Err((
                field("xy"),
                format!(
                    "{:?} is off the table (x {} ± {}, y {} ± {} m)",
                    self.xy,
                    table.centre_xy[0],
                    table.half_xy[0],
                    table.centre_xy[1],
                    table.half_xy[1]
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::TABLE;

    fn prop(kind: PropKind) -> SceneProp {
        SceneProp {
            id: "p1".into(),
            kind,
            size_m: [0.2, 0.1, 0.15],
            xy: [0.6, 0.0],
            yaw_deg: 30.0,
            rgb: [0.5, 0.2, 0.1],
        }
    }

    #[test]
    fn each_kind_stands_on_the_table_within_its_footprint() {
        for kind in [
            PropKind::Box,
            PropKind::Fruit,
            PropKind::Camera,
            PropKind::Laptop,
        ] {
            let p = prop(kind);
            let r = p.footprint_radius();
            for g in p.geoms() {
                let (along, across) = match g.shape {
                    "cylinder" => (g.size[1], g.size[0]),
                    _ => (
                        g.size[0] * g.pitch.cos().abs() + g.size[2] * g.pitch.sin().abs(),
                        g.size[1],
                    ),
                };
                let reach = (g.pos[0].abs() + along).hypot(across);
                assert!(reach <= r + 1e-9, "{kind:?}: {reach} beyond {r}");
                assert!(g.pos[2] > 0.0, "{kind:?} is above the table");
            }
            p.check(0, &TABLE).unwrap();
        }
    }

    #[test]
    fn a_prop_off_the_table_or_too_big_names_its_field() {
        let mut p = prop(PropKind::Box);
        p.xy = [2.0, 0.0];
        assert_eq!(p.check(3, &TABLE).unwrap_err().0, "props[3].xy");
        let mut p = prop(PropKind::Fruit);
        p.size_m[2] = 0.9;
        assert_eq!(p.check(0, &TABLE).unwrap_err().0, "props[0].size_m");
    }
}
