//! Training text in more of a person's words: an instruction of the generator said again with
//! the training half of the committed lexicon ([`crate::scene::lexicon::Lexicon::training`])
//! for its colour words, nouns and plain size words, in sentence shapes of this file's own,
//! sometimes with a relative clause before its relation ("the mug that is behind the bowl") or
//! a filler in front ("Um, …"). What it says is decided by the instruction's parts, so the
//! target stays the resolver's.
//!
//! None of it is the robustness suite's: the held-out half of the lexicon and the suite's
//! sentence shapes never reach this file (`tests/layers.rs`), and `tests/wording.rs` checks
//! that no paraphrase says a held-out word or has a held-out shape.

use crate::scene::Instruction;
use crate::scene::lexicon::{Lexicon, TrainingWords};
use crate::scene::wording::{
    PREFIXES, WordSlot, article_for, relation_openings, slot_swaps, split_phrase, swap_whole_words,
};
use rand::Rng;
use rand::seq::IndexedRandom;

/// Sentence shapes of the training paraphrases: text before and after the object phrase.
pub const TRAINING_SHAPES: [(&str, &str); 10] = [
    ("Pick up ", ""),
    ("Grab ", ""),
    ("Take ", ""),
    ("I want ", ""),
    ("Hand me ", ""),
    ("Give ", " to me"),
    ("Please pass ", ""),
    ("Can you hand me ", "?"),
    ("Robot, give me ", ""),
    ("Let me have ", ""),
];
/// Fillers a person says first.
pub const FILLERS: [&str; 4] = ["Um, ", "Okay, ", "Hey robot, ", "So, "];
/// Relative clauses put before a relation phrase.
pub const RELATIVES: [&str; 3] = ["that is ", "which is ", "sitting "];
/// Chance that a slot (a colour name, a category, a plain size) is said in a training word.
pub const WORD_SWAP: f64 = 0.5;
/// Chance of one of [`TRAINING_SHAPES`] rather than one of the generator's prefixes.
pub const OWN_SHAPE: f64 = 0.7;
/// Chance of a relative clause where the instruction has a relation.
pub const RELATIVE_SHARE: f64 = 0.4;
/// Chance of a filler.
pub const FILLER_SHARE: f64 = 0.15;

/// Says the generator's instructions again in the training half's words.
#[derive(Clone, Debug)]
pub struct Paraphraser {
    words: TrainingWords,
}

impl Paraphraser {
    /// With the committed lexicon's training half.
    pub fn committed() -> Paraphraser {
        Paraphraser {
            words: Lexicon::committed().training(),
        }
    }

    /// `instruction`, one the generator wrote, said again.
    pub fn paraphrase<R: Rng>(&self, instruction: &Instruction, rng: &mut R) -> String {
        let (article, phrase) = split_phrase(&instruction.text);
        let swaps = slot_swaps(|slot, name| {
            let group = match slot {
                WordSlot::Colour => &self.words.colours,
                WordSlot::Noun => &self.words.nouns,
                WordSlot::Size => &self.words.sizes,
            };
            draw(rng, group.get(name))
        });
        let mut phrase = swap_whole_words(&phrase, &swaps, |_| ());
        if instruction.parts.relation.is_some() && rng.random_bool(RELATIVE_SHARE) {
            let relative = *RELATIVES.choose(rng).expect("relatives");
            phrase = with_relative(&phrase, relative);
        }
        let article = article_for(article, &phrase);
        let (start, end) = if rng.random_bool(OWN_SHAPE) {
            *TRAINING_SHAPES.choose(rng).expect("shapes")
        } else {
            *PREFIXES.choose(rng).expect("prefixes")
        };
        let text = format!("{start}{article} {phrase}{end}");
        if rng.random_bool(FILLER_SHARE) {
            let filler = *FILLERS.choose(rng).expect("fillers");
            format!("{filler}{}", lower_first(&text))
        } else {
            text
        }
    }
}

/// With [`WORD_SWAP`]'s chance, one of `words`.
fn draw<R: Rng>(rng: &mut R, words: Option<&Vec<String>>) -> Option<String> {
    if !rng.random_bool(WORD_SWAP) {
        return None;
    }
    words.and_then(|w| w.choose(rng).cloned())
}

/// `phrase` with `relative` put before its first relation phrase ("mug behind the bowl" →
/// "mug that is behind the bowl").
fn with_relative(phrase: &str, relative: &str) -> String {
    let padded = format!(" {phrase} ");
    relation_openings()
        .into_iter()
        .filter_map(|opening| padded.find(&format!(" {opening} the ")))
        .min()
        .map(|at| format!("{}{relative}{}", &padded[1..=at], &padded[at + 1..]))
        .map(|s| s.trim_end().to_string())
        .unwrap_or_else(|| phrase.to_string())
}

fn lower_first(text: &str) -> String {
    let mut chars = text.chars();
    match chars.next() {
        Some(c) => c.to_lowercase().chain(chars).collect(),
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objects::Category;
    use crate::scene::file::InstructionType;
    use crate::scene::parts::{Anchor, Parts, Relation, RelationWord};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn relation_instruction(text: &str) -> Instruction {
        let mut parts = Parts::category(Category::Mug);
        parts.relation = Some(Relation {
            word: RelationWord::Behind,
            anchors: vec![Anchor {
                category: Category::Bowl,
                attribute: None,
            }],
        });
        Instruction {
            id: "i01".into(),
            text: text.into(),
            target: "o1".into(),
            kind: InstructionType::D,
            parts,
        }
    }

    #[test]
    fn a_relative_clause_goes_before_the_relation() {
        assert_eq!(
            with_relative("red mug behind the bowl", "that is "),
            "red mug that is behind the bowl"
        );
        assert_eq!(
            with_relative("mug to the left of the big bowl", "which is "),
            "mug which is to the left of the big bowl"
        );
        assert_eq!(
            with_relative("mug on the far left", "that is "),
            "mug on the far left"
        );
    }

    #[test]
    fn paraphrases_vary_and_keep_what_decides_the_target() {
        let p = Paraphraser::committed();
        let ins = relation_instruction("Hand the red mug behind the big bowl to me");
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let texts: Vec<String> = (0..200).map(|_| p.paraphrase(&ins, &mut rng)).collect();
        assert!(texts.iter().all(|t| t.contains("behind the ")), "{texts:?}");
        assert!(texts.iter().any(|t| t.contains(" that is behind ")));
        assert!(texts.iter().any(|t| !t.contains(" bowl")), "nouns swapped");
        assert!(
            texts.iter().any(|t| !t.contains(" red ")),
            "colours swapped"
        );
        assert!(texts.iter().any(|t| t.starts_with("Um, ")));
        let same = ChaCha8Rng::seed_from_u64(1);
        let mut again = same;
        assert_eq!(p.paraphrase(&ins, &mut again), texts[0]);
    }
}
