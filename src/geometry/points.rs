//! Back-projection of depth pixels to 3D points in the camera frame.

use super::{Intrinsics, Point3, Vector3};
use rustc_hash::FxHashMap;

/// An axis-aligned pixel rectangle, `x0..x1` × `y0..y1` (end-exclusive).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelRect {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

impl PixelRect {
    /// The whole image.
    pub fn full(k: &Intrinsics) -> PixelRect {
        PixelRect {
            x0: 0,
            y0: 0,
            x1: k.width,
            y1: k.height,
        }
    }

    /// The tight box of a row-major mask of an image of `k`'s size; `None` if it is empty.
    pub fn of_mask(mask: &[bool], k: &Intrinsics) -> Option<PixelRect> {
        let pixels = mask.iter().enumerate().filter(|(_, m)| **m).map(|(i, _)| i);
        PixelRect::of_pixels(pixels, k)
    }

    /// The tight box of row-major pixel indices of an image of `k`'s size; `None` if there are
    /// none.
    pub fn of_pixels(pixels: impl IntoIterator<Item = usize>, k: &Intrinsics) -> Option<PixelRect> {
        let w = k.width as usize;
        let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
        for i in pixels {
            let (x, y) = (i % w, i / w);
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x + 1);
            y1 = y1.max(y + 1);
        }
        (x0 != usize::MAX).then_some(PixelRect {
            x0: x0 as u32,
            y0: y0 as u32,
            x1: x1 as u32,
            y1: y1 as u32,
        })
    }

    /// Whether pixel (u, v) lies inside.
    pub fn contains(&self, u: u32, v: u32) -> bool {
        u >= self.x0 && u < self.x1 && v >= self.y0 && v < self.y1
    }

    /// The row-major indices of its pixels in an image `width` pixels wide, row by row.
    pub fn indices(&self, width: usize) -> impl Iterator<Item = usize> + use<> {
        let (x0, x1) = (self.x0 as usize, self.x1 as usize);
        (self.y0 as usize..self.y1 as usize).flat_map(move |y| (x0..x1).map(move |x| y * width + x))
    }

    /// The smallest rectangle holding this one and `other`.
    pub fn hull(&self, other: &PixelRect) -> PixelRect {
        PixelRect {
            x0: self.x0.min(other.x0),
            y0: self.y0.min(other.y0),
            x1: self.x1.max(other.x1),
            y1: self.y1.max(other.y1),
        }
    }

    /// This rectangle clipped to the image.
    pub fn clipped(&self, k: &Intrinsics) -> PixelRect {
        PixelRect {
            x0: self.x0.min(k.width),
            y0: self.y0.min(k.height),
            x1: self.x1.min(k.width),
            y1: self.y1.min(k.height),
        }
    }
}

/// The camera-frame point of pixel (u, v) of a row-major z-depth image; `None` where depth is 0.
pub fn backproject_pixel(k: &Intrinsics, depth_m: &[f32], u: u32, v: u32) -> Option<Point3> {
    let z = depth_m[v as usize * k.width as usize + u as usize];
    (z > 0.0 && z.is_finite()).then(|| k.unproject(u as f64, v as f64, z as f64))
}

/// Back-projects the valid depth pixels inside `rect` for which `keep(index)` holds.
///
/// `index` is the row-major pixel index, so a mask crop passes `|i| mask[i]` and a box crop
/// passes `|_| true`. Pixels without a depth return (0) are skipped.
pub fn backproject(
    k: &Intrinsics,
    depth_m: &[f32],
    rect: PixelRect,
    keep: impl Fn(usize) -> bool,
) -> Vec<Point3> {
    backproject_indexed(k, depth_m, rect, keep)
        .into_iter()
        .map(|(_, p)| p)
        .collect()
}

/// [`backproject`], each point with its row-major pixel index.
pub fn backproject_indexed(
    k: &Intrinsics,
    depth_m: &[f32],
    rect: PixelRect,
    keep: impl Fn(usize) -> bool,
) -> Vec<(usize, Point3)> {
    let rect = rect.clipped(k);
    let mut points = Vec::new();
    for v in rect.y0..rect.y1 {
        for u in rect.x0..rect.x1 {
            let index = v as usize * k.width as usize + u as usize;
            if keep(index)
                && let Some(p) = backproject_pixel(k, depth_m, u, v)
            {
                points.push((index, p));
            }
        }
    }
    points
}

type Voxel = (i64, i64, i64);

fn voxel(p: &Vector3, size: f64) -> Voxel {
    (
        (p.x / size).floor() as i64,
        (p.y / size).floor() as i64,
        (p.z / size).floor() as i64,
    )
}

/// The points of the largest group of touching voxels of side `voxel_m` (26-neighbourhood).
pub fn largest_cluster(points: &[Vector3], voxel_m: f64) -> Vec<Vector3> {
    points
        .iter()
        .zip(in_largest_cluster(points, voxel_m))
        .filter(|(_, keep)| *keep)
        .map(|(p, _)| *p)
        .collect()
}

/// Whether each of `points` belongs to [`largest_cluster`]'s group (all false when empty).
pub fn in_largest_cluster(points: &[Vector3], voxel_m: f64) -> Vec<bool> {
    // Fx hashing: the voxels are few small integers, and the labels do not depend on the maps'
    // order (the walks start from the sorted voxels), only their speed does.
    let mut cells: FxHashMap<Voxel, usize> = FxHashMap::default();
    for p in points {
        *cells.entry(voxel(p, voxel_m)).or_default() += 1;
    }
    let mut keys: Vec<Voxel> = cells.keys().copied().collect();
    keys.sort_unstable();
    let mut label: FxHashMap<Voxel, usize> = FxHashMap::default();
    let mut sizes: Vec<usize> = Vec::new();
    let mut stack = Vec::new();
    for start in keys {
        if label.contains_key(&start) {
            continue;
        }
        let id = sizes.len();
        let mut size = 0;
        stack.push(start);
        label.insert(start, id);
        while let Some(v) = stack.pop() {
            size += cells[&v];
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let n = (v.0 + dx, v.1 + dy, v.2 + dz);
                        if cells.contains_key(&n) && !label.contains_key(&n) {
                            label.insert(n, id);
                            stack.push(n);
                        }
                    }
                }
            }
        }
        sizes.push(size);
    }
    let Some(best) = (0..sizes.len()).max_by_key(|&i| (sizes[i], usize::MAX - i)) else {
        return Vec::new();
    };
    points
        .iter()
        .map(|p| label[&voxel(p, voxel_m)] == best)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_largest_cluster_wins_and_apart_points_are_left_out() {
        let mut points: Vec<Vector3> = (0..50)
            .map(|i| {
                Vector3::new(
                    0.6 + 0.002 * (i % 10) as f64,
                    0.0,
                    -0.1 + 0.002 * (i / 10) as f64,
                )
            })
            .collect();
        points.extend((0..5).map(|i| Vector3::new(0.8, 0.2 + 0.001 * i as f64, -0.1)));
        let c = largest_cluster(&points, 0.01);
        assert_eq!(c.len(), 50);
        assert!(c.iter().all(|p| p.x < 0.7));
    }

    #[test]
    fn box_crop_skips_missing_returns_and_respects_the_mask() {
        let k = Intrinsics {
            width: 4,
            height: 3,
            fx: 2.0,
            fy: 2.0,
            cx: 1.5,
            cy: 1.0,
        };
        let mut depth = vec![1.0f32; 12];
        depth[5] = 0.0;
        let all = backproject(&k, &depth, PixelRect::full(&k), |_| true);
        assert_eq!(all.len(), 11);
        let masked = backproject(&k, &depth, PixelRect::full(&k), |i| i % 2 == 0);
        assert_eq!(masked.len(), 6);
        let p = backproject_pixel(&k, &depth, 0, 0).unwrap();
        assert!((p.x + 0.75).abs() < 1e-12 && (p.y + 0.5).abs() < 1e-12 && p.z == 1.0);
    }
}
