//! Face Animation Tables from artist-made expression shapes (ARKit-style blendshapes): each
//! FAP a weighted sum of shapes for its positive values and another for its negative ones,
//! at an amplitude that keeps MPEG-4's meaning of a FAP value.
//!
//! MPEG-4 (ISO/IEC 14496-2 Annex C) has FAP value `F` move the FAP's feature point `F` FAPU
//! along its positive direction. A side's shapes, summed with their weights, move that point
//! by `m` along the side's direction, so they are the displacement at `F = ±A`, `A = m / FAPU`
//! (rounded to an integer: streams carry integers, so the shape plays back exactly at one),
//! and the table entry is `±sum / (A · FAPU)`. A FAP with both sides gets two intervals split
//! at 0; one with a single side is linear through 0, like every other FAT (the other sign
//! plays its shapes reversed).

use super::io_shapes::Shapes;
use super::table::{FaceDefMesh, Fat};
use crate::head::{FeaturePoints, Head, Label};
use crate::mpeg4::{self, Fapu};
use glam::Vec3;

/// Whose motion sets a side's amplitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AmplitudePoint {
    /// The FAP's own feature point (MPEG-4's meaning).
    Own,
    /// Another feature point, where the head lacks the FAP's own (its label).
    Other(&'static str),
    /// The vertex that moves farthest along the FAP's direction (cheeks, whose points 5.x are
    /// rarely marked).
    Farthest,
}

/// One FAP as shapes: `(shape name, weight)` lists per side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FapFromShapes {
    pub fap: u8,
    /// Played at positive values.
    pub positive: &'static [(&'static str, f32)],
    /// Played at negative values (may be empty).
    pub negative: &'static [(&'static str, f32)],
    pub point: AmplitudePoint,
}

/// The amplitude a side was given: FAP value `amplitude` (signed) plays its shapes in full.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapeAmplitude {
    pub fap: u8,
    pub amplitude: f32,
}

/// Tables for `mapping` on mesh `mesh` of `head` (the shapes' topology), in `fapu`;
/// `points` locate the FAPs' feature points. Also returns each side's amplitude, and warnings
/// for shapes the file lacks and sides whose point does not move their way (left out).
pub fn fat_from_shapes(
    head: &Head,
    mesh: usize,
    shapes: &Shapes,
    mapping: &[FapFromShapes],
    points: &FeaturePoints,
    fapu: Fapu,
) -> (Fat, Vec<ShapeAmplitude>, Vec<String>) {
    let m = &head.meshes[mesh];
    let n = m.positions.len();
    let mut warnings = Vec::new();
    let mut amplitudes = Vec::new();
    let mut meshes = Vec::new();
    for map in mapping {
        let Some(info) = mpeg4::fap(map.fap) else {
            warnings.push(format!("FAP {}: no such FAP; left out", map.fap));
            continue;
        };
        let dir = Vec3::from(info.direction).normalize_or_zero();
        let unit = fapu.for_fap(map.fap);
        // (sign, per-vertex entry) for each side that works.
        let mut sides: Vec<(f32, Vec<Vec3>)> = Vec::new();
        for (sign, list) in [(-1.0f32, map.negative), (1.0, map.positive)] {
            if list.is_empty() {
                continue;
            }
            let mut field = vec![Vec3::ZERO; n];
            let mut complete = true;
            for &(name, w) in list {
                let Some(s) = shapes.get(name) else {
                    warnings.push(format!(
                        "FAP {} {}: no shape {name}; left out",
                        map.fap, info.name
                    ));
                    complete = false;
                    break;
                };
                for (&v, d) in s.vertices.iter().zip(&s.displacements) {
                    if let Some(f) = field.get_mut(v as usize) {
                        *f += w * m.head_from_mesh.transform_vector3(*d);
                    }
                }
            }
            if !complete {
                continue;
            }
            let along = sign * dir;
            let moved = match map.point {
                AmplitudePoint::Farthest => field.iter().map(|d| d.dot(along)).fold(0.0, f32::max),
                AmplitudePoint::Own | AmplitudePoint::Other(_) => {
                    let label = match map.point {
                        AmplitudePoint::Other(l) => l,
                        _ => info.feature_points.first().copied().unwrap_or(""),
                    };
                    match Label::parse(label).and_then(|l| points.points.get(&l)) {
                        Some(sp) if sp.mesh == mesh => sp.locate(&field, &m.triangles).dot(along),
                        _ => {
                            warnings.push(format!(
                                "FAP {} {}: no feature point {label} on the shapes' mesh; left out",
                                map.fap, info.name
                            ));
                            continue;
                        }
                    }
                }
            };
            let a = (moved / unit).round();
            if !(a >= 1.0) {
                warnings.push(format!(
                    "FAP {} {}: its shapes move the point {moved:.3} units its way; left out",
                    map.fap, info.name
                ));
                continue;
            }
            amplitudes.push(ShapeAmplitude {
                fap: map.fap,
                amplitude: sign * a,
            });
            let scale = sign / (a * unit);
            field.iter_mut().for_each(|d| *d *= scale);
            sides.push((sign, field));
        }
        if sides.is_empty() {
            continue;
        }
        let moves = |v: usize| sides.iter().any(|(_, f)| f[v] != Vec3::ZERO);
        let vertices: Vec<u32> = (0..n).filter(|&v| moves(v)).map(|v| v as u32).collect();
        let two = sides.len() == 2;
        let displacements = vertices
            .iter()
            .flat_map(|&v| sides.iter().map(move |(_, f)| f[v as usize]))
            .collect();
        meshes.push(FaceDefMesh {
            fap: map.fap,
            mesh,
            interval_borders: if two { vec![0.0] } else { Vec::new() },
            vertices,
            displacements,
        });
    }
    (
        Fat {
            fapu,
            meshes,
            transforms: Vec::new(),
        },
        amplitudes,
        warnings,
    )
}
