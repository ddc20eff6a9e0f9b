//! Words a person uses for what the instruction generator says otherwise ("the pink dish", "the
//! mug on the right-hand side of the can"), read as the generator's words before a grounder
//! reads them: the learned grounder learnt from the generator's words, and the no-match gate
//! names the library's things with them, so that "the pink dish" read closer to "a pink
//! sandwich" than to "a pink bowl". Only phrases with one meaning on a tabletop are here; the
//! rest is left to the language model.

/// (what a person says, what the generator says), matched as whole words, case-insensitive,
/// a hyphen matching a space; longer phrases first where one contains another.
pub const SYNONYMS: [(&str, &str); 13] = [
    ("dishes", "bowls"),
    ("dish", "bowl"),
    ("flasks", "bottles"),
    ("flask", "bottle"),
    ("see-through", "transparent"),
    ("flanked by", "between"),
    ("sandwiched between", "between"),
    ("left-hand side", "left"),
    ("right-hand side", "right"),
    ("left-hand", "left"),
    ("right-hand", "right"),
    ("at the back of", "behind"),
    ("in back of", "behind"),
];

/// The single words of [`SYNONYMS`]' left sides, for the typo corrector to correct to.
pub fn synonym_words() -> impl Iterator<Item = &'static str> {
    SYNONYMS
        .iter()
        .map(|(said, _)| *said)
        .filter(|s| s.chars().all(char::is_alphabetic))
}

/// One word of a text: where it starts and ends (byte offsets) and its lower case.
struct Word {
    start: usize,
    end: usize,
    lower: String,
}

fn words_of(text: &str) -> Vec<Word> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in text.char_indices().chain([(text.len(), ' ')]) {
        match (c.is_alphanumeric(), start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                out.push(Word {
                    start: s,
                    end: i,
                    lower: text[s..i].to_lowercase(),
                });
                start = None;
            }
            _ => {}
        }
    }
    out
}

/// How many of `words` the phrase of `parts` takes when they start with it, the gaps between
/// them in `text` being spaces or hyphens only.
fn starts_with_phrase(text: &str, words: &[Word], parts: &[&str]) -> Option<usize> {
    let found = words.get(..parts.len())?;
    let same = found.iter().zip(parts).all(|(w, p)| w.lower == *p);
    let joined = found.windows(2).all(|w| {
        text[w[0].end..w[1].start]
            .chars()
            .all(|c| c == ' ' || c == '-')
    });
    (same && joined).then_some(parts.len())
}

/// `text` with the phrases of [`SYNONYMS`] replaced by the generator's words, and what was read
/// as what; `None` when there was none.
pub fn with_synonyms(text: &str) -> Option<(String, Vec<(String, String)>)> {
    let words = words_of(text);
    // Each phrase split into its words once, not at every word of the text.
    let phrases: Vec<(Vec<&str>, &str)> = SYNONYMS
        .iter()
        .map(|(said, means)| (said.split([' ', '-']).collect(), *means))
        .collect();
    let mut out = String::with_capacity(text.len());
    let mut changes = Vec::new();
    let (mut copied, mut i) = (0, 0);
    while i < words.len() {
        let hit = phrases.iter().find_map(|(parts, means)| {
            starts_with_phrase(text, &words[i..], parts).map(|n| (n, *means))
        });
        let Some((n, means)) = hit else {
            i += 1;
            continue;
        };
        let (start, end) = (words[i].start, words[i + n - 1].end);
        out.push_str(&text[copied..start]);
        out.push_str(means);
        changes.push((text[start..end].to_string(), means.to_string()));
        copied = end;
        i += n;
    }
    out.push_str(&text[copied..]);
    (!changes.is_empty()).then_some((out, changes))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> String {
        with_synonyms(text).map_or(text.to_string(), |(t, _)| t)
    }

    #[test]
    fn a_person_s_words_are_read_as_the_generator_s() {
        assert_eq!(read("Get me the pink Dish."), "Get me the pink bowl.");
        assert_eq!(
            read("the cup on the Right-Hand side of the can"),
            "the cup on the right of the can"
        );
        assert_eq!(
            read("the mug flanked by the bowl and the can"),
            "the mug between the bowl and the can"
        );
        assert_eq!(
            read("I need the flask at the back of the dishes!"),
            "I need the bottle behind the bowls!"
        );
        assert_eq!(read("a see through bottle"), "a transparent bottle");
    }

    #[test]
    fn other_words_and_parts_of_words_stay_as_typed() {
        assert_eq!(with_synonyms("the dishwasher next to the mug"), None);
        assert_eq!(with_synonyms("the can at the back"), None);
        assert_eq!(with_synonyms("the left, hand it over"), None);
        assert_eq!(with_synonyms(""), None);
        assert_eq!(read("🍎 dish 🍎"), "🍎 bowl 🍎");
        let (_, changes) = with_synonyms("the FLASK").unwrap();
        assert_eq!(changes, [("FLASK".to_string(), "bottle".to_string())]);
    }
}
