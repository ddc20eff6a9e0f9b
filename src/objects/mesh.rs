//! Triangle meshes: surfaces of revolution, swept tubes, bounds, and OBJ output.

use std::fmt::Write;

/// Rounds a coordinate to the 0.01 mm the library's files store (OBJ and collision JSON), so that
/// records computed from the geometry match what the files say.
pub fn round_to_file(x: f64) -> f64 {
    (x * 1e5).round() / 1e5
}

/// An indexed triangle mesh in the object's canonical frame (metres).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub vertices: Vec<[f64; 3]>,
    /// Counter-clockwise triangles (outward normals).
    pub faces: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Appends another mesh.
    pub fn append(&mut self, other: &TriMesh) {
        let base = self.vertices.len() as u32;
        self.vertices.extend(&other.vertices);
        self.faces.extend(
            other
                .faces
                .iter()
                .map(|f| [f[0] + base, f[1] + base, f[2] + base]),
        );
    }

    /// Moves every vertex by `offset`.
    pub fn translate(&mut self, offset: [f64; 3]) {
        for v in &mut self.vertices {
            for a in 0..3 {
                v[a] += offset[a];
            }
        }
    }

    /// Axis-aligned bounds: (min, max).
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for v in &self.vertices {
            for a in 0..3 {
                lo[a] = lo[a].min(v[a]);
                hi[a] = hi[a].max(v[a]);
            }
        }
        (lo, hi)
    }

    /// Whether every edge is shared by exactly two triangles (a closed surface).
    pub fn is_watertight(&self) -> bool {
        let mut edges = std::collections::HashMap::new();
        for f in &self.faces {
            for (a, b) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
                *edges.entry((a.min(b), a.max(b))).or_insert(0u32) += 1;
            }
        }
        edges.values().all(|&n| n == 2)
    }

    /// The mesh as Wavefront OBJ text, coordinates to 0.01 mm.
    pub fn to_obj(&self, comment: &str) -> String {
        let mut out = format!("# {comment}\n");
        for v in &self.vertices {
            let _ = writeln!(out, "v {:.5} {:.5} {:.5}", v[0], v[1], v[2]);
        }
        for f in &self.faces {
            let _ = writeln!(out, "f {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1);
        }
        out
    }
}

/// Revolves an outline of (r, y) points about the y axis with `segments` steps.
///
/// Points with r = 0 become single pole vertices, so an outline that starts and ends on the
/// axis gives a closed surface. The outline runs from bottom to top on the outside, so that the
/// triangles face outwards.
pub fn revolve(profile: &[[f64; 2]], segments: usize) -> TriMesh {
    let mut mesh = TriMesh::default();
    // For each profile point, the index of its first vertex and whether it is a pole.
    let mut rings = Vec::with_capacity(profile.len());
    for p in profile {
        let start = mesh.vertices.len() as u32;
        if p[0] <= 1e-9 {
            mesh.vertices.push([0.0, p[1], 0.0]);
            rings.push((start, true));
        } else {
            for s in 0..segments {
                let a = std::f64::consts::TAU * s as f64 / segments as f64;
                mesh.vertices.push([p[0] * a.cos(), p[1], p[0] * a.sin()]);
            }
            rings.push((start, false));
        }
    }
    let n = segments as u32;
    for w in rings.windows(2) {
        let ((a, a_pole), (b, b_pole)) = (w[0], w[1]);
        for s in 0..n {
            let t = (s + 1) % n;
            match (a_pole, b_pole) {
                (true, true) => {}
                (true, false) => mesh.faces.push([a, b + s, b + t]),
                (false, true) => mesh.faces.push([a + s, b, a + t]),
                (false, false) => {
                    mesh.faces.push([a + s, b + s, a + t]);
                    mesh.faces.push([a + t, b + s, b + t]);
                }
            }
        }
    }
    mesh
}

/// A closed tube of `radius` swept along a path in the z = 0 plane, with flat end caps.
pub fn tube(path: &[[f64; 2]], radius: f64, sides: usize) -> TriMesh {
    let mut mesh = TriMesh::default();
    let n = sides as u32;
    for (i, p) in path.iter().enumerate() {
        let prev = path[i.saturating_sub(1)];
        let next = path[(i + 1).min(path.len() - 1)];
        let (tx, ty) = (next[0] - prev[0], next[1] - prev[1]);
        let len = (tx * tx + ty * ty).sqrt().max(1e-12);
        // In-plane normal (perpendicular to the tangent) and the plane's normal z.
        let (nx, ny) = (-ty / len, tx / len);
        for s in 0..sides {
            let a = std::f64::consts::TAU * s as f64 / sides as f64;
            let (c, sn) = (a.cos() * radius, a.sin() * radius);
            mesh.vertices.push([p[0] + nx * c, p[1] + ny * c, sn]);
        }
    }
    for i in 0..path.len() as u32 - 1 {
        let (a, b) = (i * n, (i + 1) * n);
        for s in 0..n {
            let t = (s + 1) % n;
            mesh.faces.push([a + s, a + t, b + s]);
            mesh.faces.push([a + t, b + t, b + s]);
        }
    }
    // End caps: a fan around each end's centre.
    for (ring, flip) in [(0u32, true), (path.len() as u32 - 1, false)] {
        let centre = mesh.vertices.len() as u32;
        let p = path[ring as usize];
        mesh.vertices.push([p[0], p[1], 0.0]);
        for s in 0..n {
            let (a, b) = (ring * n + s, ring * n + (s + 1) % n);
            mesh.faces
                .push(if flip { [centre, b, a] } else { [centre, a, b] });
        }
    }
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn revolved_closed_outline_is_watertight() {
        let m = revolve(&[[0.0, 0.0], [0.03, 0.0], [0.03, 0.1], [0.0, 0.1]], 16);
        assert!(m.is_watertight());
        let (lo, hi) = m.bounds();
        assert!(
            (hi[0] - 0.03).abs() < 1e-12 && (lo[1]).abs() < 1e-12 && (hi[1] - 0.1).abs() < 1e-12
        );
    }

    #[test]
    fn swept_tube_is_watertight() {
        let path: Vec<[f64; 2]> = (0..=8)
            .map(|i| [0.05 * (i as f64 * 0.3).sin(), 0.01 * i as f64])
            .collect();
        assert!(tube(&path, 0.005, 10).is_watertight());
    }
}
