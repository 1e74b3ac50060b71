//! Writes feature points as the JSON sidecar [`super::read_feature_points`] reads, each point
//! `{"mesh": …, "position": [x, y, z]}` in the head frame (the head file's own coordinates),
//! with how it was found and how far to trust it beside it.

use super::Label;
use glam::Vec3;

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
            o.insert(
                "confidence".into(),
                ((k.clamp(0.0, 1.0) as f64 * 1000.0).round() / 1000.0).into(),
            );
        }
        map.insert(p.label.to_string(), o.into());
    }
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
    use crate::head::{Head, Mesh, feature_points_from_json};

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
}
