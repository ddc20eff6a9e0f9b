//! The object categories and their symmetry.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Category priors for the parts a size estimate cannot show (metres): a bottle's neck…
pub const NECK_DIAMETER_PRIOR: f64 = 0.026;
/// …the wall thickness at a rim…
pub const RIM_THICKNESS_PRIOR: f64 = 0.005;
/// …and a mug handle's bar.
pub const HANDLE_BAR_PRIOR: f64 = 0.010;

/// A category of the object library (the paper's three plus NOCS's can).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Category {
    /// Bottles: body, shoulder, neck.
    Bottle,
    /// Bowls: hollow, open top, a foot.
    Bowl,
    /// Mugs: hollow cylinder with a handle.
    Mug,
    /// Cans: closed cylinders.
    Can,
}

impl Category {
    /// Every category, in a fixed order.
    pub const ALL: [Category; 4] = [
        Category::Bottle,
        Category::Bowl,
        Category::Mug,
        Category::Can,
    ];

    /// The category's name as files and instructions write it.
    pub fn name(self) -> &'static str {
        match self {
            Category::Bottle => "bottle",
            Category::Bowl => "bowl",
            Category::Mug => "mug",
            Category::Can => "can",
        }
    }

    /// The symmetry of the category's shape (DESIGN.md: a mug is symmetric only when its
    /// handle is not visible, which the perception stage decides per view).
    pub fn symmetry(self) -> Symmetry {
        match self {
            Category::Mug => Symmetry::None,
            _ => Symmetry::AboutY,
        }
    }
}

impl fmt::Display for Category {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Category {
    type Err = String;
    fn from_str(s: &str) -> Result<Category, String> {
        Category::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| format!("unknown category `{s}` (known: bottle, bowl, mug, can)"))
    }
}

/// Rotational symmetry of a shape in its canonical frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Symmetry {
    /// Unchanged by any rotation about the canonical y axis.
    AboutY,
    /// No rotational symmetry.
    None,
}
