//! Colours, materials and patterns: one vocabulary shared with the instructions.

use serde::{Deserialize, Serialize};

/// The colour vocabulary with a representative sRGB value each.
pub const COLOURS: [(&str, [f64; 3]); 11] = [
    ("red", [0.80, 0.12, 0.10]),
    ("orange", [0.93, 0.47, 0.10]),
    ("yellow", [0.93, 0.82, 0.15]),
    ("green", [0.18, 0.58, 0.22]),
    ("blue", [0.14, 0.30, 0.78]),
    ("purple", [0.50, 0.22, 0.62]),
    ("pink", [0.94, 0.55, 0.70]),
    ("white", [0.92, 0.92, 0.90]),
    ("black", [0.08, 0.08, 0.09]),
    ("gray", [0.50, 0.50, 0.52]),
    ("brown", [0.45, 0.28, 0.14]),
];

/// CIELAB (D65) of an sRGB colour (0–1 per channel): a space in which distances follow the
/// differences people see better than RGB's do. The suite's colour shifts and the colour namer
/// both judge names in it.
pub fn to_lab(rgb: [f64; 3]) -> [f64; 3] {
    let linear = rgb.map(|c| {
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    });
    let [r, g, b] = linear;
    let xyz = [
        (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047,
        0.2126 * r + 0.7152 * g + 0.0722 * b,
        (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883,
    ];
    let f = xyz.map(|t| {
        if t > 0.008856 {
            t.cbrt()
        } else {
            7.787 * t + 16.0 / 116.0
        }
    });
    [
        116.0 * f[1] - 16.0,
        500.0 * (f[0] - f[1]),
        200.0 * (f[1] - f[2]),
    ]
}

/// The CIE 1976 colour difference ΔE*ab of two CIELAB colours.
pub fn delta_e(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
}

/// The colour name of clear glass.
pub const TRANSPARENT: &str = "transparent";

/// Every colour name an object can have: [`COLOURS`] in order, then [`TRANSPARENT`] (the
/// classes of a colour prediction).
pub const COLOUR_NAMES: [&str; 12] = [
    COLOURS[0].0,
    COLOURS[1].0,
    COLOURS[2].0,
    COLOURS[3].0,
    COLOURS[4].0,
    COLOURS[5].0,
    COLOURS[6].0,
    COLOURS[7].0,
    COLOURS[8].0,
    COLOURS[9].0,
    COLOURS[10].0,
    TRANSPARENT,
];

/// The index of `name` in [`COLOUR_NAMES`].
pub fn colour_index(name: &str) -> Option<usize> {
    COLOUR_NAMES.iter().position(|n| *n == name)
}

/// A named colour.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Colour {
    /// A word from [`COLOURS`] (or "transparent" for clear glass).
    pub name: String,
    /// Linear RGBA in 0–1; alpha < 1 is see-through.
    pub rgba: [f64; 4],
}

/// An instance's look where a scene changes it (the robustness suite's `object-look`): its
/// main colour and how glossy it is, in place of the library's.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectLook {
    /// The main colour, RGB 0–1, in place of the palette's (a pattern's second colour stays).
    pub rgb: [f64; 3],
    /// Specular reflectance 0–1 (MuJoCo's default is 0.5).
    pub specular: f64,
    /// Shininess 0–1, the highlight's sharpness (MuJoCo's default is 0.5).
    pub shininess: f64,
    /// A printed label round the body; absent, none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<Label>,
}

/// A printed label: a band of another colour round an object's body.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Label {
    /// Its colour, RGB 0–1.
    pub rgb: [f64; 3],
    /// Its middle's height above the object's bottom, a fraction of the object's height.
    pub centre: f64,
    /// Its height, a fraction of the object's height.
    pub height: f64,
}

/// The first of `named` outside 0–1, as a field and a reason.
fn within_unit(named: &[(&str, f64)]) -> Result<(), (String, String)> {
    match named.iter().find(|(_, v)| !(0.0..=1.0).contains(v)) {
        Some((name, v)) => Err((name.to_string(), format!("{v} is outside 0 to 1"))),
        None => Ok(()),
    }
}

impl ObjectLook {
    /// Checks every number; on failure the field and the reason.
    pub fn check(&self) -> Result<(), (String, String)> {
        let named = [
            ("rgb[0]", self.rgb[0]),
            ("rgb[1]", self.rgb[1]),
            ("rgb[2]", self.rgb[2]),
            ("specular", self.specular),
            ("shininess", self.shininess),
        ];
        within_unit(&named)?;
        let Some(label) = &self.label else {
            return Ok(());
        };
        let parts = [
            ("label.rgb[0]", label.rgb[0]),
            ("label.rgb[1]", label.rgb[1]),
            ("label.rgb[2]", label.rgb[2]),
            ("label.centre", label.centre),
            ("label.height", label.height),
        ];
        within_unit(&parts)?;
        if label.centre - label.height / 2.0 < 0.0 || label.centre + label.height / 2.0 > 1.0 {
            return Err((
                "label.height".into(),
                format!(
                    "a label {} high about {} runs off the object: keep centre ± height/2 within 0 to 1",
                    label.height, label.centre
                ),
            ));
        }
        Ok(())
    }
}

/// What an object is made of; sets friction and whether it is see-through.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Material {
    /// Glazed ceramic (mugs, bowls).
    Ceramic,
    /// Clear glass.
    Glass,
    /// Plastic.
    Plastic,
    /// Painted metal (cans).
    Metal,
}

impl Material {
    /// Sliding friction coefficient against the gripper pads and the table: a property of the
    /// material, the same for every object made of it.
    pub fn friction(self) -> f64 {
        match self {
            Material::Ceramic => 0.8,
            Material::Glass => 0.7,
            Material::Plastic => 0.9,
            Material::Metal => 0.7,
        }
    }
}

/// How the colour is laid on the surface.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Pattern {
    /// One colour.
    Plain,
    /// The lower part in the main colour, the upper part in `second`, split at `split` of the
    /// height.
    TwoTone {
        /// The upper part's colour.
        second: Colour,
        /// Fraction of the height where the colour changes.
        split: f64,
    },
    /// Horizontal bands of `second` on the main colour.
    Striped {
        /// The stripes' colour.
        second: Colour,
        /// Number of stripes.
        stripes: u32,
    },
}
