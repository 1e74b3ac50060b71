//! Unfolds a displacement field: where `scale × field` turns triangles over (normal by more
//! than 90°, as `tear_metrics::flipped_triangles` counts them), the field takes the mean of its
//! neighbours there, weighted by inverse edge length (linear interpolation along a line, so a
//! vertex close to one neighbour follows it), over a neighbourhood that widens while a fold
//! persists, until no triangle flips or the rounds run out. A turned-over triangle is skin
//! pushed through itself: on screen a dark crease or a hole (issue 16's smile under ICT's
//! nose). A field with no fold is left exactly as it was, and so is one whose folds smoothing
//! does not reduce.

use super::tear_metrics::turns_over;
use glam::Vec3;
use std::collections::HashMap;

/// Rounds of the outer loop (each: find flips, smooth around them) before giving up.
const MOST_ROUNDS: usize = 60;
/// Neighbour-mean sweeps per round.
const SWEEPS: usize = 2;
/// Every this many rounds a persistent fold's neighbourhood widens by one ring.
const ROUNDS_PER_RING: usize = 4;

/// What [`unfold_displacement`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Unfolded {
    /// Triangles flipped before and after.
    pub before: usize,
    pub after: usize,
}

fn is_flipped(rest: &[Vec3], t: &[u32; 3], field: &[Vec3], scale: f32) -> bool {
    let corners = |f: &dyn Fn(usize) -> Vec3| t.map(|i| f(i as usize));
    turns_over(
        corners(&|i| rest[i]),
        corners(&|i| rest[i] + scale * field[i]),
    )
}

/// Unfolds `field` in place (module docs). `rest`: #V by 3, head frame; `triangles`: #T by 3;
/// `field`: #V by 3, displacement per unit of `scale` (the value the fold is judged at);
/// `neighbours`: per vertex, the vertices it averages over (a slit's two sides left out of each
/// other's lists so they mix only inside a folded triangle); `held`: per vertex, whether it
/// takes motion from held vertices alone (the lip a FAP holds still); `kept`: per triangle,
/// whether a flip of it is meant (a source that folds there) and left alone if it is flipped
/// at the start; one that is not is watched as every other, so smoothing cannot turn it over
/// unseen.
pub fn unfold_displacement(
    rest: &[Vec3],
    triangles: &[[u32; 3]],
    neighbours: &[Vec<u32>],
    held: &[bool],
    kept: &[bool],
    scale: f32,
    field: &mut [Vec3],
) -> Unfolded {
    let n = rest.len();
    let meant: Vec<bool> = kept
        .iter()
        .zip(triangles)
        .map(|(&k, t)| k && is_flipped(rest, t, field, scale))
        .collect();
    let folds = |t: u32, field: &[Vec3]| {
        !meant[t as usize] && is_flipped(rest, &triangles[t as usize], field, scale)
    };
    let mut flipped: Vec<u32> = (0..triangles.len() as u32)
        .filter(|&t| folds(t, field))
        .collect();
    let before = flipped.len();
    if before == 0 {
        return Unfolded::default();
    }
    let mut vertex_triangles: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (ti, t) in triangles.iter().enumerate() {
        for &v in t {
            vertex_triangles[v as usize].push(ti as u32);
        }
    }
    let original = field.to_vec();
    // Stamps instead of clearing per-round sets.
    let mut in_region = vec![usize::MAX; n];
    let mut tested = vec![usize::MAX; triangles.len()];
    for round in 0..MOST_ROUNDS {
        if flipped.is_empty() {
            break;
        }
        let mut region: Vec<usize> = Vec::new();
        for &t in &flipped {
            for &v in &triangles[t as usize] {
                let v = v as usize;
                if in_region[v] != round {
                    in_region[v] = round;
                    region.push(v);
                }
            }
        }
        let mut frontier = 0;
        for _ in 0..1 + round / ROUNDS_PER_RING {
            let end = region.len();
            for i in frontier..end {
                for &w in &neighbours[region[i]] {
                    let w = w as usize;
                    if in_region[w] != round {
                        in_region[w] = round;
                        region.push(w);
                    }
                }
            }
            frontier = end;
        }
        // A folded triangle's corners average over each other even across a slit (where a
        // lip's corner triangle spans both lips, only it can give), except a `held` corner,
        // which takes nothing from the other side.
        let mut across: HashMap<usize, Vec<u32>> = HashMap::new();
        for &t in &flipped {
            let tri = triangles[t as usize];
            for k in (0..3).filter(|&k| !held[tri[k] as usize]) {
                for w in [tri[(k + 1) % 3], tri[(k + 2) % 3]] {
                    if !neighbours[tri[k] as usize].contains(&w) {
                        let extra = across.entry(tri[k] as usize).or_default();
                        // Once each, however many folded triangles the two share.
                        if !extra.contains(&w) {
                            extra.push(w);
                        }
                    }
                }
            }
        }
        region.retain(|&v| !neighbours[v].is_empty() || across.contains_key(&v));
        for _ in 0..SWEEPS {
            let next: Vec<Vec3> = region
                .iter()
                .map(|&v| {
                    let (mut sum, mut weight) = (Vec3::ZERO, 0.0f32);
                    let extra = across.get(&v).map_or(&[][..], |e| &e[..]);
                    // A held vertex averages over held ones alone: motion reaches the still
                    // lip neither across the slit nor round the mouth's corners.
                    let own = |w: &&u32| !held[v] || held[**w as usize];
                    for &w in neighbours[v].iter().filter(own).chain(extra) {
                        let length = rest[v].distance(rest[w as usize]);
                        if length > 0.0 {
                            sum += field[w as usize] / length;
                            weight += 1.0 / length;
                        }
                    }
                    if weight > 0.0 {
                        0.5 * (field[v] + sum / weight)
                    } else {
                        field[v]
                    }
                })
                .collect();
            for (&v, d) in region.iter().zip(next) {
                field[v] = d;
            }
        }
        // Only triangles around moved vertices can have changed.
        let mut next_flipped = Vec::new();
        for &v in &region {
            for &t in &vertex_triangles[v] {
                if tested[t as usize] != round {
                    tested[t as usize] = round;
                    if folds(t, field) {
                        next_flipped.push(t);
                    }
                }
            }
        }
        // A flipped triangle with no vertex free to move stays flipped, and stays listed.
        for &t in &flipped {
            if tested[t as usize] != round {
                tested[t as usize] = round;
                if folds(t, field) {
                    next_flipped.push(t);
                }
            }
        }
        flipped = next_flipped;
    }
    // Smoothing that took no fold out only blurred the motion.
    if flipped.len() >= before {
        field.copy_from_slice(&original);
        return Unfolded {
            before,
            after: before,
        };
    }
    Unfolded {
        before,
        after: flipped.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{flipped_triangles, mesh_edges};

    /// A unit grid of n × n squares in the xy plane, two triangles each, and its edge lists.
    fn grid(n: u32) -> (Vec<Vec3>, Vec<[u32; 3]>, Vec<Vec<u32>>) {
        let p: Vec<Vec3> = (0..=n)
            .flat_map(|y| (0..=n).map(move |x| Vec3::new(x as f32, y as f32, 0.0)))
            .collect();
        let id = |x: u32, y: u32| y * (n + 1) + x;
        let t: Vec<[u32; 3]> = (0..n)
            .flat_map(|y| {
                (0..n).flat_map(move |x| {
                    [
                        [id(x, y), id(x + 1, y), id(x + 1, y + 1)],
                        [id(x, y), id(x + 1, y + 1), id(x, y + 1)],
                    ]
                })
            })
            .collect();
        let mut nb = vec![Vec::new(); p.len()];
        for (a, b) in mesh_edges(&t) {
            nb[a as usize].push(b);
            nb[b as usize].push(a);
        }
        (p, t, nb)
    }

    /// [`unfold_displacement`] with nothing held or kept.
    fn unfold_free(
        p: &[Vec3],
        t: &[[u32; 3]],
        nb: &[Vec<u32>],
        scale: f32,
        field: &mut [Vec3],
    ) -> Unfolded {
        unfold_displacement(
            p,
            t,
            nb,
            &vec![false; p.len()],
            &vec![false; t.len()],
            scale,
            field,
        )
    }

    /// A bump of x-motion centred on column `c`: steep enough at `scale` to fold the columns
    /// behind it over.
    fn bump(p: &[Vec3], c: f32, width: f32) -> Vec<Vec3> {
        p.iter()
            .map(|q| {
                let r = ((q.x - c) / width).abs();
                let w = if r < 1.0 {
                    0.5 + 0.5 * (std::f32::consts::PI * r).cos()
                } else {
                    0.0
                };
                Vec3::new(w, 0.0, 0.0)
            })
            .collect()
    }

    #[test]
    fn a_folding_field_is_unfolded_and_stays_near_the_fold() {
        let (p, t, nb) = grid(20);
        let mut field = bump(&p, 10.0, 3.0);
        let scale = 4.0;
        let scaled = |f: &[Vec3]| f.iter().map(|d| scale * *d).collect::<Vec<_>>();
        assert!(
            flipped_triangles(&p, &t, &scaled(&field)) > 0,
            "the test field must fold"
        );
        let original = field.clone();
        let r = unfold_free(&p, &t, &nb, scale, &mut field);
        assert!(r.before > 0 && r.after == 0, "{r:?}");
        assert_eq!(flipped_triangles(&p, &t, &scaled(&field)), 0);
        // Far from the bump nothing moved; at its crest the motion mostly survives.
        for (q, (a, b)) in p.iter().zip(field.iter().zip(&original)) {
            if (q.x - 10.0).abs() > 7.0 {
                assert_eq!(a, b, "moved at {q}");
            }
        }
        let crest = p
            .iter()
            .position(|q| *q == Vec3::new(10.0, 10.0, 0.0))
            .unwrap();
        assert!(field[crest].x > 0.5, "{}", field[crest].x);
    }

    #[test]
    fn a_field_that_does_not_fold_is_left_exactly_as_it_was() {
        let (p, t, nb) = grid(20);
        let mut field = bump(&p, 10.0, 3.0);
        let original = field.clone();
        let r = unfold_free(&p, &t, &nb, 0.5, &mut field);
        assert_eq!(r, Unfolded::default());
        assert_eq!(field, original);
    }

    #[test]
    fn a_kept_fold_stays_and_the_rest_unfolds() {
        let (p, t, nb) = grid(20);
        let mut field = bump(&p, 10.0, 3.0);
        let scale = 4.0;
        let centroid_y = |tri: &[u32; 3]| tri.iter().map(|&v| p[v as usize].y).sum::<f32>() / 3.0;
        let kept: Vec<bool> = t.iter().map(|tri| centroid_y(tri) < 8.0).collect();
        let r = unfold_displacement(&p, &t, &nb, &vec![false; p.len()], &kept, scale, &mut field);
        assert!(r.before > 0 && r.after == 0, "{r:?}");
        let scaled: Vec<Vec3> = field.iter().map(|d| scale * *d).collect();
        let (below, above): (Vec<_>, Vec<_>) = t.iter().partition(|tri| centroid_y(tri) < 8.0);
        assert!(
            flipped_triangles(&p, &below.into_iter().copied().collect::<Vec<_>>(), &scaled) > 0
        );
        let above: Vec<[u32; 3]> = above.into_iter().copied().collect();
        assert_eq!(flipped_triangles(&p, &above, &scaled), 0);
    }

    /// A grid with a slit along y = 10 (no neighbour lists across it) and a field that moves
    /// the upper side down past it, the lower side still: at 1.5 it folds across the slit.
    fn slit_grid() -> (Vec<Vec3>, Vec<[u32; 3]>, Vec<Vec<u32>>, Vec<Vec3>) {
        let (p, t, mut nb) = grid(20);
        let side = |v: u32| p[v as usize].y > 10.0;
        for (v, list) in nb.iter_mut().enumerate() {
            list.retain(|&w| side(w) == side(v as u32));
        }
        let down = Vec3::new(0.0, -1.0, 0.0);
        let field = p
            .iter()
            .map(|q| if q.y > 10.0 { down } else { Vec3::ZERO })
            .collect();
        (p, t, nb, field)
    }

    /// Only the folded triangles' own corners can mix across the slit, and that is enough.
    #[test]
    fn a_fold_across_a_slit_unfolds_through_the_folded_triangles_alone() {
        let (p, t, nb, mut field) = slit_grid();
        let r = unfold_free(&p, &t, &nb, 1.5, &mut field);
        assert!(r.before > 0 && r.after == 0, "{r:?}");
        // Far from the slit each side keeps its motion.
        for (q, d) in p.iter().zip(&field) {
            if q.y >= 16.0 {
                assert_eq!(*d, Vec3::new(0.0, -1.0, 0.0), "at {q}");
            }
            if q.y <= 4.0 {
                assert_eq!(*d, Vec3::ZERO, "at {q}");
            }
        }
    }

    #[test]
    fn a_held_side_takes_nothing_across_the_slit() {
        let (p, t, nb, mut field) = slit_grid();
        let held: Vec<bool> = p.iter().map(|q| q.y <= 10.0).collect();
        let r = unfold_displacement(&p, &t, &nb, &held, &vec![false; t.len()], 1.5, &mut field);
        assert!(r.before > 0 && r.after == 0, "{r:?}");
        for (q, d) in p.iter().zip(&field) {
            if q.y <= 10.0 {
                assert_eq!(*d, Vec3::ZERO, "the held side moved at {q}");
            }
        }
    }
}
