//! Simple props for the default world: shapes with known geometry that show what the camera and
//! the depth model do (an opaque box, ball and can, and a glass cylinder).

use super::mjcf::Element;
use super::world::{TABLE, WorldBuilder};

/// One prop: a free body with a single primitive geom resting on the table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prop {
    /// Body (and geom) name.
    pub name: &'static str,
    /// MuJoCo geom type: box, sphere or cylinder.
    pub shape: &'static str,
    /// MuJoCo `size` (half extents, radius, radius + half height).
    pub size: [f64; 3],
    /// Centre on the table, x and y.
    pub xy: [f64; 2],
    /// Colour; alpha below 1 is glass.
    pub rgba: [f64; 4],
}

impl Prop {
    /// Height of the prop's centre above the table top when it rests upright.
    pub fn half_height(&self) -> f64 {
        match self.shape {
            "sphere" => self.size[0],
            "cylinder" => self.size[1],
            _ => self.size[2],
        }
    }

    /// The prop's free body, resting on the table.
    pub fn body(&self) -> Element {
        let z = TABLE.top_z + self.half_height();
        Element::new("body")
            .attr("name", self.name)
            .attr_vec("pos", &[self.xy[0], self.xy[1], z])
            .child(Element::new("freejoint").attr("name", format!("{}_free", self.name)))
            .child(
                Element::new("geom")
                    .attr("name", self.name)
                    .attr("type", self.shape)
                    .attr_vec("size", &self.size[..size_len(self.shape)])
                    .attr_vec("rgba", &self.rgba)
                    .attr("mass", 0.2),
            )
    }
}

/// How many numbers MuJoCo's `size` takes for a geom of `shape`.
pub fn size_len(shape: &str) -> usize {
    match shape {
        "sphere" => 1,
        "cylinder" => 2,
        _ => 3,
    }
}

/// The default world's props, spread over the near half of the table.
pub const DEFAULT_PROPS: [Prop; 4] = [
    Prop {
        name: "red_box",
        shape: "box",
        size: [0.04, 0.03, 0.03],
        xy: [0.62, 0.18],
        rgba: [0.8, 0.15, 0.12, 1.0],
    },
    Prop {
        name: "blue_ball",
        shape: "sphere",
        size: [0.035, 0.0, 0.0],
        xy: [0.70, -0.05],
        rgba: [0.15, 0.3, 0.8, 1.0],
    },
    Prop {
        name: "green_can",
        shape: "cylinder",
        size: [0.033, 0.06, 0.0],
        xy: [0.80, 0.10],
        rgba: [0.2, 0.6, 0.25, 1.0],
    },
    Prop {
        name: "glass",
        shape: "cylinder",
        size: [0.035, 0.08, 0.0],
        xy: [0.66, -0.22],
        rgba: [0.8, 0.9, 1.0, 0.25],
    },
];

/// Adds the default props to a world.
pub fn add_default_props(builder: &mut WorldBuilder) {
    for p in &DEFAULT_PROPS {
        builder.add_body(p.body());
    }
}
