//! The robustness suite's `wording` factor: instructions said in words and sentence shapes the
//! generator ([`super::wording`]) never uses, with their parts (and so their targets) unchanged.
//!
//! The words are the held-out half of the committed lexicon ([`super::lexicon`]). Only the suite
//! reads that half: `tests/layers.rs` keeps what makes training data from reaching this file,
//! and `tests/wording.rs` checks that no held-out word is one the generator or the training
//! paraphrases say.
//!
//! Levels: 1, a held-out sentence shape around the generator's phrase; 2, also the colours in
//! held-out words; 3, also the nouns and the plain size words (graded ones, "bigger", stay the
//! generator's: the lexicons have no comparatives of their rarer adjectives).

use super::file::Instruction;
use super::lexicon::{Halves, Lexicon};
use super::wording::{WordSlot, article_for, slot_swaps, split_phrase, swap_whole_words};
use rand::Rng;
use rand::seq::IndexedRandom;

/// Sentence shapes the generator never makes: text before and after the object phrase.
pub const HELD_OUT_SHAPES: [(&str, &str); 8] = [
    ("Could you bring me ", "?"),
    ("I would like ", ", please"),
    ("Fetch ", " for me"),
    ("Can I have ", "?"),
    ("I need ", " over here"),
    ("Would you pass ", " my way?"),
    ("Bring ", " over"),
    ("Get me ", " please"),
];

/// From this level on colours are said in held-out words.
pub const COLOURS_FROM: u8 = 2;
/// From this level on nouns and plain size words are held-out words.
pub const NOUNS_FROM: u8 = 3;

/// What rewording a scene's instructions changed, for its `perturbation` values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Reworded {
    /// Colour words replaced.
    pub colours: usize,
    /// Nouns replaced.
    pub nouns: usize,
    /// Size words replaced.
    pub sizes: usize,
}

/// `instruction`'s text said at `level` (1–3): a held-out shape around its phrase, and from
/// [`COLOURS_FROM`] and [`NOUNS_FROM`] on held-out words, each drawn once per instruction.
pub fn reword<R: Rng>(
    instruction: &Instruction,
    level: u8,
    lexicon: &Lexicon,
    rng: &mut R,
    count: &mut Reworded,
) -> String {
    let (article, phrase) = split_phrase(&instruction.text);
    let swaps = slot_swaps(|slot, name| {
        let (from, group) = match slot {
            WordSlot::Colour => (COLOURS_FROM, &lexicon.colours),
            WordSlot::Noun => (NOUNS_FROM, &lexicon.nouns),
            WordSlot::Size => (NOUNS_FROM, &lexicon.sizes),
        };
        if level >= from {
            draw(rng, group.get(name))
        } else {
            None
        }
    });
    let phrase = swap_whole_words(&phrase, &swaps, |slot| match slot {
        WordSlot::Colour => count.colours += 1,
        WordSlot::Noun => count.nouns += 1,
        WordSlot::Size => count.sizes += 1,
    });
    let article = article_for(article, &phrase);
    let (start, end) = *HELD_OUT_SHAPES.choose(rng).expect("shapes are not empty");
    format!("{start}{article} {phrase}{end}")
}

fn draw<R: Rng>(rng: &mut R, halves: Option<&Halves>) -> Option<String> {
    halves.and_then(|h| h.held_out.choose(rng).cloned())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objects::Category;
    use crate::scene::file::InstructionType;
    use crate::scene::parts::Parts;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn instruction(text: &str) -> Instruction {
        Instruction {
            id: "i01".into(),
            text: text.into(),
            target: "o1".into(),
            kind: InstructionType::B,
            parts: Parts::category(Category::Mug),
        }
    }

    #[test]
    fn each_level_says_more_in_held_out_words() {
        let lexicon = Lexicon::committed();
        let held = lexicon.held_out();
        let ins = instruction("Hand the red mug behind the big bowl to me");
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut count = Reworded::default();
        let one = reword(&ins, 1, &lexicon, &mut rng, &mut count);
        assert!(one.contains("the red mug behind the big bowl"), "{one}");
        assert!(!one.starts_with("Hand "), "{one}");
        let two = reword(&ins, 2, &lexicon, &mut rng, &mut count);
        assert!(!two.contains(" red ") && two.contains(" mug "), "{two}");
        let three = reword(&ins, 3, &lexicon, &mut rng, &mut count);
        assert!(
            !three.contains(" mug ") && !three.contains(" big "),
            "{three}"
        );
        assert_eq!(
            count,
            Reworded {
                colours: 2,
                nouns: 2,
                sizes: 1
            }
        );
        let used = three.trim_end_matches(['?', ' ']);
        assert!(
            held.iter().any(|w| used.contains(&format!(" {w} "))),
            "{three} uses a held-out word"
        );
    }

    #[test]
    fn plurals_and_articles_follow_the_new_words() {
        let lexicon = Lexicon::committed();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut count = Reworded::default();
        let ins = instruction("Please give me a bowl between the two mugs");
        for _ in 0..20 {
            let text = reword(&ins, 3, &lexicon, &mut rng, &mut count);
            assert!(
                !text.contains("two mugs") && !text.contains(" bowl "),
                "{text}"
            );
            let phrase = text.split_once(" a ").or_else(|| text.split_once(" an "));
            let (_, rest) = phrase.expect("the indefinite article stays");
            let article = if text.contains(" an ") { "an" } else { "a" };
            assert_eq!(super::super::wording::indefinite(rest), article, "{text}");
        }
    }
}
