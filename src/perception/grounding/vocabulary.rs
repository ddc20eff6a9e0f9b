//! Whether an instruction asks for anything in view at all — the gate every grounder passes an
//! instruction through before it chooses (so that "the laptop" is a recorded `no_match`, not
//! the nearest mug).
//!
//! The expression is compared by MiniLM sentence similarity with "a mug", "a cup", … for the
//! categories the proposals found, and with the same for the library's categories not in view
//! and for [`OTHER_THINGS`], common household objects (COCO's object names, less those that
//! are the library's or its synonyms). When something not in view reads closer, nothing
//! matches. Text with no letters or digits at all matches nothing either.

use crate::objects::Category;
use crate::scene::wording::nouns;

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

/// What the gate compares an expression with, given the categories in view: the phrases of
/// things in view and of things not in view.
pub fn gate_phrases(in_view: &[Category]) -> (Vec<String>, Vec<String>) {
    let phrase = |noun: &str| {
        let article = if noun.starts_with(['a', 'e', 'i', 'o', 'u']) {
            "an"
        } else {
            "a"
        };
        format!("{article} {noun}")
    };
    let (mut seen, mut unseen) = (Vec::new(), Vec::new());
    for c in Category::ALL {
        let side = if in_view.contains(&c) {
            &mut seen
        } else {
            &mut unseen
        };
        side.extend(nouns(c).iter().map(|n| phrase(n)));
    }
    unseen.extend(OTHER_THINGS.iter().map(|n| phrase(n)));
    (seen, unseen)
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
        let (seen, unseen) = gate_phrases(&[Category::Mug]);
        assert!(seen.contains(&"a cup".to_string()), "{seen:?}");
        assert!(unseen.contains(&"a bowl".to_string()));
        assert!(unseen.contains(&"a laptop".to_string()));
        assert!(unseen.contains(&"an apple".to_string()));
        assert!(!has_words("🍎 🍎 !!"));
        assert!(has_words("Gib mir die Tasse"));
    }
}
