//! Which triangles' backs a camera at known eyes cannot see: `render` keeps one camera for a
//! whole run, so it may cull far more than [`super::hidden_backs`]'s answer for every outside
//! viewer (issue 14). From the front, the backs of the hair cards behind the head, of the
//! ears' far sides and of the skin around the neck face the eye but lie behind the face.
//!
//! A back is seen from eye `e` when `e` lies on its side of the triangle's plane
//! (`(e − c) · n < 0`, n the front normal, counter-clockwise) and a segment from a sample
//! point of the triangle to `e` meets no surface. Samples are the centroid and a barycentric
//! grid reaching almost to the corners, finer on larger triangles ([`SPACING`]), so a large
//! hair card peeking past the neck's edge still counts as seen; a sliver narrower than the
//! grid may be culled and show what lies behind it for a pixel or two, which
//! `tests/hidden_backs.rs` measures against the two-sided image.
//!
//! The same test on the front side ([`hidden_fronts_from_eyes`]) finds the triangles whose
//! front is never seen either, hidden behind the face (the mouth's inside, hair under hair):
//! such a triangle is not drawn at all, where culling only spares its back.

use super::hidden_backs::{LIFT, head_bvh};
use super::par_map::par_map;
use crate::progress::Progress;
use glam::Vec3;
use parry3d::query::{Ray, RayCast};

/// Grid samples lie at most this share of the head's diagonal apart along a triangle's
/// longest edge, up to [`MOST_INTERVALS`] (coarser on a triangle longer than 12 times it).
// NOTE: centroid and three points at 0.6 of the way to the corners left Song's hair cards
// culled where they peek below the neck: 166 of 512² pixels changed in joy.fap against the
// two-sided image. At 512² the head's diagonal spans about 500 pixels, so 0.01 is about 5.
const SPACING: f32 = 0.01;

/// Finest grid: intervals per edge (a hair card across the head would otherwise cost
/// thousands of rays).
const MOST_INTERVALS: usize = 12;

/// The triangle `a b c`'s sample points: its centroid, then a barycentric grid of `n`
/// intervals per edge, `n` from the longest edge over `spacing`, pulled 2 % toward the
/// centroid so no sample sits on an edge the neighbours share.
fn samples(a: Vec3, b: Vec3, c: Vec3, spacing: f32) -> Vec<Vec3> {
    let centroid = (a + b + c) / 3.0;
    let longest = a.distance(b).max(b.distance(c)).max(c.distance(a));
    let n = ((longest / spacing).ceil() as usize).clamp(1, MOST_INTERVALS);
    let mut out = vec![centroid];
    for i in 0..=n {
        for j in 0..=n - i {
            let (u, v) = (i as f32 / n as f32, j as f32 / n as f32);
            let p = a + u * (b - a) + v * (c - a);
            out.push(0.98 * p + 0.02 * centroid);
        }
    }
    out
}

/// `hidden` (per mesh, per triangle: backs already hidden from every viewer, e.g. from
/// [`super::hidden_backs`]) with every further back marked whose back no eye in `eyes` sees
/// in any pose (module docs). `poses`: each pose's head-frame positions, per mesh (#V by 3);
/// `triangles`: per mesh (#T by 3); `eyes`: camera positions in the poses' frame. With no
/// pose or no eye nothing is added. Reports each pose done to `progress`.
pub fn hidden_backs_from_eyes(
    poses: &[Vec<Vec<Vec3>>],
    triangles: &[&[[u32; 3]]],
    eyes: &[Vec3],
    hidden: Vec<Vec<bool>>,
    progress: &dyn Fn(Progress),
) -> Vec<Vec<bool>> {
    hidden_from_eyes(-1.0, poses, triangles, eyes, hidden, progress)
}

/// [`hidden_backs_from_eyes`] for the front side: `hidden` with every further triangle marked
/// whose front (counter-clockwise) no eye in `eyes` sees in any pose. Triangles already marked
/// are not tested, so a caller asking only about some passes the others marked.
pub fn hidden_fronts_from_eyes(
    poses: &[Vec<Vec<Vec3>>],
    triangles: &[&[[u32; 3]]],
    eyes: &[Vec3],
    hidden: Vec<Vec<bool>>,
    progress: &dyn Fn(Progress),
) -> Vec<Vec<bool>> {
    hidden_from_eyes(1.0, poses, triangles, eyes, hidden, progress)
}

/// The test of the module docs for the side whose normal is `side` × the front normal
/// (+1 front, −1 back).
fn hidden_from_eyes(
    side: f32,
    poses: &[Vec<Vec<Vec3>>],
    triangles: &[&[[u32; 3]]],
    eyes: &[Vec3],
    hidden: Vec<Vec<bool>>,
    progress: &dyn Fn(Progress),
) -> Vec<Vec<bool>> {
    if poses.is_empty() || eyes.is_empty() {
        return hidden;
    }
    // Candidates: backs not yet hidden. Each is ruled out by the first pose and eye that sees
    // it, so later poses test fewer.
    let mut candidate: Vec<Vec<bool>> = hidden
        .iter()
        .map(|m| m.iter().map(|h| !h).collect())
        .collect();
    for (k, pose) in poses.iter().enumerate() {
        progress(Progress {
            task: "hidden backs",
            stage: if side < 0.0 {
                "rays from each triangle's back to the camera"
            } else {
                "rays from each triangle's front to the camera"
            },
            done: k as u64,
            total: poses.len() as u64,
        });
        let Some((bvh, diagonal)) = head_bvh(pose, triangles) else {
            // Nothing to hit (every triangle degenerate): no back is hidden by this view.
            return hidden;
        };
        let lift = LIFT * diagonal;
        for (m, tris) in triangles.iter().enumerate() {
            let p = &pose[m];
            let still: Vec<usize> = (0..tris.len()).filter(|&t| candidate[m][t]).collect();
            let seen = par_map(still.len(), |i| {
                let [a, b, c] = tris[still[i]].map(|v| p[v as usize]);
                let n = (b - a).cross(c - a);
                if n.length_squared() <= 0.0 || !n.is_finite() {
                    // Draws nothing either way.
                    return false;
                }
                let samples = samples(a, b, c, SPACING * diagonal);
                // Its first sample is the centroid.
                eyes.iter().any(|&e| {
                    side * (e - samples[0]).dot(n) > 0.0
                        && samples.iter().any(|&s| {
                            let to_eye = e - s;
                            let length = to_eye.length();
                            let d = to_eye / length;
                            let ray = Ray::new(s + lift * d, d);
                            !bvh.intersects_local_ray(&ray, length - lift)
                        })
                })
            });
            for (i, s) in seen.into_iter().enumerate() {
                if s {
                    candidate[m][still[i]] = false;
                }
            }
        }
    }
    hidden
        .iter()
        .zip(&candidate)
        .map(|(h, c)| h.iter().zip(c).map(|(&h, &c)| h || c).collect())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::no_progress;

    /// Two unit squares facing +z: `near` at z = 1 (wound to face +z), `far` behind it at z = 0
    /// wound to face −z, so its back faces +z.
    fn squares(far_x: f32) -> (Vec<Vec<Vec3>>, Vec<Vec<[u32; 3]>>) {
        let square = |x: f32, z: f32| {
            vec![
                Vec3::new(x, 0.0, z),
                Vec3::new(x + 1.0, 0.0, z),
                Vec3::new(x + 1.0, 1.0, z),
                Vec3::new(x, 1.0, z),
            ]
        };
        let front = vec![[0, 1, 2], [0, 2, 3]];
        let back = vec![[0, 2, 1], [0, 3, 2]];
        (
            vec![square(0.0, 1.0), square(far_x, 0.0)],
            vec![front, back],
        )
    }

    fn run(far_x: f32, eyes: &[Vec3]) -> Vec<Vec<bool>> {
        let (pose, tris) = squares(far_x);
        let t: Vec<&[[u32; 3]]> = tris.iter().map(|t| &t[..]).collect();
        let start = tris.iter().map(|t| vec![false; t.len()]).collect();
        hidden_backs_from_eyes(&[pose], &t, eyes, start, &no_progress)
    }

    #[test]
    fn a_back_behind_a_square_is_hidden_from_in_front_and_seen_from_the_side() {
        let front = Vec3::new(0.5, 0.5, 10.0);
        let h = run(0.0, &[front]);
        assert_eq!(h[1], [true, true], "covered from the front");
        // The near square's backs face away from the eye: hidden without a ray.
        assert_eq!(h[0], [true, true]);
        // Slid aside, the far square's back is in plain view.
        assert_eq!(run(3.0, &[front])[1], [false, false]);
        // One eye of several that sees it is enough.
        let aside = Vec3::new(8.0, 0.5, 3.0);
        assert_eq!(run(0.0, &[front, aside])[1], [false, false]);
        // From behind, the far square's back faces away and the near one's is hidden by it.
        let behind = Vec3::new(0.5, 0.5, -10.0);
        assert_eq!(run(0.0, &[behind]), [[true, true], [true, true]]);
    }

    #[test]
    fn a_larger_triangle_gets_a_finer_grid_reaching_near_its_corners() {
        let (a, b, c) = (Vec3::ZERO, Vec3::X, Vec3::Y);
        // One interval: the centroid and the three corners.
        assert_eq!(samples(a, b, c, 2.0).len(), 4);
        // Four intervals along the longest edge (√2 / 0.36 → 4): 15 grid points.
        let s = samples(a, b, c, 0.36);
        assert_eq!(s.len(), 16);
        let nearest = s.iter().map(|p| p.distance(b)).fold(f32::MAX, f32::min);
        assert!(nearest > 0.0 && nearest < 0.02, "{nearest}");
        assert!(
            s.iter()
                .all(|p| p.z == 0.0 && p.x >= 0.0 && p.y >= 0.0 && p.x + p.y <= 1.0)
        );
        assert_eq!(samples(a, b, c, 1e-9).len(), 1 + 13 * 14 / 2, "capped");
    }

    #[test]
    fn a_front_behind_a_square_is_hidden_from_in_front_and_seen_once_slid_aside() {
        let front = Vec3::new(0.5, 0.5, 10.0);
        let fronts = |far_x: f32, eyes: &[Vec3]| {
            let (pose, tris) = squares(far_x);
            // The far square wound to face the eye, as a tooth behind the lips is.
            let tris = [tris[0].clone(), tris[0].clone()];
            let t: Vec<&[[u32; 3]]> = tris.iter().map(|t| &t[..]).collect();
            let start = tris.iter().map(|t| vec![false; t.len()]).collect();
            hidden_fronts_from_eyes(&[pose], &t, eyes, start, &no_progress)
        };
        // The near square's front is in view, the far one's covered by it.
        assert_eq!(fronts(0.0, &[front]), [[false, false], [true, true]]);
        assert_eq!(fronts(3.0, &[front])[1], [false, false]);
        // From behind every front faces away.
        let behind = Vec3::new(0.5, 0.5, -10.0);
        assert_eq!(fronts(0.0, &[behind]), [[true, true], [true, true]]);
    }

    #[test]
    fn backs_already_hidden_stay_hidden_and_no_eye_adds_nothing() {
        let (pose, tris) = squares(3.0);
        let t: Vec<&[[u32; 3]]> = tris.iter().map(|t| &t[..]).collect();
        let start = vec![vec![false, false], vec![true, false]];
        let front = Vec3::new(0.5, 0.5, 10.0);
        let h = hidden_backs_from_eyes(&[pose.clone()], &t, &[front], start.clone(), &no_progress);
        assert_eq!(h, [[true, true], [true, false]]);
        assert_eq!(
            hidden_backs_from_eyes(&[pose], &t, &[], start.clone(), &no_progress),
            start
        );
    }
}
