//! Typos in the words that decide which object is meant: "the botle" and "the mgu" would
//! otherwise read closer to something the library lacks and be refused as a no-match, and "the
//! bottle besdie the mug" reaches the grounder as word pieces it never learnt from. A word is
//! corrected only when the language model does not know it as a whole word and it is one edit
//! (a letter dropped, added, swapped with its neighbour, or — in words of four letters or more —
//! replaced) from exactly one of the known words: the library's nouns, its colour words, the
//! household things it lacks (so "the lpatop" still reads as a laptop and matches nothing), and
//! the generator's longer words for sizes, locations and relations.

use super::synonyms::synonym_words;
use super::vocabulary::OTHER_THINGS;
use crate::objects::{COLOUR_NAMES, Category};
use crate::scene::wording::{colour_words, nouns, spatial_and_size_words};

/// Words shorter than this are never corrected.
const MIN_LETTERS: usize = 3;
/// Contractions typed without their apostrophe: not typos, though the language model does not
/// know them as whole words and some are an edit from a known word ("thats" from "hats").
const CONTRACTIONS: [&str; 16] = [
    "thats", "whats", "wheres", "theres", "heres", "dont", "doesnt", "didnt", "isnt", "arent",
    "cant", "wont", "youre", "theyre", "ive", "youll",
];
/// A letter may be replaced only in words at least this long.
const MIN_LETTERS_TO_REPLACE: usize = 4;
/// The spatial and size words typos are corrected to are at least this long: the short ones
/// ("to", "of", "the", "by") are an edit from too many real words ("two", "off", "thy").
const MIN_SPATIAL_LETTERS: usize = 4;

/// The words typos are corrected to: the nouns (and their plurals), colour words, and the longer
/// words of sizes, locations and relations.
pub fn known_words() -> Vec<String> {
    let nouns = Category::ALL
        .iter()
        .flat_map(|&c| nouns(c).iter().copied())
        .chain(OTHER_THINGS)
        .chain(synonym_words());
    let mut words: Vec<String> = nouns
        .flat_map(|n| n.split(' '))
        .flat_map(|w| [w.to_string(), format!("{w}s")])
        .chain(
            COLOUR_NAMES
                .iter()
                .flat_map(|c| colour_words(c))
                .map(str::to_string),
        )
        .chain(
            spatial_and_size_words()
                .into_iter()
                .filter(|w| w.len() >= MIN_SPATIAL_LETTERS)
                .map(str::to_string),
        )
        .collect();
    let mut seen = std::collections::HashSet::new();
    words.retain(|w| seen.insert(w.clone()));
    words
}

/// `text` with its typos corrected against `known` (lower-case words), and what was read as
/// what; `None` when nothing was corrected. `is_word` says which words the language model
/// knows.
pub fn corrected(
    text: &str,
    known: &[String],
    is_word: impl Fn(&str) -> bool,
) -> Option<(String, Vec<(String, String)>)> {
    let mut out = String::with_capacity(text.len());
    let mut changes = Vec::new();
    let mut word = String::new();
    let mut flush = |word: &mut String, out: &mut String| {
        let lower = word.to_lowercase();
        let typo = word.chars().count() >= MIN_LETTERS
            && !known.contains(&lower)
            && !CONTRACTIONS.contains(&lower.as_str())
            && !is_word(&lower);
        let fix = typo.then(|| only_one_edit_away(&lower, known)).flatten();
        match fix {
            Some(k) => {
                changes.push((word.clone(), k.to_string()));
                out.push_str(k);
            }
            None => out.push_str(word),
        }
        word.clear();
    };
    for c in text.chars() {
        if c.is_alphabetic() {
            word.push(c);
        } else {
            flush(&mut word, &mut out);
            out.push(c);
        }
    }
    flush(&mut word, &mut out);
    (!changes.is_empty()).then_some((out, changes))
}

/// The one word of `known` that `word` is one edit from, if exactly one is.
fn only_one_edit_away<'a>(word: &str, known: &'a [String]) -> Option<&'a str> {
    let mut found = known.iter().filter(|k| one_edit(word, k));
    let first = found.next()?;
    found.next().is_none().then_some(first.as_str())
}

/// Whether `a` becomes `b` by one letter dropped, added, swapped with its neighbour, or (in
/// words of [`MIN_LETTERS_TO_REPLACE`] or more) replaced.
fn one_edit(a: &str, b: &str) -> bool {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let (ra, rb) = (&a[common..], &b[common..]);
    match (ra.len(), rb.len()) {
        (0, 0) => false,
        (x, y) if x == y + 1 => ra[1..] == *rb,
        (x, y) if y == x + 1 => rb[1..] == *ra,
        (x, y) if x == y => {
            let swapped = x >= 2 && ra[0] == rb[1] && ra[1] == rb[0] && ra[2..] == rb[2..];
            let replaced = a.len() >= MIN_LETTERS_TO_REPLACE && ra[1..] == rb[1..];
            swapped || replaced
        }
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fix(text: &str) -> Option<String> {
        // A stand-in for the model's vocabulary: a few real words it knows.
        let is_word = |w: &str| ["cap", "bow", "the", "dish", "me", "to"].contains(&w);
        corrected(text, &known_words(), is_word).map(|(t, _)| t)
    }

    #[test]
    fn typos_of_the_gates_words_are_corrected_and_nothing_else() {
        assert_eq!(
            fix("Could you bring me the botle?").unwrap(),
            "Could you bring me the bottle?"
        );
        assert_eq!(
            fix("fetch the left-most mgu").unwrap(),
            "fetch the left-most mug"
        );
        assert_eq!(fix("the bule mug").unwrap(), "the blue mug");
        assert_eq!(fix("the bwol").unwrap(), "the bowl");
        assert_eq!(fix("the lpatop").unwrap(), "the laptop");
        assert_eq!(
            fix("the mug besdie the bowl").unwrap(),
            "the mug beside the bowl"
        );
        assert_eq!(fix("the smalest cup").unwrap(), "the smallest cup");
        // Known words, plurals, words the model knows, contractions without their apostrophe
        // and short words stay as they are.
        assert_eq!(fix("the mug thats left of the bowl"), None);
        assert_eq!(fix("the two mugs"), None);
        assert_eq!(fix("the cap"), None);
        assert_eq!(fix("the dish to me"), None);
        assert_eq!(fix("the cn"), None);
        // Three-letter words are not corrected by a replaced letter ("cun": cup or can?).
        assert_eq!(fix("the cun"), None);
        // One edit from two words ("bowl", "book"): left as typed.
        assert_eq!(fix("the bowk"), None);
    }

    #[test]
    fn one_edit_is_one_drop_add_swap_or_replace() {
        assert!(one_edit("botle", "bottle"));
        assert!(one_edit("bottlle", "bottle"));
        assert!(one_edit("mgu", "mug"));
        assert!(one_edit("bowk", "bowl"));
        assert!(!one_edit("mug", "mug"));
        assert!(
            !one_edit("mgg", "mug"),
            "a replaced letter in a three-letter word"
        );
        assert!(!one_edit("btolte", "bottle"));
        assert!(!one_edit("botl", "bottle"));
    }
}
