//! The target's other parts — meshes besides the skin, and pieces of the skin without feature
//! points — paired by role with the source parts whose tables they take.

use super::CloneSource;
use super::clone_memo::Keyed;
use crate::fat::Fat;
use crate::geometry::connected_components;
use crate::head::{ClosestPoint, Head, SurfacePoint};
use glam::Vec3;
use std::collections::BTreeMap;

/// A target piece and the source piece it takes its tables from.
pub(super) struct PieceMatch {
    pub target_mesh: usize,
    /// Target vertices of the piece.
    pub vertices: Vec<u32>,
    pub source_mesh: usize,
    /// Triangles of the source piece; `None` for the whole mesh.
    pub source_triangles: Option<Vec<u32>>,
}

/// One connected piece of a source mesh.
pub(super) struct SourcePiece {
    mesh: usize,
    triangles: Vec<u32>,
    finder: ClosestPoint,
    /// Some table of `fat` moves a vertex of it.
    tables: bool,
    /// A piece of the skin with feature points: the face itself.
    face: bool,
}

/// Does a table of `fat` move mesh `m` (within the vertices `in_piece`, when given)?
fn has_tables(fat: &Fat, m: usize, in_piece: Option<&[bool]>) -> bool {
    fat.meshes.iter().any(|d| {
        d.mesh == m
            && in_piece.is_none_or(|in_piece| d.vertices.iter().any(|&v| in_piece[v as usize]))
    })
}

/// Every connected piece of every source mesh.
fn source_pieces(source: &CloneSource<'_>, source_skin: usize) -> Vec<SourcePiece> {
    let face_labels: Vec<SurfacePoint> = source
        .feature_points
        .points
        .iter()
        .filter(|(l, sp)| sp.mesh == source_skin && !["3.5", "3.6"].contains(&l.as_str()))
        .map(|(_, sp)| *sp)
        .collect();
    let mut pieces = Vec::new();
    for (m, mesh) in source.head.meshes.iter().enumerate() {
        let component = connected_components(mesh.positions.len(), &mesh.triangles);
        let mut by: BTreeMap<u32, Vec<u32>> = Default::default();
        for (t, tri) in mesh.triangles.iter().enumerate() {
            by.entry(component[tri[0] as usize])
                .or_default()
                .push(t as u32);
        }
        for (c, triangles) in by {
            let in_piece: Vec<bool> = component.iter().map(|&x| x == c).collect();
            let face = m == source_skin
                && face_labels
                    .iter()
                    .any(|sp| component[mesh.triangles[sp.triangle as usize][0] as usize] == c);
            let tables = has_tables(source.fat, m, Some(&in_piece));
            if let Some(finder) = ClosestPoint::over(m, mesh, triangles.clone()) {
                pieces.push(SourcePiece {
                    mesh: m,
                    triangles,
                    finder,
                    tables,
                    face,
                });
            }
        }
    }
    pieces
}

/// The source piece (of mesh `within`, when given) nearest to where F (`f_of`) maps a sample
/// of `vertices` of target mesh `tm`, with the sample's mean distance to it.
fn nearest<'p>(
    pieces: &'p [SourcePiece],
    f_of: &dyn Fn(usize, usize) -> Option<Vec3>,
    tm: usize,
    vertices: &[u32],
    within: Option<usize>,
) -> Option<(&'p SourcePiece, f32)> {
    // NOTE: 64 vertices spread over the piece tell its place well enough and keep matching
    // cheap for dense meshes.
    let step = (vertices.len() / 64).max(1);
    let sample: Vec<Vec3> = vertices
        .iter()
        .step_by(step)
        .filter_map(|&v| f_of(tm, v as usize))
        .collect();
    if sample.is_empty() {
        return None;
    }
    pieces
        .iter()
        .filter(|p| within.is_none_or(|m| p.mesh == m))
        .map(|p| {
            let d = sample
                .iter()
                .map(|&x| p.finder.query(x).map_or(f32::INFINITY, |(_, d)| d))
                .sum::<f32>()
                / sample.len() as f32;
            (p, d)
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

/// Pairs the target's other parts with the source parts whose tables they take, by role:
/// every target mesh other than the skin, and every connected piece of the skin without
/// feature points (`free`: eyeballs, teeth, gums, tongue in a one-mesh head such as
/// ICT-FaceKit; they match pieces of the source's skin mesh only). A mesh of the same name (any case) matches first; else the source piece
/// nearest to where F maps the target piece (mean distance of a sample of its vertices under
/// 2 % of the source's diagonal), unless that is the face itself. A match without tables, or
/// none, takes no table motion (rigid parts may still move it). Also returns a warning per
/// match by place.
pub(super) fn match_pieces(
    source: &CloneSource<'_>,
    source_skin: usize,
    target: &Head,
    target_skin: usize,
    skin_component: &[u32],
    free: &[u32],
    f_of: &dyn Fn(usize, usize) -> Option<Vec3>,
    memo: &Keyed<usize, Vec<SourcePiece>>,
) -> (Vec<PieceMatch>, Vec<String>) {
    if !(0..source.head.meshes.len()).any(|m| m != source_skin && has_tables(source.fat, m, None))
        && free.is_empty()
    {
        return (Vec::new(), Vec::new());
    }
    let pieces = memo.get(source_skin, || source_pieces(source, source_skin));
    let limit = 0.02 * source.head.diagonal();
    // A match by place, with its warning.
    let take = |tm: usize, vertices: Vec<u32>, within: Option<usize>, what: String| {
        let (p, d) = nearest(&pieces, f_of, tm, &vertices, within)?;
        (d < limit && !p.face && p.tables).then(|| {
            let warning = format!(
                "{what} takes the tables of a piece of source mesh {:?} (mean distance {d:.3} under F)",
                source.head.meshes[p.mesh].name
            );
            let piece = PieceMatch {
                target_mesh: tm,
                vertices,
                source_mesh: p.mesh,
                source_triangles: Some(p.triangles.clone()),
            };
            (piece, Some(warning))
        })
    };
    let mut found: Vec<(PieceMatch, Option<String>)> = Vec::new();
    for (tm, mesh) in target.meshes.iter().enumerate() {
        if tm == target_skin || mesh.triangles.is_empty() {
            continue;
        }
        let all: Vec<u32> = (0..mesh.positions.len() as u32).collect();
        // A source mesh without tables (upper teeth) matches too: it keeps its target still.
        let by_name = (0..source.head.meshes.len()).find(|&sm| {
            sm != source_skin && source.head.meshes[sm].name.eq_ignore_ascii_case(&mesh.name)
        });
        match by_name {
            Some(sm) if has_tables(source.fat, sm, None) => found.push((
                PieceMatch {
                    target_mesh: tm,
                    vertices: all,
                    source_mesh: sm,
                    source_triangles: None,
                },
                None,
            )),
            Some(_) => {}
            None => found.extend(take(tm, all, None, format!("target mesh {:?}", mesh.name))),
        }
    }
    let mut by: BTreeMap<u32, Vec<u32>> = Default::default();
    for &v in free {
        by.entry(skin_component[v as usize]).or_default().push(v);
    }
    for (_, vertices) in by {
        let n = vertices.len();
        // Pieces of the skin mesh match pieces of the source's skin mesh only: a head built
        // like the target (ICT onto ICT). Song's mouth interior lies nearer to ICT's teeth
        // than Song's teeth do and moves with the upper lip; it must not move them.
        found.extend(take(
            target_skin,
            vertices,
            Some(source_skin),
            format!("a {n}-vertex piece of the target skin without feature points"),
        ));
    }
    let warnings = found.iter().filter_map(|f| f.1.clone()).collect();
    (found.into_iter().map(|f| f.0).collect(), warnings)
}

#[cfg(test)]
mod tests {
    use super::super::test_face::{face, grid, unit_fat};
    use super::*;
    use crate::fat::FaceDefMesh;
    use crate::head::Mesh;

    /// The grid face plus a mesh `name` beside it, moved by the FAT of the source only.
    fn with_mesh(name: &str) -> Head {
        let (mut head, _) = face(&[]);
        let mut other: Mesh = grid(1);
        other.name = name.into();
        other.positions.iter_mut().for_each(|p| p.z += 5.0);
        head.meshes.push(other);
        head
    }

    fn table(mesh: usize) -> FaceDefMesh {
        FaceDefMesh {
            fap: 19,
            mesh,
            interval_borders: Vec::new(),
            vertices: vec![0],
            displacements: vec![Vec3::Y],
        }
    }

    /// Matches of a target with a mesh `target_name` from a source with `source_name`, whose
    /// FAT moves that mesh, F the identity.
    fn matches(source_name: &str, target_name: &str) -> (Vec<PieceMatch>, Vec<String>) {
        let (_, fp) = face(&[]);
        let (sh, th) = (with_mesh(source_name), with_mesh(target_name));
        let fat = unit_fat(vec![table(1)]);
        let source = CloneSource {
            head: &sh,
            fat: &fat,
            feature_points: &fp,
        };
        let skin = &th.meshes[0];
        let component = connected_components(skin.positions.len(), &skin.triangles);
        let f_of = |m: usize, v: usize| Some(th.meshes[m].positions[v]);
        match_pieces(
            &source,
            0,
            &th,
            0,
            &component,
            &[],
            &f_of,
            &Keyed::default(),
        )
    }

    #[test]
    fn a_mesh_of_the_same_name_matches_whole_and_without_a_warning() {
        let (pieces, warnings) = matches("Eyelid", "eyelid");
        assert!(warnings.is_empty());
        assert_eq!(pieces.len(), 1);
        let p = &pieces[0];
        assert_eq!((p.target_mesh, p.source_mesh, p.vertices.len()), (1, 1, 9));
        assert!(p.source_triangles.is_none());
    }

    #[test]
    fn a_mesh_of_another_name_matches_the_source_piece_f_maps_it_onto() {
        let (pieces, warnings) = matches("lid", "upper lid");
        assert_eq!(pieces.len(), 1);
        assert_eq!(pieces[0].source_mesh, 1);
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(warnings[0].starts_with("target mesh \"upper lid\" takes the tables"));
    }
}
