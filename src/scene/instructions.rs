//! Instructions for every object of a scene, one of each description type that applies, each
//! checked by the resolver to mean its target alone (an ambiguous one is never kept).

use super::file::{Instruction, InstructionType};
use super::parts::{Anchor, Attribute, Location, Parts, Relation, RelationWord};
use super::resolve::SceneView;
use super::wording::sentence;
use rand::Rng;
use rand::seq::SliceRandom;

/// Instructions for every object of `view`, in scene order, types a–e.
pub fn generate_instructions<R: Rng>(view: &SceneView, rng: &mut R) -> Vec<Instruction> {
    let mut out = Vec::new();
    for target in 0..view.objects.len() {
        for kind in InstructionType::ALL {
            let Some(parts) = choose_parts(view, target, kind, rng) else {
                continue;
            };
            let compared = view
                .objects
                .iter()
                .filter(|o| o.category == parts.category)
                .count();
            out.push(Instruction {
                id: format!("i{:02}", out.len() + 1),
                text: sentence(rng, &parts, compared),
                target: view.objects[target].id.clone(),
                kind,
                parts,
            });
        }
    }
    out
}

/// Parts of type `kind` that mean `target` alone, if there are any.
fn choose_parts<R: Rng>(
    view: &SceneView,
    target: usize,
    kind: InstructionType,
    rng: &mut R,
) -> Option<Parts> {
    let category = view.objects[target].category;
    let base = Parts::category(category);
    let unique = |p: &Parts| view.resolve_indices(p) == [target];
    let mut options: Vec<Parts> = match kind {
        InstructionType::A => vec![base.clone()],
        InstructionType::B => attributes(view, target)
            .into_iter()
            .map(|a| with_attribute(&base, a))
            .collect(),
        InstructionType::C => Location::ALL
            .into_iter()
            .map(|l| with_location(&base, l))
            .collect(),
        InstructionType::D => relations(view, target)
            .into_iter()
            .map(|r| with_relation(&base, r))
            .collect(),
        InstructionType::E => return choose_combined(view, target, rng),
    };
    options.shuffle(rng);
    options.into_iter().find(unique)
}

/// Type (e): an attribute with a location or a relation. The location or relation is always
/// judged among the objects that share the attribute (the resolver filters by the attribute
/// first). Preferred, in order: combinations that need both halves (the attribute alone and
/// the location or relation alone are each ambiguous), as people use them; then those where
/// the attribute is shared and the location or relation tells the sharers apart; then any that
/// means the target alone.
fn choose_combined<R: Rng>(view: &SceneView, target: usize, rng: &mut R) -> Option<Parts> {
    let category = view.objects[target].category;
    let base = Parts::category(category);
    let mut options = Vec::new();
    for attribute in attributes(view, target) {
        let with = with_attribute(&base, attribute);
        if !view.resolve_indices(&with).contains(&target) {
            continue;
        }
        for l in Location::ALL {
            options.push(with_location(&with, l));
        }
        for r in relations(view, target) {
            options.push(with_relation(&with, r));
        }
    }
    options.shuffle(rng);
    let unique: Vec<Parts> = options
        .into_iter()
        .filter(|p| view.resolve_indices(p) == [target])
        .collect();
    let attribute_shared = |p: &Parts| {
        let mut attribute_only = p.clone();
        attribute_only.location = None;
        attribute_only.relation = None;
        view.resolve_indices(&attribute_only).len() > 1
    };
    let rest_ambiguous = |p: &Parts| {
        let mut rest_only = p.clone();
        rest_only.attribute = None;
        view.resolve_indices(&rest_only).len() > 1
    };
    unique
        .iter()
        .find(|p| attribute_shared(p) && rest_ambiguous(p))
        .or_else(|| unique.iter().find(|p| attribute_shared(p)))
        .or(unique.first())
        .cloned()
}

fn with_attribute(p: &Parts, a: Attribute) -> Parts {
    Parts {
        attribute: Some(a),
        ..p.clone()
    }
}

fn with_location(p: &Parts, l: Location) -> Parts {
    Parts {
        location: Some(l),
        ..p.clone()
    }
}

fn with_relation(p: &Parts, r: Relation) -> Parts {
    Parts {
        relation: Some(r),
        ..p.clone()
    }
}

/// The attributes that describe `target`: its colour, and the size words that single it out
/// in its category (a size word never stands for several similar objects).
fn attributes(view: &SceneView, target: usize) -> Vec<Attribute> {
    let category = view.objects[target].category;
    let mut out = vec![Attribute::Colour(view.objects[target].colour.clone())];
    for size in [
        Attribute::Big,
        Attribute::Small,
        Attribute::Tall,
        Attribute::Short,
    ] {
        let parts = Parts {
            attribute: Some(size.clone()),
            ..Parts::category(category)
        };
        if view.resolve_indices(&parts) == [target] {
            out.push(size);
        }
    }
    out
}

/// The shortest description of object `j` that means it alone: its category, or its colour
/// and category.
fn anchor_for(view: &SceneView, j: usize) -> Option<Anchor> {
    let o = &view.objects[j];
    [None, Some(Attribute::Colour(o.colour.clone()))]
        .into_iter()
        .map(|attribute| Anchor {
            category: o.category,
            attribute,
        })
        .find(|a| view.anchor(a) == [j])
}

/// Relations of `target` to the other objects, each anchor described uniquely.
fn relations(view: &SceneView, target: usize) -> Vec<Relation> {
    let others: Vec<(usize, Anchor)> = (0..view.objects.len())
        .filter(|&j| j != target)
        .filter_map(|j| anchor_for(view, j).map(|a| (j, a)))
        .collect();
    let mut out = Vec::new();
    for (_, anchor) in &others {
        for word in RelationWord::SINGLE {
            out.push(Relation {
                word,
                anchors: vec![anchor.clone()],
            });
        }
    }
    for (i, (_, a)) in others.iter().enumerate() {
        for (_, b) in &others[i + 1..] {
            out.push(Relation {
                word: RelationWord::Between,
                anchors: vec![a.clone(), b.clone()],
            });
        }
    }
    // "Between the two bottles": a category with exactly two members besides the target.
    for category in crate::objects::Category::ALL {
        let members: Vec<usize> = (0..view.objects.len())
            .filter(|&j| view.objects[j].category == category)
            .collect();
        if members.len() == 2 && !members.contains(&target) {
            let anchor = Anchor {
                category,
                attribute: None,
            };
            out.push(Relation {
                word: RelationWord::Between,
                anchors: vec![anchor.clone(), anchor],
            });
        }
    }
    out
}
