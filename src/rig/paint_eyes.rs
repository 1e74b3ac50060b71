//! A procedural iris for eyeballs whose texture is missing (Song ships none of its
//! `pupil_*.tga`): blank white eyes make a face unreadable.

use crate::fat::RigidParts;
use crate::head::{FeaturePoints, Label};
use crate::head::{Head, Material, Texture};
use glam::{Vec2, Vec3};
use std::sync::Arc;

const SIZE: u32 = 256;

/// Paints an iris into the UV space of each eyeball mesh that has UVs but no texture,
/// centred on its pupil feature point (3.5 left, 3.6 right). Returns what it did.
pub fn paint_missing_eye_textures(
    head: &mut Head,
    parts: &RigidParts,
    points: &FeaturePoints,
) -> Vec<String> {
    let mut notes = Vec::new();
    for (label, &(mesh_index, centre, radius)) in ["3.5", "3.6"].iter().zip(&parts.eyes) {
        let pupil = Label::parse(label)
            .and_then(|l| {
                points
                    .points
                    .get(&l)
                    .or_else(|| points.anchors.iter().find(|(a, _)| *a == l).map(|(_, s)| s))
            })
            .filter(|sp| sp.mesh == mesh_index)
            .map(|sp| sp.position(head));
        let mesh = &head.meshes[mesh_index];
        let untextured = mesh.materials.iter().all(|m| m.texture.is_none());
        let has_uv = !mesh.uvs.is_empty() && mesh.triangle_uvs.len() == mesh.triangles.len();
        let (Some(pupil), true, true) = (pupil, untextured, has_uv) else {
            continue;
        };
        let axis = (pupil - centre).normalize_or(Vec3::Z);
        let image = paint(head, mesh_index, centre, axis, radius);
        let mesh = &mut head.meshes[mesh_index];
        for m in &mut mesh.materials {
            *m = Material {
                name: m.name.clone(),
                base_color: [1.0, 1.0, 1.0, 1.0],
                texture: Some(Texture {
                    source: "procedural iris".into(),
                    image: Arc::new(image.clone()),
                }),
            };
        }
        notes.push(format!(
            "{}: no eye texture; painted a procedural iris around feature point {label}",
            mesh.name
        ));
    }
    notes
}

/// sRGB colour of the eye surface at angle `theta` (radians) from the gaze axis.
fn eye_colour(theta: f32, around: f32) -> [u8; 3] {
    // Human proportions: iris ≈ 6 mm and pupil ≈ 1.8 mm radius on a 12 mm eyeball.
    let (pupil, iris, limbus) = (0.15, 0.48, 0.53);
    let mix = |a: [f32; 3], b: [f32; 3], t: f32| {
        [0, 1, 2].map(|i| (a[i] + (b[i] - a[i]) * t.clamp(0.0, 1.0)) as u8)
    };
    if theta < pupil {
        [14, 11, 10]
    } else if theta < iris {
        // Radial fibres so the iris does not read as a flat disc.
        let fibre = 0.92 + 0.08 * (around * 23.0).sin();
        let t = (theta - pupil) / (iris - pupil);
        let c = mix([70.0, 46.0, 28.0], [132.0, 94.0, 56.0], t);
        c.map(|x| (x as f32 * fibre) as u8)
    } else if theta < limbus {
        mix(
            [60.0, 44.0, 34.0],
            [200.0, 192.0, 184.0],
            (theta - iris) / (limbus - iris),
        )
    } else {
        mix(
            [236.0, 232.0, 226.0],
            [222.0, 196.0, 190.0],
            (theta - 1.2) / 0.8,
        )
    }
}

fn paint(
    head: &Head,
    mesh_index: usize,
    centre: Vec3,
    axis: Vec3,
    _radius: f32,
) -> image::RgbaImage {
    let mesh = &head.meshes[mesh_index];
    let positions = mesh.head_positions();
    let side = axis.any_orthonormal_vector();
    let mut img = image::RgbaImage::from_pixel(SIZE, SIZE, image::Rgba([0, 0, 0, 0]));
    let s = SIZE as f32;
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let uv =
            mesh.triangle_uvs[t].map(|i| mesh.uvs.get(i as usize).copied().unwrap_or(Vec2::ZERO));
        // Texture rows run top-down; mesh v runs bottom-up.
        let px = uv.map(|u| Vec2::new(u.x * s, (1.0 - u.y) * s));
        let lo = px[0].min(px[1]).min(px[2]).floor().max(Vec2::ZERO);
        let hi = px[0].max(px[1]).max(px[2]).ceil().min(Vec2::splat(s - 1.0));
        let area = (px[1] - px[0]).perp_dot(px[2] - px[0]);
        if area.abs() < 1e-9 {
            continue;
        }
        for y in lo.y as u32..=hi.y as u32 {
            for x in lo.x as u32..=hi.x as u32 {
                let q = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let w1 = (q - px[0]).perp_dot(px[2] - px[0]) / -area;
                let w2 = (px[1] - px[0]).perp_dot(q - px[0]) / area;
                let w0 = 1.0 - w1 - w2;
                // A half-texel margin so seams between UV islands do not show.
                let m = -1.0 / s;
                if w0 < m || w1 < m || w2 < m {
                    continue;
                }
                let p = positions[tri[0] as usize] * w0
                    + positions[tri[1] as usize] * w1
                    + positions[tri[2] as usize] * w2;
                let d = (p - centre).normalize_or(axis);
                let theta = d.dot(axis).clamp(-1.0, 1.0).acos();
                let tangent = d - axis * d.dot(axis);
                let around = tangent.dot(side).atan2(tangent.dot(axis.cross(side)));
                let c = eye_colour(theta, around);
                img.put_pixel(x, y, image::Rgba([c[0], c[1], c[2], 255]));
            }
        }
    }
    img
}
