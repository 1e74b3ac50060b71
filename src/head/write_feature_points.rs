//! Writes feature points as the JSON sidecar [`super::read_feature_points`] reads: placed
//! automatically, each point `{"mesh": …, "position": [x, y, z]}` in the head frame (the head
//! file's own coordinates) with how it was found and how far to trust it beside it; placed in
//! the editor, each point the surface location it was put on.

use super::{FeaturePoints, Head, Label};
use glam::Vec3;
use std::collections::BTreeMap;

/// One point of a sidecar.
#[derive(Debug, Clone, PartialEq)]
pub struct SidecarPoint {
    pub label: Label,
    /// The mesh's name in the head file.
    pub mesh: String,
    /// Head frame.
    pub position: Vec3,
    /// How it was placed (`landmarks:front`, `eyeball`, …); `None` for a hand-placed point.
    pub method: Option<String>,
    /// 0 to 1.
    pub confidence: Option<f32>,
}

/// The sidecar's text: points in label order, then the labels that were not placed.
pub fn feature_points_json(points: &[SidecarPoint], not_placed: &[Label]) -> String {
    let mut map = serde_json::Map::new();
    let mut sorted: Vec<&SidecarPoint> = points.iter().collect();
    sorted.sort_by_key(|p| p.label);
    for p in sorted {
        let mut o = serde_json::Map::new();
        o.insert("mesh".into(), p.mesh.clone().into());
        // Rounded to 7 significant digits: f32 holds no more.
        let c = |v: f32| serde_json::Value::from((v as f64 * 1e7).round() / 1e7);
        o.insert(
            "position".into(),
            vec![c(p.position.x), c(p.position.y), c(p.position.z)].into(),
        );
        if let Some(m) = &p.method {
            o.insert("method".into(), m.clone().into());
        }
        if let Some(k) = p.confidence {
            o.insert("confidence".into(), confidence(k));
        }
        map.insert(p.label.to_string(), o.into());
    }
    sidecar_text(map, not_placed)
}

/// The sidecar's text of `points` on `head`, each as `{"mesh", "triangle", "barycentric"}`: it
/// reads back as the same surface location, exactly, and follows every shape of the head's
/// topology. Anchors (an FDP's further placements) are not feature points and are not written.
pub fn surface_points_json(points: &FeaturePoints, head: &Head) -> String {
    surface_points_json_with(points, head, &SidecarNotes::default())
}

/// What a sidecar says beside its points: how each was placed and how sure the placement was
/// (`fp --auto`), and the labels it could not place.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SidecarNotes {
    pub method: BTreeMap<Label, String>,
    pub confidence: BTreeMap<Label, f32>,
    pub not_placed: Vec<Label>,
}

impl SidecarNotes {
    /// Were most of `points` (those the sidecar held) placed automatically: does more than
    /// half of them say how, as every point `fp --auto` writes does? A point placed or moved
    /// in the editor says nothing (its method is dropped), so a placement with a few points put
    /// right by hand is still a placement, and one made mostly by hand is the user's. A file
    /// edited as text keeps its methods: it counts by what its points say.
    pub fn placed_automatically(&self, points: &FeaturePoints) -> bool {
        let placed = points
            .points
            .keys()
            .filter(|l| self.method.contains_key(l))
            .count();
        2 * placed > points.points.len()
    }

    /// The notes of a sidecar's text; nothing for what it does not hold or cannot be read
    /// (the points themselves are read, and checked, by `feature_points_from_json`).
    pub fn of_json(text: &str) -> SidecarNotes {
        serde_json::from_str::<serde_json::Value>(text)
            .map(|root| SidecarNotes::of_value(&root))
            .unwrap_or_default()
    }

    /// [`SidecarNotes::of_json`] of the parsed sidecar.
    pub fn of_value(root: &serde_json::Value) -> SidecarNotes {
        let mut notes = SidecarNotes::default();
        if let Some(map) = root.get("feature_points").and_then(|m| m.as_object()) {
            for (l, v) in map {
                let Some(label) = Label::parse(l) else {
                    continue;
                };
                if let Some(m) = v.get("method").and_then(|m| m.as_str()) {
                    notes.method.insert(label, m.to_string());
                }
                if let Some(c) = v.get("confidence").and_then(|c| c.as_f64()) {
                    notes.confidence.insert(label, c as f32);
                }
            }
        }
        if let Some(list) = root.get("not_placed").and_then(|l| l.as_array()) {
            notes.not_placed = list
                .iter()
                .filter_map(|l| Label::parse(l.as_str()?))
                .collect();
        }
        notes
    }
}

/// [`surface_points_json`] keeping `notes` (method and confidence of the labels they name, the
/// labels not placed that `points` still lacks).
pub fn surface_points_json_with(
    points: &FeaturePoints,
    head: &Head,
    notes: &SidecarNotes,
) -> String {
    let mut map = serde_json::Map::new();
    for (label, sp) in &points.points {
        let mut o = serde_json::Map::new();
        if let Some(mesh) = head.meshes.get(sp.mesh) {
            o.insert("mesh".into(), mesh.name.clone().into());
        }
        o.insert("triangle".into(), sp.triangle.into());
        // f32 → f64 exactly: the reader's f64 → f32 gives back the same weights.
        let weights: Vec<f64> = sp.barycentric.iter().map(|&w| w as f64).collect();
        o.insert("barycentric".into(), weights.into());
        if let Some(m) = notes.method.get(label) {
            o.insert("method".into(), m.clone().into());
        }
        if let Some(&k) = notes.confidence.get(label) {
            o.insert("confidence".into(), confidence(k));
        }
        map.insert(label.to_string(), o.into());
    }
    let not_placed: Vec<Label> = notes
        .not_placed
        .iter()
        .copied()
        .filter(|l| !points.points.contains_key(l))
        .collect();
    sidecar_text(map, &not_placed)
}

/// 0 to 1, to a thousandth.
fn confidence(k: f32) -> serde_json::Value {
    ((k.clamp(0.0, 1.0) as f64 * 1000.0).round() / 1000.0).into()
}

/// `{"feature_points": map, "not_placed": […]}`, pretty, with a final newline.
fn sidecar_text(map: serde_json::Map<String, serde_json::Value>, not_placed: &[Label]) -> String {
    let mut root = serde_json::Map::new();
    root.insert("feature_points".into(), map.into());
    if !not_placed.is_empty() {
        root.insert(
            "not_placed".into(),
            not_placed
                .iter()
                .map(|l| serde_json::Value::from(l.to_string()))
                .collect::<Vec<_>>()
                .into(),
        );
    }
    let mut text = serde_json::to_string_pretty(&serde_json::Value::Object(root))
        .expect("a JSON value always serialises");
    text.push('\n');
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::head::{Mesh, SurfacePoint, feature_points_from_json};
    use std::collections::BTreeMap;

    #[test]
    fn a_sidecar_is_a_placement_while_most_of_its_points_say_how() {
        let labels = ["2.1", "2.2", "2.3"].map(|l| Label::parse(l).unwrap());
        let at = SurfacePoint {
            mesh: 0,
            triangle: 0,
            barycentric: [1.0, 0.0, 0.0],
        };
        let points = |n: usize| FeaturePoints {
            source: "t".into(),
            points: labels.iter().take(n).map(|&l| (l, at)).collect(),
            anchors: Vec::new(),
            declared_fapu: None,
            snapped: BTreeMap::new(),
        };
        let said = |n: usize| SidecarNotes {
            method: labels
                .iter()
                .take(n)
                .map(|&l| (l, "landmarks:front".to_string()))
                .collect(),
            ..SidecarNotes::default()
        };
        assert!(said(3).placed_automatically(&points(3)));
        assert!(said(2).placed_automatically(&points(3)));
        assert!(!said(1).placed_automatically(&points(3)));
        assert!(!said(1).placed_automatically(&points(2)));
        assert!(!said(0).placed_automatically(&points(3)));
        assert!(!said(0).placed_automatically(&points(0)));
        // What a file that is not JSON says: nothing.
        assert!(!SidecarNotes::of_json("not json").placed_automatically(&points(3)));
    }

    #[test]
    fn a_written_sidecar_reads_back_to_the_same_points() {
        let head = Head {
            source: "t".into(),
            meshes: vec![Mesh::new(
                "skin",
                vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
                vec![[0, 1, 2], [0, 2, 3]],
            )],
        };
        let l = |s: &str| Label::parse(s).unwrap();
        let points = [
            SidecarPoint {
                label: l("9.3"),
                mesh: "skin".into(),
                position: Vec3::new(0.25, 0.5, 0.0),
                method: Some("landmarks:front".into()),
                confidence: Some(0.91),
            },
            SidecarPoint {
                label: l("2.1"),
                mesh: "skin".into(),
                position: Vec3::new(0.75, 0.125, 0.0),
                method: None,
                confidence: None,
            },
        ];
        let text = feature_points_json(&points, &[l("11.4")]);
        assert!(text.contains("\"method\": \"landmarks:front\""), "{text}");
        assert!(text.contains("\"not_placed\""), "{text}");
        let back = feature_points_from_json(&text, "t.fp.json", &head).unwrap();
        for p in &points {
            let got = back.points.position(p.label.as_str(), &head).unwrap();
            assert!(got.distance(p.position) < 1e-6, "{} {got}", p.label);
        }
        assert_eq!(back.points.points.len(), 2);
    }

    #[test]
    fn surface_points_read_back_as_the_same_surface_locations() {
        let mesh =
            |name: &str| Mesh::new(name, vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]);
        let head = Head {
            source: "two".into(),
            meshes: vec![mesh("face"), mesh("eye")],
        };
        let sp = |mesh, barycentric| SurfacePoint {
            mesh,
            triangle: 0,
            barycentric,
        };
        let points = FeaturePoints {
            source: "test".into(),
            points: BTreeMap::from([
                (Label::parse("2.1").unwrap(), sp(0, [0.2, 0.3, 0.5])),
                (Label::parse("3.5").unwrap(), sp(1, [1.0, 0.0, 0.0])),
            ]),
            anchors: Vec::new(),
            declared_fapu: None,
            snapped: BTreeMap::new(),
        };
        let text = surface_points_json(&points, &head);
        let back = feature_points_from_json(&text, "back", &head).unwrap();
        assert_eq!(back.points.points, points.points);

        // With an automatic placement's notes: kept for the points they name, and a label not
        // placed stays listed until it is placed.
        let l = |s: &str| Label::parse(s).unwrap();
        let notes = SidecarNotes {
            method: BTreeMap::from([(l("2.1"), "landmarks:front+skin".to_string())]),
            confidence: BTreeMap::from([(l("2.1"), 0.875)]),
            not_placed: vec![l("3.5"), l("11.4")],
        };
        let text = surface_points_json_with(&points, &head, &notes);
        let back = feature_points_from_json(&text, "back", &head).unwrap();
        assert_eq!(back.points.points, points.points);
        let read = SidecarNotes::of_json(&text);
        assert_eq!(read.method, notes.method);
        assert_eq!(read.confidence, notes.confidence);
        assert_eq!(read.not_placed, vec![l("11.4")], "3.5 is placed now");
    }
}
