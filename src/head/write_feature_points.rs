//! Feature points back to the sidecar form, as surface locations.

use super::{FeaturePoints, Head};

/// The sidecar JSON of `points` on `head`: every point as `{"mesh", "triangle",
/// "barycentric"}`, so it reads back as the same surface location and follows every shape of
/// the head's topology. Anchors (an FDP's further placements) are not feature points and are
/// not written.
pub fn feature_points_to_json(points: &FeaturePoints, head: &Head) -> String {
    let mut map = serde_json::Map::new();
    for (label, sp) in &points.points {
        let mut p = serde_json::Map::new();
        if let Some(mesh) = head.meshes.get(sp.mesh) {
            p.insert("mesh".into(), mesh.name.clone().into());
        }
        p.insert("triangle".into(), sp.triangle.into());
        p.insert(
            "barycentric".into(),
            sp.barycentric
                .iter()
                .map(|&w| w as f64)
                .collect::<Vec<f64>>()
                .into(),
        );
        map.insert(label.to_string(), p.into());
    }
    let mut root = serde_json::Map::new();
    root.insert("feature_points".into(), map.into());
    let mut text = serde_json::to_string_pretty(&serde_json::Value::Object(root))
        .expect("a JSON value serialises");
    text.push('\n');
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::head::{Label, Mesh, SurfacePoint, feature_points_from_json};
    use glam::Vec3;
    use std::collections::BTreeMap;

    #[test]
    fn written_points_read_back_as_the_same_surface_locations() {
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
        let text = feature_points_to_json(&points, &head);
        let back = feature_points_from_json(&text, "back", &head)
            .unwrap()
            .points;
        assert_eq!(back.points, points.points);
    }
}
