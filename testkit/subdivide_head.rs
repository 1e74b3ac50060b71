//! A dense head for the benchmark: midpoint (1 → 4) subdivision of every mesh of a rig, with
//! its FAT, UVs, materials and feature points carried over.
//!
//! Each level adds one vertex per edge at the edge's midpoint, shared by the triangles on that
//! edge, and splits triangle `a b c` into `[a, ab, ca]`, `[ab, b, bc]`, `[ca, bc, c]`,
//! `[ab, bc, ca]` (children `4t .. 4t + 4`, orientation kept). Original vertices keep their
//! indices, positions and tables; midpoints are appended in first-seen edge order. Positions are
//! not smoothed (no Loop weights), so the surface and every pose stay exactly the original's.

use faplay::fat::{FaceDefMesh, Fat};
use faplay::head::{FeaturePoints, Head, MaterialRange, Mesh, SurfacePoint};
use faplay::rig::Rig;
use glam::Vec3;
use std::collections::HashMap;

/// Subdivides `rig` until its head has at least `min_vertices` vertices (no level when it
/// already has them, or when a level would add nothing: a head without triangles).
pub fn subdivide_rig(rig: &Rig, min_vertices: usize) -> Rig {
    let mut out = rig.clone();
    let mut levels = 0;
    while out.head.vertex_count() < min_vertices && out.head.triangle_count() > 0 {
        out = subdivide_once(&out);
        levels += 1;
    }
    if levels > 0 {
        out.head.source = format!("{} (subdivided {levels}×)", rig.head.source);
    }
    out
}

/// The unique undirected edges of one mesh's index triangles, in first-seen order, and the
/// index of each triangle's edges `[ab, bc, ca]` into that list.
pub(super) struct Edges {
    pub(super) ends: Vec<[u32; 2]>,
    pub(super) of_triangle: Vec<[u32; 3]>,
}

pub(super) fn edges(triangles: &[[u32; 3]]) -> Edges {
    let mut index: HashMap<(u32, u32), u32> = HashMap::with_capacity(triangles.len() * 2);
    let mut ends = Vec::with_capacity(triangles.len() * 3 / 2 + 1);
    let of_triangle = triangles
        .iter()
        .map(|t| {
            std::array::from_fn(|k| {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *index.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    ends.push([a, b]);
                    ends.len() as u32 - 1
                })
            })
        })
        .collect();
    Edges { ends, of_triangle }
}

/// The four children of a triangle with corners `[a, b, c]` and edge midpoints `[ab, bc, ca]`.
pub(super) fn children(c: [u32; 3], m: [u32; 3]) -> [[u32; 3]; 4] {
    [
        [c[0], m[0], m[2]],
        [m[0], c[1], m[1]],
        [m[2], m[1], c[2]],
        [m[0], m[1], m[2]],
    ]
}

/// Which child of its triangle holds the point at `bary`, and its coordinates there.
fn child_point(bary: [f32; 3]) -> (u32, [f32; 3]) {
    let [u, v, w] = bary;
    if u >= 0.5 {
        (0, [2.0 * u - 1.0, 2.0 * v, 2.0 * w])
    } else if v >= 0.5 {
        (1, [2.0 * u, 2.0 * v - 1.0, 2.0 * w])
    } else if w >= 0.5 {
        (2, [2.0 * u, 2.0 * v, 2.0 * w - 1.0])
    } else {
        (3, [1.0 - 2.0 * w, 1.0 - 2.0 * u, 1.0 - 2.0 * v])
    }
}

fn subdivide_point(sp: &SurfacePoint) -> SurfacePoint {
    let (child, barycentric) = child_point(sp.barycentric);
    SurfacePoint {
        mesh: sp.mesh,
        triangle: 4 * sp.triangle + child,
        barycentric,
    }
}

/// One level; also returns each mesh's edges (for the FAT).
fn subdivide_mesh(mesh: &Mesh) -> (Mesh, Edges) {
    let e = edges(&mesh.triangles);
    let base = mesh.positions.len() as u32;
    let mut positions = mesh.positions.clone();
    positions.extend(
        e.ends
            .iter()
            .map(|&[a, b]| (mesh.positions[a as usize] + mesh.positions[b as usize]) * 0.5),
    );
    let triangles = mesh
        .triangles
        .iter()
        .zip(&e.of_triangle)
        .flat_map(|(&t, m)| children(t, m.map(|i| base + i)))
        .collect();
    let (uvs, triangle_uvs) =
        if !mesh.triangle_uvs.is_empty() && mesh.triangle_uvs.len() == mesh.triangles.len() {
            let ue = edges(&mesh.triangle_uvs);
            let ubase = mesh.uvs.len() as u32;
            let mut uvs = mesh.uvs.clone();
            uvs.extend(ue.ends.iter().map(|&[a, b]| {
                let uv = |i: u32| mesh.uvs.get(i as usize).copied().unwrap_or_default();
                (uv(a) + uv(b)) * 0.5
            }));
            let tuv = mesh
                .triangle_uvs
                .iter()
                .zip(&ue.of_triangle)
                .flat_map(|(&t, m)| children(t, m.map(|i| ubase + i)))
                .collect();
            (uvs, tuv)
        } else {
            // No (usable) per-corner UVs: the renderer ignores them either way.
            (mesh.uvs.clone(), Vec::new())
        };
    let material_ranges = split_ranges(&mesh.material_ranges);
    let out = Mesh {
        name: mesh.name.clone(),
        positions,
        triangles,
        uvs,
        triangle_uvs,
        materials: mesh.materials.clone(),
        material_ranges,
        head_from_mesh: mesh.head_from_mesh,
    };
    (out, e)
}

/// Material ranges after every triangle split into its four children.
pub(super) fn split_ranges(ranges: &[MaterialRange]) -> Vec<MaterialRange> {
    ranges
        .iter()
        .map(|r| MaterialRange {
            start: 4 * r.start,
            end: 4 * r.end,
            material: r.material,
        })
        .collect()
}

/// Vertex → incident edges of one mesh, as CSR.
fn vertex_edges(vertex_count: usize, e: &Edges) -> (Vec<u32>, Vec<u32>) {
    let mut offsets = vec![0u32; vertex_count + 1];
    for &[a, b] in &e.ends {
        offsets[a as usize + 1] += 1;
        offsets[b as usize + 1] += 1;
    }
    for v in 0..vertex_count {
        offsets[v + 1] += offsets[v];
    }
    let mut fill = offsets.clone();
    let mut list = vec![0u32; 2 * e.ends.len()];
    for (j, &[a, b]) in e.ends.iter().enumerate() {
        for v in [a, b] {
            list[fill[v as usize] as usize] = j as u32;
            fill[v as usize] += 1;
        }
    }
    (offsets, list)
}

/// The table on the subdivided mesh: original entries unchanged, then one entry per midpoint
/// of an edge with a moved endpoint, the mean of its endpoints' displacements (0 for an
/// endpoint the table does not move): the linear interpolation along the edge.
fn subdivide_table(
    def: &FaceDefMesh,
    vertex_count: usize,
    e: &Edges,
    adj: &(Vec<u32>, Vec<u32>),
) -> FaceDefMesh {
    let n = def.interval_count();
    let slot = |v: u32| def.vertices.binary_search(&v).ok();
    let mut touched: Vec<u32> = def
        .vertices
        .iter()
        .filter(|&&v| (v as usize) < vertex_count)
        .flat_map(|&v| {
            adj.1[adj.0[v as usize] as usize..adj.0[v as usize + 1] as usize]
                .iter()
                .copied()
        })
        .collect();
    touched.sort_unstable();
    touched.dedup();
    let mut vertices = def.vertices.clone();
    let mut displacements = def.displacements.clone();
    vertices.reserve(touched.len());
    displacements.reserve(touched.len() * n);
    for j in touched {
        let [a, b] = e.ends[j as usize];
        let (da, db) = (slot(a), slot(b));
        vertices.push(vertex_count as u32 + j);
        for k in 0..n {
            let d = |s: Option<usize>| s.map_or(Vec3::ZERO, |s| def.displacements_of(s)[k]);
            displacements.push((d(da) + d(db)) * 0.5);
        }
    }
    FaceDefMesh {
        fap: def.fap,
        mesh: def.mesh,
        interval_borders: def.interval_borders.clone(),
        vertices,
        displacements,
    }
}

fn subdivide_once(rig: &Rig) -> Rig {
    let (meshes, mesh_edges): (Vec<Mesh>, Vec<Edges>) =
        rig.head.meshes.iter().map(subdivide_mesh).unzip();
    let adjacency: Vec<(Vec<u32>, Vec<u32>)> = rig
        .head
        .meshes
        .iter()
        .zip(&mesh_edges)
        .map(|(m, e)| vertex_edges(m.positions.len(), e))
        .collect();
    let fat = Fat {
        fapu: rig.fat.fapu,
        meshes: rig
            .fat
            .meshes
            .iter()
            .map(|def| {
                let v = rig.head.meshes[def.mesh].positions.len();
                subdivide_table(def, v, &mesh_edges[def.mesh], &adjacency[def.mesh])
            })
            .collect(),
        transforms: rig.fat.transforms.clone(),
    };
    let fp = &rig.feature_points;
    let feature_points = FeaturePoints {
        source: fp.source.clone(),
        points: fp
            .points
            .iter()
            .map(|(l, sp)| (*l, subdivide_point(sp)))
            .collect(),
        anchors: fp
            .anchors
            .iter()
            .map(|(l, sp)| (*l, subdivide_point(sp)))
            .collect(),
        declared_fapu: fp.declared_fapu,
        snapped: fp.snapped.clone(),
    };
    Rig {
        head: Head {
            source: rig.head.source.clone(),
            meshes,
        },
        feature_points,
        skin: rig.skin,
        fat,
        fat_origin: rig.fat_origin.clone(),
        parts: rig.parts.clone(),
        warnings: rig.warnings.clone(),
        hidden_backs: None,
        unseen: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faplay::fat::{FapValues, pose_once};
    use faplay::mpeg4::{Fapu, NUM_FAPS};
    use faplay::rig::FatOrigin;
    use glam::Vec2;
    use std::collections::{BTreeMap, HashSet};

    /// A unit square of two triangles (5 unique edges) and a tetrahedron (6 edges) as two
    /// meshes; FAP 3 moves square vertices 0 and 1 on two intervals, FAP 4 moves the
    /// tetrahedron's apex.
    fn rig() -> Rig {
        let mut square = Mesh::new(
            "square",
            vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
            vec![[0, 1, 2], [0, 2, 3]],
        );
        square.uvs = square
            .positions
            .iter()
            .map(|p| Vec2::new(p.x, p.y))
            .collect();
        square.triangle_uvs = square.triangles.clone();
        square.head_from_mesh = glam::Mat4::from_translation(Vec3::new(0.0, 0.0, 2.0));
        let tetra = Mesh::new(
            "tetra",
            vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z],
            vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
        );
        let fat = Fat {
            fapu: Fapu::from_distances(1024.0, 1024.0, 1024.0, 1024.0, 1024.0),
            meshes: vec![
                FaceDefMesh {
                    fap: 3,
                    mesh: 0,
                    interval_borders: vec![0.0],
                    vertices: vec![0, 1],
                    displacements: vec![
                        Vec3::new(0.0, -1.0, 0.0),
                        Vec3::new(0.0, -2.0, 0.0),
                        Vec3::new(0.0, -3.0, 1.0),
                        Vec3::new(0.0, -4.0, 0.0),
                    ],
                },
                FaceDefMesh {
                    fap: 4,
                    mesh: 1,
                    interval_borders: vec![],
                    vertices: vec![3],
                    displacements: vec![Vec3::new(0.5, 0.0, 0.0)],
                },
            ],
            transforms: vec![],
        };
        let sp = SurfacePoint {
            mesh: 0,
            triangle: 1,
            barycentric: [0.2, 0.3, 0.5],
        };
        Rig {
            head: Head {
                source: "t".into(),
                meshes: vec![square, tetra],
            },
            feature_points: FeaturePoints {
                source: "t".into(),
                points: BTreeMap::from([(faplay::head::Label::parse("2.1").unwrap(), sp)]),
                anchors: vec![],
                declared_fapu: None,
                snapped: Default::default(),
            },
            skin: 0,
            fat,
            fat_origin: FatOrigin::Json("t".into()),
            parts: None,
            warnings: vec![],
            hidden_backs: None,
            unseen: None,
        }
    }

    #[test]
    fn each_level_adds_one_vertex_per_edge_and_splits_each_triangle_in_four() {
        let r = rig();
        let one = subdivide_rig(&r, 9);
        assert_eq!(one.head.meshes[0].positions.len(), 4 + 5);
        assert_eq!(one.head.meshes[1].positions.len(), 4 + 6);
        assert_eq!(one.head.triangle_count(), 4 * r.head.triangle_count());
        // Level two: the square has 9 V, 8 T, 16 edges; the tetrahedron 10 V, 16 T, 24 edges
        // (closed: E = 3T/2).
        let two = subdivide_rig(&r, 20);
        assert_eq!(two.head.meshes[0].positions.len(), 9 + 16);
        assert_eq!(two.head.meshes[1].positions.len(), 10 + 24);
        assert_eq!(two.head.triangle_count(), 16 * r.head.triangle_count());
        assert_eq!(
            subdivide_rig(&r, 8).head,
            r.head,
            "enough vertices: no level"
        );
        assert_eq!(two.head.meshes[0].material_ranges[0].end, 32);
        assert_eq!(two.head.meshes[0].triangle_uvs.len(), 32);
    }

    #[test]
    fn children_share_midpoints_and_keep_the_parent_area_and_orientation() {
        let r = rig();
        let s = subdivide_rig(&r, 9);
        let (m0, m1) = (&r.head.meshes[1], &s.head.meshes[1]);
        for (t, tri) in m0.triangles.iter().enumerate() {
            let n = |p: [Vec3; 3]| (p[1] - p[0]).cross(p[2] - p[0]);
            let parent = n(tri.map(|v| m0.positions[v as usize]));
            let kids: Vec<Vec3> = (0..4)
                .map(|c| n(m1.triangles[4 * t + c].map(|v| m1.positions[v as usize])))
                .collect();
            for k in &kids {
                assert!((*k * 4.0 - parent).length() < 1e-6, "{k} vs {parent}");
            }
        }
        // Closed mesh: every edge of the result lies on exactly two triangles.
        let mut count: HashMap<(u32, u32), usize> = HashMap::new();
        for t in &m1.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *count.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        assert!(count.values().all(|&c| c == 2), "{count:?}");
        let used: HashSet<u32> = m1.triangles.iter().flatten().copied().collect();
        assert_eq!(used.len(), m1.positions.len(), "every midpoint is used");
    }

    #[test]
    fn original_vertices_keep_their_positions_and_tables() {
        let r = rig();
        let s = subdivide_rig(&r, 50);
        for (a, b) in r.head.meshes.iter().zip(&s.head.meshes) {
            assert_eq!(a.positions[..], b.positions[..a.positions.len()]);
            assert_eq!(a.uvs[..], b.uvs[..a.uvs.len()]);
        }
        for (a, b) in r.fat.meshes.iter().zip(&s.fat.meshes) {
            assert_eq!(a.vertices[..], b.vertices[..a.vertices.len()]);
            assert_eq!(
                a.displacements[..],
                b.displacements[..a.displacements.len()]
            );
            assert!(
                b.vertices.windows(2).all(|w| w[0] < w[1]),
                "strictly increasing"
            );
            assert_eq!(b.displacements.len(), b.vertices.len() * b.interval_count());
        }
    }

    #[test]
    fn a_midpoint_moves_by_the_mean_of_its_endpoints() {
        let r = rig();
        let s = subdivide_rig(&r, 9);
        let (m, def) = (&s.head.meshes[0], &s.fat.meshes[0]);
        let find = |a: u32, b: u32| {
            let mid = (m.positions[a as usize] + m.positions[b as usize]) * 0.5;
            (4..m.positions.len() as u32)
                .find(|&v| m.positions[v as usize] == mid)
                .unwrap()
        };
        let disp = |v: u32| {
            def.vertices
                .iter()
                .position(|&x| x == v)
                .map(|k| def.displacements_of(k).to_vec())
        };
        let both = find(0, 1);
        let d = disp(both).unwrap();
        assert_eq!(
            d,
            vec![Vec3::new(0.0, -2.0, 0.5), Vec3::new(0.0, -3.0, 0.0)]
        );
        let one = find(1, 2);
        assert_eq!(
            disp(one).unwrap(),
            vec![Vec3::new(0.0, -1.5, 0.5), Vec3::new(0.0, -2.0, 0.0)],
            "an unmoved endpoint counts as zero"
        );
        assert_eq!(disp(find(2, 3)), None, "neither endpoint moves: no entry");
        // Entries: 2 originals + midpoints of edges 01, 02, 03, 12.
        assert_eq!(def.vertices.len(), 2 + 4);

        // So every pose interpolates linearly along the edge.
        let values: FapValues =
            faplay::mpeg4::fap_vector(&[("open_jaw", -70.0), ("lower_t_midlip", 33.0)]).unwrap();
        let posed = pose_once(&s.head, &s.fat, &values);
        let p = &posed[0];
        let mean = (p[0] + p[1]) * 0.5;
        assert!(
            (p[both as usize] - mean).length() < 1e-5,
            "{} vs {mean}",
            p[both as usize]
        );
    }

    #[test]
    fn song_subdivided_once_poses_like_song() {
        let song = faplay::rig::song(Default::default()).unwrap();
        let s = subdivide_rig(&song, song.head.vertex_count() + 1);
        for (a, b) in song.head.meshes.iter().zip(&s.head.meshes) {
            let e = edges(&a.triangles).ends.len();
            assert_eq!(b.positions.len(), a.positions.len() + e, "{}", a.name);
            assert_eq!(b.triangles.len(), 4 * a.triangles.len());
        }
        let mut values: FapValues = [0.0; faplay::mpeg4::NUM_CHANNELS];
        for (i, v) in values
            .iter_mut()
            .enumerate()
            .take(faplay::mpeg4::NUM_FAPS)
            .skip(2)
        {
            *v = ((i * 37) % 200) as f32 - 100.0;
        }
        values[2] = 400.0; // open_jaw moves the lower teeth too
        let (p0, p1) = (
            pose_once(&song.head, &song.fat, &values),
            pose_once(&s.head, &s.fat, &values),
        );
        for (m, (a, b)) in p0.iter().zip(&p1).enumerate() {
            assert_eq!(a[..], b[..a.len()], "mesh {m}: original vertices");
            let tol = 1e-5 * song.head.diagonal();
            for (j, &[u, v]) in edges(&song.head.meshes[m].triangles)
                .ends
                .iter()
                .enumerate()
            {
                let mid = (a[u as usize] + a[v as usize]) * 0.5;
                let got = b[a.len() + j];
                assert!(
                    got.distance(mid) <= tol,
                    "mesh {m} edge {j}: {got} vs {mid}"
                );
            }
        }
    }

    #[test]
    fn feature_points_stay_where_they_were() {
        let r = rig();
        let s = subdivide_rig(&r, 50);
        for (l, sp) in &r.feature_points.points {
            let moved = s.feature_points.points[l];
            assert!(
                moved
                    .barycentric
                    .iter()
                    .all(|&w| (-1e-6..=1.0 + 1e-6).contains(&w))
            );
            let (a, b) = (sp.position(&r.head), moved.position(&s.head));
            assert!(a.distance(b) < 1e-5, "{a} vs {b}");
        }
        for bary in [
            [1.0, 0.0, 0.0],
            [0.1, 0.6, 0.3],
            [0.2, 0.2, 0.6],
            [0.3, 0.3, 0.4],
        ] {
            let (_, b) = child_point(bary);
            assert!(
                (b.iter().sum::<f32>() - 1.0).abs() < 1e-6,
                "{bary:?} → {b:?}"
            );
        }
    }
}
