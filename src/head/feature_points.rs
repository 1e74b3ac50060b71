//! MPEG-4 feature points of a head: from a JSON sidecar or an Xface FDP.
//!
//! JSON form (positions in the head frame, vertex indices 0-based into that mesh's positions):
//! `{"feature_points": {"2.1": [x, y, z], "8.3": {"mesh": "name", "vertex": 123},
//!   "9.3": {"mesh": "name", "position": [x, y, z]},
//!   "3.5": {"mesh": "name", "triangle": 7, "barycentric": [0.2, 0.3, 0.5]}}}`. Automatic
//! placement adds `"method"` and `"confidence"` (0 to 1) to each point and a top-level
//! `"not_placed": ["10.1", …]`; they are checked and otherwise informational. A position is
//! snapped to the nearest surface point of the head, or of `mesh` when given; `mesh` may be left
//! out when the head has one mesh. A triangle (0-based) with barycentric weights is a surface
//! point as it is: it follows the mesh, so one file serves every shape of a fixed topology
//! (the Surrey Face Model's identities).

use super::closest_point::closest_point_on_head;
use super::{Head, SidecarNotes, SurfacePoint};
use crate::mpeg4::{self, Fapu, FapuError};
use crate::xface::{Fdp, FdpError};
use glam::Vec3;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Feature points on one head. Labels are MPEG-4 `group.index` ("2.10").
#[derive(Debug, Clone, PartialEq)]
pub struct FeaturePoints {
    /// Where the points came from, for messages.
    pub source: String,
    /// One location per label: on the skin for an FDP that lists a label on several meshes.
    pub points: BTreeMap<Label, SurfacePoint>,
    /// Further placements of a label on other meshes (Song's 2.3 on the lower teeth and the
    /// throat): they anchor those meshes, they are not the feature point.
    pub anchors: Vec<(Label, SurfacePoint)>,
    /// FAPU the file declares (an Xface FDP header does); they win over computed ones.
    pub declared_fapu: Option<Fapu>,
    /// How far each point given as a position moved when it was snapped onto the surface
    /// (model units); points given as vertices or surface locations are not listed.
    pub snapped: BTreeMap<Label, f32>,
}

/// A feature-point label that exists in the MPEG-4 table, ordered by (group, index).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Label {
    pub group: u8,
    pub index: u8,
}

impl Label {
    /// Parses "2.10"; `None` unless it is one of the 84 MPEG-4 points.
    pub fn parse(s: &str) -> Option<Label> {
        let info = mpeg4::feature_point(s.trim())?;
        Some(Label {
            group: info.group,
            index: info.index,
        })
    }

    pub fn as_str(&self) -> &'static str {
        mpeg4::FEATURE_POINTS
            .iter()
            .find(|p| p.group == self.group && p.index == self.index)
            .map_or("?", |p| p.label)
    }
}

impl std::fmt::Display for Label {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}.{}", self.group, self.index)
    }
}

#[derive(Debug, thiserror::Error)]
pub enum FeaturePointError {
    #[error("{file}: {source}")]
    Io {
        file: String,
        source: std::io::Error,
    },
    #[error("{file}: {message}")]
    Json { file: String, message: String },
    #[error("{file}: feature point {key:?}: {message}")]
    Point {
        file: String,
        key: String,
        message: String,
    },
    #[error(transparent)]
    Fdp(#[from] FdpError),
    #[error("{file}: unsupported feature-point file (expected .json, .fdp or .xml)")]
    Format { file: String },
}

impl crate::exit::ExitCode for FeaturePointError {
    /// Always a problem with an input file.
    fn exit_code(&self) -> i32 {
        crate::exit::INPUT
    }
}

/// `head.glb` → `head.glb.fp.json`: the sidecar named after the head's whole file name.
pub fn sidecar_path(head_path: &Path) -> PathBuf {
    let mut name = head_path.as_os_str().to_owned();
    name.push(".fp.json");
    PathBuf::from(name)
}

/// Feature points plus what the reader had to say about them.
#[derive(Debug, Clone)]
pub struct LoadedFeaturePoints {
    pub points: FeaturePoints,
    pub warnings: Vec<String>,
    /// Points given as bare positions (no `"mesh"`), as given: snapped to the nearest surface
    /// of the whole head here; load time snaps them again onto their own part of the head.
    pub given: BTreeMap<Label, Vec3>,
    /// What a JSON sidecar says beside its points (how each was placed); empty otherwise.
    pub notes: SidecarNotes,
}

/// Reads `.json` (the sidecar form) or `.fdp` / `.xml` (Xface FDP) for `head`.
pub fn read_feature_points(
    path: &Path,
    head: &Head,
) -> Result<LoadedFeaturePoints, FeaturePointError> {
    let file = path.display().to_string();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    match ext.as_str() {
        "json" => {
            let text = std::fs::read_to_string(path).map_err(|source| FeaturePointError::Io {
                file: file.clone(),
                source,
            })?;
            feature_points_from_json(&text, &file, head)
        }
        "fdp" | "xml" => Ok(feature_points_from_fdp(
            &crate::xface::read_fdp(path)?,
            head,
        )),
        _ => Err(FeaturePointError::Format { file }),
    }
}

/// Parses the JSON sidecar form for `head`; `source` names it in messages.
pub fn feature_points_from_json(
    text: &str,
    source: &str,
    head: &Head,
) -> Result<LoadedFeaturePoints, FeaturePointError> {
    let json_err = |message: String| FeaturePointError::Json {
        file: source.to_string(),
        message,
    };
    let root: serde_json::Value =
        serde_json::from_str(text).map_err(|e| json_err(e.to_string()))?;
    let obj = root
        .as_object()
        .ok_or_else(|| json_err("expected a JSON object".into()))?;
    if let Some(k) = obj
        .keys()
        .find(|k| !["feature_points", "not_placed"].contains(&k.as_str()))
    {
        return Err(json_err(format!(
            "unknown key {k:?} (expected \"feature_points\" and, from automatic placement, \"not_placed\")"
        )));
    }
    let map = obj
        .get("feature_points")
        .and_then(|v| v.as_object())
        .ok_or_else(|| json_err("expected \"feature_points\": { \"2.1\": ..., ... }".into()))?;
    let mut fps = FeaturePoints {
        source: source.to_string(),
        points: BTreeMap::new(),
        anchors: Vec::new(),
        declared_fapu: None,
        snapped: BTreeMap::new(),
    };
    let mut given = BTreeMap::new();
    for (key, value) in map {
        let err = |message: String| FeaturePointError::Point {
            file: source.to_string(),
            key: key.clone(),
            message,
        };
        let label = Label::parse(key)
            .ok_or_else(|| err("not an MPEG-4 feature point (groups 2-11, e.g. \"2.1\")".into()))?;
        let (sp, snapped) = locate_json_point(value, head).map_err(err)?;
        if let Some((d, bare)) = snapped {
            fps.snapped.insert(label, d);
            if let Some(p) = bare {
                given.insert(label, p);
            }
        }
        fps.points.insert(label, sp);
    }
    Ok(LoadedFeaturePoints {
        points: fps,
        warnings: Vec::new(),
        given,
        notes: SidecarNotes::of_value(&root),
    })
}

/// A snapped point's distance, and the position as given when no mesh restricted it.
type Snapped = Option<(f32, Option<Vec3>)>;

/// One JSON point → surface point, and how it was snapped when it was given as a position.
fn locate_json_point(
    value: &serde_json::Value,
    head: &Head,
) -> Result<(SurfacePoint, Snapped), String> {
    let position = |v: &serde_json::Value| -> Result<Vec3, String> {
        let a = v
            .as_array()
            .filter(|a| a.len() == 3)
            .ok_or("expected [x, y, z]")?;
        let c: Vec<f64> = a.iter().filter_map(|x| x.as_f64()).collect();
        if c.len() != 3 || c.iter().any(|x| !x.is_finite()) {
            return Err("expected three finite numbers [x, y, z]".into());
        }
        Ok(Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32))
    };
    let snap = |meshes: &[usize], p: Vec3| {
        closest_point_on_head(head, meshes, p)
            .map(|(sp, d)| (sp, Some((d, meshes.is_empty().then_some(p)))))
            .ok_or_else(|| "the head has no triangles to snap to".to_string())
    };
    if value.is_array() {
        return snap(&[], position(value)?);
    }
    let obj = value
        .as_object()
        .ok_or("expected [x, y, z] or {\"mesh\": ..., \"vertex\": ...}")?;
    if let Some(k) = obj.keys().find(|k| {
        ![
            "mesh",
            "vertex",
            "position",
            "triangle",
            "barycentric",
            "method",
            "confidence",
        ]
        .contains(&k.as_str())
    }) {
        return Err(format!(
            "unknown key {k:?} (expected \"mesh\", \"vertex\", \"position\" or \"triangle\" + \"barycentric\", and \"method\", \"confidence\")"
        ));
    }
    // How a point was placed, written by automatic placement: informational, but checked.
    if obj.get("method").is_some_and(|m| !m.is_string()) {
        return Err("\"method\" must be a string".into());
    }
    if obj
        .get("confidence")
        .is_some_and(|c| !c.as_f64().is_some_and(|c| (0.0..=1.0).contains(&c)))
    {
        return Err("\"confidence\" must be a number in [0, 1]".into());
    }
    let mesh = match obj.get("mesh") {
        Some(m) => {
            let name = m.as_str().ok_or("\"mesh\" must be a string")?;
            head.mesh_index(name).ok_or_else(|| {
                let names: Vec<&str> = head.meshes.iter().map(|m| m.name.as_str()).collect();
                format!("no mesh named {name:?} (meshes: {})", names.join(", "))
            })?
        }
        None if head.meshes.len() == 1 => 0,
        None => {
            if obj.contains_key("vertex") || obj.contains_key("triangle") {
                return Err(format!(
                    "\"mesh\" is required: the head has {} meshes",
                    head.meshes.len()
                ));
            }
            usize::MAX
        }
    };
    if obj.contains_key("triangle") || obj.contains_key("barycentric") {
        if obj.contains_key("vertex") || obj.contains_key("position") {
            return Err("expected exactly one of \"vertex\", \"position\" or \"triangle\"".into());
        }
        return triangle_point(obj, mesh, head).map(|sp| (sp, None));
    }
    match (obj.get("vertex"), obj.get("position")) {
        (Some(v), None) => {
            let count = head.meshes[mesh].positions.len();
            let i = v
                .as_u64()
                .ok_or("\"vertex\" must be a non-negative integer")?;
            if i as usize >= count {
                return Err(format!(
                    "vertex {i} is out of range: mesh {:?} has {count} vertices (0-based)",
                    head.meshes[mesh].name
                ));
            }
            let sp =
                SurfacePoint::at_vertex(mesh, &head.meshes[mesh], i as u32).ok_or_else(|| {
                    format!(
                        "vertex {i} of mesh {:?} is used by no triangle",
                        head.meshes[mesh].name
                    )
                })?;
            Ok((sp, None))
        }
        (None, Some(p)) => {
            let meshes = if mesh == usize::MAX {
                vec![]
            } else {
                vec![mesh]
            };
            snap(&meshes, position(p)?)
        }
        _ => Err("expected exactly one of \"vertex\" or \"position\"".into()),
    }
}

/// `{"triangle": t, "barycentric": [a, b, c]}` on mesh `mesh`: weights must be finite, not
/// clearly negative, and sum to 1 within rounding (they are renormalised).
fn triangle_point(
    obj: &serde_json::Map<String, serde_json::Value>,
    mesh: usize,
    head: &Head,
) -> Result<SurfacePoint, String> {
    let m = &head.meshes[mesh];
    let t = obj
        .get("triangle")
        .and_then(|v| v.as_u64())
        .ok_or("\"triangle\" must be a non-negative integer, with \"barycentric\"")?;
    if t as usize >= m.triangles.len() {
        return Err(format!(
            "triangle {t} is out of range: mesh {:?} has {} triangles (0-based)",
            m.name,
            m.triangles.len()
        ));
    }
    let w: Vec<f64> = obj
        .get("barycentric")
        .and_then(|v| v.as_array())
        .filter(|a| a.len() == 3)
        .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
        .unwrap_or_default();
    let sum: f64 = w.iter().sum();
    // 1e-3 leaves room for weights rounded to a few digits in a hand-edited file.
    if w.len() != 3 || w.iter().any(|x| !x.is_finite() || *x < -1e-3) || (sum - 1.0).abs() > 1e-3 {
        return Err("\"barycentric\" must be three finite weights >= 0 that sum to 1".into());
    }
    Ok(SurfacePoint {
        mesh,
        triangle: t as u32,
        barycentric: [
            (w[0] / sum) as f32,
            (w[1] / sum) as f32,
            (w[2] / sum) as f32,
        ],
    })
}

/// Feature points of an Xface FDP. Where the FDP names one point on several meshes, the skin's
/// placement is the feature point and the others are anchors; the skin is the mesh most FDP
/// items affect. Items on meshes the head lacks are skipped (Xface would crash on them).
pub fn feature_points_from_fdp(fdp: &Fdp, head: &Head) -> LoadedFeaturePoints {
    let mut warnings = Vec::new();
    let mut count: BTreeMap<&str, usize> = BTreeMap::new();
    for item in &fdp.items {
        *count.entry(item.affects.as_str()).or_default() += 1;
    }
    let skin = count
        .iter()
        .max_by_key(|(_, n)| **n)
        .map(|(m, _)| *m)
        .unwrap_or("");
    let mut fps = FeaturePoints {
        source: fdp.source.clone(),
        points: BTreeMap::new(),
        anchors: Vec::new(),
        snapped: BTreeMap::new(),
        declared_fapu: fdp
            .fapu
            .map(|f| Fapu::from_distances(f.irisd0, f.es0, f.ens0, f.mns0, f.mw0)),
    };
    let mut placed: Vec<(Label, SurfacePoint, bool)> = Vec::new();
    for item in &fdp.items {
        let at = format!("{}:{}: <fdp name={:?}>", fdp.source, item.line, item.name);
        let Some(label) = Label::parse(&item.name) else {
            warnings.push(format!("{at}: not an MPEG-4 feature point; skipped"));
            continue;
        };
        let Some(m) = head.mesh_index(&item.affects) else {
            warnings.push(format!(
                "{at}: the head has no mesh {:?}; skipped",
                item.affects
            ));
            continue;
        };
        let mesh = &head.meshes[m];
        let Some(sp) = SurfacePoint::at_vertex(m, mesh, item.index) else {
            warnings.push(format!(
                "{at}: pivot vertex {} is out of range or on no triangle of {:?} ({} vertices); skipped",
                item.index,
                mesh.name,
                mesh.positions.len()
            ));
            continue;
        };
        placed.push((label, sp, item.affects == skin));
    }
    for (label, sp, on_skin) in &placed {
        let skin_has_it = placed.iter().any(|(l, _, s)| l == label && *s);
        if (*on_skin || !skin_has_it) && !fps.points.contains_key(label) {
            fps.points.insert(*label, *sp);
        } else if fps.points.get(label) != Some(sp) {
            fps.anchors.push((*label, *sp));
        }
    }
    LoadedFeaturePoints {
        points: fps,
        warnings,
        given: BTreeMap::new(),
        notes: SidecarNotes::default(),
    }
}

impl FeaturePoints {
    /// Position of a point in the head frame on the undeformed head.
    pub fn position(&self, label: &str, head: &Head) -> Option<Vec3> {
        Some(self.points.get(&Label::parse(label)?)?.position(head))
    }

    /// FAPU from the points (`Err` names every missing point).
    pub fn computed_fapu(&self, head: &Head) -> Result<Fapu, FapuError> {
        Fapu::from_points(|l| self.position(l, head).map(|p| p.to_array()))
    }

    /// The FAPU this head animates with: declared ones win, else computed from the points.
    pub fn fapu(&self, head: &Head) -> Result<Fapu, FapuError> {
        match self.declared_fapu {
            Some(f) => Ok(f),
            None => self.computed_fapu(head),
        }
    }

    /// The skin: the mesh most feature points lie on (ties: the earlier mesh).
    pub fn skin_mesh(&self, head: &Head) -> usize {
        let mut count = vec![0usize; head.meshes.len()];
        for sp in self.points.values() {
            count[sp.mesh] += 1;
        }
        (0..count.len())
            .max_by_key(|&m| (count[m], std::cmp::Reverse(m)))
            .unwrap_or(0)
    }

    /// Labels missing among `required`.
    pub fn missing<'a>(&self, required: &[&'a str]) -> Vec<&'a str> {
        required
            .iter()
            .copied()
            .filter(|l| Label::parse(l).is_none_or(|l| !self.points.contains_key(&l)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::head::Mesh;

    fn two_meshes() -> Head {
        let quad = |name: &str, z: f32| {
            Mesh::new(
                name,
                vec![
                    Vec3::new(0.0, 0.0, z),
                    Vec3::new(1.0, 0.0, z),
                    Vec3::new(1.0, 1.0, z),
                    Vec3::new(0.0, 1.0, z),
                ],
                vec![[0, 1, 2], [0, 2, 3]],
            )
        };
        Head {
            source: "t".into(),
            meshes: vec![quad("skin", 0.0), quad("eye", 5.0)],
        }
    }

    #[test]
    fn json_forms_vertex_position_and_mesh_position() {
        let head = two_meshes();
        let text = r#"{"feature_points": {"2.1": [0.5, 0.25, 4.0], "8.3": {"mesh": "skin", "vertex": 2},
                      "3.5": {"mesh": "skin", "position": [0.5, 0.5, 4.9]},
                      "3.6": {"mesh": "eye", "triangle": 1, "barycentric": [0.5, 0.25, 0.25]}}}"#;
        let got = feature_points_from_json(text, "fp.json", &head).unwrap();
        let fp = &got.points;
        assert_eq!(
            fp.points[&Label::parse("2.1").unwrap()].mesh,
            1,
            "nearest mesh is the eye"
        );
        assert_eq!(fp.position("8.3", &head), Some(Vec3::new(1.0, 1.0, 0.0)));
        let p = fp.position("3.5", &head).unwrap();
        assert!(p.distance(Vec3::new(0.5, 0.5, 0.0)) < 1e-5);
        // Triangle 1 of the eye is (0, 2, 3): 0.5·(0,0) + 0.25·(1,1) + 0.25·(0,1) at z = 5.
        let p = fp.position("3.6", &head).unwrap();
        assert!(p.distance(Vec3::new(0.25, 0.5, 5.0)) < 1e-6, "{p}");
        let l = |s: &str| Label::parse(s).unwrap();
        assert!(
            (fp.snapped[&l("2.1")] - 1.0).abs() < 1e-5,
            "{:?}",
            fp.snapped
        );
        assert!(
            (fp.snapped[&l("3.5")] - 4.9).abs() < 1e-5,
            "{:?}",
            fp.snapped
        );
        assert_eq!(
            fp.snapped.len(),
            2,
            "vertex and triangle points are not snapped"
        );
        assert_eq!(
            got.given.keys().collect::<Vec<_>>(),
            [&l("2.1")],
            "only bare positions"
        );
    }

    #[test]
    fn json_errors_name_the_point_and_the_problem() {
        let head = two_meshes();
        let cases = [
            (
                r#"{"feature_points": {"2.99": [0,0,0]}}"#,
                "\"2.99\": not an MPEG-4 feature point",
            ),
            (
                r#"{"feature_points": {"2.1": {"mesh": "skin", "vertex": 4}}}"#,
                "vertex 4 is out of range",
            ),
            (
                r#"{"feature_points": {"2.1": {"vertex": 1}}}"#,
                "\"mesh\" is required",
            ),
            (
                r#"{"feature_points": {"2.1": {"mesh": "nose", "vertex": 1}}}"#,
                "no mesh named \"nose\"",
            ),
            (
                r#"{"feature_points": {"2.1": [0, "a", 0]}}"#,
                "three finite numbers",
            ),
            (r#"{"points": {}}"#, "unknown key \"points\""),
            (
                r#"{"feature_points": {"2.1": {"mesh": "skin", "vertex": 1, "confidence": 2}}}"#,
                "\"confidence\" must be a number in [0, 1]",
            ),
            (
                r#"{"feature_points": {"2.1": {"mesh": "skin", "triangle": 2, "barycentric": [1, 0, 0]}}}"#,
                "triangle 2 is out of range",
            ),
            (
                r#"{"feature_points": {"2.1": {"mesh": "skin", "triangle": 0, "barycentric": [0.5, 0.6, 0]}}}"#,
                "sum to 1",
            ),
            (
                r#"{"feature_points": {"2.1": {"triangle": 0, "barycentric": [1, 0, 0]}}}"#,
                "\"mesh\" is required",
            ),
            (r#"{"feature_points": "#, "fp.json: EOF"),
        ];
        for (text, want) in cases {
            let e = feature_points_from_json(text, "fp.json", &head)
                .unwrap_err()
                .to_string();
            assert!(e.contains(want), "{text} -> {e}");
        }
    }

    #[test]
    fn fapu_errors_name_each_missing_point() {
        let head = two_meshes();
        let got = feature_points_from_json(r#"{"feature_points": {"3.5": [1,1,0]}}"#, "f", &head)
            .unwrap();
        let e = got.points.computed_fapu(&head).unwrap_err().to_string();
        for l in ["3.1", "3.3", "3.6", "9.15", "2.2", "8.3", "8.4"] {
            assert!(e.contains(l), "{e}");
        }
        assert!(!e.contains("3.5"));
    }

    #[test]
    fn sidecar_keeps_the_whole_file_name() {
        assert_eq!(
            sidecar_path(Path::new("a/head.glb")),
            PathBuf::from("a/head.glb.fp.json")
        );
    }

    #[test]
    fn the_skin_is_the_mesh_most_points_lie_on_ties_the_earlier() {
        let head = two_meshes();
        let text = r#"{"feature_points": {"8.3": {"mesh": "skin", "vertex": 2},
                      "8.4": {"mesh": "skin", "vertex": 0},
                      "3.5": {"mesh": "eye", "vertex": 1}, "3.6": {"mesh": "eye", "vertex": 3}}}"#;
        let mut fp = feature_points_from_json(text, "fp.json", &head)
            .unwrap()
            .points;
        assert_eq!(fp.skin_mesh(&head), 0);
        fp.points.remove(&Label::parse("8.4").unwrap());
        assert_eq!(fp.skin_mesh(&head), 1);
    }
}
