//! Face Animation Tables from an Xface FDP: the raised-cosine influence model.
//!
//! As Xface computes them (Xface 1.0, github bestdpf/xface-new, and the older Xface inside
//! thuhcsi/Crystal.TTVS): weights in `RaisedCosInfluence.cpp`, per-vertex slots and per-FAP
//! directions in `DeformableGeometry.cpp` (`addInfluence`, `update`, `prepareFAPLookup`):
//! for an item with pivot `p` and area of influence `A`, influence `(c, fap, type)` gives AOI
//! vertex `i` the weight `w_i = c · (1 + cos(π · d_i / d_max))`, `d` Euclidean (Sph) or one
//! coordinate (WaveX/Y/Z) from the pivot, `d_max` the largest `d` over `A`. Weights of all
//! items and influences of one FAP add up, and the FAT entry is `dir(fap) · W_i` (model units
//! per FAPU): Xface moves vertex `i` by `dir · F · FAPU · W_i`.
//!
//! Xface's weight stops at the edge of the item's listed vertices: where the list is ragged
//! (a listed vertex well inside `d_max` next to an unlisted one), the field jumps from
//! `w_i` to 0 across one edge and the skin tears. [`FdpInfluence::Feathered`] grows each
//! influence over the mesh's edges beyond its list, the weight of an unlisted vertex `v` being
//! its own raised cosine times a raised-cosine falloff in its edge-path distance `g` from the
//! list: `c · (1 + cos(π · min(d_v / d_max, 1))) · ½ (1 + cos(π · g / h))`, `h` =
//! [`FEATHER_WIDTH`] × `d_max`, so the field reaches zero smoothly at the item's own radius or
//! within `h` of its list, whichever is nearer. Listed vertices (and so the feature points)
//! keep Xface's weight exactly.

use super::table::{FaceDefMesh, Fat};
use crate::geometry::EdgeGraph;
use crate::head::Head;
use crate::mpeg4::{self, Fapu, FapuKind};
use crate::xface::{Fdp, InfluenceKind};
use glam::Vec3;
use std::collections::BTreeMap;

/// Which Xface the tables should reproduce (they differ in FAP 19's unit and 19/20's direction).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum XfaceVariant {
    /// Crystal.TTVS's Xface, which authored Song: FAP 19 in IRISD (as MPEG-4), direction
    /// (0,−1,0) for 19/20. The default: it is what Song's FDP was tuned in.
    #[default]
    Crystal,
    /// Xface 1.0 (FBK-irst): FAP 19 scaled by MNS (its index-range bug) and 19/20 pointing
    /// (0,−1,0.5).
    Xface10,
}

/// Where an FDP influence reaches: as Xface (its listed vertices only) or feathered beyond them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FdpInfluence {
    /// Only the item's listed vertices, as Xface: reproduces Xface exactly.
    Exact,
    /// Grown over the surface until the weight reaches zero (module docs). The default for
    /// tables faplay makes on its own (docs/cloning.md, "Tears": it lowers strain on Song and on
    /// the heads cloned from it).
    #[default]
    Feathered,
}

/// How an FDP's tables are made: which Xface they follow, and how far influences reach.
/// Naming an Xface variant alone (`XfaceVariant::Crystal.into()`) asks for Xface exactly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FdpTables {
    pub xface: XfaceVariant,
    pub influence: FdpInfluence,
}

impl From<XfaceVariant> for FdpTables {
    fn from(xface: XfaceVariant) -> FdpTables {
        FdpTables {
            xface,
            influence: FdpInfluence::Exact,
        }
    }
}

/// Feathering band beyond an item's list, as a fraction of its `d_max`.
pub const FEATHER_WIDTH: f32 = 0.5;

/// The tables of every item of `fdp` on `head`, with `fapu` the head's FAPU. Items on meshes
/// the head lacks, and out-of-range indices, are skipped with a warning.
pub fn fat_from_fdp(
    fdp: &Fdp,
    head: &Head,
    fapu: Fapu,
    tables: impl Into<FdpTables>,
) -> (Fat, Vec<String>) {
    let FdpTables {
        xface: variant,
        influence,
    } = tables.into();
    let mut graphs: BTreeMap<usize, EdgeGraph> = BTreeMap::new();
    let mut warnings = Vec::new();
    // (mesh, fap) → vertex → summed weight W. Xface's 8-slot limit is not reproduced: summing
    // everything equals Xface whenever no vertex exceeds 8 slots (Song uses at most 7).
    let mut weights: BTreeMap<(usize, u8), BTreeMap<u32, f32>> = BTreeMap::new();
    for item in &fdp.items {
        let at = format!("{}:{}: <fdp name={:?}>", fdp.source, item.line, item.name);
        let Some(m) = head.mesh_index(&item.affects) else {
            warnings.push(format!(
                "{at}: the head has no mesh {:?}; its influences are skipped",
                item.affects
            ));
            continue;
        };
        let positions = &head.meshes[m].positions;
        let Some(&pivot) = positions.get(item.index as usize) else {
            warnings.push(format!(
                "{at}: pivot {} out of range ({} vertices); skipped",
                item.index,
                positions.len()
            ));
            continue;
        };
        let aoi: Vec<u32> = item
            .indices
            .iter()
            .copied()
            .filter(|&i| (i as usize) < positions.len())
            .collect();
        if aoi.len() < item.indices.len() {
            warnings.push(format!(
                "{at}: {} AOI indices out of range ({} vertices) ignored",
                item.indices.len() - aoi.len(),
                positions.len()
            ));
        }
        for inf in &item.influences {
            // FAP 1 (zero-based id 0) marks an empty slot in Xface: it never deforms.
            if inf.fap < 3 || inf.weight == 0.0 {
                continue;
            }
            let dist = |v: Vec3| -> f32 {
                let d = v - pivot;
                match inf.kind {
                    InfluenceKind::Sphere => d.length(),
                    InfluenceKind::WaveX => d.x.abs(),
                    InfluenceKind::WaveY => d.y.abs(),
                    InfluenceKind::WaveZ => d.z.abs(),
                }
            };
            let d: Vec<f32> = aoi.iter().map(|&i| dist(positions[i as usize])).collect();
            let d_max = d.iter().fold(0f32, |a, &b| a.max(b));
            // NOTE: Xface computes cos(0/0) = NaN when every AOI vertex is at the pivot's
            // distance 0 (d_max = 0); we take d/d_max = 0 there, i.e. the full weight 2c.
            let raised = |di: f32| {
                let ratio = if d_max > 0.0 {
                    (di / d_max).min(1.0)
                } else {
                    0.0
                };
                inf.weight * (1.0 + (std::f32::consts::PI * ratio).cos())
            };
            let slot = weights.entry((m, inf.fap)).or_default();
            for (&i, &di) in aoi.iter().zip(&d) {
                *slot.entry(i).or_default() += raised(di);
            }
            if influence == FdpInfluence::Feathered && d_max > 0.0 {
                let mesh = &head.meshes[m];
                let graph = graphs
                    .entry(m)
                    .or_insert_with(|| EdgeGraph::new(positions, &mesh.triangles));
                let width = FEATHER_WIDTH * d_max;
                let seeds: Vec<(u32, f32)> = aoi.iter().map(|&i| (i, 0.0)).collect();
                for (v, g) in graph.distances(&seeds, width).into_iter().enumerate() {
                    if g > 0.0 && g < width {
                        let falloff = 0.5 * (1.0 + (std::f32::consts::PI * g / width).cos());
                        let w = raised(dist(positions[v])) * falloff;
                        if w != 0.0 {
                            *slot.entry(v as u32).or_default() += w;
                        }
                    }
                }
            }
        }
    }
    let mut meshes = Vec::new();
    for ((mesh, fap), per_vertex) in weights {
        let (dir, scale) = direction_and_scale(fap, fapu, variant);
        let (vertices, displacements): (Vec<u32>, Vec<Vec3>) = per_vertex
            .into_iter()
            .filter(|&(_, w)| w != 0.0)
            .map(|(v, w)| (v, dir * (w * scale)))
            .unzip();
        if !vertices.is_empty() {
            meshes.push(FaceDefMesh {
                fap,
                mesh,
                interval_borders: Vec::new(),
                vertices,
                displacements,
            });
        }
    }
    (
        Fat {
            fapu,
            meshes,
            transforms: Vec::new(),
        },
        warnings,
    )
}

/// Xface's direction of `fap` (`prepareFAPLookup`) and a factor that re-expresses Xface 1.0's
/// FAP 19 MNS scaling in the IRISD unit the FAT is counted in.
fn direction_and_scale(fap: u8, fapu: Fapu, variant: XfaceVariant) -> (Vec3, f32) {
    let info = mpeg4::fap(fap).expect("FAP 3..=68");
    let dir = Vec3::from(info.direction);
    match (variant, fap) {
        (XfaceVariant::Xface10, 19) => (
            Vec3::new(0.0, -1.0, 0.5),
            fapu.get(FapuKind::Mns) / fapu.get(FapuKind::Irisd),
        ),
        (XfaceVariant::Xface10, 20) => (Vec3::new(0.0, -1.0, 0.5), 1.0),
        _ => (dir, 1.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::head::Mesh;
    use crate::xface::parse_fdp;

    fn line_head() -> Head {
        let positions: Vec<Vec3> = (0..5).map(|i| Vec3::new(i as f32, 0.0, 0.0)).collect();
        Head {
            source: "t".into(),
            meshes: vec![Mesh::new("skin", positions, vec![[0, 1, 2], [2, 3, 4]])],
        }
    }

    fn fdp(items: &str) -> Fdp {
        parse_fdp(&format!("<xfdp>{items}</xfdp>"), "t.fdp").unwrap()
    }

    #[test]
    fn raised_cosine_is_2c_at_the_pivot_c_halfway_and_0_at_the_edge() {
        let f = fdp(
            r#"<fdp name="2.1" index="0" affects="skin"><indices>0 1 2 3 4</indices>
            <influence weight="0.25" fap="2" type="RaisedCosInfluenceSph"/></fdp>"#,
        );
        let fapu = Fapu::from_distances(1.0, 1.0, 1.0, 1.0, 1.0);
        let (fat, w) = fat_from_fdp(&f, &line_head(), fapu, XfaceVariant::Crystal);
        assert!(w.is_empty(), "{w:?}");
        let def = &fat.meshes[0];
        assert_eq!(def.fap, 3, "zero-based fap=2 is open_jaw");
        assert_eq!(
            def.vertices,
            vec![0, 1, 2, 3],
            "the farthest AOI vertex has weight 0 and no entry"
        );
        assert!((def.displacements[0] - Vec3::new(0.0, -0.5, 0.0)).length() < 1e-6);
        assert!((def.displacements[2] - Vec3::new(0.0, -0.25, 0.0)).length() < 1e-6);
    }

    #[test]
    fn feathering_fills_a_ragged_list_smoothly_and_keeps_listed_weights() {
        // Pivot 0, list {0, 1, 3}: d_max = 3; vertex 2 is left out of the list although it lies
        // inside the item's radius, so Xface's field drops from 1.5c at 1 to 0 at 2.
        let f = fdp(
            r#"<fdp name="2.1" index="0" affects="skin"><indices>0 1 3</indices>
            <influence weight="1" fap="2" type="RaisedCosInfluenceSph"/></fdp>"#,
        );
        let fapu = Fapu::from_distances(1.0, 1.0, 1.0, 1.0, 1.0);
        let exact = fat_from_fdp(&f, &line_head(), fapu, XfaceVariant::Crystal).0;
        assert_eq!(
            exact.meshes[0].vertices,
            vec![0, 1],
            "3 is at d_max: weight 0"
        );
        let tables = FdpTables {
            xface: XfaceVariant::Crystal,
            influence: FdpInfluence::Feathered,
        };
        let feathered = fat_from_fdp(&f, &line_head(), fapu, tables).0;
        let def = &feathered.meshes[0];
        assert_eq!(def.vertices, vec![0, 1, 2], "4 lies beyond d_max: still 0");
        assert_eq!(
            &def.displacements[..2],
            &exact.meshes[0].displacements[..],
            "listed vertices keep Xface's weight"
        );
        // Vertex 2: its own raised cosine c(1 + cos(2π/3)) = 0.5 times the falloff one edge
        // from the list over h = 1.5: ½(1 + cos(π/1.5)) = 0.25.
        assert!(
            (def.displacements[2].y + 0.125).abs() < 1e-6,
            "{:?}",
            def.displacements[2]
        );
    }

    #[test]
    fn overlapping_items_of_one_fap_add_and_wave_uses_one_axis() {
        let f = fdp(
            r#"<fdp name="3.1" index="2" affects="skin"><indices>0 2 4</indices>
            <influence weight="0.05" fap="18" type="RaisedCosInfluenceWaveY"/>
            <influence weight="0.25" fap="18" type="RaisedCosInfluenceWaveX"/></fdp>"#,
        );
        let fapu = Fapu::from_distances(1.0, 1.0, 1.0, 1.0, 1.0);
        let (fat, _) = fat_from_fdp(&f, &line_head(), fapu, XfaceVariant::Crystal);
        let def = &fat.meshes[0];
        // WaveY: all at the pivot's height → d_max = 0 → 2c everywhere (the NaN fix).
        assert_eq!(def.vertices, vec![0, 2, 4]);
        assert!(
            (def.displacements[1].y + 0.6).abs() < 1e-6,
            "0.1 + 0.5 at the pivot"
        );
        assert!(
            (def.displacements[0].y + 0.1).abs() < 1e-6,
            "WaveX edge gives 0, WaveY 0.1"
        );
    }

    #[test]
    fn xface10_scales_fap19_by_mns_and_tilts_it() {
        let f = fdp(
            r#"<fdp name="3.1" index="0" affects="skin"><indices>0</indices>
            <influence weight="0.5" fap="18" type="RaisedCosInfluenceSph"/></fdp>"#,
        );
        let fapu = Fapu::from_distances(2.0, 1.0, 1.0, 6.0, 1.0);
        let (fat, _) = fat_from_fdp(&f, &line_head(), fapu, XfaceVariant::Xface10);
        // Moves F·MNS·(0,−1,0.5) = F·IRISD·3·(0,−1,0.5).
        assert!((fat.meshes[0].displacements[0] - Vec3::new(0.0, -3.0, 1.5)).length() < 1e-5);
    }

    #[test]
    fn missing_meshes_and_bad_indices_warn() {
        let f = fdp(
            r#"<fdp name="2.1" index="9" affects="skin"><indices>0</indices></fdp>
            <fdp name="2.1" index="0" affects="jaw"><indices>0</indices></fdp>
            <fdp name="2.2" index="0" affects="skin"><indices>0 70</indices></fdp>"#,
        );
        let (_, w) = fat_from_fdp(
            &f,
            &line_head(),
            Fapu::from_distances(1.0, 1.0, 1.0, 1.0, 1.0),
            XfaceVariant::Crystal,
        );
        assert_eq!(w.len(), 3, "{w:?}");
        assert!(
            w[0].contains("t.fdp:1") && w[1].contains("\"jaw\"") && w[2].contains("1 AOI indices")
        );
    }
}
