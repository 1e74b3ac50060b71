//! Plausibility checks on a head's feature points, each naming the point it doubts.
//!
//! A point is *implausible* when the others do not support it: fitted by an affine map from a
//! reference head's points (the bundled Song at load time, the source head when cloning), the
//! others predict it far from where it is. Order along the face's up axis, left/right twins,
//! pupils between their eye's corners and FAPU far from the declared ones are checked too; when
//! one of them fails, the point of the pair the fit supports least is the one named.

use super::{FeaturePoints, Head, Label};
use crate::mpeg4::FapuKind;
use glam::{DMat4, DVec3, DVec4, Vec3};
use std::collections::BTreeMap;

/// How far (in ES0) the affine fit of the other points may predict a point from where it is.
/// NOTE: two real faces differ from an affine image of each other by up to a quarter of ES0
/// (measured: ICT-FaceKit and the Surrey model against Song stay under 0.25); a point half an
/// eye separation away from where its neighbours put it is misplaced, not a different face.
pub const AFFINE_LIMIT_ES0: f32 = 0.5;

/// Snapping farther than this (in ES0) is warned about. NOTE: 10 % of the eye separation is
/// where the 300-W landmark benchmark counts a detection as failed (normalised error 0.08-0.1
/// of the inter-ocular distance), so a point snapped farther was not where its file said.
pub const SNAP_LIMIT_ES0: f32 = 0.1;

/// Left twins (the face's left, +x) and their right twins, as the MPEG-4 table describes
/// them (3.7 and 3.12 the outer eye corners, 3.11 and 3.8 the inner ones).
pub const TWINS: [(&str, &str); 32] = [
    ("2.4", "2.5"),
    ("2.6", "2.7"),
    ("2.8", "2.9"),
    ("2.11", "2.12"),
    ("2.13", "2.14"),
    ("3.1", "3.2"),
    ("3.3", "3.4"),
    ("3.5", "3.6"),
    ("3.7", "3.12"),
    ("3.11", "3.8"),
    ("3.9", "3.10"),
    ("3.13", "3.14"),
    ("4.1", "4.2"),
    ("4.3", "4.4"),
    ("4.5", "4.6"),
    ("5.1", "5.2"),
    ("5.3", "5.4"),
    ("6.3", "6.4"),
    ("8.3", "8.4"),
    ("8.5", "8.6"),
    ("8.7", "8.8"),
    ("8.10", "8.9"),
    ("9.1", "9.2"),
    ("9.5", "9.4"),
    ("9.7", "9.6"),
    ("9.13", "9.14"),
    ("10.1", "10.2"),
    ("10.3", "10.4"),
    ("10.5", "10.6"),
    ("10.7", "10.8"),
    ("10.9", "10.10"),
    ("11.3", "11.2"),
];

/// One finding: a message, and the points it doubts (dropped when cloning), if any.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    pub implausible: Vec<Label>,
    pub message: String,
}

/// What [`check_points`] found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointChecks {
    pub findings: Vec<Finding>,
}

impl PointChecks {
    /// The points found implausible, each once.
    pub fn implausible(&self) -> Vec<Label> {
        let mut out: Vec<Label> = self
            .findings
            .iter()
            .flat_map(|f| f.implausible.iter().copied())
            .collect();
        out.sort();
        out.dedup();
        out
    }

    pub fn warnings(&self) -> Vec<String> {
        self.findings.iter().map(|f| f.message.clone()).collect()
    }
}

/// Checks `fps` on `head`; `reference` holds another head's points (head frame) to fit an
/// affine map from, `None` to skip the fit (pairs out of order then name both points).
pub fn check_points(
    head: &Head,
    fps: &FeaturePoints,
    reference: Option<&BTreeMap<Label, Vec3>>,
) -> PointChecks {
    let at: BTreeMap<Label, Vec3> = fps
        .points
        .iter()
        .map(|(l, sp)| (*l, sp.position(head)))
        .collect();
    let get = |s: &str| Label::parse(s).and_then(|l| at.get(&l).copied());
    let es0 = es0_of(fps, &at, head);
    let mut out = PointChecks::default();
    let src = &fps.source;

    // Points far from every surface (snapped far).
    for (l, d) in &fps.snapped {
        if *d > SNAP_LIMIT_ES0 * es0 {
            out.findings.push(Finding {
                implausible: Vec::new(),
                message: format!(
                    "{src}: feature point {l} was {d:.3} units ({:.0} % of ES0) off its part of the surface and was snapped onto it (more than {:.0} % of ES0 is more than landmark placement errs)",
                    100.0 * d / es0,
                    100.0 * SNAP_LIMIT_ES0
                ),
            });
        }
    }

    // The affine fit: a residual per point, large for the ones the others do not support.
    let residual = reference
        .map(|r| affine_residuals(r, &at, es0))
        .unwrap_or_default();
    for (l, r) in &residual {
        if *r > AFFINE_LIMIT_ES0 {
            out.findings.push(Finding {
                implausible: vec![*l],
                message: format!(
                    "{src}: feature point {l} looks misplaced: the other points put it {r:.2} ES0 from where it is"
                ),
            });
        }
    }
    let doubt = |a: &str, b: &str| -> Option<Label> {
        let (la, lb) = (Label::parse(a)?, Label::parse(b)?);
        let (ra, rb) = (residual.get(&la)?, residual.get(&lb)?);
        // The one the fit supports clearly less; neither when both fit alike, or both well
        // (a tenth of ES0 is well within how faces differ).
        if ra.max(*rb) < 0.1 {
            None
        } else if ra > &(2.0 * rb) {
            Some(la)
        } else if rb > &(2.0 * ra) {
            Some(lb)
        } else {
            None
        }
    };
    // A pair that breaks a rule: the one the fit blames is implausible; when it blames neither,
    // `both` says whether both are (swapped twins) or neither (an order within tolerance of
    // what faces do).
    let pair = |a: &str, b: &str, what: String, both: bool| {
        let (implausible, blame) = match doubt(a, b) {
            Some(l) => (
                vec![l],
                format!("{l} is the one its neighbours do not support"),
            ),
            None if both => (
                [a, b].iter().filter_map(|l| Label::parse(l)).collect(),
                "neither is supported more than the other".to_string(),
            ),
            None => (Vec::new(), format!("{a} or {b} is misplaced")),
        };
        Finding {
            implausible,
            message: format!("{src}: feature points {a} and {b}: {what}; {blame}"),
        }
    };

    // Order along the face's up axis, as the eyes and the mouth give it (the points the fit
    // supports).
    let supported = |l: &str| {
        Label::parse(l).is_some_and(|l| residual.get(&l).is_none_or(|r| *r <= AFFINE_LIMIT_ES0))
    };
    let mean = |labels: &[&str]| -> Option<Vec3> {
        let p: Vec<Vec3> = labels
            .iter()
            .filter(|l| supported(l))
            .filter_map(|l| get(l))
            .collect();
        (!p.is_empty()).then(|| p.iter().sum::<Vec3>() / p.len() as f32)
    };
    let eyes = mean(&["3.5", "3.6"]).or_else(|| mean(&["3.1", "3.2", "3.3", "3.4"]));
    let mouth = mean(&["2.2", "2.3", "8.1", "8.2", "8.3", "8.4", "2.4", "2.5"]);
    let up = match (eyes, mouth) {
        (Some(e), Some(m)) if e.distance(m) > 0.0 => (e - m).normalize(),
        _ => Vec3::Y,
    };
    // NOTE: lips that touch may cross by a little; 5 % of ES0 is a lip's thickness at most.
    // Everything else must keep its order up to rounding (1 % of ES0).
    let order: [(&str, &str, f32); 16] = [
        ("4.1", "3.1", 0.01),
        ("4.3", "3.1", 0.01),
        ("4.5", "3.1", 0.01),
        ("4.2", "3.2", 0.01),
        ("4.4", "3.2", 0.01),
        ("4.6", "3.2", 0.01),
        ("3.1", "3.3", 0.01),
        ("3.2", "3.4", 0.01),
        ("3.5", "9.3", 0.01),
        ("3.6", "9.3", 0.01),
        ("9.15", "8.1", 0.01),
        ("8.1", "2.2", 0.01),
        ("2.2", "2.3", 0.05),
        ("2.3", "2.1", 0.01),
        ("8.2", "2.1", 0.01),
        ("9.3", "8.1", 0.01),
    ];
    for (a, b, tol) in order {
        if let (Some(pa), Some(pb)) = (get(a), get(b)) {
            let drop = (pb - pa).dot(up);
            if drop > tol * es0 {
                let what = format!(
                    "{a} should lie above {b} but is {:.2} ES0 below it",
                    drop / es0
                );
                out.findings.push(pair(a, b, what, false));
            }
        }
    }
    // Left twins at +x of their right twins.
    for (left, right) in TWINS {
        if let (Some(l), Some(r)) = (get(left), get(right))
            && l.x <= r.x
        {
            let what = format!(
                "the face's left point {left} (x = {:.3}) is not left (+x) of {right} (x = {:.3})",
                l.x, r.x
            );
            out.findings.push(pair(left, right, what, true));
        }
    }
    // Pupils between their eye's corners (5 % of ES0 of slack for a pupil on a corner).
    for (pupil, c1, c2) in [("3.5", "3.7", "3.11"), ("3.6", "3.8", "3.12")] {
        if let (Some(p), Some(a), Some(b)) = (get(pupil), get(c1), get(c2)) {
            let slack = 0.05 * es0;
            if p.x < a.x.min(b.x) - slack || p.x > a.x.max(b.x) + slack {
                let what = format!(
                    "pupil {pupil} (x = {:.3}) is not between its eye's corners {c1} and {c2} (x = {:.3}, {:.3})",
                    p.x, a.x, b.x
                );
                let corner = doubt(pupil, c1).or_else(|| doubt(pupil, c2));
                out.findings.push(Finding {
                    implausible: vec![corner.unwrap_or(Label::parse(pupil).expect("a label"))],
                    message: format!(
                        "{src}: {what}; {} is the one its neighbours do not support",
                        corner.map_or(pupil.to_string(), |l| l.to_string())
                    ),
                });
            }
        }
    }
    // FAPU from the points far from the declared ones.
    if let Some(declared) = fps.declared_fapu {
        for kind in FapuKind::DISTANCES {
            let (a, b, axis) = kind.defining_points().expect("a distance unit");
            let (Some(pa), Some(pb)) = (get(a), get(b)) else {
                continue;
            };
            let computed = pa[axis] - pb[axis];
            let d = declared.get(kind) * 1024.0;
            let ratio = computed / d;
            if !(0.5..=2.0).contains(&ratio) {
                let what = format!(
                    "they give {}0 = {computed:.4}, {ratio:.1}× the declared {d:.4}",
                    kind.name()
                );
                out.findings.push(pair(a, b, what, false));
            }
        }
    }
    out
}

/// ES0 for tolerances: declared, else from the pupils, else a fifth of the head's size.
fn es0_of(fps: &FeaturePoints, at: &BTreeMap<Label, Vec3>, head: &Head) -> f32 {
    let pupils = |s: &str| Label::parse(s).and_then(|l| at.get(&l));
    let from_points = match (pupils("3.5"), pupils("3.6")) {
        (Some(l), Some(r)) => Some(l.distance(*r)),
        _ => None,
    };
    let es0 = fps
        .declared_fapu
        .map(|f| f.es * 1024.0)
        .or(from_points)
        .unwrap_or(0.2 * head.diagonal());
    es0.max(f32::MIN_POSITIVE)
}

/// Leave-one-out residual of each point shared with `reference`, in ES0: the distance from
/// where the affine map fitted to the others (reference → these points) puts it. Points that
/// are clearly off are left out of the others' fits one by one, the worst first, so one bad
/// point does not make its neighbours look bad.
fn affine_residuals(
    reference: &BTreeMap<Label, Vec3>,
    at: &BTreeMap<Label, Vec3>,
    es0: f32,
) -> BTreeMap<Label, f32> {
    let shared: Vec<(Label, DVec3, DVec3)> = at
        .iter()
        .filter_map(|(l, t)| Some((*l, reference.get(l)?.as_dvec3(), t.as_dvec3())))
        .collect();
    // 12 unknowns: fewer than 8 points leave too little to judge one by the others.
    if shared.len() < 8 {
        return BTreeMap::new();
    }
    let mut out_of_fit = vec![false; shared.len()];
    let loo = |out_of_fit: &[bool]| -> Vec<f32> {
        (0..shared.len())
            .map(|i| {
                let fit: Vec<(DVec3, DVec3)> = shared
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != i && !out_of_fit[*j])
                    .map(|(_, (_, s, t))| (*s, *t))
                    .collect();
                fit_affine(&fit).map_or(0.0, |a| {
                    (a(shared[i].1).distance(shared[i].2) / es0 as f64) as f32
                })
            })
            .collect()
    };
    let mut r = loo(&out_of_fit);
    // At most a quarter of the points can be the odd ones out.
    for _ in 0..shared.len() / 4 {
        let worst = (0..shared.len())
            .filter(|&i| !out_of_fit[i])
            .max_by(|&a, &b| r[a].total_cmp(&r[b]));
        match worst {
            Some(w) if r[w] > AFFINE_LIMIT_ES0 => {
                out_of_fit[w] = true;
                r = loo(&out_of_fit);
            }
            _ => break,
        }
    }
    shared.iter().zip(r).map(|((l, _, _), r)| (*l, r)).collect()
}

/// Least-squares affine map through `pairs` (s → t); `None` when they are too few or flat.
fn fit_affine(pairs: &[(DVec3, DVec3)]) -> Option<impl Fn(DVec3) -> DVec3> {
    if pairs.len() < 5 {
        return None;
    }
    let mean = pairs.iter().map(|(s, _)| *s).sum::<DVec3>() / pairs.len() as f64;
    // Normal equations AᵀA · X = AᵀT of the rows [s − mean, 1], in f64.
    let (mut ata, mut att) = (DMat4::ZERO, DMat4::ZERO);
    for (s, t) in pairs {
        let row = (*s - mean).extend(1.0);
        ata += DMat4::from_cols(row * row.x, row * row.y, row * row.z, row * row.w);
        att += DMat4::from_cols(row * t.x, row * t.y, row * t.z, DVec4::ZERO);
    }
    // NOTE: relative to the largest entry, a determinant under 1e-12 is a flat (coplanar) set.
    let scale = ata.to_cols_array().iter().fold(0f64, |m, v| m.max(v.abs()));
    if ata.determinant().abs() <= 1e-12 * scale.powi(4) {
        return None;
    }
    // Column k of X = (AᵀA)⁻¹ AᵀT maps [q, 1] to coordinate k of t.
    let x = ata.inverse() * att;
    Some(move |s: DVec3| {
        let row = (s - mean).extend(1.0);
        DVec3::new(x.x_axis.dot(row), x.y_axis.dot(row), x.z_axis.dot(row))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::head::{Mesh, SurfacePoint};

    /// A face of points at their own vertices, from label → position.
    fn face(points: &[(&str, [f32; 3])]) -> (Head, FeaturePoints) {
        let positions: Vec<Vec3> = points.iter().map(|(_, p)| Vec3::from(*p)).collect();
        let n = positions.len() as u32;
        let triangles = (0..n).map(|i| [i, (i + 1) % n, (i + 2) % n]).collect();
        let head = Head {
            source: "t".into(),
            meshes: vec![Mesh::new("skin", positions, triangles)],
        };
        let fps = FeaturePoints {
            source: "t.fp.json".into(),
            points: points
                .iter()
                .enumerate()
                .map(|(i, (l, _))| {
                    let sp = SurfacePoint::at_vertex(0, &head.meshes[0], i as u32).unwrap();
                    (Label::parse(l).unwrap(), sp)
                })
                .collect(),
            anchors: vec![],
            declared_fapu: None,
            snapped: BTreeMap::new(),
        };
        (head, fps)
    }

    const FACE: [(&str, [f32; 3]); 16] = [
        ("4.1", [1.0, 5.0, 1.0]),
        ("4.2", [-1.0, 5.0, 1.0]),
        ("3.1", [3.0, 4.0, 0.5]),
        ("3.2", [-3.0, 4.0, 0.5]),
        ("3.3", [3.0, 3.0, 0.5]),
        ("3.4", [-3.0, 3.0, 0.5]),
        ("3.5", [3.0, 3.5, 0.6]),
        ("3.6", [-3.0, 3.5, 0.6]),
        ("9.3", [0.0, 0.5, 3.0]),
        ("9.15", [0.0, -1.0, 2.0]),
        ("8.1", [0.0, -2.5, 2.2]),
        ("2.2", [0.0, -3.3, 2.0]),
        ("2.3", [0.0, -3.4, 2.0]),
        ("8.3", [2.5, -3.5, 1.0]),
        ("8.4", [-2.5, -3.5, 1.0]),
        ("2.1", [0.0, -7.5, 1.5]),
    ];

    fn reference() -> BTreeMap<Label, Vec3> {
        FACE.iter()
            .map(|(l, p)| (Label::parse(l).unwrap(), Vec3::from(*p)))
            .collect()
    }

    /// Asserts that `label` alone is implausible; the warnings as one text.
    fn only(got: &PointChecks, label: &str) -> String {
        assert_eq!(
            got.implausible(),
            [Label::parse(label).unwrap()],
            "{got:#?}"
        );
        got.warnings().join("\n")
    }

    fn moved(label: &str, to: [f32; 3]) -> Vec<(&'static str, [f32; 3])> {
        FACE.iter()
            .map(|&(l, p)| (l, if l == label { to } else { p }))
            .collect()
    }

    #[test]
    fn a_sane_face_passes_and_an_affine_image_of_it_too() {
        let (head, fps) = face(&FACE);
        assert_eq!(
            check_points(&head, &fps, Some(&reference())),
            PointChecks::default()
        );
        let stretched: Vec<(&str, [f32; 3])> = FACE
            .iter()
            .map(|&(l, p)| (l, [1.3 * p[0], 0.8 * p[1] + 0.1 * p[2], p[2] + 5.0]))
            .collect();
        let (head, fps) = face(&stretched);
        assert_eq!(
            check_points(&head, &fps, Some(&reference())),
            PointChecks::default()
        );
    }

    #[test]
    fn a_lower_lid_far_below_the_eye_is_named_with_its_fapu() {
        let (head, mut fps) = face(&moved("3.3", [3.0, -17.0, 0.5]));
        fps.declared_fapu = Some(crate::mpeg4::Fapu::from_distances(1.0, 6.0, 3.5, 2.0, 5.0));
        let got = check_points(&head, &fps, Some(&reference()));
        let text = only(&got, "3.3");
        assert!(
            text.contains("IRISD0 = 21.0000, 21.0× the declared"),
            "{text}"
        );
        assert!(
            text.contains("3.3 is the one its neighbours do not support"),
            "{text}"
        );
    }

    #[test]
    fn out_of_order_pairs_name_the_unsupported_point_or_both() {
        // 8.1 above 9.15 (the nose bottom): the fit blames 8.1.
        let (head, fps) = face(&moved("8.1", [0.0, 0.0, 2.2]));
        let got = check_points(&head, &fps, Some(&reference()));
        assert_eq!(
            got.implausible(),
            [Label::parse("8.1").unwrap()],
            "{got:#?}"
        );
        assert!(
            got.warnings()
                .iter()
                .any(|w| w.contains("9.15 should lie above 8.1"))
        );
        // Without a reference both are named and neither is dropped.
        let got = check_points(&head, &fps, None);
        assert!(got.implausible().is_empty());
        assert!(
            got.warnings()
                .iter()
                .any(|w| w.contains("9.15 or 8.1 is misplaced")),
            "{got:#?}"
        );
    }

    #[test]
    fn swapped_twins_a_stray_pupil_and_far_snaps_are_reported() {
        let (head, fps) = face(&moved("8.3", [-3.0, -3.5, 1.0]));
        let got = check_points(&head, &fps, Some(&reference()));
        assert!(
            got.implausible().contains(&Label::parse("8.3").unwrap()),
            "{got:#?}"
        );
        assert!(
            got.warnings()
                .iter()
                .any(|w| w.contains("8.3 (x = -3.000) is not left"))
        );

        let mut with_corners = FACE.to_vec();
        with_corners.extend([("3.7", [4.5, 3.4, 0.0]), ("3.11", [1.8, 3.3, 0.4])]);
        with_corners
            .iter_mut()
            .filter(|(l, _)| *l == "3.5")
            .for_each(|p| p.1 = [6.0, 3.5, 0.6]);
        let (head, mut fps) = face(&with_corners);
        fps.snapped.insert(Label::parse("2.1").unwrap(), 2.0);
        let got = check_points(&head, &fps, None);
        let text = only(&got, "3.5");
        assert!(
            text.contains("pupil 3.5 (x = 6.000) is not between"),
            "{text}"
        );
        assert!(text.contains("feature point 2.1 was 2.000 units"), "{text}");
    }
}
