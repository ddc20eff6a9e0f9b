//! The referent resolver: which objects of a scene satisfy an instruction's parts. The spatial
//! words are defined here once, in the camera's view (DESIGN.md): left/right by the image
//! column of an object's centre, front/behind by its distance from the camera along the table,
//! "between" in the image plane. It is the check on generated instructions and, later, an
//! oracle grounder.

use super::parts::{Anchor, Attribute, Location, Parts, RelationWord};
use crate::geometry::{CameraPose, Intrinsics, Pose, Vector3};
use crate::objects::{Category, ObjectRecord};

/// Two objects whose image columns differ by less than this are side by side, not left/right
/// of each other, pixels.
pub const SIDE_MARGIN_PX: f64 = 20.0;
/// Two objects whose distances from the camera differ by less than this are level, metres.
pub const DEPTH_MARGIN_M: f64 = 0.05;
/// "Behind" and "in front of" need the two roughly in line: image columns at most this far
/// apart, pixels.
pub const IN_LINE_PX: f64 = 200.0;
/// "Next to": footprints at most this far apart, metres.
pub const NEXT_TO_GAP_M: f64 = 0.08;
/// "Between": the object's projection onto the line joining the anchors' centres falls in
/// this middle part of the segment…
pub const BETWEEN_SPAN: (f64, f64) = (0.2, 0.8);
/// …and it lies at most this fraction of the anchors' separation off the line (image plane).
pub const BETWEEN_OFFSET: f64 = 0.3;
/// "Big"/"small" need the extreme object's volume to beat the next by this ratio.
pub const VOLUME_RATIO: f64 = 1.25;
/// "Tall"/"short" need the extreme object's height to beat the next by this ratio.
pub const HEIGHT_RATIO: f64 = 1.12;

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
    /// Image position of the box centre, pixels.
    pub pixel: (f64, f64),
    /// Distance from the camera to the object's footprint centre along the table, metres.
    pub distance: f64,
    /// Footprint centre on the table.
    pub xy: (f64, f64),
    /// Footprint radius.
    pub radius: f64,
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
        let eye = camera.position();
        let objects = objects
            .iter()
            .map(|(id, record, pose)| {
                let c = pose.translation.vector;
                let pixel = k
                    .project(&camera.to_camera(&c.into()))
                    .unwrap_or((f64::NAN, f64::NAN));
                ViewObject {
                    id: id.clone(),
                    category: record.category,
                    colour: record.colour.name.clone(),
                    volume: record.size.iter().product(),
                    height: record.size[1],
                    pixel,
                    distance: (c.xy() - eye.coords.xy()).norm(),
                    xy: (c.x, c.y),
                    radius: super::file::footprint_radius(record),
                }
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
            Attribute::Big => self.extreme(&of_category, |o| o.volume, VOLUME_RATIO),
            Attribute::Small => self.extreme(&of_category, |o| 1.0 / o.volume, VOLUME_RATIO),
            Attribute::Tall => self.extreme(&of_category, |o| o.height, HEIGHT_RATIO),
            Attribute::Short => self.extreme(&of_category, |o| 1.0 / o.height, HEIGHT_RATIO),
        }
    }

    /// The objects whose `value` comes within `ratio` of the largest; nothing when fewer than
    /// two are compared (a lone bowl is not "the big bowl").
    fn extreme(&self, set: &[usize], value: impl Fn(&ViewObject) -> f64, ratio: f64) -> Vec<usize> {
        if set.len() < 2 {
            return Vec::new();
        }
        let best = set
            .iter()
            .map(|&i| value(&self.objects[i]))
            .fold(f64::MIN, f64::max);
        set.iter()
            .copied()
            .filter(|&i| value(&self.objects[i]) * ratio > best)
            .collect()
    }

    /// The objects of `set` at `location`; nothing when fewer than two are compared (a lone
    /// bottle is not "the leftmost bottle").
    fn locate(&self, set: &[usize], location: Location) -> Vec<usize> {
        if set.len() < 2 {
            return Vec::new();
        }
        let u = |i: usize| self.objects[i].pixel.0;
        let d = |i: usize| self.objects[i].distance;
        let within = |key: &dyn Fn(usize) -> f64, margin: f64, lowest: bool| -> Vec<usize> {
            let sign = if lowest { 1.0 } else { -1.0 };
            let best = set.iter().map(|&i| sign * key(i)).fold(f64::MAX, f64::min);
            set.iter()
                .copied()
                .filter(|&i| sign * key(i) < best + margin)
                .collect()
        };
        match location {
            Location::Leftmost => within(&u, SIDE_MARGIN_PX, true),
            Location::Rightmost => within(&u, SIDE_MARGIN_PX, false),
            Location::Nearest => within(&d, DEPTH_MARGIN_M, true),
            Location::Farthest => within(&d, DEPTH_MARGIN_M, false),
            Location::Middle => {
                if set.len() < 3 || set.len().is_multiple_of(2) {
                    return Vec::new();
                }
                let mut order = set.to_vec();
                order.sort_by(|&a, &b| u(a).total_cmp(&u(b)));
                let m = order.len() / 2;
                let centre = u(order[m]);
                order
                    .into_iter()
                    .filter(|&i| (u(i) - centre).abs() < SIDE_MARGIN_PX)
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
        let du = ox.pixel.0 - oa.pixel.0;
        let dd = ox.distance - oa.distance;
        match word {
            RelationWord::Behind => dd >= DEPTH_MARGIN_M && du.abs() <= IN_LINE_PX,
            RelationWord::InFrontOf => dd <= -DEPTH_MARGIN_M && du.abs() <= IN_LINE_PX,
            RelationWord::LeftOf => du <= -SIDE_MARGIN_PX,
            RelationWord::RightOf => du >= SIDE_MARGIN_PX,
            RelationWord::NextTo => {
                let centres = ((ox.xy.0 - oa.xy.0).powi(2) + (ox.xy.1 - oa.xy.1).powi(2)).sqrt();
                centres - ox.radius - oa.radius <= NEXT_TO_GAP_M
            }
            RelationWord::Between => false,
        }
    }

    /// Whether `x` lies between `a` and `b` in the image plane.
    pub fn between(&self, x: usize, a: usize, b: usize) -> bool {
        let p = |i: usize| {
            let (u, v) = self.objects[i].pixel;
            Vector3::new(u, v, 0.0)
        };
        let (pa, pb, px) = (p(a), p(b), p(x));
        let ab = pb - pa;
        let length = ab.norm();
        if length < 1.0 {
            return false;
        }
        let t = (px - pa).dot(&ab) / (length * length);
        let off = (px - (pa + ab * t)).norm();
        (BETWEEN_SPAN.0..=BETWEEN_SPAN.1).contains(&t) && off <= BETWEEN_OFFSET * length
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::parts::Relation;

    /// A hand-made view: (id, category, colour, pixel u, distance, x, y).
    fn view(objects: &[(&str, Category, &str, f64, f64)]) -> SceneView {
        SceneView {
            objects: objects
                .iter()
                .map(|&(id, category, colour, u, distance)| ViewObject {
                    id: id.into(),
                    category,
                    colour: colour.into(),
                    volume: 0.001,
                    height: 0.1,
                    pixel: (u, 240.0),
                    distance,
                    xy: (distance, -(u - 320.0) / 600.0),
                    radius: 0.04,
                })
                .collect(),
        }
    }

    fn parts(category: Category) -> Parts {
        Parts::category(category)
    }

    fn relation(word: RelationWord, anchors: &[Category]) -> Option<Relation> {
        Some(Relation {
            word,
            anchors: anchors
                .iter()
                .map(|&c| Anchor {
                    category: c,
                    attribute: None,
                })
                .collect(),
        })
    }

    use Category::{Bottle, Bowl, Mug};

    #[test]
    fn a_lone_category_resolves_alone() {
        let v = view(&[
            ("o1", Mug, "red", 100.0, 0.8),
            ("o2", Bowl, "red", 300.0, 0.8),
        ]);
        assert_eq!(v.resolve(&parts(Mug)), ["o1"]);
    }

    #[test]
    fn colour_singles_out_within_the_category() {
        let v = view(&[
            ("o1", Mug, "red", 100.0, 0.8),
            ("o2", Mug, "blue", 300.0, 0.8),
        ]);
        let mut p = parts(Mug);
        p.attribute = Some(Attribute::Colour("blue".into()));
        assert_eq!(v.resolve(&p), ["o2"]);
    }

    #[test]
    fn leftmost_and_rightmost_follow_image_columns() {
        let v = view(&[
            ("o1", Mug, "red", 100.0, 0.8),
            ("o2", Mug, "red", 300.0, 0.8),
            ("o3", Mug, "red", 500.0, 0.8),
        ]);
        let mut p = parts(Mug);
        p.location = Some(Location::Leftmost);
        assert_eq!(v.resolve(&p), ["o1"]);
        p.location = Some(Location::Rightmost);
        assert_eq!(v.resolve(&p), ["o3"]);
        p.location = Some(Location::Middle);
        assert_eq!(v.resolve(&p), ["o2"]);
    }

    #[test]
    fn a_tie_in_columns_leaves_leftmost_ambiguous() {
        let v = view(&[
            ("o1", Bottle, "red", 100.0, 0.7),
            ("o2", Bottle, "red", 105.0, 0.9),
            ("o3", Bottle, "red", 400.0, 0.8),
        ]);
        let mut p = parts(Bottle);
        p.location = Some(Location::Leftmost);
        assert_eq!(v.resolve(&p), ["o1", "o2"]);
        p.location = Some(Location::Middle);
        assert_eq!(
            v.resolve(&p),
            ["o1", "o2"],
            "the median ties with its neighbour"
        );
    }

    #[test]
    fn a_lone_object_has_no_location() {
        let v = view(&[
            ("o1", Bottle, "red", 100.0, 0.8),
            ("o2", Bowl, "red", 300.0, 0.8),
        ]);
        let mut p = parts(Bottle);
        p.location = Some(Location::Leftmost);
        assert!(v.resolve(&p).is_empty());
    }

    #[test]
    fn middle_needs_an_odd_number_of_at_least_three() {
        let v = view(&[
            ("o1", Bowl, "red", 100.0, 0.8),
            ("o2", Bowl, "red", 300.0, 0.8),
        ]);
        let mut p = parts(Bowl);
        p.location = Some(Location::Middle);
        assert!(v.resolve(&p).is_empty());
    }

    #[test]
    fn nearest_and_farthest_follow_distance_from_the_camera() {
        let v = view(&[
            ("o1", Bowl, "red", 300.0, 0.6),
            ("o2", Bowl, "red", 320.0, 0.9),
        ]);
        let mut p = parts(Bowl);
        p.location = Some(Location::Nearest);
        assert_eq!(v.resolve(&p), ["o1"]);
        p.location = Some(Location::Farthest);
        assert_eq!(v.resolve(&p), ["o2"]);
    }

    #[test]
    fn behind_and_in_front_need_depth_and_line() {
        let v = view(&[
            ("o1", Mug, "red", 300.0, 0.9),
            ("o2", Bowl, "red", 320.0, 0.7),
            ("o3", Mug, "blue", 620.0, 0.95),
        ]);
        let mut p = parts(Mug);
        p.relation = relation(RelationWord::Behind, &[Bowl]);
        assert_eq!(
            v.resolve(&p),
            ["o1"],
            "o3 is farther but far off to the side"
        );
        let mut p = parts(Bowl);
        p.relation = relation(RelationWord::InFrontOf, &[Mug]);
        assert_eq!(v.resolve(&p), ["o2"]);
        let v = view(&[
            ("o1", Mug, "red", 300.0, 0.72),
            ("o2", Bowl, "red", 320.0, 0.7),
        ]);
        let mut p = parts(Mug);
        p.relation = relation(RelationWord::Behind, &[Bowl]);
        assert!(v.resolve(&p).is_empty(), "2 cm is level, not behind");
    }

    #[test]
    fn left_of_and_right_of_use_the_image_and_a_margin() {
        let v = view(&[
            ("o1", Mug, "red", 200.0, 0.8),
            ("o2", Bowl, "red", 300.0, 0.8),
            ("o3", Mug, "red", 310.0, 0.8),
        ]);
        let mut p = parts(Mug);
        p.relation = relation(RelationWord::LeftOf, &[Bowl]);
        assert_eq!(v.resolve(&p), ["o1"]);
        p.relation = relation(RelationWord::RightOf, &[Bowl]);
        assert!(v.resolve(&p).is_empty(), "10 px is a tie, not right of");
    }

    #[test]
    fn next_to_is_a_small_gap_on_the_table() {
        let v = view(&[
            ("o1", Mug, "red", 300.0, 0.8),
            ("o2", Bowl, "red", 360.0, 0.8),
            ("o3", Mug, "blue", 600.0, 0.8),
        ]);
        let mut p = parts(Mug);
        p.relation = relation(RelationWord::NextTo, &[Bowl]);
        assert_eq!(v.resolve(&p), ["o1"]);
    }

    #[test]
    fn between_two_anchors_in_the_image_plane() {
        let v = view(&[
            ("o1", Bottle, "red", 100.0, 0.8),
            ("o2", Mug, "red", 300.0, 0.8),
            ("o3", Bottle, "red", 500.0, 0.8),
            ("o4", Mug, "blue", 560.0, 0.8),
        ]);
        let mut p = parts(Mug);
        p.relation = relation(RelationWord::Between, &[Bottle, Bottle]);
        assert_eq!(v.resolve(&p), ["o2"], "exactly between, and o4 is outside");
        // An object right at an anchor's end is not between.
        let v = view(&[
            ("o1", Bottle, "red", 100.0, 0.8),
            ("o2", Mug, "red", 480.0, 0.8),
            ("o3", Bottle, "red", 500.0, 0.8),
        ]);
        assert!(v.resolve(&p).is_empty());
    }

    #[test]
    fn the_two_anchors_must_be_exactly_two() {
        let v = view(&[
            ("o1", Bottle, "red", 100.0, 0.8),
            ("o2", Mug, "red", 300.0, 0.8),
            ("o3", Bottle, "red", 500.0, 0.8),
            ("o4", Bottle, "red", 600.0, 0.8),
        ]);
        let mut p = parts(Mug);
        p.relation = relation(RelationWord::Between, &[Bottle, Bottle]);
        assert!(
            v.resolve(&p).is_empty(),
            "three bottles are not 'the two bottles'"
        );
    }
}
