//! Methods as compositions of stages (DESIGN.md's method matrix): a method is a name and a
//! [`Composition`] — one choice per stage — and is built once per worker into [`Stages`], the
//! stage objects an episode runs in a straight line. Adding a method with existing stages is a
//! row of [`NAMED_METHODS`]; adding a stage implementation is its own file in its stage's folder
//! and a choice here.
//!
//! - [`composition`]: the stage choices, their defaults and checks, and the `--compose` syntax;
//! - [`stages`]: a composition built into stage objects, and the straight line they run.

pub mod composition;
pub mod stages;

pub use composition::{
    ComposeError, Composition, GroundingChoice, PlannerChoice, PoseChoice, ProposalsChoice,
    parse_composition,
};
pub use stages::{StageOutputs, Stages};

/// A method: a name, its stages, and one line saying what it is.
#[derive(Clone, Debug, PartialEq)]
pub struct Method {
    /// Name on the command line and in tables.
    pub name: String,
    /// One choice per stage.
    pub composition: Composition,
    /// One line for `--help` and the README.
    pub summary: String,
}

/// The named methods, in table order: name, composition (the `--compose` syntax), summary.
pub const NAMED_METHODS: [(&str, &str, &str); 9] = [
    (
        "ingress",
        "proposals=learned,grounding=ingress,crop=bbox,pose=none,planner=ingress",
        "learned proposals → INGRESS-style caption grounding → 2D box → the INGRESS-style planner",
    ),
    (
        "ours-bbox",
        "proposals=learned,grounding=learned,crop=bbox,seg=on,pose=learned,planner=six-dof",
        "learned proposals → MAttNet-style grounding → box crop → learned segmenter → learned estimator → the 6-DoF planner",
    ),
    (
        "ours-mask",
        "proposals=learned,grounding=learned,crop=mask,seg=on,pose=learned,planner=six-dof",
        "learned proposals → MAttNet-style grounding → mask crop → learned segmenter → learned estimator → the 6-DoF planner",
    ),
    (
        "ours-bbox-noseg",
        "proposals=learned,grounding=learned,crop=bbox,seg=off,pose=learned,planner=six-dof",
        "as ours-bbox without the 3D segmenter",
    ),
    (
        "ours-mask-noseg",
        "proposals=learned,grounding=learned,crop=mask,seg=off,pose=learned,planner=six-dof",
        "as ours-mask without the 3D segmenter",
    ),
    (
        "oracle",
        "grounding=oracle,crop=mask,pose=oracle,planner=six-dof",
        "ground-truth grounding and pose → the 6-DoF planner",
    ),
    (
        "ingress-oracle",
        "grounding=oracle,crop=bbox,pose=none,planner=ingress",
        "ground-truth 2D box → the INGRESS-style planner (the box's point cluster, top-down antipodal grasps)",
    ),
    (
        "box-centre-oracle",
        "grounding=oracle,crop=bbox,pose=none,planner=box-centre",
        "ground-truth 2D box → top-down at the box centre (naive)",
    ),
    (
        "oracle-grounding",
        "grounding=oracle,crop=mask,seg=on,pose=learned,planner=six-dof",
        "ground-truth mask → crop → learned segmenter → learned estimator → the 6-DoF planner",
    ),
];

/// Every named method, in table order.
pub fn named_methods() -> Vec<Method> {
    NAMED_METHODS
        .iter()
        .map(|(name, spec, summary)| Method {
            name: name.to_string(),
            composition: parse_composition(spec).expect("named methods are valid compositions"),
            summary: summary.to_string(),
        })
        .collect()
}

/// The named method called `name`, or an error listing the known ones.
pub fn method(name: &str) -> Result<Method, String> {
    named_methods()
        .into_iter()
        .find(|m| m.name == name)
        .ok_or_else(|| {
            let known: Vec<&str> = NAMED_METHODS.iter().map(|m| m.0).collect();
            format!(
                "unknown method `{name}`: known methods are {} (or give your own with --compose)",
                known.join(", ")
            )
        })
}

/// A user's composition under a user's name, checked against the named methods' names.
pub fn composed_method(name: &str, spec: &str) -> Result<Method, String> {
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
    {
        return Err(format!(
            "--name `{name}`: use letters, digits, `-`, `_` or `.` (it names files and table rows)"
        ));
    }
    if NAMED_METHODS.iter().any(|m| m.0 == name) {
        return Err(format!(
            "--name `{name}` is a named method: give the composition another name"
        ));
    }
    let composition = parse_composition(spec).map_err(|e| format!("--compose: {e}"))?;
    Ok(Method {
        name: name.to_string(),
        summary: composition.to_string(),
        composition,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_named_method_is_a_valid_composition_with_a_unique_name() {
        let methods = named_methods();
        assert_eq!(methods.len(), NAMED_METHODS.len());
        for (i, m) in methods.iter().enumerate() {
            assert!(methods[i + 1..].iter().all(|o| o.name != m.name));
        }
    }

    #[test]
    fn unknown_names_list_the_known_ones() {
        let e = method("nope").unwrap_err();
        assert!(
            e.contains("oracle-grounding") && e.contains("--compose"),
            "{e}"
        );
        assert!(composed_method("oracle", "pose=oracle").is_err());
        assert!(composed_method("my variant", "pose=oracle").is_err());
        let m = composed_method("box-noseg", "crop=bbox,seg=off").unwrap();
        assert_eq!(m.composition.pose, PoseChoice::Learned);
        assert!(!m.composition.segment);
    }
}
