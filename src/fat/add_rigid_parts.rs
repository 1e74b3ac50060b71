//! Rigid parts an Xface FDP lacks: eyeballs that rotate about their centres (FAPs 23-26),
//! lower teeth that follow the jaw (FAPs 3, 14, 15), and the head rotation (FAPs 48-50).

use super::table::{FaceDefTransform, Fat, TransformKind};
use crate::geometry::fit_sphere;
use crate::head::{FeaturePoints, Head, Label, SurfacePoint};
use glam::Vec3;

/// What [`add_rigid_parts`] found, for `info` and tests.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RigidParts {
    /// (mesh, centre, radius) of the left and right eyeballs (FPs 3.5, 3.6).
    pub eyes: Vec<(usize, Vec3, f32)>,
    /// The mesh that follows the jaw (the non-skin mesh that FP 2.1 anchors).
    pub lower_teeth: Option<usize>,
    /// Head-rotation pivot, head frame.
    pub head_pivot: Vec3,
}

/// Adds the transforms to `fat` (the skin's tables must already be in it) and returns where it
/// put them; warnings say what it could not find. `skin` is the mesh the face lies on.
pub fn add_rigid_parts(
    fat: &mut Fat,
    head: &Head,
    fps: &FeaturePoints,
    skin: usize,
) -> (RigidParts, Vec<String>) {
    let mut warnings = Vec::new();
    let mut parts = RigidParts::default();
    let placements = |label: &str| -> Vec<SurfacePoint> {
        let Some(l) = Label::parse(label) else {
            return vec![];
        };
        fps.points
            .get(&l)
            .into_iter()
            .chain(fps.anchors.iter().filter(|(a, _)| *a == l).map(|(_, s)| s))
            .copied()
            .collect()
    };
    let off_skin = |label: &str| placements(label).into_iter().find(|sp| sp.mesh != skin);

    // Eyeballs: MPEG-4 yaw/pitch are rotations (AU = 1e-5 rad); Xface only translates the front
    // of the eyeball by a negligible amount (Song's FDP items 3.5/3.6: 0.001 units at FAP 500;
    // Crystal.TTVS's Xface has no eye-rotation code). The centre is the fitted sphere's, not
    // the pupil, which lies on the sphere's surface. Pitch first, then yaw: M = R_yaw · R_pitch.
    for (label, pitch, yaw) in [("3.5", 25u8, 23u8), ("3.6", 26, 24)] {
        let Some(sp) = off_skin(label) else {
            warnings.push(format!("no separate eyeball mesh carries feature point {label}: FAPs {yaw} and {pitch} do not rotate an eye"));
            continue;
        };
        let positions = head.meshes[sp.mesh].head_positions();
        let Some((centre, radius, rms)) = fit_sphere(&positions) else {
            warnings.push(format!(
                "mesh {:?} (eye {label}) is not sphere-like: no eye rotation",
                head.meshes[sp.mesh].name
            ));
            continue;
        };
        let pupil = sp.position(head);
        // NOTE: 10 % of the radius separates "pupil on the eyeball" from "wrong mesh".
        if rms > 0.1 * radius || (pupil.distance(centre) - radius).abs() > 0.1 * radius {
            warnings.push(format!(
                "eyeball {:?}: sphere fit residual {rms:.3}, pupil {:.3} from the centre for radius {radius:.3}",
                head.meshes[sp.mesh].name,
                pupil.distance(centre)
            ));
        }
        fat.meshes
            .retain(|d| !(d.mesh == sp.mesh && [pitch, yaw].contains(&d.fap)));
        for (fap, axis) in [(pitch, Vec3::X), (yaw, Vec3::Y)] {
            fat.transforms.push(FaceDefTransform {
                fap,
                meshes: vec![sp.mesh],
                kind: TransformKind::Rotation {
                    axis,
                    pivot: centre,
                },
            });
        }
        parts.eyes.push((sp.mesh, centre, radius));
    }

    // Lower teeth: rigid, moving exactly as the chin point 2.1 does for the jaw FAPs. Their own
    // FDP influences (a raised-cosine bend, and FAP 5 moving teeth with the lip) are dropped.
    if let (Some(teeth), Some(chin)) = (
        off_skin("2.1"),
        fps.points.get(&Label::parse("2.1").unwrap()),
    ) {
        fat.meshes.retain(|d| d.mesh != teeth.mesh);
        for fap in [3u8, 14, 15] {
            let direction = skin_displacement(fat, head, chin, fap);
            if direction != Vec3::ZERO {
                fat.transforms.push(FaceDefTransform {
                    fap,
                    meshes: vec![teeth.mesh],
                    kind: TransformKind::Translation { direction },
                });
            }
        }
        parts.lower_teeth = Some(teeth.mesh);
    } else {
        warnings.push(
            "no separate mesh carries feature point 2.1: no lower teeth follow the jaw".into(),
        );
    }

    // Head rotation about the top of the spine: FP 7.1 when given; else on the midline at the
    // chin's height (2.1) and the ears' depth (10.1-10.4), which is where a neck pivot sits.
    let bounds = head.bounds().unwrap_or((Vec3::ZERO, Vec3::ZERO));
    let at = |l: &str| fps.position(l, head);
    parts.head_pivot = at("7.1").unwrap_or_else(|| {
        let centre = (bounds.0 + bounds.1) * 0.5;
        let x = match (at("3.5"), at("3.6")) {
            (Some(l), Some(r)) => (l.x + r.x) * 0.5,
            _ => centre.x,
        };
        let y = at("2.1").map_or(bounds.0.y, |p| p.y);
        let ears: Vec<Vec3> = ["10.1", "10.2", "10.3", "10.4"]
            .iter()
            .filter_map(|l| at(l))
            .collect();
        let z = if ears.is_empty() {
            centre.z
        } else {
            ears.iter().map(|p| p.z).sum::<f32>() / ears.len() as f32
        };
        Vec3::new(x, y, z)
    });
    // MPEG-4 signs, the same as Crystal.TTVS's Xface turns Song (`RendererGL::render`): positive
    // pitch turns the nose down, yaw to the face's left, roll tilts the top to the face's right:
    // M = Rx(pitch) · Ry(yaw) · Rz(roll), roll applied first.
    let all: Vec<usize> = (0..head.meshes.len()).collect();
    for (fap, axis) in [(50u8, Vec3::Z), (49, Vec3::Y), (48, Vec3::X)] {
        fat.transforms.push(FaceDefTransform {
            fap,
            meshes: all.clone(),
            kind: TransformKind::Rotation {
                axis,
                pivot: parts.head_pivot,
            },
        });
    }
    (parts, warnings)
}

/// The skin's FAT displacement of `fap` at a surface point (first interval), model units per FAPU.
fn skin_displacement(fat: &Fat, head: &Head, at: &SurfacePoint, fap: u8) -> Vec3 {
    let tri = head.meshes[at.mesh].triangles[at.triangle as usize];
    let mut d = Vec3::ZERO;
    for def in fat
        .meshes
        .iter()
        .filter(|d| d.mesh == at.mesh && d.fap == fap)
    {
        for (k, &v) in tri.iter().enumerate() {
            if let Ok(i) = def.vertices.binary_search(&v) {
                d += at.barycentric[k] * def.displacements_of(i)[0];
            }
        }
    }
    d
}
