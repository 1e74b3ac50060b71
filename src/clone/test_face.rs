//! A small "face" for the steps' unit tests: a grid over a shallow dome, +x the face's left,
//! with feature points at grid vertices.

use crate::head::{FeaturePoints, Head, Label, Mesh, SurfacePoint};
use glam::Vec3;

/// Grid vertices from −`half` to `half` in x and y, unit spacing, on a shallow dome.
pub fn grid(half: i32) -> Mesh {
    let n = 2 * half + 1;
    // A shallow dome, not a plane: an RBF's linear term needs points that are not coplanar.
    let positions = (0..n * n)
        .map(|i| {
            let (x, y) = ((i % n - half) as f32, (i / n - half) as f32);
            Vec3::new(x, y, -0.02 * (x * x + y * y))
        })
        .collect();
    let mut triangles = Vec::new();
    for y in 0..n - 1 {
        for x in 0..n - 1 {
            let v = (y * n + x) as u32;
            let (right, up) = (v + 1, v + n as u32);
            triangles.push([v, right, up + 1]);
            triangles.push([v, up + 1, up]);
        }
    }
    Mesh::new("face", positions, triangles)
}

/// Label and grid position (x, y) of every point of [`face`]: mirror twins left (+x) of
/// their right twins, the mouth on y = 0.
pub const POINTS: [(&str, i32, i32); 16] = [
    ("2.1", 0, -3),
    ("2.2", 0, 1),
    ("2.3", 0, -1),
    ("2.4", 1, 0),
    ("2.5", -1, 0),
    ("3.5", 1, 3),
    ("3.6", -1, 3),
    ("4.1", 3, 3),
    ("4.2", -3, 3),
    ("4.5", 3, 2),
    ("4.6", -3, 2),
    ("5.1", 3, -1),
    ("5.2", -3, -1),
    ("8.3", 2, 0),
    ("8.4", -2, 0),
    ("9.15", 0, 2),
];

/// A 9 × 9 grid head with [`POINTS`], `moved` overriding where some labels lie.
pub fn face(moved: &[(&str, i32, i32)]) -> (Head, FeaturePoints) {
    let half = 4;
    let mesh = grid(half);
    let mut points = std::collections::BTreeMap::new();
    for &(label, x, y) in &POINTS {
        let (x, y) = moved
            .iter()
            .find(|m| m.0 == label)
            .map_or((x, y), |m| (m.1, m.2));
        let v = ((y + half) * (2 * half + 1) + x + half) as u32;
        let sp = SurfacePoint::at_vertex(0, &mesh, v).expect("every grid vertex is on a triangle");
        points.insert(Label::parse(label).expect("an MPEG-4 label"), sp);
    }
    let head = Head {
        source: "grid".into(),
        meshes: vec![mesh],
    };
    let fp = FeaturePoints {
        source: "grid".into(),
        points,
        anchors: Vec::new(),
        declared_fapu: None,
        snapped: Default::default(),
    };
    (head, fp)
}

/// FATs in unit FAPU with `meshes` and no transforms.
pub fn unit_fat(meshes: Vec<crate::fat::FaceDefMesh>) -> crate::fat::Fat {
    let one = 1.0;
    crate::fat::Fat {
        fapu: crate::mpeg4::Fapu {
            irisd: one,
            es: one,
            ens: one,
            mns: one,
            mw: one,
        },
        meshes,
        transforms: Vec::new(),
    }
}
