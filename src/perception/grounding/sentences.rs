//! MiniLM sentence vectors as the grounders use them: computed once per text (captions repeat
//! across a scene's instructions, and instructions across methods), compared by cosine, and
//! the no-match gate of [`super::vocabulary`].

use super::spelling::{corrected, known_words};
use super::synonyms::with_synonyms;
use super::vocabulary::{
    GENERIC_THINGS, OTHER_THINGS, colour_words_in, gate_nouns, has_words, subject_phrase,
    taught_nouns, with_article,
};
use crate::objects::Category;
use crate::perception::language::{LanguageError, MAX_TOKENS, TextEncoder, TokenFeatures, cosine};
use crate::perception::stages::StageError;
use crate::scene::wording::nouns;
use std::collections::HashMap;

/// How many of the closest things on either side of the gate are also named in colour.
const GATE_COLOURED: usize = 4;
/// How much of an instruction a message quotes, in characters.
const QUOTED_CHARS: usize = 60;

/// What the no-match gate found: the closest phrase in view and the closest not in view, each
/// with its cosine to the instruction.
#[derive(Debug, Clone, PartialEq)]
pub struct Gate {
    /// The closest thing in view.
    pub seen: (f32, String),
    /// The closest thing not in view.
    pub unseen: (f32, String),
}

/// The sentence encoder with what it has computed.
pub struct Sentences {
    encoder: TextEncoder,
    vectors: HashMap<String, (Vec<f32>, Option<usize>)>,
    tokens: HashMap<String, TokenFeatures>,
    /// What typos are corrected to.
    known: Vec<String>,
    /// Per category, the names the gate gives it ([`Sentences::category_names`]).
    names: HashMap<Category, Vec<String>>,
}

impl Sentences {
    /// On the language model `make deps` fetched.
    pub fn load_default() -> Result<Sentences, LanguageError> {
        Ok(Sentences::new(TextEncoder::load_default()?))
    }

    /// On `encoder`.
    pub fn new(encoder: TextEncoder) -> Sentences {
        Sentences {
            encoder,
            vectors: HashMap::new(),
            tokens: HashMap::new(),
            known: known_words(),
            names: HashMap::new(),
        }
    }

    /// `instruction` as the grounders read it: typos of the known words corrected
    /// ([`super::spelling`]), then a person's words for the generator's read as the generator's
    /// ([`super::synonyms`]), with a note of what was read as what.
    pub fn as_read(&self, instruction: &str) -> (String, Option<String>) {
        let spelled = corrected(instruction, &self.known, |w| self.encoder.knows_word(w));
        let (text, mut changes) = spelled.unwrap_or_else(|| (instruction.to_string(), Vec::new()));
        let (text, synonyms) = with_synonyms(&text).unwrap_or((text, Vec::new()));
        changes.extend(synonyms);
        if changes.is_empty() {
            return (text, None);
        }
        let read: Vec<String> = changes
            .iter()
            .map(|(typed, read)| format!("\"{typed}\" as \"{read}\""))
            .collect();
        (text, Some(format!("read {}", read.join(", "))))
    }

    fn encode(&mut self, text: &str) -> Result<TokenFeatures, StageError> {
        self.encoder.encode(text).map_err(|e| StageError {
            stage: "grounding",
            why: e.to_string(),
        })
    }

    /// The unit sentence vector of `text`.
    pub fn vector(&mut self, text: &str) -> Result<&[f32], StageError> {
        if !self.vectors.contains_key(text) {
            let f = self.encode(text)?;
            self.vectors
                .insert(text.to_string(), (f.sentence(), f.cut_from));
        }
        Ok(&self.vectors[text].0)
    }

    /// The per-token features of `text` (kept for instructions, not for captions); its sentence
    /// vector comes from the same run of the model.
    pub fn token_features(&mut self, text: &str) -> Result<&TokenFeatures, StageError> {
        if !self.tokens.contains_key(text) {
            let f = self.encode(text)?;
            self.vectors
                .entry(text.to_string())
                .or_insert_with(|| (f.sentence(), f.cut_from));
            self.tokens.insert(text.to_string(), f);
        }
        Ok(&self.tokens[text])
    }

    /// The note for a text longer than the language model reads, if it is.
    pub fn cut_note(&mut self, text: &str) -> Result<Option<String>, StageError> {
        self.vector(text)?;
        Ok(self.vectors[text].1.map(|n| {
            format!(
                "the instruction is {n} tokens long; the language model read its first {MAX_TOKENS}"
            )
        }))
    }

    /// The best cosine of `vector` with any of `texts`, and which one.
    pub fn best_match(
        &mut self,
        vector: &[f32],
        texts: &[String],
    ) -> Result<(f32, usize), StageError> {
        let mut best = (f32::NEG_INFINITY, 0);
        for (i, t) in texts.iter().enumerate() {
            let s = cosine(vector, self.vector(t)?);
            if s > best.0 {
                best = (s, i);
            }
        }
        Ok(best)
    }

    /// Why nothing in view can match `instruction` when the proposals are of `in_view`, or
    /// `None` when something can.
    pub fn no_match(
        &mut self,
        instruction: &str,
        in_view: &[Category],
    ) -> Result<Option<String>, StageError> {
        if !has_words(instruction) {
            return Ok(Some(format!(
                "the instruction \"{}\" has no words",
                quoted(instruction)
            )));
        }
        if in_view.is_empty() {
            return Ok(Some("the proposal stage found no objects in view".into()));
        }
        let g = self.gate(instruction, in_view)?;
        if g.unseen.0 > g.seen.0 {
            return Ok(Some(format!(
                "\"{}\" reads closest to \"{}\" ({:.2}), which is not in view; the closest thing in view is \"{}\" ({:.2})",
                quoted(instruction),
                g.unseen.1,
                g.unseen.0,
                g.seen.1,
                g.seen.0
            )));
        }
        self.subject_not_in_view(instruction, in_view)
    }

    /// Why the subject of `instruction` (the words before its anchor) names nothing in view,
    /// or `None` when it does, names no thing at all, or there is no anchor.
    fn subject_not_in_view(
        &mut self,
        instruction: &str,
        in_view: &[Category],
    ) -> Result<Option<String>, StageError> {
        let Some(subject) = subject_phrase(instruction).filter(|s| has_words(s)) else {
            return Ok(None);
        };
        let g = self.gate(&subject, in_view)?;
        let vector = self.vector(&subject)?.to_vec();
        // Coloured as the gate colours its nouns, or "the blue one" reads as "a blue phone".
        let colours = colour_words_in(&subject);
        let generic: Vec<String> = GENERIC_THINGS
            .iter()
            .flat_map(|t| {
                std::iter::once(t.to_string())
                    .chain(colours.iter().map(move |c| format!("{c} {t}")))
            })
            .collect();
        let (s_generic, _) = self.best_match(&vector, &generic)?;
        Ok((g.unseen.0 > g.seen.0 && g.unseen.0 > s_generic).then(|| {
            format!(
                "\"{}\" asks for \"{}\", which reads closest to \"{}\" ({:.2}), not in view; the closest thing in view is \"{}\" ({:.2})",
                quoted(instruction),
                quoted(&subject),
                g.unseen.1,
                g.unseen.0,
                g.seen.1,
                g.seen.0
            )
        }))
    }

    /// The closest thing in view and the closest thing not in view to `instruction`, each
    /// with its cosine, when the proposals are of `in_view` (not empty).
    pub fn gate(&mut self, instruction: &str, in_view: &[Category]) -> Result<Gate, StageError> {
        for c in Category::ALL {
            self.category_names(c)?;
        }
        let (seen, unseen) = gate_nouns(in_view, |c| self.names[&c].clone());
        self.gate_among(instruction, &seen, &unseen)
    }

    /// The names the gate gives `category`: the generator's nouns, and those of its taught
    /// nouns ([`taught_nouns`]) that the language model itself reads as the category ("a
    /// flask" closest to a generator noun of bottles among every category's and the household
    /// things'). A taught word the model does not know ("a cruet") would otherwise draw every
    /// text the model does not know either toward the things in view, a German request too.
    pub fn category_names(&mut self, category: Category) -> Result<&[String], StageError> {
        if !self.names.contains_key(&category) {
            let mut named: Vec<String> = nouns(category).iter().map(|n| n.to_string()).collect();
            let mut references: Vec<(Option<Category>, String)> = Category::ALL
                .iter()
                .flat_map(|&c| nouns(c).iter().map(move |n| (Some(c), with_article(n))))
                .collect();
            references.extend(OTHER_THINGS.iter().map(|t| (None, with_article(t))));
            let texts: Vec<String> = references.iter().map(|(_, t)| t.clone()).collect();
            for noun in taught_nouns(category) {
                let vector = self.vector(&with_article(noun))?.to_vec();
                let (_, best) = self.best_match(&vector, &texts)?;
                if references[best].0 == Some(category) {
                    named.push(noun.clone());
                }
            }
            self.names.insert(category, named);
        }
        Ok(&self.names[&category])
    }

    /// The closest of `seen` and the closest of `unseen` (nouns) to `instruction`, each with
    /// its cosine.
    fn gate_among(
        &mut self,
        instruction: &str,
        seen: &[String],
        unseen: &[String],
    ) -> Result<Gate, StageError> {
        let expression = self.vector(instruction)?.to_vec();
        let seen = self.ranked(&expression, seen)?;
        let unseen = self.ranked(&expression, unseen)?;
        let (mut s_in, mut seen_as) = closest(&seen);
        let (mut s_out, mut unseen_as) = closest(&unseen);
        let colours = colour_words_in(instruction);
        // The second look is there to rescue a colour word that outweighed its noun, so it is
        // taken only on a no; it also costs new sentence vectors, which most texts never need.
        if s_out > s_in && !colours.is_empty() {
            (s_in, seen_as) = self.closest_in_colour(&expression, &seen, &colours)?;
            (s_out, unseen_as) = self.closest_in_colour(&expression, &unseen, &colours)?;
        }
        Ok(Gate {
            seen: (s_in, seen_as),
            unseen: (s_out, unseen_as),
        })
    }

    /// The cosine of `vector` with "a {noun}" for each of `nouns`, closest first.
    fn ranked<'a>(
        &mut self,
        vector: &[f32],
        nouns: &'a [String],
    ) -> Result<Vec<(f32, &'a str)>, StageError> {
        let mut ranked = Vec::with_capacity(nouns.len());
        for n in nouns {
            ranked.push((cosine(vector, self.vector(&with_article(n))?), n.as_str()));
        }
        ranked.sort_by(|a, b| b.0.total_cmp(&a.0));
        Ok(ranked)
    }

    /// The closest of `ranked` and of "a {colour} {noun}" over each of `colours` and the
    /// [`GATE_COLOURED`] closest nouns of `ranked`: its cosine with `vector`, and its phrase.
    fn closest_in_colour(
        &mut self,
        vector: &[f32],
        ranked: &[(f32, &str)],
        colours: &[&str],
    ) -> Result<(f32, String), StageError> {
        let mut best = closest(ranked);
        for (_, n) in ranked.iter().take(GATE_COLOURED) {
            for c in colours {
                let phrase = with_article(&format!("{c} {n}"));
                let s = cosine(vector, self.vector(&phrase)?);
                if s > best.0 {
                    best = (s, phrase);
                }
            }
        }
        Ok(best)
    }
}

/// The first of `ranked` with its phrase; nothing scores when it is empty.
fn closest(ranked: &[(f32, &str)]) -> (f32, String) {
    ranked
        .first()
        .map_or((f32::NEG_INFINITY, String::new()), |&(s, n)| {
            (s, with_article(n))
        })
}

/// Two notes as one.
pub fn joined(a: Option<String>, b: Option<String>) -> Option<String> {
    match (a, b) {
        (Some(a), Some(b)) => Some(format!("{a}; {b}")),
        (a, b) => a.or(b),
    }
}

/// The start of `text` for a message, with an ellipsis when cut.
pub fn quoted(text: &str) -> String {
    let mut q: String = text.chars().take(QUOTED_CHARS).collect();
    if text.chars().count() > QUOTED_CHARS {
        q.push('…');
    }
    q
}
