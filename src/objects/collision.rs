//! Collision geometry from convex pieces, so that a bowl's rim can be pinched, a mug is hollow
//! and its handle is a loop (MuJoCo collides a mesh as its convex hull: a bowl mesh used as-is
//! would be a solid dome).

use super::category::Category;
use super::mesh::round_to_file;
use super::shape::Shape;
use serde::{Deserialize, Serialize};

/// Angular pieces in a hollow wall ring.
const WALL_SEGMENTS: usize = 18;
/// Angular samples of a solid band's hull.
const HULL_SEGMENTS: usize = 20;
/// Capsules along a mug handle.
const HANDLE_CAPSULES: usize = 6;

/// One convex collision piece in the object's canonical frame (centred, y up).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum CollisionPiece {
    /// The convex hull of these points.
    Hull {
        /// Points whose hull is the piece.
        vertices: Vec<[f64; 3]>,
    },
    /// A capsule between two points.
    Capsule {
        /// One end of the axis.
        from: [f64; 3],
        /// The other end.
        to: [f64; 3],
        /// Radius.
        radius: f64,
    },
}

fn ring(r: f64, y: f64, segments: usize) -> impl Iterator<Item = [f64; 3]> {
    (0..segments).map(move |s| {
        let a = std::f64::consts::TAU * s as f64 / segments as f64;
        [r * a.cos(), y, r * a.sin()]
    })
}

/// A solid band of revolution between two heights (convex when the radius changes little).
fn band(shape: &Shape, y0: f64, y1: f64) -> CollisionPiece {
    let mut vertices: Vec<[f64; 3]> = ring(shape.outer_radius_at(y0), y0, HULL_SEGMENTS).collect();
    vertices.extend(ring(shape.outer_radius_at(y1), y1, HULL_SEGMENTS));
    CollisionPiece::Hull { vertices }
}

/// Heights of the outer outline's points (bottom to top), for splitting solids into bands.
fn outline_heights(shape: &Shape) -> Vec<f64> {
    let end = shape.inner_from.unwrap_or(shape.profile.len());
    let mut ys: Vec<f64> = shape.profile[..end].iter().map(|p| p[1]).collect();
    ys.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
    ys
}

/// Pieces of a solid of revolution (bottle, can): bands of the outline, merging flat stretches.
fn solid_pieces(shape: &Shape) -> Vec<CollisionPiece> {
    let ys = outline_heights(shape);
    let mut cuts = vec![ys[0]];
    for w in ys.windows(2) {
        let last = *cuts.last().unwrap();
        let (r_last, r_next) = (
            shape.outer_radius_at(last + 1e-6),
            shape.outer_radius_at(w[1] - 1e-6),
        );
        // Start a new band where the radius has changed by more than 3 mm since the last cut.
        if (r_next - r_last).abs() > 0.003 || w[1] == *ys.last().unwrap() {
            cuts.push(w[1]);
        }
    }
    cuts.windows(2)
        .map(|w| band(shape, w[0] + 1e-6, w[1] - 1e-6))
        .collect()
}

/// Pieces of a hollow shape (bowl, mug): a solid floor and a ring of wall wedges per band.
fn hollow_pieces(shape: &Shape, floor_top: f64, bands: usize) -> Vec<CollisionPiece> {
    let mut pieces = vec![band(shape, 1e-6, floor_top)];
    let rim = shape.height - shape.wall / 2.0;
    let w = shape.wall;
    for b in 0..bands {
        let y0 = floor_top + (rim - floor_top) * b as f64 / bands as f64;
        let y1 = floor_top + (rim - floor_top) * (b + 1) as f64 / bands as f64;
        let (r0, r1) = (shape.outer_radius_at(y0), shape.outer_radius_at(y1));
        for s in 0..WALL_SEGMENTS {
            let a0 = std::f64::consts::TAU * s as f64 / WALL_SEGMENTS as f64;
            let a1 = std::f64::consts::TAU * (s + 1) as f64 / WALL_SEGMENTS as f64;
            let mut vertices = Vec::with_capacity(8);
            for (r, y) in [(r0, y0), (r1, y1)] {
                for a in [a0, a1] {
                    vertices.push([r * a.cos(), y, r * a.sin()]);
                    vertices.push([(r - w) * a.cos(), y, (r - w) * a.sin()]);
                }
            }
            pieces.push(CollisionPiece::Hull { vertices });
        }
    }
    pieces
}

fn handle_pieces(shape: &Shape) -> Vec<CollisionPiece> {
    let Some(h) = shape.handle else {
        return Vec::new();
    };
    let path = shape.handle_path(HANDLE_CAPSULES);
    path.windows(2)
        .map(|w| CollisionPiece::Capsule {
            from: [w[0][0], w[0][1], 0.0],
            to: [w[1][0], w[1][1], 0.0],
            radius: h.bar / 2.0,
        })
        .collect()
}

/// The collision pieces of a shape, in the frame of its outline (base at y = 0).
pub fn collision_pieces(shape: &Shape) -> Vec<CollisionPiece> {
    match shape.category {
        Category::Bottle | Category::Can => solid_pieces(shape),
        Category::Bowl => {
            let floor_top = floor_top(shape);
            hollow_pieces(shape, floor_top, 3)
        }
        Category::Mug => {
            let mut pieces = hollow_pieces(shape, floor_top(shape), 2);
            pieces.extend(handle_pieces(shape));
            pieces
        }
    }
}

/// Height of the inside floor of a hollow shape (the last point of its outline).
pub fn floor_top(shape: &Shape) -> f64 {
    shape.profile.last().map_or(0.0, |p| p[1])
}

impl CollisionPiece {
    /// The same piece with every point mapped by `point` and the radius by `length`.
    fn map(
        &self,
        point: impl Fn(&[f64; 3]) -> [f64; 3],
        length: impl Fn(f64) -> f64,
    ) -> CollisionPiece {
        match self {
            CollisionPiece::Hull { vertices } => CollisionPiece::Hull {
                vertices: vertices.iter().map(point).collect(),
            },
            CollisionPiece::Capsule { from, to, radius } => CollisionPiece::Capsule {
                from: point(from),
                to: point(to),
                radius: length(*radius),
            },
        }
    }

    /// The same piece moved by `offset`.
    pub fn translated(&self, offset: [f64; 3]) -> CollisionPiece {
        self.map(
            |p| [p[0] + offset[0], p[1] + offset[1], p[2] + offset[2]],
            |r| r,
        )
    }

    /// The same piece with coordinates rounded to what the files store.
    pub fn rounded(&self) -> CollisionPiece {
        self.map(|p| p.map(round_to_file), round_to_file)
    }
}
