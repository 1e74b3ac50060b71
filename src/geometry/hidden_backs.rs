//! Which triangles' backs no viewer outside the head can see, so the renderer may cull them
//! on an open mesh: the skin's backs face into the skull, and llvmpipe spends most of a frame
//! rasterising triangles (issue 14), half of them seen from behind and then hidden.
//!
//! A back is seen from direction `d` when `d · n < 0` (n the front normal, counter-clockwise).
//! From the triangle's centroid (and near its corners, for a large one), one ray per
//! direction of a Fibonacci sphere on its back's side
//! (González 2010, "Measurement of areas on a sphere using Fibonacci and latitude-longitude
//! lattices") runs outward; if any escapes the head, a viewer there sees the back. A back is
//! hidden when every ray meets a surface, in every pose given. Sampled, so not exact: a back
//! seen only through a gap narrower than the directions' spacing (about 26° for
//! [`DIRECTIONS`]) or only from near its own plane may be culled, and then shows the
//! background for a few pixels; `tests/hidden_backs.rs` measures that against the two-sided
//! image over many views and poses.

use super::closed_surface::is_closed_outward;
use super::par_map::par_map;
use crate::progress::Progress;
use glam::Vec3;
use parry3d::query::{Ray, RayCast};
use parry3d::shape::TriMesh;

/// Directions over the whole sphere; about half lie on a back's side.
pub const DIRECTIONS: usize = 64;

/// A triangle whose longest edge exceeds this share of the head's diagonal is also tested
/// from points near its corners.
// NOTE: measured with tests/hidden_backs.rs (Song's worst view is from below) and the load
// time in release: no corner samples, Song 51 pixels changed at most, 59 % culled, 0.7 s;
// 0.02 (6,865 of Song's 11,996 triangles, 2,431 of ICT's 52,220): 35 pixels, 55 %, 1.6 s
// (ICT 3.0 -> 3.4 s, still at most 1 pixel); 0.01: 31 pixels, 54 %, 2.2 s (ICT 5.3 s).
const LARGE: f32 = 0.02;

// NOTE: a ray starts this share of the head's diagonal off the surface so it cannot meet its
// own triangle or its neighbours at the centroid through rounding; 1e-5 of the head is far
// below a pixel at any framing.
pub(super) const LIFT: f32 = 1e-5;

/// One BVH over every mesh of one pose (any surface of the head may hide a back) and the
/// pose's bounding-box diagonal; `None` when every triangle is degenerate.
pub(super) fn head_bvh(pose: &[Vec<Vec3>], triangles: &[&[[u32; 3]]]) -> Option<(TriMesh, f32)> {
    let (mut points, mut indices) = (Vec::new(), Vec::new());
    for (m, t) in triangles.iter().enumerate() {
        let base = points.len() as u32;
        points.extend_from_slice(&pose[m]);
        indices.extend(t.iter().map(|t| t.map(|v| base + v)));
    }
    let (lo, hi) = points.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let diagonal = lo.distance(hi);
    TriMesh::new(points, indices)
        .ok()
        .map(|bvh| (bvh, diagonal))
}

/// `n` directions spread evenly over the unit sphere (golden-angle spiral).
fn fibonacci_sphere(n: usize) -> Vec<Vec3> {
    let golden = std::f32::consts::PI * (3.0 - 5f32.sqrt());
    (0..n)
        .map(|i| {
            let y = 1.0 - 2.0 * (i as f32 + 0.5) / n as f32;
            let r = (1.0 - y * y).max(0.0).sqrt();
            let phi = golden * i as f32;
            Vec3::new(r * phi.cos(), y, r * phi.sin())
        })
        .collect()
}

/// Per mesh, per triangle: true when its back is hidden from every outside viewer in every
/// pose (module docs). `poses`: each pose's head-frame positions, per mesh (#V by 3, the same
/// counts in every pose); `triangles`: per mesh (#T by 3). A mesh that is a closed surface
/// wound outward at rest has every back hidden without a ray. Degenerate triangles count as
/// hidden (they draw nothing). Reports each pose done to `progress`.
pub fn hidden_backs(
    poses: &[Vec<Vec<Vec3>>],
    triangles: &[&[[u32; 3]]],
    progress: &dyn Fn(Progress),
) -> Vec<Vec<bool>> {
    let Some(rest) = poses.first() else {
        return triangles.iter().map(|t| vec![false; t.len()]).collect();
    };
    let mut hidden: Vec<Vec<bool>> = triangles
        .iter()
        .enumerate()
        .map(|(m, t)| vec![is_closed_outward(&rest[m], t); t.len()])
        .collect();
    let open: Vec<usize> = (0..triangles.len())
        .filter(|&m| !hidden[m].first().copied().unwrap_or(true))
        .collect();
    if open.is_empty() {
        return hidden;
    }
    for m in &open {
        hidden[*m].fill(true);
    }
    let directions = fibonacci_sphere(DIRECTIONS);
    for (k, pose) in poses.iter().enumerate() {
        progress(Progress {
            task: "hidden backs",
            stage: "rays from behind each triangle",
            done: k as u64,
            total: poses.len() as u64,
        });
        let Some((bvh, diagonal)) = head_bvh(pose, triangles) else {
            // Nothing to hit (every triangle degenerate): every back is seen.
            for m in &open {
                hidden[*m].fill(false);
            }
            return hidden;
        };
        let lift = LIFT * diagonal;
        for &m in &open {
            let p = &pose[m];
            let still: Vec<usize> = (0..triangles[m].len()).filter(|&t| hidden[m][t]).collect();
            let escapes = |from: Vec3, d: Vec3| {
                let ray = Ray::new(from + lift * d, d);
                !bvh.intersects_local_ray(&ray, 2.0 * diagonal)
            };
            let seen = par_map(still.len(), |i| {
                let [a, b, c] = triangles[m][still[i]].map(|v| p[v as usize]);
                let n = (b - a).cross(c - a);
                if n.length_squared() <= 0.0 || !n.is_finite() {
                    return false;
                }
                let centroid = (a + b + c) / 3.0;
                // A large triangle may be seen near a corner while its centroid is hidden.
                let longest = a.distance(b).max(b.distance(c)).max(c.distance(a));
                let near = |corner: Vec3| 0.6 * corner + 0.4 * centroid;
                let samples = [centroid, near(a), near(b), near(c)];
                let samples = match longest > LARGE * diagonal {
                    true => &samples[..],
                    false => &samples[..1],
                };
                directions
                    .iter()
                    .filter(|d| d.dot(n) < 0.0)
                    .any(|&d| samples.iter().any(|&s| escapes(s, d)))
            });
            for (i, s) in seen.into_iter().enumerate() {
                if s {
                    hidden[m][still[i]] = false;
                }
            }
        }
    }
    hidden
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::no_progress;

    /// A unit cube's six faces wound outward, as 12 triangles; `open` leaves the top out.
    fn cube(open: bool) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p: Vec<Vec3> = (0..8)
            .map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32))
            .collect();
        let mut t = vec![
            [0, 2, 1],
            [1, 2, 3], // z = 0
            [4, 5, 6],
            [5, 7, 6], // z = 1
            [0, 1, 4],
            [1, 5, 4], // y = 0
            [0, 4, 2],
            [2, 4, 6], // x = 0
            [1, 3, 5],
            [3, 7, 5], // x = 1
        ];
        if !open {
            t.extend([[2, 6, 3], [3, 6, 7]]); // y = 1
        }
        (p, t)
    }

    #[test]
    fn a_closed_box_hides_every_back_and_an_open_one_none() {
        let (p, t) = cube(false);
        assert!(
            hidden_backs(&[vec![p.clone()]], &[&t], &no_progress)[0]
                .iter()
                .all(|&h| h)
        );
        // Through the missing top, every inside face is seen from some direction above.
        let (p, t) = cube(true);
        let h = hidden_backs(&[vec![p]], &[&t], &no_progress);
        assert!(h[0].iter().all(|&h| !h), "{h:?}");
    }

    #[test]
    fn a_back_is_hidden_only_if_hidden_in_every_pose() {
        // An open box (no top) whose inside is covered by a lid, a second mesh just above it.
        let (p, t) = cube(true);
        let lid = |y: f32| {
            vec![
                Vec3::new(-1.0, y, -1.0),
                Vec3::new(2.0, y, -1.0),
                Vec3::new(2.0, y, 2.0),
                Vec3::new(-1.0, y, 2.0),
            ]
        };
        let lid_t: Vec<[u32; 3]> = vec![[0, 2, 1], [0, 3, 2]];
        let closed = vec![p.clone(), lid(1.01)];
        let h = hidden_backs(std::slice::from_ref(&closed), &[&t, &lid_t], &no_progress);
        assert!(h[0].iter().all(|&h| h), "lid on: {h:?}");
        // The lid lifted far in a second pose opens the box from the side.
        let opened = vec![p, lid(20.0)];
        let h = hidden_backs(&[closed, opened], &[&t, &lid_t], &no_progress);
        assert!(h[0].iter().all(|&h| !h), "lid off in one pose: {h:?}");
    }
}
