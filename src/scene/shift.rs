//! What a robustness-suite scene records of its shift: the factor, the level and the values
//! ([`Perturbation`], a scene file's `perturbation` block). The shifts themselves, and their
//! values per level, are [`super::perturb`]'s, which nothing that makes training data imports.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The strongest level; level 0 is the clean scene.
pub const LEVELS: u8 = 3;

/// One kind of shift.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Factor {
    /// Table tops outside the training finishes.
    Table,
    /// Light intensity and the key light's elevation.
    Light,
    /// The camera elsewhere, the robot told where.
    Viewpoint,
    /// The camera off where the robot believes.
    Calibration,
    /// A worse depth sensor.
    Depth,
    /// Objects' colours shifted within their names, and glossier.
    ObjectLook,
    /// More objects, closer together.
    Clutter,
    /// The table higher or lower, the robot where it is.
    TableHeight,
    /// Instructions in held-out words and sentence shapes.
    Wording,
    /// Things of categories the pipeline does not grasp on the table.
    Distractors,
    /// The target partly hidden behind a box.
    Occlusion,
}

impl Factor {
    /// Every factor built so far, in the suite's order.
    pub const ALL: [Factor; 11] = [
        Factor::Table,
        Factor::Light,
        Factor::Viewpoint,
        Factor::Calibration,
        Factor::Depth,
        Factor::ObjectLook,
        Factor::Clutter,
        Factor::TableHeight,
        Factor::Wording,
        Factor::Distractors,
        Factor::Occlusion,
    ];

    /// The name in scene files, folders and tables.
    pub fn name(self) -> &'static str {
        match self {
            Factor::Table => "table",
            Factor::Light => "light",
            Factor::Viewpoint => "viewpoint",
            Factor::Calibration => "calibration",
            Factor::Depth => "depth",
            Factor::ObjectLook => "object-look",
            Factor::Clutter => "clutter",
            Factor::TableHeight => "table-height",
            Factor::Wording => "wording",
            Factor::Distractors => "distractors",
            Factor::Occlusion => "occlusion",
        }
    }

    /// The factor called `name`.
    pub fn named(name: &str) -> Option<Factor> {
        Factor::ALL.into_iter().find(|f| f.name() == name)
    }
}

/// What a perturbed scene records of its shift: the factor, the level and every value the
/// level drew (named, in the units their names end with).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Perturbation {
    /// The factor.
    pub factor: Factor,
    /// 1–[`LEVELS`].
    pub level: u8,
    /// Every perturbed value.
    pub values: BTreeMap<String, f64>,
}

impl Perturbation {
    /// Checks the level and the values; on failure the field and the reason.
    pub fn validate(&self) -> Result<(), (String, String)> {
        if !(1..=LEVELS).contains(&self.level) {
            return Err((
                "perturbation.level".into(),
                format!(
                    "level {} is not 1 to {LEVELS} (level 0 is the clean scene, without a perturbation)",
                    self.level
                ),
            ));
        }
        match self.values.iter().find(|(_, v)| !v.is_finite()) {
            Some((name, v)) => Err((
                format!("perturbation.values.{name}"),
                format!("{v} is not finite"),
            )),
            None => Ok(()),
        }
    }
}
