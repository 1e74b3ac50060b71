//! The second bundled source, made by artists: ICT-FaceKit's generic neutral head (ICT-VGL,
//! MIT; `assets/ict-facekit/`) with FATs from its ARKit expression shapes, each MPEG-4 FAP a
//! combination of shapes ([`ICT_FAPS`]), and its own feature points. Embedded in the binary
//! like Song, so `--source ict` works anywhere.

use super::load_rig::{FatOrigin, Rig, RigError};
use crate::fat::{AmplitudePoint, FapFromShapes, ShapeAmplitude, fat_from_shapes, read_shapes};
use crate::head;

const ICT_OBJ: &str = include_str!("../../assets/ict-facekit/generic_neutral_mesh.obj");
const ICT_POINTS: &str = include_str!("../../assets/ict-facekit/generic_neutral_mesh.obj.fp.json");
/// `examples/pack_ict_shapes.rs` writes it from ICT's `*.delta.gz` shapes.
pub const ICT_SHAPES: &[u8] = include_bytes!("../../assets/ict-facekit/ict_arkit_shapes.bin");

/// Name shown for the bundled ICT head in messages and `info`.
pub const ICT_NAME: &str = "generic_neutral_mesh.obj (ICT-FaceKit, bundled)";

use AmplitudePoint::{Farthest, Other, Own};

const fn fap(
    fap: u8,
    positive: &'static [(&'static str, f32)],
    negative: &'static [(&'static str, f32)],
    point: AmplitudePoint,
) -> FapFromShapes {
    FapFromShapes {
        fap,
        positive,
        negative,
        point,
    }
}

/// ICT's ARKit shapes as MPEG-4 FAPs (`assets/ict-facekit/README.md` gives the reasons, the
/// amplitudes and the FAPs left out). ARKit's `_L` is the face's left, MPEG-4's `l`. Shapes
/// are regional where FAPs are points: each shape goes to the one FAP whose point it moves
/// most, so FAPs a stream sets together do not count a shape twice; a symmetric shape that
/// two FAPs share is split in halves, so both at once play it whole.
pub const ICT_FAPS: [FapFromShapes; 30] = [
    fap(3, &[("jawOpen", 1.0)], &[], Own),
    // The upper lip's middle rises with mouthShrugUpper; no shape lowers it.
    fap(4, &[], &[("mouthShrugUpper", 1.0)], Own),
    // mouthClose raises the lower lip against an open jaw: FAP 3 opens the jaw, not the mouth.
    fap(5, &[("mouthClose", 1.0)], &[], Own),
    fap(6, &[("mouthStretch_L", 1.0)], &[("mouthPucker", 0.5)], Own),
    fap(7, &[("mouthStretch_R", 1.0)], &[("mouthPucker", 0.5)], Own),
    fap(8, &[], &[("mouthUpperUp_L", 1.0)], Own),
    fap(9, &[], &[("mouthUpperUp_R", 1.0)], Own),
    fap(10, &[], &[("mouthLowerDown_L", 1.0)], Own),
    fap(11, &[], &[("mouthLowerDown_R", 1.0)], Own),
    fap(12, &[("mouthSmile_L", 1.0)], &[("mouthFrown_L", 1.0)], Own),
    fap(13, &[("mouthSmile_R", 1.0)], &[("mouthFrown_R", 1.0)], Own),
    fap(14, &[("jawForward", 1.0)], &[], Own),
    // shift_jaw's positive direction is the face's right.
    fap(15, &[("jawRight", 1.0)], &[("jawLeft", 1.0)], Own),
    fap(16, &[("mouthFunnel", 0.5)], &[("mouthRollLower", 1.0)], Own),
    fap(17, &[("mouthFunnel", 0.5)], &[("mouthRollUpper", 1.0)], Own),
    // ICT marks no 2.10 (chin bottom); the chin's 2.1 rises with it.
    fap(18, &[("mouthShrugLower", 1.0)], &[], Other("2.1")),
    fap(19, &[("eyeBlink_L", 1.0)], &[("eyeWide_L", 1.0)], Own),
    fap(20, &[("eyeBlink_R", 1.0)], &[("eyeWide_R", 1.0)], Own),
    fap(21, &[("eyeSquint_L", 1.0)], &[], Own),
    fap(22, &[("eyeSquint_R", 1.0)], &[], Own),
    fap(31, &[("browInnerUp_L", 1.0)], &[], Own),
    fap(32, &[("browInnerUp_R", 1.0)], &[], Own),
    fap(35, &[("browOuterUp_L", 1.0)], &[], Own),
    fap(36, &[("browOuterUp_R", 1.0)], &[], Own),
    // The corrugator: browDown draws the brow in (4.1 towards the nose) and down.
    fap(37, &[("browDown_L", 1.0)], &[], Own),
    fap(38, &[("browDown_R", 1.0)], &[], Own),
    // ICT marks no cheek points 5.x.
    fap(39, &[("cheekPuff_L", 1.0)], &[], Farthest),
    fap(40, &[("cheekPuff_R", 1.0)], &[], Farthest),
    fap(41, &[("cheekRaiser_L", 1.0)], &[], Farthest),
    fap(42, &[("cheekRaiser_R", 1.0)], &[], Farthest),
];
// Eyeballs (23–28) and the head (48–50) turn as rigid parts on the target; the FAPs not listed
// have no shape that plays them (README).

/// Every shape [`ICT_FAPS`] names, once, in order of first use.
pub fn ict_shape_names() -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Vec::new();
    for m in &ICT_FAPS {
        for (name, _) in m.positive.iter().chain(m.negative) {
            if !out.contains(name) {
                out.push(name);
            }
        }
    }
    out
}

/// The ICT head and its own feature points, without tables: the template that automatic
/// placement fits onto a head for the points its landmarks place poorly.
pub fn ict_head_and_points() -> Result<(head::Head, head::FeaturePoints), RigError> {
    let (head, points, _) = load_head_and_points()?;
    Ok((head, points))
}

/// The head, its points snapped onto their parts, and what snapping said.
fn load_head_and_points() -> Result<(head::Head, head::FeaturePoints, Vec<String>), RigError> {
    let no_files = |_: &str| None;
    let head = head::load_obj_str(ICT_OBJ, ICT_NAME, &no_files)?.head;
    let head::LoadedFeaturePoints {
        mut points, given, ..
    } = head::feature_points_from_json(ICT_POINTS, "generic_neutral_mesh.obj.fp.json", &head)?;
    let warnings = super::snap_to_parts(&head, &mut points, &given);
    Ok((head, points, warnings))
}

/// The ICT rig: its head, its own feature points, FATs from [`ICT_FAPS`] in the FAPU its
/// points measure (no rigid parts: as a source only its skin tables are cloned), and each
/// side's amplitude.
pub fn ict() -> Result<(Rig, Vec<ShapeAmplitude>), RigError> {
    let (head, points, mut warnings) = load_head_and_points()?;
    let fapu = points.fapu(&head).map_err(|source| RigError::Fapu {
        head: ICT_NAME.into(),
        source,
    })?;
    let shapes = read_shapes(ICT_SHAPES, "ict_arkit_shapes.bin (bundled)")?;
    let skin = points.skin_mesh(&head);
    let (fat, amplitudes, w) = fat_from_shapes(&head, skin, &shapes, &ICT_FAPS, &points, fapu);
    warnings.extend(w);
    Ok((
        Rig {
            head,
            feature_points: points,
            skin,
            fat,
            fat_origin: FatOrigin::Shapes("ICT-FaceKit's ARKit shapes (bundled)".into()),
            parts: None,
            warnings,
            hidden_backs: None,
            unseen: None,
        },
        amplitudes,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_mapped_fap_is_low_level_and_once() {
        let mut seen = std::collections::BTreeSet::new();
        for m in &ICT_FAPS {
            assert!((3..=68).contains(&m.fap), "{}", m.fap);
            assert!(seen.insert(m.fap), "FAP {} twice", m.fap);
        }
    }
}
