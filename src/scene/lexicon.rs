//! The committed word lexicon, `scenes/wording-lexicon.json`: colour words, nouns and size
//! adjectives from two public lexicons (the CSS colour list and WordNet 3.1), each slot split
//! once by a fixed rule into a training half and a held-out half. The file records its sources
//! and its rule (`scripts/wording_lexicon.py` writes it).
//!
//! The held-out half belongs to the robustness suite's `wording` factor ([`super::reword`]);
//! what makes training text gets only [`Lexicon::training`], which leaves out every training
//! word that contains a held-out one (WordNet's "toby fillpot jug" says "toby").

use serde::Deserialize;
use std::collections::BTreeMap;

/// The committed lexicon (its sources, its rule and both halves).
const LEXICON: &str = include_str!("../../scenes/wording-lexicon.json");

/// One slot's words, split by the lexicon's rule.
#[derive(Clone, Debug, Deserialize)]
pub struct Halves {
    /// Words training may use.
    pub training: Vec<String>,
    /// Words only the suite uses.
    pub held_out: Vec<String>,
}

/// The lexicon file.
#[derive(Clone, Debug, Deserialize)]
pub struct Lexicon {
    /// Colour words per colour name.
    pub colours: BTreeMap<String, Halves>,
    /// Nouns per category.
    pub nouns: BTreeMap<String, Halves>,
    /// Adjectives per plain size word (`big`, `small`, `tall`, `short`).
    pub sizes: BTreeMap<String, Halves>,
    /// The rule that split them.
    pub rule: String,
    /// The packages the words came from.
    pub sources: Vec<BTreeMap<String, String>>,
    /// The CSS RGB of the colour words the CSS list has.
    pub css_rgb: BTreeMap<String, [u8; 3]>,
}

/// The training half of the lexicon: per slot (a colour name, a category, a plain size word),
/// the words training text may say for it.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TrainingWords {
    /// Colour words per colour name.
    pub colours: BTreeMap<String, Vec<String>>,
    /// Nouns per category name.
    pub nouns: BTreeMap<String, Vec<String>>,
    /// Adjectives per plain size word.
    pub sizes: BTreeMap<String, Vec<String>>,
}

impl Lexicon {
    /// The committed lexicon.
    pub fn committed() -> Lexicon {
        serde_json::from_str(LEXICON)
            .expect("scenes/wording-lexicon.json parses (tests/wording.rs checks it)")
    }

    /// Every held-out word and phrase, each once, sorted.
    pub fn held_out(&self) -> Vec<&str> {
        let mut words: Vec<&str> = [&self.colours, &self.nouns, &self.sizes]
            .into_iter()
            .flat_map(|group| group.values())
            .flat_map(|h| h.held_out.iter().map(String::as_str))
            .collect();
        words.sort_unstable();
        words.dedup();
        words
    }

    /// The training half, without the training words that contain a held-out word.
    pub fn training(&self) -> TrainingWords {
        let held = self.held_out();
        let clean = |group: &BTreeMap<String, Halves>| -> BTreeMap<String, Vec<String>> {
            group
                .iter()
                .map(|(slot, h)| {
                    let words = h
                        .training
                        .iter()
                        .filter(|w| !held.iter().any(|x| contains_words(w, x)))
                        .cloned()
                        .collect();
                    (slot.clone(), words)
                })
                .collect()
        };
        TrainingWords {
            colours: clean(&self.colours),
            nouns: clean(&self.nouns),
            sizes: clean(&self.sizes),
        }
    }
}

/// Whether `phrase` stands in `text` as whole words (words split at spaces and hyphens).
pub fn contains_words(text: &str, phrase: &str) -> bool {
    let split = |s: &str| -> Vec<String> {
        s.to_lowercase()
            .split([' ', '-'])
            .filter(|w| !w.is_empty())
            .map(String::from)
            .collect()
    };
    let (text, phrase) = (split(text), split(phrase));
    !phrase.is_empty() && text.windows(phrase.len()).any(|w| w == phrase.as_slice())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_training_half_leaves_out_words_that_say_a_held_out_one() {
        let lexicon = Lexicon::committed();
        let training = lexicon.training();
        let mugs = &training.nouns["mug"];
        assert!(!mugs.iter().any(|w| w == "toby fillpot jug"), "{mugs:?}");
        assert!(training.nouns["bottle"].iter().any(|w| w == "carafe"));
        let held = lexicon.held_out();
        for words in [&training.colours, &training.nouns, &training.sizes]
            .into_iter()
            .flat_map(|g| g.values())
        {
            for w in words {
                assert!(!held.iter().any(|h| contains_words(w, h)), "{w}");
            }
        }
    }

    #[test]
    fn whole_words_are_whole_words() {
        assert!(contains_words("the toby fillpot jug", "toby"));
        assert!(contains_words("a sky-blue mug", "sky blue"));
        assert!(!contains_words("a stein", "tin"));
        assert!(!contains_words("anything", ""));
    }
}
