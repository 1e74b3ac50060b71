//! Which side of a slit of the face — the lips, an eyelid — a point lies on, in the face frame
//! (+x the face's left, +y up).

use crate::geometry::{EdgeGraph, FastMarching, border_edges};
use crate::head::{FeaturePoints, Head, Label};
use glam::Vec3;
use std::sync::Arc;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SlitSide {
    Upper,
    Lower,
    Neither,
}

/// A polyline through a slit's two corners and the midpoint of its two centre points, and the
/// band around it that counts as its upper and lower side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slit {
    pub right: Vec3,
    pub middle: Vec3,
    pub left: Vec3,
    /// Half-height of the band (model units).
    pub band: f32,
}

impl Slit {
    /// Through `corners` (either order) and the midpoint of `centres`; `None` when the head
    /// lacks one of the points or the corners coincide in x.
    pub fn through(
        points: &FeaturePoints,
        head: &Head,
        corners: [&str; 2],
        centres: [&str; 2],
    ) -> Option<Slit> {
        let at = |l: &str| points.position(l, head);
        let (a, b) = (at(corners[0])?, at(corners[1])?);
        let (right, left) = if a.x < b.x { (a, b) } else { (b, a) };
        let middle = (at(centres[0])? + at(centres[1])?) * 0.5;
        // NOTE: 40 % of the slit's width reaches past the outer lip contour (8.1, 8.2), or the
        // lids, on typical faces without reaching the nose, the chin or the brows.
        let band = 0.4 * (left.x - right.x);
        (band > 0.0).then_some(Slit {
            right,
            middle,
            left,
            band,
        })
    }

    /// The line where the lips meet: inner corners 2.5 and 2.4, inner lip midpoints 2.2/2.3.
    pub fn lips(points: &FeaturePoints, head: &Head) -> Option<Slit> {
        Slit::through(points, head, ["2.5", "2.4"], ["2.2", "2.3"])
    }

    /// The lines where each eye's lids meet, those the head has: corners 3.11/3.7 and
    /// 3.12/3.8, lid midpoints 3.1/3.3 and 3.2/3.4.
    pub fn eyes(points: &FeaturePoints, head: &Head) -> Vec<Slit> {
        [
            (["3.11", "3.7"], ["3.1", "3.3"]),
            (["3.12", "3.8"], ["3.2", "3.4"]),
        ]
        .into_iter()
        .filter_map(|(corners, centres)| Slit::through(points, head, corners, centres))
        .collect()
    }

    /// The polyline's point at `p`'s x (its end beyond a corner).
    fn at_x(&self, p: Vec3) -> Vec3 {
        let (a, b) = if p.x < self.middle.x {
            (self.right, self.middle)
        } else {
            (self.middle, self.left)
        };
        let t = ((p.x - a.x) / (b.x - a.x).max(f32::MIN_POSITIVE)).clamp(0.0, 1.0);
        a.lerp(b, t)
    }

    /// Height of `p` above the polyline.
    pub fn offset(&self, p: Vec3) -> f32 {
        p.y - self.at_x(p).y
    }

    /// Depth of `p` in front of the polyline (+z towards the viewer).
    pub fn depth(&self, p: Vec3) -> f32 {
        p.z - self.at_x(p).z
    }

    /// [`Slit::side`] within `bands` bands (of [`Slit::band`]) in front of or behind the line,
    /// else neither.
    pub fn side_near(&self, p: Vec3, bands: f32) -> SlitSide {
        match self.depth(p).abs() > bands * self.band {
            true => SlitSide::Neither,
            false => self.side(p),
        }
    }

    /// Upper or lower inside the band between the corners, else neither.
    pub fn side(&self, p: Vec3) -> SlitSide {
        if p.x <= self.right.x || p.x >= self.left.x {
            return SlitSide::Neither;
        }
        let dy = self.offset(p);
        if dy.abs() > self.band {
            SlitSide::Neither
        } else if dy >= 0.0 {
            SlitSide::Upper
        } else {
            SlitSide::Lower
        }
    }
}

impl Slit {
    /// The side of every vertex of mesh `m` (#V). Inside the band, the lip whose inner
    /// midpoint (2.2 upper, 2.3 lower) is clearly nearer along the surface: Vila Mani & Ostermann's
    /// reason for surface distance — paths do not cross the mouth's slit, while a straight
    /// line through the lips misjudges vertices at the contact. Where neither is clearly nearer,
    /// on a mouth open in the mesh, the side of the nearest clear vertex along the surface (if
    /// the distances lean that way); else, and where neither point is reachable (a closed mesh
    /// piece without them), the side of the line.
    pub fn vertex_sides(&self, points: &FeaturePoints, head: &Head, m: usize) -> Vec<SlitSide> {
        let mesh = &head.meshes[m];
        let positions = mesh.head_positions();
        let geometric: Vec<SlitSide> = positions.iter().map(|&p| self.side(p)).collect();
        let at = |l: &str| {
            Label::parse(l)
                .and_then(|l| points.points.get(&l))
                .filter(|sp| sp.mesh == m)
        };
        let (Some(upper), Some(lower)) = (at("2.2"), at("2.3")) else {
            return geometric;
        };
        let graph = FastMarching::new(&positions, &mesh.triangles);
        // NOTE: 4 bands reach every vertex of the band from the lips' midpoints on any
        // plausible mouth, while keeping the searches local.
        let cutoff = 4.0 * self.band;
        let du = graph.distances_from(mesh, &positions, upper, cutoff);
        let dl = graph.distances_from(mesh, &positions, lower, cutoff);
        // NOTE: only a 2:1 decision counts. Where a mouth socket joins the lips' inner sides
        // (ICT-FaceKit) paths from 2.2 reach the lower lip nearly as fast as from 2.3.
        let decided: Vec<SlitSide> = geometric
            .iter()
            .enumerate()
            .map(|(v, &g)| match g {
                SlitSide::Neither => SlitSide::Neither,
                _ if du[v] * 2.0 < dl[v] => SlitSide::Upper,
                _ if dl[v] * 2.0 < du[v] => SlitSide::Lower,
                _ => SlitSide::Neither,
            })
            .collect();
        // The rest of the band at the face's surface takes the side of the nearest decided
        // vertex along that surface where its surface distances lean that way too ([`LEAN`]),
        // not of the line, and only where the mouth is open in the mesh (a rim of boundary
        // edges at the line): by the corners of a mouth open in the mesh but
        // closed in space (Surrey's), a lower-lip vertex at the line lies above it and 1.8× as
        // far from 2.2 as from 2.3, and its edges lead to the lower lip alone. Where the lips
        // are one surface with a socket behind them (ICT-FaceKit's) edges cross the line
        // everywhere and the line decides, as before (measured: flooding there adds a flipped
        // sliver at the inner corners cloning Song's lower-lip raises).
        let surface: Vec<bool> = positions
            .iter()
            .map(|&p| self.side_near(p, SURFACE_BANDS) != SlitSide::Neither)
            .collect();
        // NOTE: a quarter band of the line: the lips' rims (Surrey's within 0.15), not a
        // nostril's or a mask's edge inside the band.
        let at_line: Vec<bool> = positions
            .iter()
            .zip(&surface)
            .map(|(&p, &near)| near && self.offset(p).abs() <= 0.25 * self.band)
            .collect();
        // Edge-path distances to the nearest decided upper and lower vertex, inside the band.
        let to_decided = open_rim(&mesh.triangles, &at_line).then(|| {
            let in_band: Vec<[u32; 3]> = mesh
                .triangles
                .iter()
                .copied()
                .filter(|t| t.iter().all(|&v| surface[v as usize]))
                .collect();
            let graph = EdgeGraph::new(&positions, &in_band);
            let from = |side: SlitSide| {
                let seeds: Vec<(u32, f32)> = (0..positions.len() as u32)
                    .filter(|&v| decided[v as usize] == side)
                    .map(|v| (v, 0.0))
                    .collect();
                graph.distances(&seeds, cutoff)
            };
            (from(SlitSide::Upper), from(SlitSide::Lower))
        });
        geometric
            .iter()
            .enumerate()
            .map(|(v, &g)| match (g, decided[v], &to_decided) {
                (SlitSide::Neither, _, _) => SlitSide::Neither,
                (_, SlitSide::Upper | SlitSide::Lower, _) => decided[v],
                (_, _, Some((up, low))) if up[v] < low[v] && du[v] * LEAN < dl[v] => {
                    SlitSide::Upper
                }
                (_, _, Some((up, low))) if low[v] < up[v] && dl[v] * LEAN < du[v] => {
                    SlitSide::Lower
                }
                _ => g,
            })
            .collect()
    }
}

/// How far an undecided vertex's surface distances must lean towards the side of the nearest
/// decided vertex along the band's edges, for that side to count. NOTE: 1.1, measured: the Surrey mean's
/// lower-lip vertices by the corners lean 1.12–1.82 to 2.3; Song's corner vertices that lean
/// 1.07 to 2.3 move with the upper lip, and flooding them added flips at FAPs 53/54 on an ICT
/// identity.
const LEAN: f32 = 1.1;

/// Whether a boundary edge (on one triangle of `triangles`) joins two vertices `near` the
/// slit's line: the slit is open in the mesh.
fn open_rim(triangles: &[[u32; 3]], near: &[bool]) -> bool {
    border_edges(triangles)
        .iter()
        .any(|&(a, b)| near[a as usize] && near[b as usize])
}

/// Each eye's side of every vertex of `rest` (#V), within `bands` of the eye's line's depth.
fn eye_sides(points: &FeaturePoints, head: &Head, rest: &[Vec3], bands: f32) -> Vec<Vec<SlitSide>> {
    Slit::eyes(points, head)
        .iter()
        .map(|s| rest.iter().map(|&p| s.side_near(p, bands)).collect())
        .collect()
}

/// How deep in front of or behind its line a slit's sides reach where a tear is measured, in
/// bands: a closed mesh's edges across its lid and lip lines lie at the line (Surrey's within
/// 0.14), while a mouth socket (ICT's, down to 10 bands behind its lips) or the back of a head at
/// the same x and y is one surface, not a slit.
pub const SURFACE_BANDS: f32 = 0.5;

/// Per vertex of one mesh (#V each), its side of the lips (by [`Slit::vertex_sides`]) and of
/// each eye's line (by [`Slit::side_near`]), those the head has: the slits whose two sides
/// move apart by design.
#[derive(Debug, Clone, Default)]
pub struct SlitSides {
    pub lips: Option<Arc<Vec<SlitSide>>>,
    pub eyes: Vec<Vec<SlitSide>>,
}

impl SlitSides {
    /// The slits of mesh `mesh` of `head` where its surface meets them, for measuring tears:
    /// each side within [`SURFACE_BANDS`] of its line's depth.
    pub fn of(points: &FeaturePoints, head: &Head, mesh: usize) -> SlitSides {
        let rest = head.meshes[mesh].head_positions();
        let lips = Slit::lips(points, head).map(|l| {
            let sides = l.vertex_sides(points, head, mesh);
            Arc::new(
                sides
                    .into_iter()
                    .zip(&rest)
                    .map(|(side, &p)| match l.side_near(p, SURFACE_BANDS) {
                        SlitSide::Neither => SlitSide::Neither,
                        _ => side,
                    })
                    .collect(),
            )
        });
        SlitSides {
            lips,
            eyes: eye_sides(points, head, &rest, SURFACE_BANDS),
        }
    }

    /// The slits cloning keeps apart on mesh `mesh`: `lips` as correspondence decides them
    /// (whole lips, a mouth socket's halves with them; cloning caches them), each eye's sides
    /// within 2 bands of its line.
    pub(super) fn for_cloning(
        points: &FeaturePoints,
        head: &Head,
        mesh: usize,
        lips: Option<Arc<Vec<SlitSide>>>,
    ) -> SlitSides {
        let rest = head.meshes[mesh].head_positions();
        // NOTE: 2 bands (0.8 of an eye's width) reach round the eyeball as far as the lids
        // curve, and not to the back of a head (ICT's skin has one) at the same x and y.
        SlitSides {
            lips,
            eyes: eye_sides(points, head, &rest, 2.0),
        }
    }

    /// Whether vertices `a` and `b` lie on the two sides of one slit (upper and lower).
    pub fn apart(&self, a: u32, b: u32) -> bool {
        let (a, b) = (a as usize, b as usize);
        let cut = |s: &[SlitSide]| {
            matches!(
                (s[a], s[b]),
                (SlitSide::Upper, SlitSide::Lower) | (SlitSide::Lower, SlitSide::Upper)
            )
        };
        self.lips.as_deref().is_some_and(|s| cut(s)) || self.eyes.iter().any(|s| cut(s))
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_face::face;
    use super::*;

    #[test]
    fn vertices_take_the_side_of_the_nearer_lip_midpoint_inside_the_band() {
        // Lips 2.2 at (0, 1), 2.3 at (0, −1), corners (±1, 0): the band is 0.8 high.
        let (head, fp) = face(&[]);
        let lips = Slit::lips(&fp, &head).unwrap();
        let sides = lips.vertex_sides(&fp, &head, 0);
        let at = |x: i32, y: i32| sides[((y + 4) * 9 + x + 4) as usize];
        assert_eq!(at(0, 0), SlitSide::Upper, "on the line counts as upper");
        assert_eq!(at(0, 1), SlitSide::Neither, "beyond the band");
        assert_eq!(at(3, 0), SlitSide::Neither, "beyond the corners");
    }

    #[test]
    fn the_near_side_stops_behind_the_line() {
        let (head, fp) = face(&[]);
        let line = Slit::lips(&fp, &head).unwrap();
        let front = Vec3::new(0.0, 0.5, 0.0);
        assert_eq!(line.side_near(front, 2.0), SlitSide::Upper);
        assert_eq!(
            line.side_near(front - Vec3::Z * line.band, 2.0),
            SlitSide::Upper
        );
        assert_eq!(
            line.side_near(front - Vec3::Z * 3.0 * line.band, 2.0),
            SlitSide::Neither,
            "a head's back behind the line"
        );
        assert_eq!(
            line.side(front - Vec3::Z * 3.0 * line.band),
            SlitSide::Upper
        );
    }

    #[test]
    fn measured_slits_are_apart_only_at_the_surface() {
        // A wide mouth (corners at x = ±3, band 2.4): grid row y = 0 lies on the line (upper),
        // y = −1 below it (lower, at 2.3).
        let (mut head, fp) = face(&[("2.4", 3, 0), ("2.5", -3, 0)]);
        let at = |x: i32, y: i32| ((y + 4) * 9 + x + 4) as u32;
        assert!(SlitSides::of(&fp, &head, 0).apart(at(0, 0), at(0, -1)));
        // The same two vertices pushed 2 bands behind the line: a socket's inside, one surface.
        let band = Slit::lips(&fp, &head).unwrap().band;
        for v in [at(0, 0), at(0, -1)] {
            head.meshes[0].positions[v as usize].z -= 2.0 * band;
        }
        assert!(!SlitSides::of(&fp, &head, 0).apart(at(0, 0), at(0, -1)));
    }

    #[test]
    fn regression_a_lower_lip_vertex_above_the_line_by_a_corner_took_the_upper_side() {
        // A mouth open in the mesh and closed in space (Surrey's): a slit on y = 0 between the
        // corners (±3, 0), the lower lip's row a copy of the upper's. The lower copy at x = 2
        // lies just above the line, 1.8× as far from 2.2 (round the corner) as from 2.3: no
        // 2:1 decision, and the line alone called it upper.
        let (mut head, fp) = face(&[("2.4", 3, 0), ("2.5", -3, 0)]);
        let mesh = &mut head.meshes[0];
        let at = |x: i32, y: i32| ((y + 4) * 9 + x + 4) as u32;
        let mut copy = std::collections::HashMap::new();
        for x in -2..=2 {
            copy.insert(at(x, 0), mesh.positions.len() as u32);
            let p = mesh.positions[at(x, 0) as usize];
            mesh.positions.push(p);
        }
        for t in mesh.triangles.iter_mut() {
            // Triangles between rows y = −1 and y = 0 are the lower lip's.
            if t.iter().any(|&v| v < at(-4, 0)) {
                for v in t.iter_mut() {
                    *v = *copy.get(v).unwrap_or(v);
                }
            }
        }
        let lower = copy[&at(2, 0)];
        mesh.positions[lower as usize].y += 0.1;
        let p = mesh.head_positions()[lower as usize];
        let lips = Slit::lips(&fp, &head).unwrap();
        assert_eq!(lips.side(p), SlitSide::Upper, "above the line");
        let sides = lips.vertex_sides(&fp, &head, 0);
        assert_eq!(
            sides[lower as usize],
            SlitSide::Lower,
            "its edges lead to the lower lip"
        );
        assert_eq!(
            sides[at(2, 0) as usize],
            SlitSide::Upper,
            "its twin on the upper lip"
        );
        assert_eq!(sides[at(0, -1) as usize], SlitSide::Lower);
    }

    #[test]
    fn only_a_boundary_edge_at_the_line_opens_the_rim() {
        // A closed grid's only boundary is its outer edge; cut along the line it has a rim.
        let (head, _) = face(&[]);
        let tris = &head.meshes[0].triangles;
        let n = head.meshes[0].positions.len();
        let at = |x: i32, y: i32| ((y + 4) * 9 + x + 4) as usize;
        let mut near = vec![false; n];
        for x in -2..=2 {
            near[at(x, 0)] = true;
        }
        assert!(!open_rim(tris, &near), "inner vertices only");
        let mut cut = tris.clone();
        for t in cut.iter_mut() {
            if t.iter().any(|&v| (v as usize) < at(-4, 0)) {
                for v in t.iter_mut() {
                    if (at(-2, 0)..=at(2, 0)).contains(&(*v as usize)) {
                        *v += n as u32;
                    }
                }
            }
        }
        let mut near_cut = near.clone();
        near_cut.extend(near.iter().copied());
        assert!(
            open_rim(&cut, &near_cut),
            "the cut's edges lie on one triangle each"
        );
        near.iter_mut().for_each(|b| *b = false);
        near[at(-4, 0)] = true;
        near[at(-4, 1)] = true;
        assert!(
            open_rim(tris, &near),
            "the outer edge counts where it is near"
        );
    }

    #[test]
    fn without_the_lip_midpoints_the_side_of_the_line() {
        let (head, mut fp) = face(&[]);
        let lips = Slit::lips(&fp, &head).unwrap();
        fp.points.remove(&Label::parse("2.3").unwrap());
        let p = head.meshes[0].head_positions();
        let sides = lips.vertex_sides(&fp, &head, 0);
        assert!(p.iter().zip(&sides).all(|(&p, &s)| s == lips.side(p)));
    }
}

/// The side of a slit a field leaves still: the one that moves under a quarter of the other's
/// summed motion (4:1 separates FAPs of one lip or lid — Song's upper-lip FAPs move the lower
/// lip less than 5 % as much — from jaw and corner FAPs that move both), with the moving
/// side's summed motion; `None` when both move or nothing does.
pub fn still_side(sides: &[SlitSide], field: &[Vec3]) -> Option<(SlitSide, f64)> {
    let (mut up, mut low) = (0.0f64, 0.0f64);
    for (s, d) in sides.iter().zip(field) {
        match s {
            SlitSide::Upper => up += d.length() as f64,
            SlitSide::Lower => low += d.length() as f64,
            SlitSide::Neither => {}
        }
    }
    let still = if up > 4.0 * low {
        SlitSide::Lower
    } else if low > 4.0 * up {
        SlitSide::Upper
    } else {
        return None;
    };
    let moving = up.max(low);
    (moving > 0.0).then_some((still, moving))
}
