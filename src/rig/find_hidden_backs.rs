//! Which triangles of a rig the renderer may draw with back faces culled, over the poses that
//! open the face most: from any viewer ([`crate::geometry::hidden_backs`]), or from the one
//! camera of a `render` run at every head turn of its stream
//! ([`crate::geometry::hidden_backs_from_eyes`]). Cached by content: a second load of the same
//! head, tables (and view) reads the answer back.

use super::load_rig::Rig;
use crate::fat::{self, FapValues, Fat};
use crate::geometry::{hidden_backs, hidden_backs_from_eyes};
use crate::head::Head;
use crate::mpeg4::NUM_CHANNELS;
use crate::progress::Progress;
use glam::Vec3;
use std::path::{Path, PathBuf};

/// Bumped when a test (`geometry::hidden_backs`: its directions, its sample points;
/// `geometry::hidden_backs_from_eyes`: its samples, its spacing, what counts as seen) or the
/// poses change, so old answers (`.backs`, `.view-backs`, `.view-unseen`) are not read back.
/// 2: the tests leave out what the renderer does not draw.
const BACKS_VERSION: u32 = 2;

/// Per mesh, `head`'s triangles as the renderer draws them: those of a fully transparent
/// material (alpha 0, e.g. ICT's eye-occlusion and eye-blend shells), which it leaves out,
/// collapsed onto their first corner so they neither hide what lies behind them nor count as
/// seen. Without this ICT's eyeballs were left out: the invisible shells in front of them hid
/// them from the camera's rays.
fn drawn_triangles(head: &Head) -> Vec<Vec<[u32; 3]>> {
    head.meshes
        .iter()
        .map(|mesh| {
            let mut t = mesh.triangles.clone();
            for r in &mesh.material_ranges {
                let invisible = mesh
                    .materials
                    .get(r.material as usize)
                    .is_some_and(|m| m.base_color[3] <= 0.0);
                let end = (r.end as usize).min(t.len());
                if invisible && (r.start as usize) < end {
                    t[r.start as usize..end]
                        .iter_mut()
                        .for_each(|t| *t = [t[0]; 3]);
                }
            }
            t
        })
        .collect()
}

/// The FAPs that open the mouth and the eyes, with the sign that opens them (ISO/IEC 14496-2
/// Annex C: 3 open_jaw down; 4, 8, 9, 51, 55, 56 lower the upper lip, so negative raises it;
/// 5, 10, 11, 52, 57, 58 raise the lower lip, negative lowers it; 6, 7, 53, 54 stretch the
/// corners outward; 19–22 close the lids, negative opens them wide).
const OPENING: [(u8, f32); 21] = [
    (3, 1.0),
    (4, -1.0),
    (5, -1.0),
    (6, 1.0),
    (7, 1.0),
    (8, -1.0),
    (9, -1.0),
    (10, -1.0),
    (11, -1.0),
    (19, -1.0),
    (20, -1.0),
    (21, -1.0),
    (22, -1.0),
    (51, -1.0),
    (52, -1.0),
    (53, 1.0),
    (54, 1.0),
    (55, -1.0),
    (56, -1.0),
    (57, -1.0),
    (58, -1.0),
];

/// Shares of the head's diagonal the opening FAPs move their most-moved vertex by in the
/// probed poses: the bench's strong expression (`fat::TEAR_FRACTION`) and twice it, a mouth
/// wide open. A back is culled only if hidden at rest and in both.
const OPENINGS: [f32; 2] = [fat::TEAR_FRACTION, 2.0 * fat::TEAR_FRACTION];

/// The poses the test runs over: rest, then [`OPENINGS`] (per pose, per mesh, #V by 3, head
/// frame).
pub fn opening_poses(head: &Head, fat: &Fat) -> Vec<Vec<Vec<Vec3>>> {
    let faps = fat.faps();
    let mut poses = vec![head.meshes.iter().map(|m| m.head_positions()).collect()];
    for share in OPENINGS {
        let mut values = [0.0f32; NUM_CHANNELS];
        for (fap, sign) in OPENING.iter().filter(|(f, _)| faps.contains(f)) {
            values[*fap as usize - 1] = sign * fat::value_moving(head, fat, *fap, share);
        }
        if values.iter().any(|&v| v != 0.0) {
            poses.push(fat::pose_once(head, fat, &values));
        }
    }
    poses
}

/// The cache key: the poses' coordinates and the triangles as drawn ([`drawn_triangles`], so
/// a material made transparent or opaque again is tested again). A collision with another
/// head would cull its backs wrongly, so the cached answer also carries each mesh's triangle
/// count, checked on reading.
fn backs_key(poses: &[Vec<Vec<Vec3>>], drawn: &[Vec<[u32; 3]>]) -> u64 {
    let coordinates = poses.iter().flatten().map(|m| bytemuck::cast_slice(m));
    let triangles = drawn.iter().map(|t| bytemuck::cast_slice(t));
    super::content_key::content_key(coordinates.chain(triangles))
}

/// `backs` as bytes: per mesh its triangle count (u32, little-endian), then one bit per
/// triangle, lowest first.
fn to_bytes(backs: &[Vec<bool>]) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend((backs.len() as u32).to_le_bytes());
    for mesh in backs {
        out.extend((mesh.len() as u32).to_le_bytes());
        for chunk in mesh.chunks(8) {
            out.push(
                chunk
                    .iter()
                    .enumerate()
                    .fold(0u8, |b, (i, &h)| b | (u8::from(h) << i)),
            );
        }
    }
    out
}

/// The inverse of [`to_bytes`], `None` unless it matches `head`'s triangle counts exactly.
fn from_bytes(bytes: &[u8], head: &Head) -> Option<Vec<Vec<bool>>> {
    let mut at = 0usize;
    let u32_at = |at: &mut usize| {
        let v = u32::from_le_bytes(bytes.get(*at..*at + 4)?.try_into().ok()?);
        *at += 4;
        Some(v as usize)
    };
    if u32_at(&mut at)? != head.meshes.len() {
        return None;
    }
    let mut backs = Vec::with_capacity(head.meshes.len());
    for m in &head.meshes {
        let n = u32_at(&mut at)?;
        if n != m.triangles.len() {
            return None;
        }
        let bits = bytes.get(at..at + n.div_ceil(8))?;
        at += bits.len();
        backs.push((0..n).map(|i| bits[i / 8] >> (i % 8) & 1 == 1).collect());
    }
    (at == bytes.len()).then_some(backs)
}

/// Where the answer for triangles `drawn` at `poses` lies in `cache_dir`.
fn hidden_backs_path(
    cache_dir: &Path,
    poses: &[Vec<Vec<Vec3>>],
    drawn: &[Vec<[u32; 3]>],
) -> PathBuf {
    let key = backs_key(poses, drawn);
    cache_dir.join(format!("{key:016x}-v{BACKS_VERSION}.backs"))
}

/// Reads the answer at `path`, or finds it with `find` and writes it there; returns it and
/// the warning of a cache that could not be written (the answer then serves this run only).
fn cached_backs(
    path: Option<PathBuf>,
    head: &Head,
    find: impl FnOnce() -> Vec<Vec<bool>>,
) -> (Vec<Vec<bool>>, Vec<String>) {
    if let Some(backs) = path
        .as_ref()
        .and_then(|p| std::fs::read(p).ok())
        .and_then(|b| from_bytes(&b, head))
    {
        return (backs, Vec::new());
    }
    let backs = find();
    let mut messages = Vec::new();
    if let Some(path) = &path {
        let written = path
            .parent()
            .map_or(Ok(()), std::fs::create_dir_all)
            .and_then(|()| crate::io_atomic::write_atomic(path, &to_bytes(&backs)));
        if let Err(e) = written {
            messages.push(format!(
                "could not cache which backs are hidden in {}: {e}",
                path.display()
            ));
        }
    }
    (backs, messages)
}

/// Sets `rig.hidden_backs`: read from `cache_dir` when found before for this head and these
/// tables, else found now (release, two cores: 3.4 s for ICT-FaceKit's 52,220 triangles, 1.6 s
/// for Song's 11,996) and written there. Returns warnings: a cache that could not be written
/// (the answer then serves this run only).
pub fn find_hidden_backs(
    rig: &mut Rig,
    cache_dir: Option<&Path>,
    progress: &dyn Fn(Progress),
) -> Vec<String> {
    let poses = opening_poses(&rig.head, &rig.fat);
    let drawn = drawn_triangles(&rig.head);
    let path = cache_dir.map(|d| hidden_backs_path(d, &poses, &drawn));
    let triangles: Vec<&[[u32; 3]]> = drawn.iter().map(|t| &t[..]).collect();
    let (backs, messages) = cached_backs(path, &rig.head, || {
        hidden_backs(&poses, &triangles, progress)
    });
    rig.hidden_backs = Some(backs);
    // What a camera never sees was found with the backs this replaces.
    rig.unseen = None;
    messages
}

/// The FAPs that turn the whole head (ISO/IEC 14496-2 Annex C: 48 head_pitch, 49 head_yaw,
/// 50 head_roll).
const HEAD_TURNS: [u8; 3] = [48, 49, 50];

/// Eyes closer than this, in degrees as seen from the camera's target, count as one: a back
/// seen from between two of them is at worst a grazing sliver.
// NOTE: joy.fap turns the head by at most 3.6° (roll) and gives 6 eyes at this spacing.
const EYE_SPACING_DEG: f32 = 0.25;

/// More distinct eyes than this and the run turns the head too much for one view's culling to
/// pay (each eye is a ray per candidate triangle per pose).
pub const MOST_EYES: usize = 64;

/// Why a run's camera cannot be culled for: its answer for every viewer stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum NoViewCulling {
    #[error("the stream turns the head to more than {MOST_EYES} views")]
    TooManyViews,
    #[error(
        "the tables' head turn (FAPs 48-50) is not one rigid motion of every mesh applied after \
         all else"
    )]
    NotRigid,
}

/// The camera at `eye` (head frame, looking at `target`) as the unturned head sees it in each
/// frame of `values`: `head_from_turned · eye`, the head turn being the FAT's transforms of
/// FAPs 48–50 ([`HEAD_TURNS`]), merged to one per [`EYE_SPACING_DEG`]. The head turn must be
/// the tables' last transforms and move every mesh alike, with no displacements of its own
/// (a frame is then its unturned pose, turned), and give at most [`MOST_EYES`] eyes.
pub fn camera_eyes(
    fat: &Fat,
    mesh_count: usize,
    eye: Vec3,
    target: Vec3,
    values: &[FapValues],
) -> Result<Vec<Vec3>, NoViewCulling> {
    let is_turn = |fap: u8| HEAD_TURNS.contains(&fap);
    let turns_last = match fat.transforms.iter().position(|t| is_turn(t.fap)) {
        Some(i) => fat.transforms[i..].iter().all(|t| is_turn(t.fap)),
        None => true,
    };
    if !turns_last || fat.meshes.iter().any(|m| is_turn(m.fap)) {
        return Err(NoViewCulling::NotRigid);
    }
    let spacing = EYE_SPACING_DEG.to_radians();
    let mut eyes: Vec<Vec3> = vec![eye];
    for v in values {
        let mut turn = [0.0f32; NUM_CHANNELS];
        for f in HEAD_TURNS {
            turn[f as usize - 1] = v[f as usize - 1];
        }
        if turn.iter().all(|&x| x == 0.0) {
            continue;
        }
        let turned_from_head = fat::mesh_transforms(fat, mesh_count, &turn);
        let first = *turned_from_head.first().ok_or(NoViewCulling::NotRigid)?;
        if turned_from_head.iter().any(|m| *m != first) {
            return Err(NoViewCulling::NotRigid);
        }
        let e = first.inverse().transform_point3(eye);
        if !e.is_finite() {
            return Err(NoViewCulling::NotRigid);
        }
        let far = |k: &Vec3| (*k - target).angle_between(e - target) >= spacing;
        if eyes.iter().all(far) {
            eyes.push(e);
            if eyes.len() > MOST_EYES {
                return Err(NoViewCulling::TooManyViews);
            }
        }
    }
    Ok(eyes)
}

/// How many of a run's frames, those moving the face most ([`strongest_frames`]), join the
/// poses [`backs_hidden_from_eyes`] tests.
// NOTE: the opening poses already span the widest mouth and lids; the stream's own strongest
// frames add what it combines (a smile with an open jaw). Each costs a ray test of the
// remaining candidates.
const STREAM_POSES: usize = 2;

/// The channels a stream's poses are scored and bounded over: every one but FAPs 1 and 2
/// (selectors of a viseme and an expression; what they select moves the face through the
/// other channels) and the head turns (the eyes carry those).
fn moving_channels() -> impl Iterator<Item = usize> {
    (2..NUM_CHANNELS).filter(|&i| !HEAD_TURNS.contains(&(i as u8 + 1)))
}

/// The `n` frames of `values` that move the face most, by the sum of their channels'
/// magnitudes over each FAP's coding range (`mpeg4::CODING_RANGE`; 1 for the head's own
/// viseme and expression weights), head turns left out; first first among equals.
fn strongest_frames(values: &[FapValues], n: usize) -> Vec<FapValues> {
    let range = |i: usize| {
        crate::mpeg4::CODING_RANGE
            .get(i)
            .map_or(1.0, |r| r.max(1.0))
    };
    let strength =
        |v: &FapValues| -> f32 { moving_channels().map(|i| v[i].abs() / range(i)).sum() };
    let mut order: Vec<(usize, f32)> = values.iter().map(strength).enumerate().collect();
    order.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    order
        .iter()
        .filter(|(_, s)| *s > 0.0)
        .take(n)
        .map(|&(i, _)| values[i])
        .collect()
}

/// The frames of a run that [`backs_hidden_from_eyes`] tests besides the opening poses: its
/// [`STREAM_POSES`] strongest frames, then two made-up frames holding every channel at its
/// largest and at its smallest value in the run, so that a shape no strong frame shows (a
/// pucker, a jaw shift, a viseme of the head's own) is tested at its extreme too.
pub fn stream_poses(values: &[FapValues]) -> Vec<FapValues> {
    let mut poses = strongest_frames(values, STREAM_POSES);
    for pick in [f32::max, f32::min] {
        let mut bound = [0.0f32; NUM_CHANNELS];
        for v in values {
            for i in moving_channels() {
                bound[i] = pick(bound[i], v[i]);
            }
        }
        if bound.iter().any(|&x| x != 0.0) && !poses.contains(&bound) {
            poses.push(bound);
        }
    }
    poses
}

/// The poses [`backs_hidden_from_eyes`] tests: [`opening_poses`], then each of `extra` (a
/// stream's frames) with its head turn taken out (the eyes carry it).
fn view_poses(head: &Head, fat: &Fat, extra: &[FapValues]) -> Vec<Vec<Vec<Vec3>>> {
    let mut poses = opening_poses(head, fat);
    for v in extra {
        let mut v = *v;
        for f in HEAD_TURNS {
            v[f as usize - 1] = 0.0;
        }
        poses.push(fat::pose_once(head, fat, &v));
    }
    poses
}

/// Which backs the renderer may cull for a camera at `eyes` ([`camera_eyes`]): the rig's
/// `hidden_backs` (none when unset) plus every back hidden from each eye in
/// [`opening_poses`] and in each of `extra` (the run's [`stream_poses`]). Read from
/// `cache_dir` when found before for this head, these tables, poses and eyes, else found now
/// and written there; returns it with the warnings of [`find_hidden_backs`].
pub fn backs_hidden_from_eyes(
    rig: &Rig,
    eyes: &[Vec3],
    extra: &[FapValues],
    cache_dir: Option<&Path>,
    progress: &dyn Fn(Progress),
) -> (Vec<Vec<bool>>, Vec<String>) {
    let head = &rig.head;
    let poses = view_poses(head, &rig.fat, extra);
    let start = rig.hidden_backs.clone().unwrap_or_else(|| {
        head.meshes
            .iter()
            .map(|m| vec![false; m.triangles.len()])
            .collect()
    });
    let drawn = drawn_triangles(head);
    let path = cache_dir.map(|d| {
        let start_bits = to_bytes(&start);
        let key = super::content_key::content_key([
            backs_key(&poses, &drawn).to_le_bytes().as_slice(),
            bytemuck::cast_slice(eyes),
            &start_bits,
        ]);
        d.join(format!("{key:016x}-v{BACKS_VERSION}.view-backs"))
    });
    let triangles: Vec<&[[u32; 3]]> = drawn.iter().map(|t| &t[..]).collect();
    cached_backs(path, head, || {
        hidden_backs_from_eyes(&poses, &triangles, eyes, start, progress)
    })
}

/// Which triangles a camera at `eyes` never sees from either side, so `render` leaves them
/// out of its draw: those whose back `view_backs` (from [`backs_hidden_from_eyes`], same
/// eyes and `extra`) hides and whose front no eye sees in those poses either
/// (`geometry::hidden_fronts_from_eyes`): the mouth's inside behind closed lips, hair under
/// hair. Cached in `cache_dir` like [`backs_hidden_from_eyes`]; returns it with the warnings
/// of [`find_hidden_backs`].
pub fn unseen_from_eyes(
    rig: &Rig,
    eyes: &[Vec3],
    extra: &[FapValues],
    view_backs: &[Vec<bool>],
    cache_dir: Option<&Path>,
    progress: &dyn Fn(Progress),
) -> (Vec<Vec<bool>>, Vec<String>) {
    let head = &rig.head;
    let poses = view_poses(head, &rig.fat, extra);
    let drawn = drawn_triangles(head);
    let path = cache_dir.map(|d| {
        let key = super::content_key::content_key([
            backs_key(&poses, &drawn).to_le_bytes().as_slice(),
            bytemuck::cast_slice(eyes),
            &to_bytes(view_backs),
        ]);
        d.join(format!("{key:016x}-v{BACKS_VERSION}.view-unseen"))
    });
    let triangles: Vec<&[[u32; 3]]> = drawn.iter().map(|t| &t[..]).collect();
    cached_backs(path, head, || {
        // Only triangles whose back is hidden are asked about: the others are drawn anyway,
        // so they start marked (not tested) and are cleared again below.
        let start: Vec<Vec<bool>> = view_backs
            .iter()
            .map(|m| m.iter().map(|&b| !b).collect())
            .collect();
        let fronts =
            crate::geometry::hidden_fronts_from_eyes(&poses, &triangles, eyes, start, progress);
        fronts
            .iter()
            .zip(view_backs)
            .map(|(f, b)| f.iter().zip(b).map(|(&f, &b)| f && b).collect())
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::head::Mesh;

    fn head(counts: &[usize]) -> Head {
        Head {
            source: "t".into(),
            meshes: counts
                .iter()
                .map(|&n| Mesh::new("m", vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]; n]))
                .collect(),
        }
    }

    #[test]
    fn a_transparent_material_neither_hides_nor_keys_like_an_opaque_one() {
        use crate::head::{Material, MaterialRange};
        let mut h = head(&[3]);
        let mesh = &mut h.meshes[0];
        mesh.materials = vec![Material::default(), Material::default()];
        mesh.material_ranges = vec![
            MaterialRange {
                start: 0,
                end: 1,
                material: 0,
            },
            MaterialRange {
                start: 1,
                end: 9,
                material: 1,
            },
        ];
        let poses = vec![vec![h.meshes[0].positions.clone()]];
        let opaque = backs_key(&poses, &drawn_triangles(&h));
        assert_eq!(drawn_triangles(&h), [vec![[0, 1, 2]; 3]]);
        h.meshes[0].materials[1].base_color[3] = 0.0;
        // Collapsed, past the range's end clamped to the triangles.
        assert_eq!(drawn_triangles(&h), [vec![[0, 1, 2], [0, 0, 0], [0, 0, 0]]]);
        assert_ne!(
            backs_key(&poses, &drawn_triangles(&h)),
            opaque,
            "made transparent: tested again"
        );
    }

    /// Tables with only the head turns (FAPs 48-50) about `pivot`, on `meshes` of two.
    fn turning(pivot: Vec3, meshes: Vec<usize>) -> Fat {
        use crate::fat::{FaceDefTransform, TransformKind};
        let fapu = crate::mpeg4::Fapu {
            irisd: 1.0,
            es: 1.0,
            ens: 1.0,
            mns: 1.0,
            mw: 1.0,
        };
        let transforms = [(50u8, Vec3::Z), (49, Vec3::Y), (48, Vec3::X)]
            .map(|(fap, axis)| FaceDefTransform {
                fap,
                meshes: meshes.clone(),
                kind: TransformKind::Rotation { axis, pivot },
            })
            .to_vec();
        Fat {
            fapu,
            meshes: Vec::new(),
            transforms,
        }
    }

    /// Values with head yaw (FAP 49) at `degrees`.
    fn yaw(degrees: f32) -> FapValues {
        let mut v = [0.0; NUM_CHANNELS];
        v[48] = degrees.to_radians() / crate::mpeg4::AU_RADIANS;
        v
    }

    #[test]
    fn the_camera_moves_against_each_head_turn_once_per_distinct_view() {
        let fat = turning(Vec3::ZERO, vec![0, 1]);
        let (eye, target) = (Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO);
        let eyes = |v: &[FapValues]| camera_eyes(&fat, 2, eye, target, v);
        // No turn: the camera alone.
        assert_eq!(eyes(&[[0.0; NUM_CHANNELS]; 3]), Ok(vec![eye]));
        // The head turned 10° to its left (+y) sees the camera 10° to its right.
        let e = eyes(&[yaw(10.0)]).unwrap();
        assert_eq!(e.len(), 2);
        let expected = Vec3::new(-(10f32.to_radians().sin()), 0.0, 10f32.to_radians().cos());
        assert!(e[1].distance(10.0 * expected) < 1e-3, "{}", e[1]);
        // Turns closer than EYE_SPACING_DEG are one view.
        let near = [yaw(10.0), yaw(10.0 + 0.5 * EYE_SPACING_DEG)];
        assert_eq!(eyes(&near).unwrap().len(), 2);
        // More views than MOST_EYES: none (the answer for every viewer stands).
        let many: Vec<FapValues> = (0..=MOST_EYES).map(|k| yaw(k as f32)).collect();
        assert_eq!(eyes(&many[..MOST_EYES]).map(|e| e.len()), Ok(MOST_EYES));
        assert_eq!(eyes(&many), Err(NoViewCulling::TooManyViews));
        // A turn that moves one mesh and not the other is no rigid view.
        let partial = turning(Vec3::ZERO, vec![0]);
        let not_rigid = Err(NoViewCulling::NotRigid);
        assert_eq!(
            camera_eyes(&partial, 2, eye, target, &[yaw(5.0)]),
            not_rigid
        );
        // Nor one followed by another transform (it would apply after the turn), nor one with
        // displacements of its own: both even before any frame turns the head.
        let mut later = turning(Vec3::ZERO, vec![0, 1]);
        let mut jaw = later.transforms[0].clone();
        jaw.fap = 3;
        later.transforms.push(jaw);
        assert_eq!(camera_eyes(&later, 2, eye, target, &[]), not_rigid);
        let mut displaced = turning(Vec3::ZERO, vec![0, 1]);
        displaced.meshes.push(crate::fat::FaceDefMesh {
            fap: 49,
            mesh: 0,
            interval_borders: Vec::new(),
            vertices: vec![0],
            displacements: vec![Vec3::X],
        });
        assert_eq!(camera_eyes(&displaced, 2, eye, target, &[]), not_rigid);
    }

    #[test]
    fn the_strongest_frames_move_the_face_most_and_head_turns_do_not_count() {
        let mut jaw = [0.0; NUM_CHANNELS];
        jaw[2] = 0.5 * crate::mpeg4::CODING_RANGE[2];
        let mut wide = jaw;
        wide[3] = crate::mpeg4::CODING_RANGE[3];
        let frames = [yaw(40.0), jaw, [0.0; NUM_CHANNELS], wide];
        assert_eq!(strongest_frames(&frames, 1), vec![wide]);
        assert_eq!(
            strongest_frames(&frames, 5),
            vec![wide, jaw],
            "no still frame"
        );
        // A head's own viseme weight counts too.
        let mut viseme = [0.0; NUM_CHANNELS];
        viseme[crate::mpeg4::NUM_FAPS] = 1.0;
        assert_eq!(strongest_frames(&[yaw(40.0), viseme], 1), vec![viseme]);
    }

    #[test]
    fn a_runs_poses_hold_each_shape_at_its_extremes_even_when_no_strong_frame_shows_it() {
        let frame = |pairs: &[(usize, f32)]| {
            let mut v = [0.0; NUM_CHANNELS];
            pairs.iter().for_each(|&(i, x)| v[i] = x);
            v
        };
        // The jaw opens wide twice; a slight pucker (FAP 16, index 15) and a jaw shift to
        // the right (FAP 15, negative) each in one weak frame of their own, one turned.
        let mut pucker = frame(&[(15, 50.0)]);
        pucker[48] = 9000.0;
        let frames = [
            frame(&[(2, 1000.0)]),
            frame(&[(2, 900.0)]),
            pucker,
            frame(&[(14, -30.0)]),
        ];
        let poses = stream_poses(&frames);
        assert_eq!(&poses[..2], &frames[..2], "the two strongest first");
        assert_eq!(
            poses[2],
            frame(&[(2, 1000.0), (15, 50.0)]),
            "largest of each"
        );
        assert_eq!(
            poses[3],
            frame(&[(14, -30.0)]),
            "smallest of each, turns left out"
        );
        assert_eq!(poses.len(), 4);
        assert!(stream_poses(&[[0.0; NUM_CHANNELS]]).is_empty());
    }

    #[test]
    fn the_answer_reads_back_as_written_and_not_for_another_head() {
        let backs = vec![
            (0..13).map(|i| i % 3 == 0).collect::<Vec<_>>(),
            vec![],
            vec![true; 8],
        ];
        let h = head(&[13, 0, 8]);
        assert_eq!(from_bytes(&to_bytes(&backs), &h), Some(backs.clone()));
        assert_eq!(from_bytes(&to_bytes(&backs), &head(&[13, 0, 9])), None);
        assert_eq!(from_bytes(&to_bytes(&backs), &head(&[13, 0])), None);
        let mut long = to_bytes(&backs);
        long.push(0);
        assert_eq!(from_bytes(&long, &h), None, "trailing bytes");
        assert_eq!(from_bytes(&long[..5], &h), None, "cut short");
    }
}
