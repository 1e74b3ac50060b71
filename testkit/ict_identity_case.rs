//! Case (d) of `bench clone`: the ICT-FaceKit neutral with its authored shapes as FATs → another
//! person of the ICT model (`SHARED/data/ict-facekit/identities/identity00k.obj`, same topology).
//!
//! The model is linear, so the truth for identity k and shape s is `identity k + (s − neutral)`.
//! The target is re-triangulated (1 → 4, as the warped cases) and its vertices shuffled, so no
//! target vertex is a source vertex and nothing can match by index.
//!
//! Two sets of feature points per identity:
//! - **vertex-exact**: the project's ICT points (`assets/ict-facekit/generic_neutral_mesh.obj.fp.json`)
//!   moved to the identity by their vertex index; the pupils re-derived as that file's README
//!   says (the centre of each eye's six iBUG landmarks, 0.3 units forward, snapped onto the
//!   eyeball);
//! - **from landmarks**: what a landmark tool gives, no hand fix: each eyelid centre 3.1-3.4 the
//!   midpoint of its two iBUG lid landmarks, given as a position and snapped by anatomy
//!   (`snap_to_parts`); every other point is an iBUG landmark vertex already.

use super::subdivide_head::split_ranges;
use super::warp_head::{Origin, retriangulate};
use faplay::head::{ClosestPoint, FeaturePoints, Head, Label, Mesh, SurfacePoint};
use faplay::rig::Rig;
use glam::{Mat4, Vec3};
use std::collections::BTreeMap;
use std::path::Path;

/// One ICT identity as a target.
pub struct IctIdentity {
    pub name: String,
    /// Re-triangulated and shuffled; one mesh, head frame.
    pub head: Head,
    /// Where each new vertex lies on the identity's own (= the neutral's) topology.
    pub origins: Vec<Origin>,
    pub exact: FeaturePoints,
    pub from_landmarks: FeaturePoints,
    /// How far snapping moved each landmark-derived lid point, % of ES0.
    pub lid_snaps: Vec<(Label, f32)>,
}

/// The eyelid centres as iBUG landmark midpoints (0-based iBUG indices,
/// assets/ict-facekit/README.md).
const LID_MIDPOINTS: [(&str, [usize; 2]); 4] = [
    ("3.1", [43, 44]),
    ("3.2", [37, 38]),
    ("3.3", [46, 47]),
    ("3.4", [40, 41]),
];

/// The pupils: the centre of each eye's six landmarks (3.5 the face's left eye, +x).
const PUPILS: [(&str, std::ops::RangeInclusive<usize>); 2] = [("3.5", 42..=47), ("3.6", 36..=41)];

/// NOTE: 0.3 ICT units (cm) forward puts the landmark centre in front of the eyeball, so the
/// nearest eyeball point is the pupil's, as the shipped points were made (README).
const PUPIL_FORWARD: f32 = 0.3;

/// The iBUG landmark vertices of the ICT topology (`vertex_indices.json` →
/// `idx_to_landmark_verts`, 68 entries).
pub fn read_landmark_vertices(data: &Path) -> Result<Vec<u32>, String> {
    let path = data.join("ict-facekit/vertex_indices.json");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let list = v["idx_to_landmark_verts"]
        .as_array()
        .ok_or_else(|| format!("{}: no idx_to_landmark_verts", path.display()))?;
    let out: Vec<u32> = list
        .iter()
        .filter_map(|x| x.as_u64().map(|x| x as u32))
        .collect();
    if out.len() != 68 {
        return Err(format!(
            "{}: idx_to_landmark_verts has {} entries, not 68",
            path.display(),
            out.len()
        ));
    }
    Ok(out)
}

/// SplitMix64 from a fixed seed: reproducible shuffles and jitter.
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    /// A uniformly distributed unit vector.
    pub fn direction(&mut self) -> Vec3 {
        let z = 2.0 * self.uniform() - 1.0;
        let a = std::f32::consts::TAU * self.uniform();
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * a.cos(), r * a.sin(), z)
    }
}

/// Loads identity `k` (1-based) and builds its target; `neutral` is the ICT neutral rig
/// (one mesh) whose points are moved by vertex index.
pub fn ict_identity(
    data: &Path,
    k: usize,
    neutral: &Rig,
    landmarks: &[u32],
) -> Result<IctIdentity, String> {
    let name = format!("identity{k:03}");
    let path = data.join(format!("ict-facekit/identities/{name}.obj"));
    let loaded = faplay::head::load_head(&path).map_err(|e| e.to_string())?;
    let src = &neutral.head.meshes[0];
    let [mesh] = &loaded.head.meshes[..] else {
        return Err(format!("{}: expected one mesh", path.display()));
    };
    if mesh.positions.len() != src.positions.len() || mesh.triangles != src.triangles {
        return Err(format!(
            "{}: not the ICT neutral's topology",
            path.display()
        ));
    }
    let old = mesh.head_positions();
    let (triangles, origins) = retriangulate(old.len(), &mesh.triangles);
    // Shuffle the new vertices (fixed seed), so no index means what it meant on the source.
    let n = origins.len();
    let mut order: Vec<usize> = (0..n).collect();
    let mut rng = SplitMix(0x1C7_0000 + k as u64);
    for i in (1..n).rev() {
        order.swap(i, (rng.next_u64() % (i as u64 + 1)) as usize);
    }
    let mut new_of_old = vec![0u32; n];
    for (new, &o) in order.iter().enumerate() {
        new_of_old[o] = new as u32;
    }
    let origins: Vec<Origin> = order.iter().map(|&o| origins[o]).collect();
    let triangles: Vec<[u32; 3]> = triangles
        .iter()
        .map(|t| t.map(|v| new_of_old[v as usize]))
        .collect();
    let positions = origins.iter().map(|o| o.locate(&old)).collect();
    let mut out_mesh = Mesh::new(mesh.name.clone(), positions, triangles);
    out_mesh.materials = mesh.materials.clone();
    out_mesh.material_ranges = split_ranges(&mesh.material_ranges);
    out_mesh.head_from_mesh = Mat4::IDENTITY;
    let head = Head {
        source: format!("{} (re-triangulated, shuffled)", path.display()),
        meshes: vec![out_mesh],
    };
    let closest = ClosestPoint::new(0, &head.meshes[0]).ok_or("identity without triangles")?;
    let on_target = |p: Vec3| closest.query(p).map(|(sp, _)| sp);
    // The neutral's points at the same place of the identity's (same) topology.
    let moved = |sp: &SurfacePoint| sp.locate(&old, &mesh.triangles);
    let lm = |i: usize| old[landmarks[i] as usize];
    let pupils: BTreeMap<Label, Vec3> = PUPILS
        .iter()
        .filter_map(|(l, range)| {
            let c = range.clone().map(lm).sum::<Vec3>() / 6.0;
            Some((Label::parse(l)?, c + Vec3::Z * PUPIL_FORWARD))
        })
        .collect();
    let mut exact = FeaturePoints {
        source: format!("{} (vertex-exact ICT points)", name),
        points: neutral
            .feature_points
            .points
            .iter()
            .filter(|(l, _)| !pupils.contains_key(l))
            .filter_map(|(l, sp)| Some((*l, on_target(moved(sp))?)))
            .collect(),
        anchors: Vec::new(),
        declared_fapu: None,
        snapped: Default::default(),
    };
    // The pupils snap onto the eyeballs as positions, through the same anatomy snap.
    let place = |points: &mut FeaturePoints, given: &BTreeMap<Label, Vec3>| {
        for (l, &p) in given {
            if let Some(sp) = on_target(p) {
                points.points.insert(*l, sp);
            }
        }
        faplay::rig::snap_to_parts(&head, points, given);
    };
    place(&mut exact, &pupils);
    let mut from_landmarks = exact.clone();
    from_landmarks.source = format!("{name} (iBUG landmark midpoints for 3.1-3.4, snapped)");
    let lids: BTreeMap<Label, Vec3> = LID_MIDPOINTS
        .iter()
        .filter_map(|(l, [a, b])| Some((Label::parse(l)?, (lm(*a) + lm(*b)) * 0.5)))
        .collect();
    let mut given = lids.clone();
    given.extend(pupils.iter().map(|(l, p)| (*l, *p)));
    place(&mut from_landmarks, &given);
    let es0 = exact
        .position("3.5", &head)
        .zip(exact.position("3.6", &head))
        .map_or(1.0, |(a, b)| a.distance(b));
    let lid_snaps = lids
        .keys()
        .filter_map(|l| Some((*l, 100.0 * from_landmarks.snapped.get(l)? / es0)))
        .collect();
    Ok(IctIdentity {
        name,
        head,
        origins,
        exact,
        from_landmarks,
        lid_snaps,
    })
}
