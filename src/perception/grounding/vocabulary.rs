//! Whether an instruction asks for anything in view at all — the gate every grounder passes an
//! instruction through before it chooses (so that "the laptop" is a recorded `no_match`, not
//! the nearest mug).
//!
//! The expression is compared by MiniLM sentence similarity with "a mug", "a cup", … for the
//! categories the proposals found, and with the same for the library's categories not in view
//! and for [`OTHER_THINGS`], common household objects (COCO's object names, less those that
//! are the library's or its synonyms). When something not in view reads closer, nothing
//! matches. Text with no letters or digits at all matches nothing either.
//!
//! When the bare nouns say no and the expression has colour words, the closest few things on
//! either side are named again with each of them ("a glass bottle" beside "a glass vase"):
//! against bare nouns a colour word could outweigh the thing it names, so that "the bowl right
//! of the glass bottle" read closer to "a wine glass" than to "a bowl".

use crate::objects::{COLOUR_NAMES, Category};
use crate::scene::wording::{colour_words, nouns};

/// Things a person might ask a tabletop robot for that the library does not have.
pub const OTHER_THINGS: [&str; 36] = [
    "laptop",
    "phone",
    "book",
    "keyboard",
    "computer mouse",
    "remote control",
    "scissors",
    "banana",
    "apple",
    "sandwich",
    "pizza",
    "donut",
    "cake",
    "spoon",
    "fork",
    "knife",
    "plate",
    "vase",
    "clock",
    "teddy bear",
    "toothbrush",
    "umbrella",
    "backpack",
    "handbag",
    "shoe",
    "hat",
    "pen",
    "pencil",
    "box",
    "towel",
    "sponge",
    "toy car",
    "ball",
    "wine glass",
    "chair",
    "potted plant",
];

/// The things the gate compares an expression with, given the categories in view: the nouns
/// of things in view and of things not in view.
pub fn gate_nouns(in_view: &[Category]) -> (Vec<&'static str>, Vec<&'static str>) {
    let (mut seen, mut unseen) = (Vec::new(), Vec::new());
    for c in Category::ALL {
        let side = if in_view.contains(&c) {
            &mut seen
        } else {
            &mut unseen
        };
        side.extend(nouns(c));
    }
    unseen.extend(OTHER_THINGS);
    (seen, unseen)
}

/// The library's colour words that `text` uses, in the library's order.
pub fn colour_words_in(text: &str) -> Vec<&'static str> {
    let words: Vec<String> = text
        .split(|c: char| !c.is_alphanumeric())
        .map(str::to_lowercase)
        .collect();
    COLOUR_NAMES
        .iter()
        .flat_map(|c| colour_words(c))
        .filter(|w| words.iter().any(|t| t == w))
        .collect()
}

/// "a mug", "an apple".
pub fn with_article(noun: &str) -> String {
    let article = if noun.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    format!("{article} {noun}")
}

/// Whether `text` has any word at all (a letter or a digit in any script).
pub fn has_words(text: &str) -> bool {
    text.chars().any(char::is_alphanumeric)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gate_sorts_phrases_by_what_is_in_view() {
        let (seen, unseen) = gate_nouns(&[Category::Mug]);
        assert!(seen.contains(&"cup"), "{seen:?}");
        assert!(unseen.contains(&"bowl"));
        assert!(unseen.contains(&"laptop"));
        assert_eq!(with_article("apple"), "an apple");
        assert_eq!(
            colour_words_in("Give me the Red cup, not the glass one"),
            ["red", "glass"]
        );
        assert!(colour_words_in("the redder mug").is_empty());
        assert!(!has_words("🍎 🍎 !!"));
        assert!(has_words("Gib mir die Tasse"));
    }
}
