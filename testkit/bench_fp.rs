//! `faplay bench fp`: automatic feature points against heads whose points are known, and
//! cloning with automatic points against cloning with the authored ones.
//!
//! Truth per case: Song's FDP; the ICT-FaceKit neutral's hand-checked vertex-exact points
//! (`assets/ict-facekit/generic_neutral_mesh.obj.fp.json`), moved onto each ICT identity by
//! vertex index (same topology; the pupils are eyeball vertices, so they move with each
//! identity's eyeballs); the Surrey model's points (`assets/eos-sfm/sfm_shape_3448.fp.json`,
//! surface locations, so they hold for every identity); and stylised versions of these
//! ([`stylise`]: eyes 1.8× larger, nose 0.7×, squashed 0.9× in height), whose truth is the same
//! surface locations on the moved vertices.

use super::{CloneBenchOptions, FidelityCase, score_case, score_clone_with};
use faplay::clone::CloneOptions;
use faplay::head::{FeaturePoints, Head, Label, feature_points_from_json, load_head};
use faplay::landmarks::FaceModels;
use faplay::rig::auto_feature_points;
use glam::Vec3;
use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;
use std::time::{Duration, Instant};

/// Error groups of the report, by MPEG-4 label.
pub const GROUPS: [&str; 5] = ["eyes", "brows", "mouth", "nose", "jaw and chin"];

/// The group of a label (`None`: not scored, e.g. cheeks).
pub fn group_of(label: Label) -> Option<usize> {
    match (label.group, label.index) {
        (3, _) => Some(0),
        (4, _) => Some(1),
        (2, 2..=9) | (8, _) => Some(2),
        (9, _) => Some(3),
        (2, 1) | (2, 10..=14) => Some(4),
        _ => None,
    }
}

/// A head with known points.
pub struct FpCase {
    pub name: String,
    pub truth_name: String,
    pub head: Head,
    pub truth: FeaturePoints,
    pub stylised: bool,
    /// The case is the template's own mesh (an ICT head, or its warp): it shares the
    /// template's topology and annotation, so the template fit is near exact there and says
    /// little about other heads.
    pub template_kin: bool,
}

/// The errors of one case.
#[derive(Debug, Clone)]
pub struct FpCaseReport {
    pub name: String,
    pub truth_name: String,
    pub stylised: bool,
    /// Error per scored label, % of the truth's ES0 (pupil distance).
    pub errors: BTreeMap<Label, f32>,
    /// Model loading + placement.
    pub time: Duration,
    /// Points placed with low confidence.
    pub weak: usize,
    /// `Some(message)` when no face was found or placement failed.
    pub failed: Option<String>,
}

/// Cloning fidelity, automatic vs authored points.
#[derive(Debug, Clone)]
pub struct CloneFpRow {
    pub case: String,
    pub authored: f32,
    pub auto: f32,
}

pub struct FpBenchReport {
    pub cases: Vec<FpCaseReport>,
    pub cloning: Vec<CloneFpRow>,
    pub machine: String,
}

pub(super) fn median(v: &mut [f32]) -> f32 {
    if v.is_empty() {
        return f32::NAN;
    }
    v.sort_by(f32::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Moves every vertex of `head` by a stylising warp built on its points: each eye enlarged
/// 1.8× about the middle of its corners within 0.45 ES0, the nose 0.7× about its tip within
/// 0.5 ES0, then the whole head 0.9× in height about its centre. The radial weight
/// (1 − t²)² keeps the map one-to-one (its radial derivative stays above 0.3).
pub fn stylise(head: &Head, points: &FeaturePoints) -> Option<Head> {
    let at = |s: &str| points.position(s, head);
    let es0 = at("3.5")?.distance(at("3.6")?);
    let bumps = [
        ((at("3.7")? + at("3.11")?) * 0.5, 0.45 * es0, 1.8f32),
        ((at("3.12")? + at("3.8")?) * 0.5, 0.45 * es0, 1.8),
        (at("9.3")?, 0.5 * es0, 0.7),
    ];
    let (lo, hi) = head.bounds()?;
    let centre = (lo + hi) * 0.5;
    let warp = |p: Vec3| {
        let mut q = p;
        for (c, r, s) in bumps {
            let t = p.distance(c) / r;
            if t < 1.0 {
                let w = (1.0 - t * t).powi(2);
                q += (s - 1.0) * w * (p - c);
            }
        }
        Vec3::new(q.x, centre.y + 0.9 * (q.y - centre.y), q.z)
    };
    let mut out = head.clone();
    out.source = format!("{} (stylised)", head.source);
    out.map_positions(warp);
    Some(out)
}

/// Places points on one case and scores them.
pub fn run_fp_case(case: &FpCase) -> FpCaseReport {
    let start = Instant::now();
    let placed = FaceModels::load()
        .map_err(|e| e.to_string())
        .and_then(|m| auto_feature_points(&case.head, &m).map_err(|e| e.to_string()));
    let time = start.elapsed();
    let mut errors = BTreeMap::new();
    let (weak, failed) = match &placed {
        Ok(auto) => {
            let at = |s: &str| case.truth.position(s, &case.head);
            let es0 = at("3.5")
                .zip(at("3.6"))
                .map_or(f32::NAN, |(a, b)| a.distance(b));
            for (label, sp) in &auto.loaded.points.points {
                let Some(truth) = case.truth.points.get(label) else {
                    continue;
                };
                if group_of(*label).is_none() {
                    continue;
                }
                let d = sp.position(&case.head).distance(truth.position(&case.head));
                errors.insert(*label, 100.0 * d / es0);
            }
            (auto.weak.len(), None)
        }
        Err(e) => (0, Some(e.clone())),
    };
    FpCaseReport {
        name: case.name.clone(),
        truth_name: case.truth_name.clone(),
        stylised: case.stylised,
        errors,
        time,
        weak,
        failed,
    }
}

const ICT_HEAD: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/ict-facekit/generic_neutral_mesh.obj"
);
const ICT_POINTS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/ict-facekit/generic_neutral_mesh.obj.fp.json"
);

/// The ICT head at `path` (the neutral or an identity of the same topology) with the neutral's
/// points moved onto it by vertex index.
fn ict_case(path: &Path, name: &str) -> Result<FpCase, String> {
    let mut head = load_head(path).map_err(|e| e.to_string())?.head;
    // The identities' OBJ files name their one mesh differently; the points name the neutral's.
    if head.meshes.len() == 1 {
        head.meshes[0].name = "generic_neutral_mesh".into();
    }
    let text = std::fs::read_to_string(ICT_POINTS).map_err(|e| e.to_string())?;
    let truth = feature_points_from_json(&text, ICT_POINTS, &head)
        .map_err(|e| e.to_string())?
        .points;
    Ok(FpCase {
        name: name.into(),
        truth_name: "ICT points (vertex-exact), moved by vertex index".into(),
        head,
        truth,
        stylised: false,
        template_kin: true,
    })
}

/// The cases: Song, the ICT neutral, ICT identities found under `data` (`ict-facekit/
/// identities/identity00k.obj`), Surrey identities, and a stylised version of each group's
/// first head. `quick`: Song, the ICT neutral and a stylised Song only.
pub fn fp_cases(data: Option<&Path>, quick: bool) -> Result<Vec<FpCase>, String> {
    let mut cases = Vec::new();
    let song = faplay::rig::song(Default::default()).map_err(|e| e.to_string())?;
    cases.push(FpCase {
        name: "Song".into(),
        truth_name: "its Xface FDP".into(),
        head: song.head.clone(),
        truth: song.feature_points.clone(),
        stylised: false,
        template_kin: false,
    });
    cases.push(ict_case(Path::new(ICT_HEAD), "ICT-FaceKit neutral")?);
    if !quick {
        if let Some(dir) = data {
            for k in 1..=6 {
                let p = dir.join(format!("ict-facekit/identities/identity00{k}.obj"));
                if p.exists() {
                    cases.push(ict_case(&p, &format!("ICT identity00{k}"))?);
                }
            }
        }
        let model = super::SfmModel::read(Path::new(SFM_MODEL)).map_err(|e| e.to_string())?;
        for (k, c) in [[1.5f32, -1.0, 0.5], [-1.5, 1.0, 1.0], [0.5, 1.5, -1.5]]
            .iter()
            .enumerate()
        {
            let head = model.head(&model.identity(c)).map_err(|e| e.to_string())?;
            let truth = super::sfm_feature_points(&head).map_err(|e| e.to_string())?;
            cases.push(FpCase {
                name: format!("Surrey identity {} ({c:?} σ)", k + 1),
                truth_name: "Surrey points (surface locations)".into(),
                head,
                truth,
                stylised: false,
                template_kin: false,
            });
        }
    }
    let firsts: Vec<usize> = if quick {
        vec![0]
    } else {
        let mut f = vec![0, 1];
        if let Some(i) = cases.iter().position(|c| c.name.starts_with("Surrey")) {
            f.push(i);
        }
        f
    };
    let stylised: Vec<FpCase> = firsts
        .into_iter()
        .filter_map(|i| {
            let c = &cases[i];
            Some(FpCase {
                name: format!("{} stylised", c.name),
                truth_name: format!("{}, warped", c.truth_name),
                head: stylise(&c.head, &c.truth)?,
                truth: c.truth.clone(),
                stylised: true,
                template_kin: c.template_kin,
            })
        })
        .collect();
    cases.extend(stylised);
    Ok(cases)
}

const SFM_MODEL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/eos-sfm/sfm_shape_3448.bin"
);

/// Cloning fidelity on the cloning benchmark's ground-truth cases: the default interpolator
/// with the case's authored target points, then with points placed automatically on the
/// target.
pub fn clone_with_auto_points(quick: bool) -> Result<Vec<CloneFpRow>, String> {
    let options = CloneOptions::default();
    let mut cases: Vec<FidelityCase> = super::fidelity_cases(&CloneBenchOptions {
        quick,
        ..CloneBenchOptions::default()
    })
    .map_err(|e| e.to_string())?;
    if quick {
        cases.truncate(1);
    }
    let models = FaceModels::load().map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    for case in &cases {
        let authored = score_case(case, &options).median_relative();
        let auto = auto_feature_points(&case.target, &models).map_err(|e| e.to_string())?;
        // As loading a head does with points it placed; scored in the authored points' frame.
        let smoothed = faplay::rig::placed_points_options(options);
        let auto = score_clone_with(case, &auto.loaded.points, &smoothed).median_relative();
        rows.push(CloneFpRow {
            case: case.name.clone(),
            authored,
            auto,
        });
    }
    Ok(rows)
}

/// Runs everything.
pub fn run_fp_bench(data: Option<&Path>, quick: bool) -> Result<FpBenchReport, String> {
    let cases = fp_cases(data, quick)?;
    let reports = cases.iter().map(run_fp_case).collect();
    let cloning = clone_with_auto_points(quick)?;
    Ok(FpBenchReport {
        cases: reports,
        cloning,
        machine: format!("{} ({} cores)", super::cpu_model(), super::core_count()),
    })
}

impl FpBenchReport {
    /// Per group (and "all"): median and maximum error over the human or the stylised cases.
    pub fn group_stats(&self, stylised: bool) -> Vec<(String, f32, f32)> {
        let mut per: Vec<Vec<f32>> = vec![Vec::new(); GROUPS.len()];
        let mut all = Vec::new();
        for c in self.cases.iter().filter(|c| c.stylised == stylised) {
            for (l, e) in &c.errors {
                if let Some(g) = group_of(*l) {
                    per[g].push(*e);
                    all.push(*e);
                }
            }
        }
        let stat = |v: &mut Vec<f32>| {
            let max = v.iter().copied().fold(f32::NAN, f32::max);
            (median(v), max)
        };
        let mut out: Vec<(String, f32, f32)> = GROUPS
            .iter()
            .zip(per.iter_mut())
            .map(|(g, v)| {
                let (m, x) = stat(v);
                (g.to_string(), m, x)
            })
            .collect();
        let (m, x) = stat(&mut all);
        out.push(("all".into(), m, x));
        out
    }
}

impl fmt::Display for FpBenchReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "Automatic feature points ({}):", self.machine)?;
        writeln!(
            f,
            "| case | truth | median % ES0 | max % ES0 (point) | weak | time s |"
        )?;
        writeln!(f, "|---|---|---|---|---|---|")?;
        for c in &self.cases {
            if let Some(e) = &c.failed {
                writeln!(f, "| {} | {} | failed: {e} | | | |", c.name, c.truth_name)?;
                continue;
            }
            let mut v: Vec<f32> = c.errors.values().copied().collect();
            let worst = c.errors.iter().max_by(|a, b| a.1.total_cmp(b.1));
            writeln!(
                f,
                "| {} | {} | {:.1} | {} | {} | {:.2} |",
                c.name,
                c.truth_name,
                median(&mut v),
                worst.map_or("-".into(), |(l, e)| format!("{e:.1} ({l})")),
                c.weak,
                c.time.as_secs_f64()
            )?;
        }
        for (stylised, goal) in [
            (false, "human: all ≤ 4, each group ≤ 8, max ≤ 20"),
            (true, "stylised: all ≤ 8"),
        ] {
            if !self.cases.iter().any(|c| c.stylised == stylised) {
                let which = if stylised { "stylised" } else { "human" };
                writeln!(f, "\nNo {which} heads in this run.")?;
                continue;
            }
            writeln!(
                f,
                "\n{} heads, % of ES0 (goal {goal}):",
                if stylised { "Stylised" } else { "Human" }
            )?;
            writeln!(f, "| group | median | max |")?;
            writeln!(f, "|---|---|---|")?;
            for (g, m, x) in self.group_stats(stylised) {
                writeln!(f, "| {g} | {m:.1} | {x:.1} |")?;
            }
        }
        let times: Vec<f64> = self.cases.iter().map(|c| c.time.as_secs_f64()).collect();
        let worst = times.iter().copied().fold(0.0, f64::max);
        writeln!(
            f,
            "\nTime per head (models loaded each time): max {worst:.2} s (goal < 3 s)"
        )?;
        writeln!(
            f,
            "\nCloning, median relative error per FAP (default interpolator; goal: auto ≤ 1.5 × authored):"
        )?;
        writeln!(f, "| case | authored points | automatic points | ratio |")?;
        writeln!(f, "|---|---|---|---|")?;
        for r in &self.cloning {
            writeln!(
                f,
                "| {} | {:.3} | {:.3} | {:.2} |",
                r.case,
                r.authored,
                r.auto,
                r.auto / r.authored
            )?;
        }
        Ok(())
    }
}
