//! What a captioner would say about each proposal, from what the proposal stage found: its
//! category and colour ("a red mug"), and, among the others in view, its size, its place and
//! its spatial relations, all read off the 2D boxes as the image shows them (INGRESS's
//! captions came from DenseCap; these come from the proposals' own labels).
//!
//! The 2D rules: **left / right of** when the box centres differ across the image by more than
//! [`MARGIN_OF_WIDTH`] of the wider box and more than they differ in height; **behind / in front
//! of** by the boxes' bottom edges (an object standing farther back stands higher in the image),
//! likewise; **next to** the nearest other box; **between** two others when the centre lies
//! between theirs across the image; **leftmost / rightmost / middle / nearest / farthest** by the
//! same measures among the proposals of one category; **big / small / tall / short** by the
//! box's size in metres at the proposal's median depth.

use crate::geometry::PixelRect;
use crate::objects::Category;
use crate::perception::stages::Observation;
use crate::perception::stages::Proposal;

/// Two boxes' positions differ when they differ by more than this fraction of the wider box.
pub const MARGIN_OF_WIDTH: f64 = 0.25;
/// "Big"/"small": the box's area in m² beats every other of its category by this ratio.
pub const AREA_RATIO: f64 = 1.3;
/// "Tall"/"short": the box's height in metres beats every other of its category by this ratio.
pub const HEIGHT_RATIO: f64 = 1.15;

/// One proposal as the captioner describes it.
#[derive(Clone, Debug, PartialEq)]
pub struct Seen {
    /// Category.
    pub category: Category,
    /// Colour name.
    pub colour: &'static str,
    /// Box.
    pub bbox: PixelRect,
    /// The box's width and height in metres at the object's depth ([`super::metric_extent`]).
    pub extent_m: Option<(f64, f64)>,
}

impl Seen {
    /// Every proposal of `obs`, described.
    pub fn all(obs: &Observation, proposals: &[Proposal]) -> Vec<Seen> {
        proposals
            .iter()
            .map(|p| Seen {
                category: p.category,
                colour: p.colour(),
                bbox: p.bbox,
                extent_m: Some(super::metric_extent(obs, p)),
            })
            .collect()
    }

    fn centre_x(&self) -> f64 {
        (self.bbox.x0 + self.bbox.x1) as f64 / 2.0
    }

    fn centre_y(&self) -> f64 {
        (self.bbox.y0 + self.bbox.y1) as f64 / 2.0
    }

    fn bottom(&self) -> f64 {
        self.bbox.y1 as f64
    }

    fn width(&self) -> f64 {
        (self.bbox.x1 - self.bbox.x0) as f64
    }

    fn noun(&self) -> &'static str {
        self.category.name()
    }

    /// "red mug", and the plain "mug".
    fn names(&self) -> [String; 2] {
        [
            format!("{} {}", self.colour, self.noun()),
            self.noun().to_string(),
        ]
    }
}

/// The self-referential caption of a proposal: "a red mug".
pub fn caption(s: &Seen) -> String {
    let name = &s.names()[0];
    let article = if name.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    format!("{article} {name}")
}

/// The spatial words that hold for box `a` against box `b` (at most one of left/right and one
/// of behind/in front).
pub fn relation_words(a: &Seen, b: &Seen) -> Vec<&'static str> {
    let margin = MARGIN_OF_WIDTH * a.width().max(b.width());
    let across = a.centre_x() - b.centre_x();
    let along = a.bottom() - b.bottom();
    let mut words = Vec::new();
    if across.abs() > margin && across.abs() >= along.abs() {
        words.push(if across < 0.0 {
            "to the left of"
        } else {
            "to the right of"
        });
    }
    if along.abs() > margin && along.abs() >= across.abs() {
        words.push(if along < 0.0 { "behind" } else { "in front of" });
    }
    words
}

/// Whether `a` lies between `b` and `c` across the image.
fn between(a: &Seen, b: &Seen, c: &Seen) -> bool {
    let margin = MARGIN_OF_WIDTH * a.width();
    let (lo, hi) = if b.centre_x() < c.centre_x() {
        (b, c)
    } else {
        (c, b)
    };
    a.centre_x() > lo.centre_x() + margin && a.centre_x() < hi.centre_x() - margin
}

/// Location and size words of proposal `i` among the proposals of its category.
fn standing_words(all: &[Seen], i: usize) -> Vec<&'static str> {
    let me = &all[i];
    let others: Vec<&Seen> = all
        .iter()
        .enumerate()
        .filter(|(j, s)| *j != i && s.category == me.category)
        .map(|(_, s)| s)
        .collect();
    if others.is_empty() {
        return Vec::new();
    }
    let margin = |o: &Seen| MARGIN_OF_WIDTH * me.width().max(o.width());
    let mut words = Vec::new();
    if others
        .iter()
        .all(|o| me.centre_x() < o.centre_x() - margin(o))
    {
        words.push("leftmost");
    }
    if others
        .iter()
        .all(|o| me.centre_x() > o.centre_x() + margin(o))
    {
        words.push("rightmost");
    }
    if others.len().is_multiple_of(2) {
        let left = others
            .iter()
            .filter(|o| o.centre_x() < me.centre_x() - margin(o))
            .count();
        let right = others
            .iter()
            .filter(|o| o.centre_x() > me.centre_x() + margin(o))
            .count();
        if left == right && left * 2 == others.len() {
            words.push("middle");
        }
    }
    if others.iter().all(|o| me.bottom() > o.bottom() + margin(o)) {
        words.push("nearest");
    }
    if others.iter().all(|o| me.bottom() < o.bottom() - margin(o)) {
        words.push("farthest");
    }
    if let Some((w, h)) = me.extent_m {
        let sizes: Vec<(f64, f64)> = others.iter().filter_map(|o| o.extent_m).collect();
        if sizes.len() == others.len() {
            let area = w * h;
            if sizes.iter().all(|(ow, oh)| area > ow * oh * AREA_RATIO) {
                words.push("big");
            }
            if sizes.iter().all(|(ow, oh)| area * AREA_RATIO < ow * oh) {
                words.push("small");
            }
            if sizes.iter().all(|(_, oh)| h > oh * HEIGHT_RATIO) {
                words.push("tall");
            }
            if sizes.iter().all(|(_, oh)| h * HEIGHT_RATIO < *oh) {
                words.push("short");
            }
        }
    }
    words
}

/// Every caption of proposal `i` that the relational step compares the expression with: its
/// own names with its location and size words, and its relations to every other proposal (each
/// object named with and without its colour).
pub fn relational_captions(all: &[Seen], i: usize) -> Vec<String> {
    let me = &all[i];
    let mut out = Vec::new();
    for name in me.names() {
        out.push(format!("the {name}"));
        for word in standing_words(all, i) {
            out.push(format!("the {word} {name}"));
        }
    }
    for (j, other) in all.iter().enumerate().filter(|(j, _)| *j != i) {
        for word in relation_words(me, other) {
            for name in me.names() {
                for anchor in other.names() {
                    out.push(format!("the {name} {word} the {anchor}"));
                }
            }
        }
        if nearest_other(all, i) == Some(j) {
            for name in me.names() {
                for anchor in other.names() {
                    out.push(format!("the {name} next to the {anchor}"));
                }
            }
        }
        let thirds = all.iter().enumerate().skip(j + 1).filter(|(k, _)| *k != i);
        for (_, third) in thirds {
            if !between(me, other, third) {
                continue;
            }
            for name in me.names() {
                let [coloured_b, plain_b] = other.names();
                let [coloured_c, plain_c] = third.names();
                out.push(format!(
                    "the {name} between the {coloured_b} and the {coloured_c}"
                ));
                out.push(format!(
                    "the {name} between the {plain_b} and the {plain_c}"
                ));
                if other.category == third.category {
                    out.push(format!("the {name} between the two {plain_b}s"));
                }
            }
        }
    }
    out
}

/// The proposal whose box centre is nearest to proposal `i`'s.
fn nearest_other(all: &[Seen], i: usize) -> Option<usize> {
    let me = &all[i];
    let distance = |s: &Seen| (s.centre_x() - me.centre_x()).hypot(s.centre_y() - me.centre_y());
    (0..all.len())
        .filter(|&j| j != i)
        .min_by(|&a, &b| distance(&all[a]).total_cmp(&distance(&all[b])))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seen(category: Category, colour: &'static str, x0: u32, y1: u32) -> Seen {
        Seen {
            category,
            colour,
            bbox: PixelRect {
                x0,
                y0: y1 - 60,
                x1: x0 + 50,
                y1,
            },
            extent_m: Some((0.08, 0.1)),
        }
    }

    #[test]
    fn boxes_give_the_words_a_person_would_use() {
        let mug = seen(Category::Mug, "red", 100, 300);
        let bowl = seen(Category::Bowl, "blue", 300, 310);
        let back = seen(Category::Bottle, "green", 110, 200);
        assert_eq!(relation_words(&mug, &bowl), ["to the left of"]);
        assert_eq!(relation_words(&bowl, &mug), ["to the right of"]);
        assert_eq!(relation_words(&back, &mug), ["behind"]);
        assert_eq!(relation_words(&mug, &back), ["in front of"]);
        assert_eq!(caption(&bowl), "a blue bowl");
        assert_eq!(
            caption(&seen(Category::Can, "orange", 0, 100)),
            "an orange can"
        );
    }

    #[test]
    fn locations_and_sizes_are_among_the_category() {
        let mut big = seen(Category::Mug, "red", 100, 300);
        big.extent_m = Some((0.12, 0.14));
        let all = vec![
            big,
            seen(Category::Mug, "blue", 250, 300),
            seen(Category::Mug, "blue", 400, 300),
            seen(Category::Bowl, "blue", 600, 300),
        ];
        assert_eq!(standing_words(&all, 0), ["leftmost", "big", "tall"]);
        assert_eq!(standing_words(&all, 1), ["middle"]);
        assert_eq!(standing_words(&all, 2), ["rightmost"]);
        assert!(standing_words(&all, 3).is_empty());
        let captions = relational_captions(&all, 1);
        assert!(captions.contains(&"the middle mug".to_string()));
        assert!(captions.contains(&"the blue mug between the two mugs".to_string()));
        assert!(captions.contains(&"the mug to the right of the red mug".to_string()));
    }
}
