//! What an instruction says, as parts: the category, and maybe an attribute, an absolute
//! location, or a relation to other objects. The resolver and the wording both read these.

use crate::objects::Category;
use serde::{Deserialize, Serialize};

/// A property that singles an object out among those of its category.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Attribute {
    /// A colour word of the library's vocabulary, or `transparent`.
    Colour(String),
    /// The biggest (by volume) of its category in the scene.
    Big,
    /// The smallest.
    Small,
    /// The tallest.
    Tall,
    /// The shortest.
    Short,
}

/// An absolute location among the objects of a category, in the view's table frame
/// (`scene::resolve` defines each).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Location {
    /// Farthest left across the table, as the camera sees it.
    Leftmost,
    /// Farthest right across the table.
    Rightmost,
    /// The median left to right (an odd number of at least three).
    Middle,
    /// Nearest the camera along the table.
    Nearest,
    /// Farthest from the camera along the table.
    Farthest,
}

impl Location {
    /// All of them.
    pub const ALL: [Location; 5] = [
        Location::Leftmost,
        Location::Rightmost,
        Location::Middle,
        Location::Nearest,
        Location::Farthest,
    ];
}

/// A spatial relation to other objects, in the view's table frame (`scene::resolve` defines
/// each).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RelationWord {
    /// Farther along the table than the anchor, within 45° of straight behind it.
    Behind,
    /// Nearer along the table than the anchor, within 45° of straight in front of it.
    InFrontOf,
    /// Left of the anchor across the table, within 45° of straight across.
    LeftOf,
    /// Right of the anchor across the table, within 45° of straight across.
    RightOf,
    /// Close to the anchor on the table, and clearly the closest of its category.
    NextTo,
    /// Between two anchors on the table, near the segment joining them.
    Between,
}

impl RelationWord {
    /// The one-anchor words.
    pub const SINGLE: [RelationWord; 5] = [
        RelationWord::Behind,
        RelationWord::InFrontOf,
        RelationWord::LeftOf,
        RelationWord::RightOf,
        RelationWord::NextTo,
    ];

    /// How many anchors the word takes.
    pub fn anchors(self) -> usize {
        match self {
            RelationWord::Between => 2,
            _ => 1,
        }
    }
}

/// An object a relation refers to: its category and maybe an attribute.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Anchor {
    /// Category.
    pub category: Category,
    /// Attribute, if the category alone is not unique.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attribute: Option<Attribute>,
}

/// A relation and its anchors.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Relation {
    /// The spatial word.
    pub word: RelationWord,
    /// One anchor, or two for `between` (the same anchor twice means "the two …s").
    pub anchors: Vec<Anchor>,
}

/// The parts of an instruction.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parts {
    /// The target's category.
    pub category: Category,
    /// An attribute of the target.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attribute: Option<Attribute>,
    /// An absolute location.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub location: Option<Location>,
    /// A relation to other objects.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relation: Option<Relation>,
}

impl Parts {
    /// Category only.
    pub fn category(category: Category) -> Parts {
        Parts {
            category,
            attribute: None,
            location: None,
            relation: None,
        }
    }

    /// Whether the parts are well formed (at most one of location and relation; the right
    /// number of anchors).
    pub fn check(&self) -> Result<(), String> {
        if self.location.is_some() && self.relation.is_some() {
            return Err("give a location or a relation, not both".into());
        }
        if let Some(r) = &self.relation
            && r.anchors.len() != r.word.anchors()
        {
            return Err(format!(
                "relation {:?} takes {} anchor(s), got {}",
                r.word,
                r.word.anchors(),
                r.anchors.len()
            ));
        }
        Ok(())
    }
}
