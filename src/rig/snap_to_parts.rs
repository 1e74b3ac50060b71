//! Snapping by anatomy: a feature point given as a position lands on its own part of the head.
//!
//! Every MPEG-4 point belongs to a part: the pupils 3.5 / 3.6 to the eyeballs, 9.8-9.11 to the
//! teeth, 6.1-6.4 to the tongue, every other point to the skin. The nearest surface is often
//! another part: a lid point given between the lids (the midpoint of two landmarks) is nearer
//! the iris behind the open lids than the lid itself. The parts are found from the connected
//! pieces of the meshes and a first, unrestricted snap of every point:
//!
//! - the **skin** is the piece holding most skin points, with every other piece that holds
//!   one, save pieces of the eyes or the mouth's inside (points given as vertices are trusted,
//!   so their pieces are skin whatever they look like);
//! - a piece of an **eye** lies wholly in a box about that eye (from the pupil, else the lids
//!   and corners) of about one eye separation; its **eyeballs** are those that fit a sphere
//!   (RMS residual under 10 % of the radius) about the centre of the largest such piece, which
//!   leaves the lashes out;
//! - a piece of the **mouth's inside** lies wholly within the mouth's width, between the chin
//!   and the nose, and behind the front of the lips: teeth, gums and tongue (one part here for
//!   both 9.8-9.11 and 6.1-6.4, since gums and tongue are often one piece, as on ICT-FaceKit).
//!
//! A part that is not found (a head without separate eyeballs) leaves its points where the
//! first snap put them.

use crate::geometry::{connected_components, fit_sphere};
use crate::head::{ClosestPoint, FeaturePoints, Head, Label};
use glam::Vec3;
use std::collections::{BTreeMap, HashMap};

/// Which part of the head an MPEG-4 point lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    LeftEyeball,
    RightEyeball,
    /// Teeth and tongue: the mouth's inside.
    MouthInside,
    Skin,
}

impl Part {
    pub fn of(label: Label) -> Part {
        match (label.group, label.index) {
            (3, 5) => Part::LeftEyeball,
            (3, 6) => Part::RightEyeball,
            (9, 8..=11) | (6, _) => Part::MouthInside,
            _ => Part::Skin,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Part::LeftEyeball => "the left eyeball",
            Part::RightEyeball => "the right eyeball",
            Part::MouthInside => "the teeth and tongue",
            Part::Skin => "the skin",
        }
    }
}

/// A connected piece of one mesh.
struct Piece {
    mesh: usize,
    triangles: Vec<u32>,
    lo: Vec3,
    hi: Vec3,
    vertices: usize,
    /// Centre, radius and RMS residual of its sphere fit.
    sphere: Option<(Vec3, f32, f32)>,
}

/// Snaps every point of `given` (positions as the file gave them, with no mesh) again, onto
/// the nearest surface of its own [`Part`], and records how far it moved in `points.snapped`.
/// Returns notes on parts it could not find.
pub fn snap_to_parts(
    head: &Head,
    points: &mut FeaturePoints,
    given: &BTreeMap<Label, Vec3>,
) -> Vec<String> {
    if given.is_empty() {
        return Vec::new();
    }
    let pieces = pieces(head);
    // The piece of every triangle.
    let mut piece_of_triangle: Vec<Vec<usize>> = head
        .meshes
        .iter()
        .map(|m| vec![usize::MAX; m.triangles.len()])
        .collect();
    for (i, p) in pieces.iter().enumerate() {
        for &t in &p.triangles {
            piece_of_triangle[p.mesh][t as usize] = i;
        }
    }
    let piece_of = |l: &Label| {
        points
            .points
            .get(l)
            .map(|sp| piece_of_triangle[sp.mesh][sp.triangle as usize])
    };
    let at = |s: &str| points.position(s, head);
    let es0 = points
        .declared_fapu
        .map(|f| f.es * 1024.0)
        .or_else(|| Some(at("3.5")?.distance(at("3.6")?)))
        .filter(|d| *d > 0.0)
        .unwrap_or(0.2 * head.diagonal());

    // The skin's main piece: the one holding most skin points.
    let mut count = vec![0usize; pieces.len()];
    for l in points.points.keys().filter(|l| Part::of(**l) == Part::Skin) {
        if let Some(p) = piece_of(l) {
            count[p] += 1;
        }
    }
    let Some(main) = (0..pieces.len()).max_by_key(|&p| (count[p], std::cmp::Reverse(p))) else {
        return Vec::new();
    };

    let mean = |labels: &[&str]| -> Option<Vec3> {
        let p: Vec<Vec3> = labels.iter().filter_map(|l| at(l)).collect();
        (!p.is_empty()).then(|| p.iter().sum::<Vec3>() / p.len() as f32)
    };
    let inside = |p: &Piece, lo: Vec3, hi: Vec3| p.lo.cmpge(lo).all() && p.hi.cmple(hi).all();
    // NOTE: an eyeball is about 0.7 ES0 across (Song 0.73, ICT 0.48) and its lashes reach
    // 0.3 ES0 beyond the pupil: half an ES0 either side, one behind and 0.4 in front hold it.
    let eye_box = |centre: Vec3| {
        (
            centre - Vec3::new(0.5, 0.5, 1.0) * es0,
            centre + Vec3::new(0.5, 0.5, 0.4) * es0,
        )
    };
    let eyes: Vec<Vec<usize>> = [
        ["3.5", "3.1", "3.3", "3.7", "3.11"],
        ["3.6", "3.2", "3.4", "3.8", "3.12"],
    ]
    .iter()
    .map(|labels| {
        let Some(centre) = at(labels[0]).or_else(|| mean(&labels[1..])) else {
            return Vec::new();
        };
        let (lo, hi) = eye_box(centre);
        (0..pieces.len())
            .filter(|&p| p != main && inside(&pieces[p], lo, hi))
            .collect()
    })
    .collect();
    let mouth: Vec<usize> = mouth_box(&at, es0)
        .map(|(lo, hi)| {
            (0..pieces.len())
                .filter(|&p| p != main && inside(&pieces[p], lo, hi))
                .collect()
        })
        .unwrap_or_default();
    let excluded = |p: usize| eyes.iter().any(|e| e.contains(&p)) || mouth.contains(&p);
    let mut skin = vec![main];
    for (l, _) in points
        .points
        .iter()
        .filter(|(l, _)| Part::of(**l) == Part::Skin)
    {
        let Some(p) = piece_of(l) else { continue };
        // Trusted: given on the mesh by vertex or surface location, neither snapped nor a bare
        // position (points placed automatically come only as `given`).
        let trusted = !points.snapped.contains_key(l) && !given.contains_key(l);
        if !skin.contains(&p) && (trusted || !excluded(p)) {
            skin.push(p);
        }
    }
    let eyeballs: Vec<Vec<usize>> = eyes.iter().map(|e| eyeballs(&pieces, e)).collect();

    let mut notes = Vec::new();
    let mut snappers: HashMap<&'static str, Vec<ClosestPoint>> = HashMap::new();
    for (label, p) in given {
        let part = Part::of(*label);
        let chosen: &[usize] = match part {
            Part::LeftEyeball => &eyeballs[0],
            Part::RightEyeball => &eyeballs[1],
            Part::MouthInside => &mouth,
            Part::Skin => &skin,
        };
        if chosen.is_empty() {
            notes.push(format!(
                "{}: feature point {label}: no separate piece of {} found; it stays on the nearest surface",
                points.source,
                part.name()
            ));
            continue;
        }
        let over = snappers
            .entry(part.name())
            .or_insert_with(|| closest_over(head, &pieces, chosen));
        let best = over
            .iter()
            .filter_map(|c| c.query(*p))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((sp, d)) = best {
            points.points.insert(*label, sp);
            points.snapped.insert(*label, d);
        }
    }
    notes
}

/// The eyeballs among an eye's pieces: sphere-like ones about the largest one's centre.
fn eyeballs(pieces: &[Piece], eye: &[usize]) -> Vec<usize> {
    // NOTE: 10 % of the radius separates a sphere (ICT's eyes: under 5 %) from a lash strip or
    // a lid (over 10 % once its fit's centre is held to the eyeball's below).
    let round = |p: usize| {
        pieces[p]
            .sphere
            .filter(|(_, r, rms)| *rms < 0.1 * r)
            .map(|(c, r, _)| (c, r))
    };
    let Some(largest) = eye
        .iter()
        .copied()
        .filter(|&p| round(p).is_some())
        .max_by_key(|&p| pieces[p].vertices)
    else {
        return Vec::new();
    };
    let (centre, radius) = round(largest).expect("round");
    eye.iter()
        .copied()
        .filter(|&p| round(p).is_some_and(|(c, _)| c.distance(centre) < 0.5 * radius))
        .collect()
}

/// The box the mouth's inside lies in: within the mouth's width either side of its middle,
/// from the chin to the nose, behind the front of the lips.
fn mouth_box(at: &dyn Fn(&str) -> Option<Vec3>, es0: f32) -> Option<(Vec3, Vec3)> {
    let lips: Vec<Vec3> = ["2.2", "2.3", "8.1", "8.2", "2.4", "2.5", "8.3", "8.4"]
        .iter()
        .filter_map(|l| at(l))
        .collect();
    if lips.is_empty() {
        return None;
    }
    let middle = lips.iter().sum::<Vec3>() / lips.len() as f32;
    let width = match (at("8.3").or(at("2.4")), at("8.4").or(at("2.5"))) {
        (Some(l), Some(r)) => l.distance(r),
        _ => 0.8 * es0,
    };
    let front = lips.iter().fold(f32::MIN, |z, p| z.max(p.z));
    let bottom = at("2.1").map_or(middle.y - width, |c| c.y);
    let top = at("9.3").or(at("9.15")).map_or(middle.y + width, |n| n.y);
    Some((
        Vec3::new(middle.x - width, bottom, f32::MIN),
        Vec3::new(middle.x + width, top, front),
    ))
}

/// Closest-point queries over the pieces `chosen`, one per mesh they lie on.
fn closest_over(head: &Head, pieces: &[Piece], chosen: &[usize]) -> Vec<ClosestPoint> {
    let mut by_mesh: BTreeMap<usize, Vec<u32>> = BTreeMap::new();
    for &p in chosen {
        by_mesh
            .entry(pieces[p].mesh)
            .or_default()
            .extend(&pieces[p].triangles);
    }
    by_mesh
        .into_iter()
        .filter_map(|(m, mut t)| {
            t.sort_unstable();
            ClosestPoint::over(m, &head.meshes[m], t)
        })
        .collect()
}

/// The connected pieces of every mesh, in the head frame.
fn pieces(head: &Head) -> Vec<Piece> {
    let mut out = Vec::new();
    for (m, mesh) in head.meshes.iter().enumerate() {
        let label = connected_components(mesh.positions.len(), &mesh.triangles);
        let positions = mesh.head_positions();
        let mut by_label: BTreeMap<u32, Vec<u32>> = BTreeMap::new();
        for (t, tri) in mesh.triangles.iter().enumerate() {
            by_label
                .entry(label[tri[0] as usize])
                .or_default()
                .push(t as u32);
        }
        for (_, triangles) in by_label {
            let mut vertices: Vec<u32> = triangles
                .iter()
                .flat_map(|&t| mesh.triangles[t as usize])
                .collect();
            vertices.sort_unstable();
            vertices.dedup();
            let pts: Vec<Vec3> = vertices.iter().map(|&v| positions[v as usize]).collect();
            let lo = pts.iter().fold(Vec3::splat(f32::MAX), |a, b| a.min(*b));
            let hi = pts.iter().fold(Vec3::splat(f32::MIN), |a, b| a.max(*b));
            out.push(Piece {
                mesh: m,
                triangles,
                lo,
                hi,
                vertices: pts.len(),
                sphere: fit_sphere(&pts),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_point_belongs_to_its_part() {
        let part = |s: &str| Part::of(Label::parse(s).unwrap());
        assert_eq!(part("3.5"), Part::LeftEyeball);
        assert_eq!(part("3.6"), Part::RightEyeball);
        for l in ["9.8", "9.9", "9.10", "9.11", "6.1", "6.4"] {
            assert_eq!(part(l), Part::MouthInside, "{l}");
        }
        for l in ["3.1", "3.3", "9.3", "9.12", "2.2", "4.1", "11.1"] {
            assert_eq!(part(l), Part::Skin, "{l}");
        }
    }
}
