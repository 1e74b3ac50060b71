//! Steps 2-3: every target skin vertex → F → closest point on the source skin, each lip's
//! vertices on their own lip and the face only on the face's own pieces; then the target's
//! other parts (see `match_pieces.rs`) on the source parts of the same role.

use super::CloneSource;
use super::clone_error::CloneError;
use super::clone_memo::CloneMemo;
use super::correspond_by_fit::{fit_source_to_target, through_fit};
use super::feature_pairs::Pair;
use super::fit_mapping::Mapping;
use super::match_pieces::{PieceMatch, match_pieces};
use super::slit_side::{Slit, SlitSide};
use crate::geometry::{connected_components, par_map, vertex_normals};
use crate::head::{ClosestPoint, FeaturePoints, Head, Mesh, SurfacePoint};
use glam::Vec3;
use std::sync::Arc;

/// Where a target mesh's vertices read the source's motion.
pub(super) struct Correspondence {
    pub target_mesh: usize,
    /// Per target vertex; `None` for vertices that take no motion. Anchors of one target mesh
    /// may lie on several source meshes (ICT's one mesh holds face, teeth and gums).
    pub anchors: Vec<Option<Anchor>>,
}

#[derive(Debug, Clone, Copy)]
pub(super) struct Anchor {
    /// The corresponding point on the source mesh, whose tables it reads.
    pub point: SurfacePoint,
    /// The source skin point G's distances are measured from, and `point`'s offset from it
    /// (zero on the skin).
    pub on_skin: SurfacePoint,
    pub offset: Vec3,
}

/// The connected pieces of `mesh` (per vertex) and whether each carries a feature point of
/// `pairs` (`side` picks the head's point). The pupils 3.5/3.6 do not count: eyeballs are
/// rigid parts, and in a one-mesh head (ICT-FaceKit) separate pieces of the skin mesh.
fn carrying_pieces(
    mesh: &Mesh,
    pairs: &[Pair],
    side: fn(&Pair) -> SurfacePoint,
) -> (Vec<u32>, Vec<bool>) {
    let component = connected_components(mesh.positions.len(), &mesh.triangles);
    let carries = pieces_carrying(mesh, &component, pairs, side);
    (component, carries)
}

/// [`carrying_pieces`]' second half: per piece of `component`, whether it carries a point.
fn pieces_carrying(
    mesh: &Mesh,
    component: &[u32],
    pairs: &[Pair],
    side: fn(&Pair) -> SurfacePoint,
) -> Vec<bool> {
    let mut carries = vec![false; mesh.positions.len()];
    for p in pairs {
        if !["3.5", "3.6"].contains(&p.label.as_str()) {
            let v = mesh.triangles[side(p).triangle as usize][0] as usize;
            carries[component[v] as usize] = true;
        }
    }
    carries
}

/// Closest-point finders on the source skin.
pub(super) struct SourceFinders {
    /// The whole skin: where G's surface distances are measured from.
    skin: ClosestPoint,
    /// The face's own pieces: a one-mesh source (ICT-FaceKit) also holds eyeballs and teeth
    /// there, and upper-lid vertices must not project onto the eyeball.
    face: ClosestPoint,
    /// The face without the lower lip, for the target's upper-lip vertices, and without the
    /// upper lip, for its lower-lip ones; `None` without lips on both heads.
    upper: Option<ClosestPoint>,
    lower: Option<ClosestPoint>,
}

/// How much farther than the nearest source point a target skin vertex may look for one that
/// faces its way, in diagonals of the head searched (the source's, or the target's for the
/// source fitted onto it). NOTE: 1 %, the one value measured (`bench clone`, this change
/// alone): ICT identity005's worst vertex, where its lips touch by the inner corner 2.5, from
/// 4.10 to 2.07 % of the diagonal; Song → ICT-FaceKit neutral's flips over the tear poses 27 →
/// 18. It bounds how far off its nearest point a vertex can be moved.
const FACING_REACH: f32 = 0.01;

/// The source skin's triangles on pieces that carry feature points: the face.
pub(super) fn face_triangles(
    mesh: &Mesh,
    pairs: &[Pair],
    side: fn(&Pair) -> SurfacePoint,
) -> Vec<u32> {
    let (component, carries) = carrying_pieces(mesh, pairs, side);
    (0..mesh.triangles.len() as u32)
        .filter(|&t| carries[component[mesh.triangles[t as usize][0] as usize] as usize])
        .collect()
}

/// The finders over `shape`, the source head or its copy fitted onto the target (same
/// topology, so what they find are source surface points); `sides`, the source's own lip
/// sides (#V of its skin), split the face between the lips.
fn source_finders(
    source: &CloneSource<'_>,
    shape: &Head,
    source_skin: usize,
    pairs: &[Pair],
    sides: Option<&[SlitSide]>,
) -> Result<SourceFinders, CloneError> {
    let no_skin = CloneError::NoSkin { which: "source" };
    let skin = ClosestPoint::new(source_skin, &source.head.meshes[source_skin]).ok_or(no_skin)?;
    let mesh = &shape.meshes[source_skin];
    let face = face_triangles(mesh, pairs, |p| p.source);
    let face_finder = ClosestPoint::over(source_skin, mesh, face.clone())
        .ok_or(CloneError::NoSkin { which: "source" })?;
    let Some(sides) = sides else {
        return Ok(SourceFinders {
            skin,
            face: face_finder,
            upper: None,
            lower: None,
        });
    };
    // A triangle belongs to a lip when a corner does and no corner is on the other: triangles
    // across the line serve both, so every vertex keeps its own triangles.
    let keep = |not: SlitSide| -> Vec<u32> {
        let own = if not == SlitSide::Lower {
            SlitSide::Upper
        } else {
            SlitSide::Lower
        };
        face.iter()
            .copied()
            .filter(|&t| {
                let s = mesh.triangles[t as usize].map(|v| sides[v as usize]);
                !s.contains(&not) || s.contains(&own)
            })
            .collect()
    };
    Ok(SourceFinders {
        upper: ClosestPoint::over(source_skin, mesh, keep(SlitSide::Lower)),
        lower: ClosestPoint::over(source_skin, mesh, keep(SlitSide::Upper)),
        skin,
        face: face_finder,
    })
}

/// Steps 2-3 for the target skin's face pieces (`carries` per piece of `component`): each
/// vertex through F onto the source face, around the mouth onto its own lip (`sides`), onto a
/// surface facing its way within `reach` of the nearest ([`ClosestPoint::query_facing`]);
/// `fitted`, the finders search the source fitted onto the target.
fn correspond_skin(
    target: &Head,
    target_skin: usize,
    (component, carries): (&[u32], &[bool]),
    f: &Mapping,
    (fitted, reach): (bool, f32),
    finders: &SourceFinders,
    sides: Option<&[SlitSide]>,
) -> Correspondence {
    let tmesh = &target.meshes[target_skin];
    let at_vertex = SurfacePoint::at_vertices(target_skin, tmesh);
    let normals = vertex_normals(&tmesh.head_positions(), &tmesh.triangles);
    // NOTE: a step of 1e-4 of the diagonal resolves F's Jacobian (smooth over the spacing of
    // the feature points) well inside f32's precision.
    let step = 1e-4 * target.diagonal();
    let skin_points: Vec<Option<SurfacePoint>> = par_map(tmesh.positions.len(), |v| {
        let sp = at_vertex[v]?;
        if !carries[component[v] as usize] {
            return None;
        }
        // With the source fitted onto the target, the finders search the fitted copy: the
        // vertex itself is the query, its normal the one to face.
        let (x, normal) = match fitted {
            true => (sp.position(target), normals[v]),
            false => {
                let x = f.eval(target, &sp, Vec3::ZERO);
                // The target's tangent plane carried through F: its normal in the source
                // (a × b = n, so the carried normal keeps its side).
                let a = normals[v].any_orthogonal_vector().normalize();
                let b = normals[v].cross(a);
                let fa = f.eval(target, &sp, step * a) - x;
                let fb = f.eval(target, &sp, step * b) - x;
                (x, fa.cross(fb))
            }
        };
        let by_side = match sides.map_or(SlitSide::Neither, |s| s[v]) {
            SlitSide::Upper => finders.upper.as_ref(),
            SlitSide::Lower => finders.lower.as_ref(),
            SlitSide::Neither => None,
        };
        by_side
            .unwrap_or(&finders.face)
            .query_facing(x, normal, reach)
            .map(|(c, _)| c)
    });
    Correspondence {
        target_mesh: target_skin,
        anchors: skin_points
            .iter()
            .map(|c| {
                c.map(|c| Anchor {
                    point: c,
                    on_skin: c,
                    offset: Vec3::ZERO,
                })
            })
            .collect(),
    }
}

/// Steps 2-3 for a matched piece: its vertices through F onto the source piece, each anchor
/// with the source skin point G's surface distances start from; `None` for an empty piece.
fn correspond_piece(
    source: &CloneSource<'_>,
    piece: &PieceMatch,
    finder: &ClosestPoint,
    f_of: &(dyn Fn(usize, usize) -> Option<Vec3> + Sync),
    skin: &ClosestPoint,
) -> Option<Vec<Option<Anchor>>> {
    Some(par_map(piece.vertices.len(), |i| {
        f_of(piece.target_mesh, piece.vertices[i] as usize)
            .and_then(|x| finder.query(x))
            .and_then(|(point, _)| {
                let p = point.position(source.head);
                // G's surface distances live on the skin; off it they grow by the offset
                // from the nearest skin point (see `Mapping::eval`).
                let (on_skin, _) = skin.query(p)?;
                Some(Anchor {
                    point,
                    on_skin,
                    offset: p - on_skin.position(source.head),
                })
            })
    }))
}

/// Closest points on a matched source piece; `None` for one without triangles.
fn piece_finder(source: &CloneSource<'_>, piece: &PieceMatch) -> Option<ClosestPoint> {
    let smesh = &source.head.meshes[piece.source_mesh];
    match &piece.source_triangles {
        Some(t) => ClosestPoint::over(piece.source_mesh, smesh, t.clone()),
        None => ClosestPoint::new(piece.source_mesh, smesh),
    }
}

/// Steps 2-3 for every target mesh: the skin's face pieces, then the other meshes and skin
/// pieces matched by role. Also returns the warnings.
pub(super) fn correspond(
    source: &CloneSource<'_>,
    source_skin: usize,
    target: &Head,
    tfp: &FeaturePoints,
    target_skin: usize,
    pairs: &[Pair],
    f: &Mapping,
    fit_surface: bool,
    memo: &CloneMemo,
) -> Result<(Vec<Correspondence>, Vec<String>), CloneError> {
    let mut warnings = Vec::new();
    // Around the mouth a vertex only looks on its own side of the lip line on the source
    // (upper-lip vertices on the upper lip): neither Euclidean nor surface distance keeps a
    // closed mouth's lips apart on its own (ICT's mouth socket joins their inner sides).
    let (s_lips, t_lips) = (
        Slit::lips(source.feature_points, source.head),
        Slit::lips(tfp, target),
    );
    let (lips, sides) = match (s_lips, t_lips) {
        (Some(s), Some(_)) => (Some(s), memo.lip_sides(true, tfp, target, target_skin)),
        _ => {
            warnings.push(
                "feature points 2.2-2.5 missing on one head: the lips are not kept apart".into(),
            );
            (None, None)
        }
    };
    let tmesh = &target.meshes[target_skin];
    let fitted = match fit_surface {
        true => Some(fit_source_to_target(
            source.head,
            source_skin,
            &face_triangles(&source.head.meshes[source_skin], pairs, |p| p.source),
            target,
            target_skin,
            &face_triangles(tmesh, pairs, |p| p.target),
            pairs,
            &super::correspond_by_fit::schedule(),
        )?),
        false => None,
    };
    let s_sides =
        lips.and_then(|_| memo.lip_sides(false, source.feature_points, source.head, source_skin));
    let s_sides = s_sides.as_deref().map(|s| s.as_slice());
    let finders = match &fitted {
        Some(shape) => Arc::new(source_finders(source, shape, source_skin, pairs, s_sides)?),
        None => {
            let key = (
                source_skin,
                pairs.iter().map(|p| (p.label, p.source)).collect(),
                lips,
            );
            memo.source_finders.try_get(key, || {
                source_finders(source, source.head, source_skin, pairs, s_sides)
            })?
        }
    };
    // Only the connected pieces of the target skin that carry feature points take the face's
    // motion: in a one-mesh head (ICT-FaceKit) the eyeballs, teeth and gums are separate
    // pieces and must not take eyelid or lip motion.
    let component = memo.target_components.get(target_skin, || {
        connected_components(tmesh.positions.len(), &tmesh.triangles)
    });
    let carries = pieces_carrying(tmesh, &component, pairs, |p| p.target);
    let skin = correspond_skin(
        target,
        target_skin,
        (&component, &carries),
        f,
        // The fitted copy lies in the target's frame, the source in its own.
        match fitted {
            Some(_) => (true, FACING_REACH * target.diagonal()),
            None => (false, FACING_REACH * source.head.diagonal()),
        },
        &finders,
        sides.as_ref().map(|s| s.as_slice()),
    );
    let mut parts = vec![skin];
    // Other meshes (eyelids, lashes, tongue, teeth) take the tables of the source mesh of the
    // same role: the same name, else the one F maps them onto.
    let t_closest = memo
        .target_closest
        .get(target_skin, || ClosestPoint::new(target_skin, tmesh));
    let t_closest = (*t_closest)
        .as_ref()
        .ok_or(CloneError::NoSkin { which: "target" })?;
    let f_of = |m: usize, v: usize| -> Option<Vec3> {
        let mesh = &target.meshes[m];
        let p = mesh.head_from_mesh.transform_point3(mesh.positions[v]);
        if let Some(fitted) = &fitted {
            return through_fit(source.head, fitted, &finders.face, p);
        }
        let (on, _) = t_closest.query(p)?;
        Some(f.eval(target, &on, p - on.position(target)))
    };
    let free: Vec<u32> = (0..tmesh.positions.len() as u32)
        .filter(|&v| !carries[component[v as usize] as usize])
        .collect();
    let (pieces, w) = match_pieces(
        source,
        source_skin,
        target,
        target_skin,
        &component,
        &free,
        &f_of,
        &memo.source_pieces,
    );
    warnings.extend(w);
    for piece in pieces {
        let finder = memo
            .piece_finders
            .get((piece.source_mesh, piece.source_triangles.clone()), || {
                piece_finder(source, &piece)
            });
        let Some(finder) = finder.as_ref() else {
            continue;
        };
        let Some(found) = correspond_piece(source, &piece, finder, &f_of, &finders.skin) else {
            continue;
        };
        let i = match parts
            .iter()
            .position(|p| p.target_mesh == piece.target_mesh)
        {
            Some(i) => i,
            None => {
                parts.push(Correspondence {
                    target_mesh: piece.target_mesh,
                    anchors: vec![None; target.meshes[piece.target_mesh].positions.len()],
                });
                parts.len() - 1
            }
        };
        for (&v, a) in piece.vertices.iter().zip(found) {
            parts[i].anchors[v as usize] = a;
        }
    }
    Ok((parts, warnings))
}

#[cfg(test)]
mod tests {
    use super::super::feature_pairs::feature_pairs;
    use super::super::fit_mapping::fit_mapping;
    use super::super::options::CloneOptions;
    use super::super::test_face::{face, unit_fat};
    use super::*;

    /// The grid face as its own source, and its pairs.
    fn grid_pairs(head: &Head, fp: &FeaturePoints) -> Vec<Pair> {
        let fat = unit_fat(Vec::new());
        let source = CloneSource {
            head,
            fat: &fat,
            feature_points: fp,
        };
        feature_pairs(&source, 0, head, fp).unwrap().pairs
    }

    #[test]
    fn only_pieces_with_feature_points_other_than_the_pupils_carry_the_face() {
        let (head, fp) = face(&[]);
        let mut pairs = grid_pairs(&head, &fp);
        // The grid plus a separate triangle holding only the pupil 3.5.
        let mut mesh = head.meshes[0].clone();
        let n = mesh.positions.len() as u32;
        mesh.positions
            .extend([Vec3::X, Vec3::Y, Vec3::Z].map(|p| p + 10.0));
        mesh.triangles.push([n, n + 1, n + 2]);
        for p in pairs.iter_mut().filter(|p| p.label.as_str() == "3.5") {
            p.target.triangle = mesh.triangles.len() as u32 - 1;
        }
        let (component, carries) = carrying_pieces(&mesh, &pairs, |p| p.target);
        assert!(carries[component[0] as usize]);
        assert!(!carries[component[n as usize] as usize]);
    }

    #[test]
    fn a_head_onto_itself_corresponds_each_skin_vertex_to_itself() {
        let (head, fp) = face(&[]);
        let pairs = grid_pairs(&head, &fp);
        let fat = unit_fat(Vec::new());
        let source = CloneSource {
            head: &head,
            fat: &fat,
            feature_points: &fp,
        };
        let from: Vec<SurfacePoint> = pairs.iter().map(|p| p.target).collect();
        let to: Vec<Vec3> = pairs.iter().map(|p| p.s).collect();
        let (f, _) = fit_mapping("F", &CloneOptions::default(), &head, 0, &from, &to).unwrap();
        let (parts, warnings) = correspond(
            &source,
            0,
            &head,
            &fp,
            0,
            &pairs,
            &f,
            false,
            &CloneMemo::default(),
        )
        .unwrap();
        assert!(warnings.is_empty(), "{warnings:?}");
        assert_eq!(parts.len(), 1);
        let positions = head.meshes[0].head_positions();
        for (v, a) in parts[0].anchors.iter().enumerate() {
            let a = a.expect("every grid vertex is on the face");
            assert!(
                a.point.position(&head).distance(positions[v]) < 1e-3,
                "vertex {v}"
            );
        }
    }
}
