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
//! An expression with a relation ("the stapler next to the bowl") names its anchor too, and the
//! anchor alone can make it read closer to the things in view. So the words before the first
//! phrase that introduces an anchor ([`ANCHOR_PHRASES`]; [`subject_phrase`]) pass the same gate
//! on their own. A subject that names no thing ("the one next to the bowl") reads closest to
//! [`GENERIC_THINGS`], and is then left to the whole expression.
//!
//! When the bare nouns say no and the expression has colour words, the closest few things on
//! either side are named again with each of them ("a glass bottle" beside "a glass vase"):
//! against bare nouns a colour word could outweigh the thing it names, so that "the bowl right
//! of the glass bottle" read closer to "a wine glass" than to "a bowl".

use crate::objects::{COLOUR_NAMES, Category};
use crate::scene::lexicon::{Lexicon, TrainingWords};
use crate::scene::wording::colour_words;
use std::sync::OnceLock;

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

/// Phrases that introduce an anchor object: the generator's relation words and others a person
/// uses, each as whole words.
pub const ANCHOR_PHRASES: [&str; 21] = [
    "next to",
    "beside",
    "by",
    "near",
    "close to",
    "closest to",
    "nearest to",
    "behind",
    "in front of",
    "left of",
    "right of",
    "between",
    "beneath",
    "underneath",
    "under",
    "on top of",
    "above",
    "below",
    "alongside",
    "against",
    "opposite",
];

/// What a subject that names no thing reads closest to ("the one", "the thing").
pub const GENERIC_THINGS: [&str; 6] = ["one", "a thing", "an object", "something", "it", "an item"];

/// The words of `text` before the first of [`ANCHOR_PHRASES`] that follows at least one word,
/// as typed; `None` when there is no such phrase.
pub fn subject_phrase(text: &str) -> Option<String> {
    let typed: Vec<&str> = text.split_whitespace().collect();
    let words: Vec<String> = typed
        .iter()
        .map(|w| {
            w.trim_matches(|c: char| !c.is_alphanumeric())
                .to_lowercase()
        })
        .collect();
    let starts_anchor = |i: usize| {
        ANCHOR_PHRASES.iter().any(|phrase| {
            let parts: Vec<&str> = phrase.split(' ').collect();
            words.get(i..i + parts.len()).is_some_and(|w| w == parts)
        })
    };
    (1..words.len())
        .find(|&i| starts_anchor(i))
        .map(|i| typed[..i].join(" "))
}

/// The things the gate compares an expression with, given the categories in view: the nouns
/// of things in view and of things not in view, each category named by `names` (the
/// generator's nouns and the taught nouns the language model reads as the category,
/// `Sentences::category_names`).
pub fn gate_nouns(
    in_view: &[Category],
    mut names: impl FnMut(Category) -> Vec<String>,
) -> (Vec<String>, Vec<String>) {
    let (mut seen, mut unseen) = (Vec::new(), Vec::new());
    for c in Category::ALL {
        let side = if in_view.contains(&c) {
            &mut seen
        } else {
            &mut unseen
        };
        side.extend(names(c));
    }
    unseen.extend(OTHER_THINGS.iter().map(|t| t.to_string()));
    (seen, unseen)
}

/// The lexicon's training-half nouns for `category` (what `dataset::paraphrase` teaches the
/// learned grounder), read once.
pub fn taught_nouns(category: Category) -> &'static [String] {
    static TAUGHT: OnceLock<TrainingWords> = OnceLock::new();
    TAUGHT
        .get_or_init(|| Lexicon::committed().training())
        .nouns
        .get(category.name())
        .map_or(&[], Vec::as_slice)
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
        let generator = |c: Category| {
            crate::scene::wording::nouns(c)
                .iter()
                .map(|n| n.to_string())
                .collect()
        };
        let (seen, unseen) = gate_nouns(&[Category::Mug], generator);
        let has = |side: &[String], w: &str| side.iter().any(|s| s == w);
        assert!(has(&seen, "cup"), "{seen:?}");
        assert!(has(&unseen, "bowl") && has(&unseen, "laptop"));
        assert!(taught_nouns(Category::Bottle).iter().any(|n| n == "carafe"));
        assert_eq!(with_article("apple"), "an apple");
        assert_eq!(
            colour_words_in("Give me the Red cup, not the glass one"),
            ["red", "glass"]
        );
        assert!(colour_words_in("the redder mug").is_empty());
        assert!(!has_words("🍎 🍎 !!"));
        assert!(has_words("Gib mir die Tasse"));
    }

    #[test]
    fn the_subject_is_the_words_before_the_anchor() {
        assert_eq!(
            subject_phrase("Pass me the stapler, next to the bowl").as_deref(),
            Some("Pass me the stapler,")
        );
        assert_eq!(
            subject_phrase("the red mug in front of the can").as_deref(),
            Some("the red mug")
        );
        assert_eq!(
            subject_phrase("Grasp the cup BY the bowl").as_deref(),
            Some("Grasp the cup")
        );
        // "nearest" is a location, not "near"; "to me" has no anchor.
        assert_eq!(subject_phrase("Pick the nearest cup to me"), None);
        assert_eq!(subject_phrase("Behind the bowl"), None);
        assert_eq!(subject_phrase(""), None);
    }
}
