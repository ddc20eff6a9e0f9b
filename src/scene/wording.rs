//! Turning parts into what a person would say: the paper's six prefixes, and several natural
//! ways to say each part (synonyms, comparatives, locations before or after the noun).

use super::parts::{Anchor, Attribute, Location, Parts, RelationWord};
use crate::objects::{COLOUR_NAMES, Category};
use rand::Rng;
use rand::seq::IndexedRandom;

/// The paper's six instruction prefixes, verbatim: text before and after the object phrase.
pub const PREFIXES: [(&str, &str); 6] = [
    ("Please give me ", ""),
    ("Hand ", " to me"),
    ("Grasp ", ""),
    ("Pick ", " to me"),
    ("Pass me ", ""),
    ("Give me ", ""),
];
/// The prefix that takes an indefinite article ("Please give me a ___").
const INDEFINITE_PREFIX: usize = 0;

/// Ways to name a category.
pub fn nouns(category: Category) -> &'static [&'static str] {
    match category {
        Category::Bottle => &["bottle", "water bottle"],
        Category::Bowl => &["bowl"],
        Category::Mug => &["mug", "cup", "coffee mug"],
        Category::Can => &["can", "tin"],
    }
}

/// Ways to say a colour name.
pub fn colour_words(colour: &str) -> Vec<&str> {
    match colour {
        "transparent" => vec!["transparent", "clear", "glass"],
        "gray" => vec!["gray", "grey"],
        other => vec![other],
    }
}

/// The generator's plain size words, by the lexicon's slot (graded ones, "bigger", have no
/// counterpart in the lexicon).
const PLAIN_SIZES: [(&str, &[&str]); 4] = [
    ("big", &["big", "large"]),
    ("small", &["small", "little"]),
    ("tall", &["tall"]),
    ("short", &["short"]),
];

/// What a word said in place of the generator's stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WordSlot {
    /// A colour name's words ("red", "clear").
    Colour,
    /// A category's nouns and their plurals.
    Noun,
    /// A plain size word's ("big", "large").
    Size,
}

/// The swaps (from, to, slot) that say slots in other words: for each colour name, each
/// category and each plain size word, in that order, `word_for(slot, name)` gives its word, or
/// `None` to keep the generator's, and every word the generator says for it is swapped for that
/// one (a noun's plural for the word's plural).
pub fn slot_swaps(
    mut word_for: impl FnMut(WordSlot, &str) -> Option<String>,
) -> Vec<(String, String, WordSlot)> {
    let mut swaps = Vec::new();
    for name in COLOUR_NAMES {
        if let Some(word) = word_for(WordSlot::Colour, name) {
            for said in colour_words(name) {
                swaps.push((said.to_string(), word.clone(), WordSlot::Colour));
            }
        }
    }
    for category in Category::ALL {
        if let Some(word) = word_for(WordSlot::Noun, category.name()) {
            for said in nouns(category) {
                swaps.push((plural(said), plural(&word), WordSlot::Noun));
                swaps.push((said.to_string(), word.clone(), WordSlot::Noun));
            }
        }
    }
    for (plain, said) in PLAIN_SIZES {
        if let Some(word) = word_for(WordSlot::Size, plain) {
            for s in said {
                swaps.push((s.to_string(), word.clone(), WordSlot::Size));
            }
        }
    }
    swaps
}

/// The article for `phrase` once its words were swapped: an indefinite one follows the new
/// first word ("a bowl" → "an ample bowl"), "the" stays.
pub fn article_for<'a>(article: &'a str, phrase: &str) -> &'a str {
    match article {
        "a" | "an" => indefinite(phrase),
        other => other,
    }
}

/// The generator's sentence split into its article and the phrase after it ("the", "red mug
/// behind the bowl"), its prefix and suffix dropped.
pub fn split_phrase(text: &str) -> (&str, String) {
    let core = PREFIXES
        .iter()
        .filter_map(|(start, end)| text.strip_prefix(start)?.strip_suffix(end))
        .max_by_key(|core| std::cmp::Reverse(core.len()))
        .unwrap_or(text);
    match core.split_once(' ') {
        Some((article @ ("the" | "a" | "an"), rest)) => (article, rest.to_string()),
        _ => ("the", core.to_string()),
    }
}

/// `phrase` with each of `swaps`' word sequences (from, to, tag) replaced where it stands as
/// whole words, the longest match first; `on_swap` hears each swap's tag.
pub fn swap_whole_words<T>(
    phrase: &str,
    swaps: &[(String, String, T)],
    mut on_swap: impl FnMut(&T),
) -> String {
    let words: Vec<&str> = phrase.split(' ').collect();
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < words.len() {
        let best = swaps
            .iter()
            .map(|s| (s, s.0.split(' ').collect::<Vec<_>>()))
            .filter(|(_, from)| words[i..].starts_with(from))
            .max_by_key(|(_, from)| from.len());
        match best {
            Some(((_, to, tag), from)) => {
                out.push(to.clone());
                on_swap(tag);
                i += from.len();
            }
            None => {
                out.push(words[i].to_string());
                i += 1;
            }
        }
    }
    out.join(" ")
}

/// Words for a size attribute, given how many objects of the category are compared.
fn size_words(attribute: &Attribute, compared: usize) -> Vec<&'static str> {
    let (plain, comparative, superlative): (&[&str], &[&str], &[&str]) = match attribute {
        Attribute::Big => (
            &["big", "large"],
            &["bigger", "larger"],
            &["biggest", "largest"],
        ),
        Attribute::Small => (&["small", "little"], &["smaller"], &["smallest"]),
        Attribute::Tall => (&["tall"], &["taller"], &["tallest"]),
        Attribute::Short => (&["short"], &["shorter"], &["shortest"]),
        Attribute::Colour(_) => (&[], &[], &[]),
    };
    let graded = if compared == 2 {
        comparative
    } else {
        superlative
    };
    plain.iter().chain(graded).copied().collect()
}

fn pick<'a, R: Rng>(rng: &mut R, words: &[&'a str]) -> &'a str {
    words
        .choose(rng)
        .copied()
        .expect("word lists are not empty")
}

/// The article "a" or "an" for a word.
pub fn indefinite(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    }
}

/// Words of an attribute in front of a noun.
fn adjective<R: Rng>(rng: &mut R, attribute: &Attribute, compared: usize) -> String {
    match attribute {
        Attribute::Colour(c) => pick(rng, &colour_words(c)).to_string(),
        other => pick(rng, &size_words(other, compared)).to_string(),
    }
}

/// An anchor as a phrase: "the green bottle".
fn anchor_phrase<R: Rng>(rng: &mut R, anchor: &Anchor) -> String {
    let noun = pick(rng, nouns(anchor.category));
    match &anchor.attribute {
        Some(a) => format!("the {} {noun}", adjective(rng, a, 2)),
        None => format!("the {noun}"),
    }
}

/// A noun's plural ("mugs").
pub fn plural(noun: &str) -> String {
    format!("{noun}s")
}

fn relation_phrase<R: Rng>(rng: &mut R, word: RelationWord, anchors: &[Anchor]) -> String {
    if word == RelationWord::Between {
        if anchors[0] == anchors[1] {
            let noun = pick(rng, nouns(anchors[0].category));
            let adjective = anchors[0]
                .attribute
                .as_ref()
                .map(|a| format!("{} ", adjective(rng, a, 2)))
                .unwrap_or_default();
            return format!("{BETWEEN} the two {adjective}{}", plural(noun));
        }
        let (a, b) = (
            anchor_phrase(rng, &anchors[0]),
            anchor_phrase(rng, &anchors[1]),
        );
        return format!("{BETWEEN} {a} and {b}");
    }
    let a = anchor_phrase(rng, &anchors[0]);
    format!("{} {a}", pick(rng, relation_words(word)))
}

/// The word of a relation to two anchors.
const BETWEEN: &str = "between";

/// Ways to say a relation word, before its anchor (for "between", the word that
/// [`relation_phrase`] puts before its two anchors).
fn relation_words(word: RelationWord) -> &'static [&'static str] {
    match word {
        RelationWord::Behind => &["behind"],
        RelationWord::InFrontOf => &["in front of"],
        RelationWord::LeftOf => &["to the left of", "left of", "on the left of"],
        RelationWord::RightOf => &["to the right of", "right of", "on the right of"],
        RelationWord::NextTo => &["next to", "beside", "by"],
        RelationWord::Between => &[BETWEEN],
    }
}

/// Every way the generator opens a relation phrase before its anchor ("to the left of",
/// "between").
pub fn relation_openings() -> Vec<&'static str> {
    RelationWord::SINGLE
        .into_iter()
        .chain([RelationWord::Between])
        .flat_map(|r| relation_words(r).iter().copied())
        .collect()
}

/// Every word the generator uses to say a size, a location or a relation (the words, besides
/// the nouns and colours, that decide which object is meant), each once.
pub fn spatial_and_size_words() -> Vec<&'static str> {
    let sizes = [
        Attribute::Big,
        Attribute::Small,
        Attribute::Tall,
        Attribute::Short,
    ]
    .into_iter()
    .flat_map(|a| [2, 3].into_iter().flat_map(move |n| size_words(&a, n)));
    let locations = Location::ALL.into_iter().flat_map(|l| {
        let (before, after) = location_phrases(l);
        before.iter().chain(after).copied()
    });
    let relations = RelationWord::SINGLE
        .into_iter()
        .chain([RelationWord::Between])
        .flat_map(|r| relation_words(r).iter().copied());
    let mut words: Vec<&'static str> = sizes
        .chain(locations)
        .chain(relations)
        .flat_map(|phrase| phrase.split(' '))
        .collect();
    let mut seen = std::collections::HashSet::new();
    words.retain(|w| seen.insert(*w));
    words
}

/// A location either before the noun ("leftmost") or after it ("on the far left").
fn location_words<R: Rng>(
    rng: &mut R,
    location: Location,
) -> (Option<&'static str>, Option<&'static str>) {
    let (before, after) = location_phrases(location);
    if rng.random_bool(0.5) {
        (Some(pick(rng, before)), None)
    } else {
        (None, Some(pick(rng, after)))
    }
}

/// Ways to say a location before the noun and after it.
fn location_phrases(location: Location) -> (&'static [&'static str], &'static [&'static str]) {
    match location {
        Location::Leftmost => (
            &["leftmost"],
            &["on the far left", "furthest to the left", "on the left"],
        ),
        Location::Rightmost => (
            &["rightmost"],
            &["on the far right", "furthest to the right", "on the right"],
        ),
        Location::Middle => (&["middle"], &["in the middle"]),
        Location::Nearest => (
            &["nearest", "closest"],
            &["closest to you", "nearest to you"],
        ),
        Location::Farthest => (
            &["farthest", "furthest"],
            &["farthest from you", "at the back"],
        ),
    }
}

/// Whether the phrase needs "the" (a location or a graded size makes it definite).
fn needs_definite(parts: &Parts) -> bool {
    parts.location.is_some()
        || matches!(
            parts.attribute,
            Some(Attribute::Big | Attribute::Small | Attribute::Tall | Attribute::Short)
        )
}

/// The whole instruction for `parts`; `compared` is how many objects of the target's category
/// the scene has (for "bigger" vs "biggest").
pub fn sentence<R: Rng>(rng: &mut R, parts: &Parts, compared: usize) -> String {
    let prefix = if needs_definite(parts) {
        rng.random_range(1..PREFIXES.len())
    } else {
        rng.random_range(0..PREFIXES.len())
    };
    let noun = pick(rng, nouns(parts.category));
    let mut before = Vec::new();
    let mut after = Vec::new();
    if let Some(location) = parts.location {
        let (b, a) = location_words(rng, location);
        before.extend(b.map(String::from));
        after.extend(a.map(String::from));
    }
    if let Some(attribute) = &parts.attribute {
        before.push(adjective(rng, attribute, compared));
    }
    if let Some(relation) = &parts.relation {
        after.push(relation_phrase(rng, relation.word, &relation.anchors));
    }
    let mut words: Vec<String> = before;
    words.push(noun.to_string());
    words.extend(after);
    let core = words.join(" ");
    let article = if prefix == INDEFINITE_PREFIX {
        indefinite(&core)
    } else {
        "the"
    };
    let (start, end) = PREFIXES[prefix];
    format!("{start}{article} {core}{end}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn the_spatial_and_size_words_are_every_such_word_once() {
        let words = spatial_and_size_words();
        for w in [
            "behind", "beside", "leftmost", "furthest", "smallest", "taller", "between",
        ] {
            assert!(words.contains(&w), "{w} missing from {words:?}");
        }
        let mut unique = words.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), words.len());
        assert!(!words.contains(&"mug"), "nouns are not spatial words");
    }

    #[test]
    fn definite_parts_never_take_the_indefinite_prefix() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut parts = Parts::category(Category::Mug);
        parts.location = Some(Location::Leftmost);
        for _ in 0..50 {
            let s = sentence(&mut rng, &parts, 3);
            assert!(!s.starts_with("Please give me a"), "{s}");
        }
    }

    #[test]
    fn the_indefinite_prefix_takes_a_or_an() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let mut parts = Parts::category(Category::Bowl);
        parts.attribute = Some(Attribute::Colour("orange".into()));
        let seen: Vec<String> = (0..60).map(|_| sentence(&mut rng, &parts, 2)).collect();
        assert!(
            seen.iter().any(|s| s == "Please give me an orange bowl"),
            "{seen:?}"
        );
    }
}
