//! faplay's FAT JSON: a head's Face Animation Tables, loaded with `--fat FILE` beside `--head`.
//!
//! ```json
//! { "format": "faplay-fat", "version": 1,
//!   "fapu": { "IRISD0": 5.66, "ES0": 35.31, "ENS0": 25.58, "MNS0": 13.95, "MW0": 24.95 },
//!   "meshes": [ { "fap": 3, "name": "open_jaw", "mesh": "song_head-FACES",
//!                 "interval_borders": [], "vertices": [23, 24],
//!                 "displacements": [[0, -0.6, 0], [0, -0.58, 0]] } ],
//!   "transforms": [ { "fap": 23, "name": "yaw_l_eyeball", "meshes": ["song_eyeball_left-FACES"],
//!                     "rotation": { "axis": [0, 1, 0], "pivot": [16.4, 10.6, 26.7] } } ] }
//! ```
//! `fapu` holds the five distances (model units; each FAPU is the distance ÷ 1024). Each
//! displacement `d` is in **model units per FAPU**, head frame: FAP value `F` moves the vertex
//! by `F · FAPU · d` on its interval. With `n` interval borders (FAP units, increasing) every
//! vertex has `n + 1` displacements, vertex-major. `name` fields are informative; `fap` counts.
//! A mesh table may also be a head's own viseme or expression ([`crate::mpeg4::Channel`]: `fap`
//! 69..=90, named `viseme_PP` … / `expression_joy` …), displacements per unit weight.
//! Transforms: `rotation` (radians per AU-scaled unit about `axis` through `pivot`),
//! `translation` `{ "direction": [..] }` (model units per FAPU) or `scale`
//! `{ "factor": [..], "pivot": [..] }`; applied in file order after the mesh tables.

use super::table::{FaceDefMesh, FaceDefTransform, Fat, TransformKind};
use crate::head::Head;
use crate::mpeg4::{self, Fapu};
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum FatJsonError {
    #[error("{file}: {source}")]
    Io {
        file: String,
        source: std::io::Error,
    },
    #[error("{file}: {message}")]
    Json { file: String, message: String },
    #[error("{file}: {field}: {message}")]
    Field {
        file: String,
        field: String,
        message: String,
    },
}

impl crate::exit::ExitCode for FatJsonError {
    /// Reading FATs; a failed write is reported by the writer's caller as output.
    fn exit_code(&self) -> i32 {
        crate::exit::INPUT
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FatFile {
    format: String,
    version: u32,
    fapu: FapuJson,
    meshes: Vec<MeshJson>,
    #[serde(default)]
    transforms: Vec<TransformJson>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FapuJson {
    #[serde(rename = "IRISD0")]
    irisd0: f32,
    #[serde(rename = "ES0")]
    es0: f32,
    #[serde(rename = "ENS0")]
    ens0: f32,
    #[serde(rename = "MNS0")]
    mns0: f32,
    #[serde(rename = "MW0")]
    mw0: f32,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct MeshJson {
    fap: u8,
    #[serde(default)]
    name: String,
    mesh: String,
    #[serde(default)]
    interval_borders: Vec<f32>,
    vertices: Vec<u32>,
    displacements: Vec<[f32; 3]>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TransformJson {
    fap: u8,
    #[serde(default)]
    name: String,
    meshes: Vec<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rotation: Option<RotationJson>,
    #[serde(skip_serializing_if = "Option::is_none")]
    translation: Option<TranslationJson>,
    #[serde(skip_serializing_if = "Option::is_none")]
    scale: Option<ScaleJson>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RotationJson {
    axis: [f32; 3],
    pivot: [f32; 3],
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TranslationJson {
    direction: [f32; 3],
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScaleJson {
    factor: [f32; 3],
    pivot: [f32; 3],
}

/// The JSON text of `fat` for `head` (mesh indices written as names).
pub fn fat_to_json(fat: &Fat, head: &Head) -> String {
    let name = |f: u8| mpeg4::Channel::of(f).map_or(String::new(), |c| c.name());
    let file = FatFile {
        format: "faplay-fat".into(),
        version: 1,
        fapu: FapuJson {
            irisd0: fat.fapu.irisd * 1024.0,
            es0: fat.fapu.es * 1024.0,
            ens0: fat.fapu.ens * 1024.0,
            mns0: fat.fapu.mns * 1024.0,
            mw0: fat.fapu.mw * 1024.0,
        },
        meshes: fat
            .meshes
            .iter()
            .map(|d| MeshJson {
                fap: d.fap,
                name: name(d.fap),
                mesh: head.meshes[d.mesh].name.clone(),
                interval_borders: d.interval_borders.clone(),
                vertices: d.vertices.clone(),
                displacements: d.displacements.iter().map(|v| v.to_array()).collect(),
            })
            .collect(),
        transforms: fat
            .transforms
            .iter()
            .map(|t| {
                let mut j = TransformJson {
                    fap: t.fap,
                    name: name(t.fap),
                    meshes: t
                        .meshes
                        .iter()
                        .map(|&m| head.meshes[m].name.clone())
                        .collect(),
                    rotation: None,
                    translation: None,
                    scale: None,
                };
                match t.kind {
                    TransformKind::Rotation { axis, pivot } => {
                        j.rotation = Some(RotationJson {
                            axis: axis.to_array(),
                            pivot: pivot.to_array(),
                        })
                    }
                    TransformKind::Translation { direction } => {
                        j.translation = Some(TranslationJson {
                            direction: direction.to_array(),
                        })
                    }
                    TransformKind::Scale { factor, pivot } => {
                        j.scale = Some(ScaleJson {
                            factor: factor.to_array(),
                            pivot: pivot.to_array(),
                        })
                    }
                }
                j
            })
            .collect(),
    };
    serde_json::to_string(&file).expect("FAT serialises")
}

/// Writes `fat` as JSON to `path` through a temporary file, so an interruption never leaves a
/// half-written table in place of a good one.
pub fn write_fat_json(path: &Path, fat: &Fat, head: &Head) -> std::io::Result<()> {
    crate::io_atomic::write_atomic(path, fat_to_json(fat, head).as_bytes())
}

/// Reads a FAT JSON file for `head`.
pub fn read_fat_json(path: &Path, head: &Head) -> Result<Fat, FatJsonError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| FatJsonError::Io {
        file: file.clone(),
        source,
    })?;
    fat_from_json(&text, &file, head)
}

/// Parses and checks FAT JSON against `head`: every mesh name, vertex index, FAP number and
/// array length, naming the offending field.
pub fn fat_from_json(text: &str, source: &str, head: &Head) -> Result<Fat, FatJsonError> {
    let file: FatFile = serde_json::from_str(text).map_err(|e| FatJsonError::Json {
        file: source.to_string(),
        message: e.to_string(),
    })?;
    let err = |field: String, message: String| FatJsonError::Field {
        file: source.to_string(),
        field,
        message,
    };
    if file.format != "faplay-fat" || file.version != 1 {
        return Err(err(
            "format".into(),
            format!(
                "expected \"faplay-fat\" version 1, found {:?} {}",
                file.format, file.version
            ),
        ));
    }
    let f = &file.fapu;
    for (n, v) in [
        ("IRISD0", f.irisd0),
        ("ES0", f.es0),
        ("ENS0", f.ens0),
        ("MNS0", f.mns0),
        ("MW0", f.mw0),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(err(
                format!("fapu.{n}"),
                format!("must be a positive distance, found {v}"),
            ));
        }
    }
    let fapu = Fapu::from_distances(f.irisd0, f.es0, f.ens0, f.mns0, f.mw0);
    let mesh_index = |field: String, name: &str| {
        head.mesh_index(name)
            .ok_or_else(|| err(field, format!("the head has no mesh {name:?}")))
    };
    let check_fap = |field: String, fap: u8| {
        if (3..=68).contains(&fap) {
            Ok(())
        } else {
            Err(err(field, format!("FAP {fap} is not 3..=68")))
        }
    };
    let check_channel = |field: String, fap: u8| match mpeg4::Channel::of(fap) {
        Some(_) if fap > 2 => Ok(()),
        _ => Err(err(
            field,
            format!("{fap} is no FAP 3..=68 and no viseme or expression channel 69..=90"),
        )),
    };
    let finite = |field: String, v: &[f32]| {
        if v.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(err(field, "non-finite number".into()))
        }
    };
    let mut meshes = Vec::with_capacity(file.meshes.len());
    for (i, m) in file.meshes.into_iter().enumerate() {
        let at = |k: &str| format!("meshes[{i}].{k}");
        check_channel(at("fap"), m.fap)?;
        let mesh = mesh_index(at("mesh"), &m.mesh)?;
        let count = head.meshes[mesh].positions.len() as u32;
        if let Some(w) = m.vertices.windows(2).position(|w| w[0] >= w[1]) {
            return Err(err(
                at(&format!("vertices[{}]", w + 1)),
                "vertices must be strictly increasing".into(),
            ));
        }
        if let Some(j) = m.vertices.iter().position(|&v| v >= count) {
            return Err(err(
                at(&format!("vertices[{j}]")),
                format!(
                    "vertex {} out of range: mesh {:?} has {count} vertices",
                    m.vertices[j], m.mesh
                ),
            ));
        }
        finite(at("interval_borders"), &m.interval_borders)?;
        if m.interval_borders.windows(2).any(|w| w[0] >= w[1]) {
            return Err(err(
                at("interval_borders"),
                "borders must be strictly increasing".into(),
            ));
        }
        let want = m.vertices.len() * (m.interval_borders.len() + 1);
        if m.displacements.len() != want {
            return Err(err(
                at("displacements"),
                format!(
                    "expected {want} ({} vertices × {} intervals), found {}",
                    m.vertices.len(),
                    m.interval_borders.len() + 1,
                    m.displacements.len()
                ),
            ));
        }
        finite(at("displacements"), m.displacements.as_flattened())?;
        meshes.push(FaceDefMesh {
            fap: m.fap,
            mesh,
            interval_borders: m.interval_borders,
            vertices: m.vertices,
            displacements: m.displacements.into_iter().map(Vec3::from).collect(),
        });
    }
    let mut transforms = Vec::with_capacity(file.transforms.len());
    for (i, t) in file.transforms.into_iter().enumerate() {
        let at = |k: &str| format!("transforms[{i}].{k}");
        check_fap(at("fap"), t.fap)?;
        let ids = t
            .meshes
            .iter()
            .enumerate()
            .map(|(j, n)| mesh_index(at(&format!("meshes[{j}]")), n))
            .collect::<Result<Vec<_>, _>>()?;
        let kind = match (t.rotation, t.translation, t.scale) {
            (Some(r), None, None) => {
                finite(at("rotation"), &[r.axis, r.pivot].concat())?;
                if Vec3::from(r.axis).length() == 0.0 {
                    return Err(err(at("rotation.axis"), "the axis must not be zero".into()));
                }
                TransformKind::Rotation {
                    axis: Vec3::from(r.axis).normalize(),
                    pivot: r.pivot.into(),
                }
            }
            (None, Some(tr), None) => {
                finite(at("translation"), &tr.direction)?;
                TransformKind::Translation {
                    direction: tr.direction.into(),
                }
            }
            (None, None, Some(s)) => {
                finite(at("scale"), &[s.factor, s.pivot].concat())?;
                TransformKind::Scale {
                    factor: s.factor.into(),
                    pivot: s.pivot.into(),
                }
            }
            _ => {
                return Err(err(
                    at(""),
                    "expected exactly one of rotation, translation, scale".into(),
                ));
            }
        };
        transforms.push(FaceDefTransform {
            fap: t.fap,
            meshes: ids,
            kind,
        });
    }
    Ok(Fat {
        fapu,
        meshes,
        transforms,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::head::Mesh;

    fn head() -> Head {
        Head {
            source: "t".into(),
            meshes: vec![Mesh::new(
                "skin",
                vec![Vec3::ZERO, Vec3::X, Vec3::Y],
                vec![[0, 1, 2]],
            )],
        }
    }

    fn fat() -> Fat {
        Fat {
            fapu: Fapu::from_distances(5.5, 35.25, 25.5, 13.75, 24.5),
            meshes: vec![FaceDefMesh {
                fap: 3,
                mesh: 0,
                interval_borders: vec![0.0, 300.0],
                vertices: vec![0, 2],
                displacements: (0..6)
                    .map(|i| Vec3::new(0.1 * i as f32, -1.0 / 3.0, 1e-7))
                    .collect(),
            }],
            transforms: vec![
                FaceDefTransform {
                    fap: 48,
                    meshes: vec![0],
                    kind: TransformKind::Rotation {
                        axis: Vec3::X,
                        pivot: Vec3::new(0.0, -3.0, 1.0),
                    },
                },
                FaceDefTransform {
                    fap: 14,
                    meshes: vec![0],
                    kind: TransformKind::Translation { direction: Vec3::Z },
                },
                FaceDefTransform {
                    fap: 29,
                    meshes: vec![0],
                    kind: TransformKind::Scale {
                        factor: Vec3::ONE,
                        pivot: Vec3::ZERO,
                    },
                },
            ],
        }
    }

    #[test]
    fn round_trips_exactly() {
        let (h, f) = (head(), fat());
        let back = fat_from_json(&fat_to_json(&f, &h), "t.json", &h).unwrap();
        assert_eq!(back, f);
    }

    #[test]
    fn a_heads_own_viseme_table_round_trips_under_its_channel_name() {
        let h = head();
        let mut f = fat();
        let mut viseme = f.meshes[0].clone();
        viseme.fap = mpeg4::Channel::Viseme(10).number();
        viseme.interval_borders.clear();
        viseme.displacements.truncate(2);
        f.meshes.push(viseme);
        let text = fat_to_json(&f, &h);
        assert!(text.contains("\"fap\":79,\"name\":\"viseme_aa\""), "{text}");
        assert_eq!(fat_from_json(&text, "t.json", &h).unwrap(), f);
    }

    #[test]
    fn errors_name_the_field() {
        let (h, f) = (head(), fat());
        let text = fat_to_json(&f, &h);
        let cases = [
            (
                text.replace("\"vertices\":[0,2]", "\"vertices\":[0,7]"),
                "meshes[0].vertices[1]: vertex 7 out of range",
            ),
            (
                text.replace("\"mesh\":\"skin\"", "\"mesh\":\"jaw\""),
                "meshes[0].mesh: the head has no mesh \"jaw\"",
            ),
            (
                text.replace("\"vertices\":[0,2]", "\"vertices\":[0,1,2]"),
                "meshes[0].displacements: expected 9",
            ),
            (
                text.replace("\"fap\":3", "\"fap\":1"),
                "meshes[0].fap: 1 is no FAP 3..=68",
            ),
            (
                text.replace("\"fap\":3", "\"fap\":91"),
                "meshes[0].fap: 91 is no FAP 3..=68 and no viseme or expression channel 69..=90",
            ),
            (text.replace("\"MW0\":24.5", "\"MW0\":-1"), "fapu.MW0"),
            (text.replace("faplay-fat", "other"), "format"),
            (
                text.replace("\"version\":1", "\"version\":1,\"extra\":2"),
                "unknown field `extra`",
            ),
        ];
        for (t, want) in cases {
            let e = fat_from_json(&t, "t.json", &h).unwrap_err().to_string();
            assert!(e.contains(want), "want {want:?}, got {e}");
        }
    }
}
