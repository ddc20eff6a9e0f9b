//! The referent resolver: which objects of a scene satisfy an instruction's parts. The spatial
//! words are defined here once, as a person reads a tabletop from the camera's side of it. It
//! is the check on generated instructions, the benchmark's ground truth for every description
//! of types c–e, and the training signal of a learned grounder.
//!
//! Every spatial word is measured in the **table frame of the view**: *forward* is the distance
//! along the table in the direction the camera looks (its optical axis projected onto the
//! table), *sideways* the distance across it (positive to the image's right), both from the
//! camera to an object's centre, in metres. Radial distance from the camera is not used: an
//! object 20–25 cm to the side of another at the same forward distance is 5–7 cm farther from
//! the camera, which reads as "behind" although a person sees the two side by side.
//!
//! - **behind / in front of** the anchor: the forward difference is at least
//!   [`FORWARD_MARGIN_M`] and at least the sideways difference (within 45° of straight behind
//!   or in front), and the two are roughly in line: at most [`IN_LINE_M`] apart across the
//!   table (farther apart, a person sees them as diagonal neighbours).
//! - **left / right of** the anchor: the sideways difference is at least [`SIDE_MARGIN_M`] and
//!   larger than the forward difference (within 45° of straight across).
//! - **nearest / farthest**: the extreme forward distance, at least [`FORWARD_MARGIN_M`] ahead
//!   of every other candidate.
//! - **leftmost / rightmost**: the extreme sideways position, at least [`SIDE_MARGIN_M`] ahead
//!   of every other candidate. **middle**: the median of an odd number (three or more) left to
//!   right, at least [`SIDE_MARGIN_M`] from each neighbour.
//! - **next to** the anchor: footprints at most [`NEXT_TO_GAP_M`] apart, and every other
//!   object of the target's category at least [`NEXT_TO_CLEAR_M`] farther from the anchor.
//! - **between** two anchors: on the table plane, the projection onto the segment joining them
//!   falls in its middle ([`BETWEEN_SPAN`]) and the object's centre is within
//!   [`BETWEEN_OFFSET_M`] (and [`BETWEEN_OFFSET`] of the segment's length) of it.
//! - **big / small**: the extreme bounding-box volume beats every other of the category by
//!   [`VOLUME_RATIO`]; **tall / short**: the extreme height beats every other by
//!   [`HEIGHT_RATIO`] and by [`HEIGHT_DIFF_M`].
//!
//! A location or size word needs at least two objects to compare. The margins are sized to
//! what the 640×480 D415 image shows at the benchmark's ranges (0.55–1.0 m from the camera to
//! the objects; fx = 615 px): 4 cm across the table is 25–45 px in the image, and 5 cm along it,
//! foreshortened by the camera's 40–50° downward view, 20–35 px — differences a person sees at
//! a glance. Smaller ones (a bowl 3 cm farther, a cup 1.5 cm to the side) are ties.

use super::parts::{Anchor, Attribute, Location, Parts, RelationWord};
use crate::geometry::{CameraPose, Intrinsics, Pose, Vector3};
use crate::objects::{Category, ObjectRecord};

/// Across the table: a smaller sideways difference is a tie (left/right, leftmost/rightmost,
/// middle), metres.
pub const SIDE_MARGIN_M: f64 = 0.04;
/// Along the table: a smaller forward difference is a tie (behind/in front, nearest/farthest),
/// metres.
pub const FORWARD_MARGIN_M: f64 = 0.05;
/// "Behind"/"in front of" need the two at most this far apart across the table (about two
/// mugs' width), metres.
pub const IN_LINE_M: f64 = 0.15;
/// "Next to": footprints at most this far apart, metres…
pub const NEXT_TO_GAP_M: f64 = 0.08;
/// …and every other object of the target's category at least this much farther from the
/// anchor, metres.
pub const NEXT_TO_CLEAR_M: f64 = 0.04;
/// "Between": the object's projection onto the segment joining the anchors' centres (on the
/// table) falls in this middle part of it…
pub const BETWEEN_SPAN: (f64, f64) = (0.2, 0.8);
/// …and its centre lies at most this far off the segment, metres…
pub const BETWEEN_OFFSET_M: f64 = 0.06;
/// …and at most this fraction of the anchors' separation.
pub const BETWEEN_OFFSET: f64 = 0.3;
/// "Big"/"small" need the extreme object's volume to beat every other by this ratio (1.5 in
/// volume is about 15% in each dimension).
pub const VOLUME_RATIO: f64 = 1.5;
/// "Tall"/"short" need the extreme object's height to beat every other by this ratio…
pub const HEIGHT_RATIO: f64 = 1.2;
/// …and by this much (about 10 px in the image at 0.9 m), metres.
pub const HEIGHT_DIFF_M: f64 = 0.015;

/// One object as the resolver sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewObject {
    /// Scene id.
    pub id: String,
    /// Category.
    pub category: Category,
    /// Colour word (`transparent` for glass).
    pub colour: String,
    /// Bounding-box volume, m³.
    pub volume: f64,
    /// Height, metres.
    pub height: f64,
    /// Image position of the box centre, pixels (for pictures).
    pub pixel: (f64, f64),
    /// Distance along the table from the camera, in the direction it looks, metres.
    pub forward: f64,
    /// Distance across the table from the camera's axis, positive to the image's right, metres.
    pub sideways: f64,
    /// Footprint centre on the table.
    pub xy: (f64, f64),
    /// Footprint radius.
    pub radius: f64,
}

impl ViewObject {
    /// An object of `category` centred at world point `centre`, as `camera` sees it (colour,
    /// size and footprint left for the caller: none, 1 litre, 10 cm, 4 cm).
    pub fn seen_at(
        id: &str,
        category: Category,
        centre: &Vector3,
        camera: &CameraPose,
        k: &Intrinsics,
    ) -> ViewObject {
        let from_eye = centre.xy() - camera.position().coords.xy();
        let (ahead, right) = table_axes(camera);
        ViewObject {
            id: id.to_string(),
            category,
            colour: String::new(),
            volume: 0.001,
            height: 0.1,
            pixel: k
                .project(&camera.to_camera(&(*centre).into()))
                .unwrap_or((f64::NAN, f64::NAN)),
            forward: from_eye.dot(&ahead),
            sideways: from_eye.dot(&right),
            xy: (centre.x, centre.y),
            radius: 0.04,
        }
    }
}

/// The view's table frame: the camera's looking direction projected onto the table, and the
/// direction to the image's right on it (unit vectors in the world's x-y plane).
pub fn table_axes(camera: &CameraPose) -> (nalgebra::Vector2<f64>, nalgebra::Vector2<f64>) {
    let look = camera.world_from_camera.rotation * Vector3::z();
    let ahead = look.xy().normalize();
    // The world's z is up, so the image's right on the table is the look direction turned
    // clockwise seen from above.
    (ahead, nalgebra::Vector2::new(ahead.y, -ahead.x))
}

/// A scene's objects in the camera's view.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneView {
    /// The objects, in scene order.
    pub objects: Vec<ViewObject>,
}

impl SceneView {
    /// The view of objects `(id, record, pose)` from a camera.
    pub fn new(
        objects: &[(String, &ObjectRecord, Pose)],
        camera: &CameraPose,
        k: &Intrinsics,
    ) -> SceneView {
        let objects = objects
            .iter()
            .map(|(id, record, pose)| {
                let mut o =
                    ViewObject::seen_at(id, record.category, &pose.translation.vector, camera, k);
                o.colour = record.colour.name.clone();
                o.volume = record.size.iter().product();
                o.height = record.size[1];
                o.radius = super::file::footprint_radius(record);
                o
            })
            .collect();
        SceneView { objects }
    }

    /// The view of a loaded scene from the camera that renders it (its true pose: the words
    /// describe the image a person sees).
    pub fn of_scene(
        scene: &super::file::SceneFile,
        library: &crate::objects::Library,
    ) -> SceneView {
        let objects: Vec<(String, &ObjectRecord, Pose)> = scene
            .objects
            .iter()
            .zip(scene.records(library))
            .map(|(o, r)| (o.id.clone(), r, Pose::from(&o.pose)))
            .collect();
        let rig = super::world::scene_camera(&scene.camera);
        SceneView::new(&objects, &rig.actual, &rig.intrinsics)
    }

    /// The scene ids of the objects that satisfy `parts`, in scene order.
    pub fn resolve(&self, parts: &Parts) -> Vec<&str> {
        self.resolve_indices(parts)
            .into_iter()
            .map(|i| self.objects[i].id.as_str())
            .collect()
    }

    /// As [`SceneView::resolve`], as indices.
    pub fn resolve_indices(&self, parts: &Parts) -> Vec<usize> {
        let mut set = self.described(parts.category, parts.attribute.as_ref());
        if let Some(location) = parts.location {
            set = self.locate(&set, location);
        }
        if let Some(relation) = &parts.relation {
            let anchors: Vec<Vec<usize>> =
                relation.anchors.iter().map(|a| self.anchor(a)).collect();
            let same = relation.anchors.len() == 2 && relation.anchors[0] == relation.anchors[1];
            set.retain(|&x| self.related(x, relation.word, &anchors, same));
        }
        set
    }

    /// The objects an anchor phrase could mean.
    pub fn anchor(&self, anchor: &Anchor) -> Vec<usize> {
        self.described(anchor.category, anchor.attribute.as_ref())
    }

    /// Objects of `category` with `attribute`.
    fn described(&self, category: Category, attribute: Option<&Attribute>) -> Vec<usize> {
        let of_category: Vec<usize> = (0..self.objects.len())
            .filter(|&i| self.objects[i].category == category)
            .collect();
        let Some(attribute) = attribute else {
            return of_category;
        };
        match attribute {
            Attribute::Colour(c) => of_category
                .into_iter()
                .filter(|&i| &self.objects[i].colour == c)
                .collect(),
            Attribute::Big => self.extreme(&of_category, |o| o.volume, true, VOLUME_RATIO, 0.0),
            Attribute::Small => self.extreme(&of_category, |o| o.volume, false, VOLUME_RATIO, 0.0),
            Attribute::Tall => self.extreme(
                &of_category,
                |o| o.height,
                true,
                HEIGHT_RATIO,
                HEIGHT_DIFF_M,
            ),
            Attribute::Short => self.extreme(
                &of_category,
                |o| o.height,
                false,
                HEIGHT_RATIO,
                HEIGHT_DIFF_M,
            ),
        }
    }

    /// The objects of `set` that `value` cannot tell from the largest (`largest`) or smallest:
    /// those within `ratio` or within `min_diff` of it. Nothing when fewer than two are compared
    /// (a lone bowl is not "the big bowl").
    fn extreme(
        &self,
        set: &[usize],
        value: impl Fn(&ViewObject) -> f64,
        largest: bool,
        ratio: f64,
        min_diff: f64,
    ) -> Vec<usize> {
        if set.len() < 2 {
            return Vec::new();
        }
        let v = |i: usize| value(&self.objects[i]);
        let pick = if largest { f64::max } else { f64::min };
        let start = if largest { f64::MIN } else { f64::MAX };
        let best = set.iter().map(|&i| v(i)).fold(start, pick);
        set.iter()
            .copied()
            .filter(|&i| {
                let (hi, lo) = if largest { (best, v(i)) } else { (v(i), best) };
                lo * ratio > hi || hi - lo < min_diff
            })
            .collect()
    }

    /// The objects of `set` at `location`; nothing when fewer than two are compared (a lone
    /// bottle is not "the leftmost bottle").
    fn locate(&self, set: &[usize], location: Location) -> Vec<usize> {
        if set.len() < 2 {
            return Vec::new();
        }
        let s = |i: usize| self.objects[i].sideways;
        let f = |i: usize| self.objects[i].forward;
        let within = |key: &dyn Fn(usize) -> f64, margin: f64, lowest: bool| -> Vec<usize> {
            let sign = if lowest { 1.0 } else { -1.0 };
            let best = set.iter().map(|&i| sign * key(i)).fold(f64::MAX, f64::min);
            set.iter()
                .copied()
                .filter(|&i| sign * key(i) < best + margin)
                .collect()
        };
        match location {
            Location::Leftmost => within(&s, SIDE_MARGIN_M, true),
            Location::Rightmost => within(&s, SIDE_MARGIN_M, false),
            Location::Nearest => within(&f, FORWARD_MARGIN_M, true),
            Location::Farthest => within(&f, FORWARD_MARGIN_M, false),
            Location::Middle => {
                if set.len() < 3 || set.len().is_multiple_of(2) {
                    return Vec::new();
                }
                let mut order = set.to_vec();
                order.sort_by(|&a, &b| s(a).total_cmp(&s(b)));
                let centre = s(order[order.len() / 2]);
                order
                    .into_iter()
                    .filter(|&i| (s(i) - centre).abs() < SIDE_MARGIN_M)
                    .collect()
            }
        }
    }

    fn related(&self, x: usize, word: RelationWord, anchors: &[Vec<usize>], same: bool) -> bool {
        if word == RelationWord::Between {
            if same {
                let a = &anchors[0];
                return a.len() == 2 && !a.contains(&x) && self.between(x, a[0], a[1]);
            }
            return anchors[0].iter().any(|&a| {
                anchors[1]
                    .iter()
                    .any(|&b| a != b && a != x && b != x && self.between(x, a, b))
            });
        }
        anchors[0].iter().any(|&a| a != x && self.holds(x, word, a))
    }

    /// Whether object `x` stands in relation `word` to object `a`.
    pub fn holds(&self, x: usize, word: RelationWord, a: usize) -> bool {
        let (ox, oa) = (&self.objects[x], &self.objects[a]);
        let ds = ox.sideways - oa.sideways;
        let df = ox.forward - oa.forward;
        match word {
            RelationWord::Behind => {
                df >= FORWARD_MARGIN_M && df >= ds.abs() && ds.abs() <= IN_LINE_M
            }
            RelationWord::InFrontOf => {
                -df >= FORWARD_MARGIN_M && -df >= ds.abs() && ds.abs() <= IN_LINE_M
            }
            RelationWord::LeftOf => -ds >= SIDE_MARGIN_M && ds.abs() > df.abs(),
            RelationWord::RightOf => ds >= SIDE_MARGIN_M && ds.abs() > df.abs(),
            RelationWord::NextTo => {
                let gap = self.gap(x, a);
                gap <= NEXT_TO_GAP_M
                    && (0..self.objects.len())
                        .filter(|&y| y != x && y != a && self.objects[y].category == ox.category)
                        .all(|y| self.gap(y, a) >= gap + NEXT_TO_CLEAR_M)
            }
            RelationWord::Between => false,
        }
    }

    /// The distance between two objects' footprints on the table, metres (negative when they
    /// overlap).
    pub fn gap(&self, x: usize, a: usize) -> f64 {
        let (ox, oa) = (&self.objects[x], &self.objects[a]);
        let centres = ((ox.xy.0 - oa.xy.0).powi(2) + (ox.xy.1 - oa.xy.1).powi(2)).sqrt();
        centres - ox.radius - oa.radius
    }

    /// Whether `x` lies between `a` and `b` on the table.
    pub fn between(&self, x: usize, a: usize, b: usize) -> bool {
        let p = |i: usize| {
            let (x, y) = self.objects[i].xy;
            Vector3::new(x, y, 0.0)
        };
        let (pa, pb, px) = (p(a), p(b), p(x));
        let ab = pb - pa;
        let length = ab.norm();
        if length < 1e-3 {
            return false;
        }
        let t = (px - pa).dot(&ab) / (length * length);
        let off = (px - (pa + ab * t)).norm();
        (BETWEEN_SPAN.0..=BETWEEN_SPAN.1).contains(&t)
            && off <= BETWEEN_OFFSET_M
            && off <= BETWEEN_OFFSET * length
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::parts::Relation;
    use crate::sim::{CameraRig, TABLE};

    /// A hand-made view from the benchmark's D415 (on the base, looking along +x: forward is
    /// x − 0.12 m, sideways is −y): (id, category, colour, x, y) on the table.
    fn view(objects: &[(&str, Category, &str, f64, f64)]) -> SceneView {
        let rig = CameraRig::d415_on_base();
        SceneView {
            objects: objects
                .iter()
                .map(|&(id, category, colour, x, y)| {
                    let centre = Vector3::new(x, y, TABLE.top_z + 0.05);
                    let mut o =
                        ViewObject::seen_at(id, category, &centre, &rig.actual, &rig.intrinsics);
                    o.colour = colour.into();
                    o
                })
                .collect(),
        }
    }

    fn parts(category: Category) -> Parts {
        Parts::category(category)
    }

    fn located(category: Category, location: Location) -> Parts {
        Parts {
            location: Some(location),
            ..parts(category)
        }
    }

    fn related(category: Category, word: RelationWord, anchors: &[Category]) -> Parts {
        Parts {
            relation: Some(Relation {
                word,
                anchors: anchors
                    .iter()
                    .map(|&c| Anchor {
                        category: c,
                        attribute: None,
                    })
                    .collect(),
            }),
            ..parts(category)
        }
    }

    use Category::{Bottle, Bowl, Mug};

    #[test]
    fn the_table_frame_follows_the_camera() {
        let v = view(&[("o1", Mug, "red", 0.62, 0.10)]);
        let o = &v.objects[0];
        assert!((o.forward - 0.50).abs() < 1e-9 && (o.sideways + 0.10).abs() < 1e-9);
        assert!(o.pixel.0 < 320.0, "left on the table is left in the image");
    }

    #[test]
    fn a_lone_category_resolves_alone() {
        let v = view(&[("o1", Mug, "red", 0.6, 0.2), ("o2", Bowl, "red", 0.6, 0.0)]);
        assert_eq!(v.resolve(&parts(Mug)), ["o1"]);
    }

    #[test]
    fn colour_singles_out_within_the_category() {
        let v = view(&[("o1", Mug, "red", 0.6, 0.2), ("o2", Mug, "blue", 0.6, 0.0)]);
        let mut p = parts(Mug);
        p.attribute = Some(Attribute::Colour("blue".into()));
        assert_eq!(v.resolve(&p), ["o2"]);
    }

    #[test]
    fn leftmost_rightmost_and_middle_go_across_the_table() {
        let v = view(&[
            ("o1", Mug, "red", 0.55, 0.25),
            ("o2", Mug, "red", 0.70, 0.0),
            ("o3", Mug, "red", 0.60, -0.25),
        ]);
        assert_eq!(v.resolve(&located(Mug, Location::Leftmost)), ["o1"]);
        assert_eq!(v.resolve(&located(Mug, Location::Rightmost)), ["o3"]);
        assert_eq!(v.resolve(&located(Mug, Location::Middle)), ["o2"]);
    }

    #[test]
    fn a_tie_across_leaves_leftmost_ambiguous() {
        let v = view(&[
            ("o1", Bottle, "red", 0.50, 0.25),
            ("o2", Bottle, "red", 0.75, 0.23),
            ("o3", Bottle, "red", 0.60, -0.20),
        ]);
        assert_eq!(
            v.resolve(&located(Bottle, Location::Leftmost)),
            ["o1", "o2"]
        );
    }

    #[test]
    fn middle_needs_an_odd_number_and_a_clear_gap_to_each_neighbour() {
        let two = view(&[("o1", Bowl, "red", 0.6, 0.2), ("o2", Bowl, "red", 0.6, 0.0)]);
        assert!(two.resolve(&located(Bowl, Location::Middle)).is_empty());
        // Two bowls 3 cm apart across the table, one behind the other: neither is the middle.
        let v = view(&[
            ("o1", Bowl, "red", 0.55, 0.25),
            ("o2", Bowl, "red", 0.55, 0.00),
            ("o3", Bowl, "red", 0.75, -0.03),
        ]);
        assert_eq!(v.resolve(&located(Bowl, Location::Middle)), ["o2", "o3"]);
    }

    #[test]
    fn a_lone_object_has_no_location() {
        let v = view(&[
            ("o1", Bottle, "red", 0.6, 0.1),
            ("o2", Bowl, "red", 0.6, -0.1),
        ]);
        assert!(v.resolve(&located(Bottle, Location::Leftmost)).is_empty());
    }

    #[test]
    fn nearest_and_farthest_follow_the_forward_distance() {
        let v = view(&[
            ("o1", Bowl, "red", 0.50, 0.0),
            ("o2", Bowl, "red", 0.72, 0.05),
        ]);
        assert_eq!(v.resolve(&located(Bowl, Location::Nearest)), ["o1"]);
        assert_eq!(v.resolve(&located(Bowl, Location::Farthest)), ["o2"]);
    }

    #[test]
    fn nearly_equal_forward_distances_give_no_farthest_however_far_apart_across() {
        // 1.5 cm apart along the table, 40 cm across: far apart from the camera, yet level.
        let v = view(&[
            ("o1", Bowl, "red", 0.700, 0.30),
            ("o2", Bowl, "red", 0.715, -0.10),
            ("o3", Bowl, "red", 0.50, 0.0),
        ]);
        assert_eq!(v.resolve(&located(Bowl, Location::Farthest)), ["o1", "o2"]);
    }

    #[test]
    fn side_by_side_objects_are_never_behind_each_other_even_far_to_the_side() {
        // Same forward distance; the outer one is 12 cm farther from the camera.
        let v = view(&[
            ("o1", Mug, "red", 0.60, -0.45),
            ("o2", Bowl, "red", 0.60, -0.25),
        ]);
        assert!(
            v.resolve(&related(Mug, RelationWord::Behind, &[Bowl]))
                .is_empty()
        );
        assert!(
            v.resolve(&related(Bowl, RelationWord::InFrontOf, &[Mug]))
                .is_empty()
        );
        assert_eq!(
            v.resolve(&related(Mug, RelationWord::RightOf, &[Bowl])),
            ["o1"]
        );
    }

    #[test]
    fn straight_behind_by_six_cm_is_behind_and_by_four_is_level() {
        let v = view(&[
            ("o1", Mug, "red", 0.66, 0.0),
            ("o2", Bowl, "red", 0.60, 0.0),
        ]);
        assert_eq!(
            v.resolve(&related(Mug, RelationWord::Behind, &[Bowl])),
            ["o1"]
        );
        assert_eq!(
            v.resolve(&related(Bowl, RelationWord::InFrontOf, &[Mug])),
            ["o2"]
        );
        let level = view(&[
            ("o1", Mug, "red", 0.64, 0.0),
            ("o2", Bowl, "red", 0.60, 0.0),
        ]);
        assert!(
            level
                .resolve(&related(Mug, RelationWord::Behind, &[Bowl]))
                .is_empty()
        );
    }

    #[test]
    fn diagonal_neighbours_far_apart_across_are_not_behind() {
        // 30 cm farther and 28 cm to the side: within 45°, but not in line.
        let v = view(&[
            ("o1", Mug, "red", 0.90, -0.28),
            ("o2", Bowl, "red", 0.60, 0.0),
        ]);
        assert!(
            v.resolve(&related(Mug, RelationWord::Behind, &[Bowl]))
                .is_empty()
        );
        let v = view(&[
            ("o1", Mug, "red", 0.75, -0.12),
            ("o2", Bowl, "red", 0.60, 0.0),
        ]);
        assert_eq!(
            v.resolve(&related(Mug, RelationWord::Behind, &[Bowl])),
            ["o1"]
        );
    }

    #[test]
    fn more_than_45_degrees_off_is_beside_not_behind() {
        // 8 cm farther but 12 cm to the side.
        let v = view(&[
            ("o1", Mug, "red", 0.68, -0.12),
            ("o2", Bowl, "red", 0.60, 0.0),
        ]);
        assert!(
            v.resolve(&related(Mug, RelationWord::Behind, &[Bowl]))
                .is_empty()
        );
        assert_eq!(
            v.resolve(&related(Mug, RelationWord::RightOf, &[Bowl])),
            ["o1"]
        );
        // 20 cm in front and 3 cm to the side: in front, not beside.
        let v = view(&[
            ("o1", Mug, "red", 0.50, -0.03),
            ("o2", Bowl, "red", 0.70, 0.0),
        ]);
        assert!(
            v.resolve(&related(Mug, RelationWord::RightOf, &[Bowl]))
                .is_empty()
        );
        assert_eq!(
            v.resolve(&related(Mug, RelationWord::InFrontOf, &[Bowl])),
            ["o1"]
        );
    }

    #[test]
    fn left_and_right_need_the_margin() {
        let v = view(&[
            ("o1", Mug, "red", 0.60, 0.10),
            ("o2", Bowl, "red", 0.60, 0.0),
            ("o3", Mug, "blue", 0.60, -0.03),
        ]);
        assert_eq!(
            v.resolve(&related(Mug, RelationWord::LeftOf, &[Bowl])),
            ["o1"]
        );
        assert!(
            v.resolve(&related(Mug, RelationWord::RightOf, &[Bowl]))
                .is_empty(),
            "3 cm is a tie"
        );
    }

    #[test]
    fn next_to_needs_the_target_clearly_closest_of_its_category() {
        // Footprints: radius 4 cm each. o1's gap to the bowl is 2 cm, o3's 4 cm: too close a
        // second.
        let v = view(&[
            ("o1", Mug, "red", 0.60, 0.10),
            ("o2", Bowl, "red", 0.60, 0.0),
            ("o3", Mug, "blue", 0.72, 0.0),
        ]);
        assert!(
            v.resolve(&related(Mug, RelationWord::NextTo, &[Bowl]))
                .is_empty()
        );
        let v = view(&[
            ("o1", Mug, "red", 0.60, 0.10),
            ("o2", Bowl, "red", 0.60, 0.0),
            ("o3", Mug, "blue", 0.60, -0.25),
        ]);
        assert_eq!(
            v.resolve(&related(Mug, RelationWord::NextTo, &[Bowl])),
            ["o1"]
        );
    }

    #[test]
    fn between_is_close_to_the_segment_on_the_table() {
        let on_line = view(&[
            ("o1", Mug, "red", 0.60, 0.20),
            ("o2", Bowl, "red", 0.62, 0.0),
            ("o3", Mug, "red", 0.60, -0.20),
        ]);
        let p = related(Bowl, RelationWord::Between, &[Mug, Mug]);
        assert_eq!(on_line.resolve(&p), ["o2"]);
        let off_line = view(&[
            ("o1", Mug, "red", 0.60, 0.20),
            ("o2", Bowl, "red", 0.77, 0.0),
            ("o3", Mug, "red", 0.60, -0.20),
        ]);
        assert!(off_line.resolve(&p).is_empty(), "17 cm off the line");
        let at_an_end = view(&[
            ("o1", Mug, "red", 0.60, 0.20),
            ("o2", Bowl, "red", 0.60, -0.17),
            ("o3", Mug, "red", 0.60, -0.20),
        ]);
        assert!(at_an_end.resolve(&p).is_empty());
    }

    #[test]
    fn the_two_anchors_must_be_exactly_two() {
        let v = view(&[
            ("o1", Bottle, "red", 0.60, 0.20),
            ("o2", Mug, "red", 0.60, 0.0),
            ("o3", Bottle, "red", 0.60, -0.20),
            ("o4", Bottle, "red", 0.70, -0.30),
        ]);
        let p = related(Mug, RelationWord::Between, &[Bottle, Bottle]);
        assert!(
            v.resolve(&p).is_empty(),
            "three bottles are not 'the two bottles'"
        );
    }

    #[test]
    fn tall_and_short_need_a_difference_one_can_see() {
        let mut v = view(&[("o1", Bowl, "red", 0.6, 0.2), ("o2", Bowl, "red", 0.6, 0.0)]);
        v.objects[0].height = 0.046;
        v.objects[1].height = 0.040;
        let mut p = parts(Bowl);
        p.attribute = Some(Attribute::Tall);
        assert_eq!(v.resolve(&p).len(), 2, "6 mm is not a visible difference");
        v.objects[0].height = 0.060;
        assert_eq!(v.resolve(&p), ["o1"]);
        p.attribute = Some(Attribute::Short);
        assert_eq!(v.resolve(&p), ["o2"]);
    }

    #[test]
    fn big_and_small_need_a_clear_volume_ratio() {
        let mut v = view(&[("o1", Mug, "red", 0.6, 0.2), ("o2", Mug, "red", 0.6, 0.0)]);
        v.objects[0].volume = 0.0013;
        let mut p = parts(Mug);
        p.attribute = Some(Attribute::Big);
        assert_eq!(
            v.resolve(&p).len(),
            2,
            "30% more volume is under 10% per dimension"
        );
        v.objects[0].volume = 0.0016;
        assert_eq!(v.resolve(&p), ["o1"]);
    }
}
