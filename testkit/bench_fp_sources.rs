//! `faplay bench fp --compare-sources`: where each automatic point should come from. Every
//! case is placed once by the landmark model; then, group by group, that group's points are
//! read off the bundled ICT head fitted onto the case, pinned at the landmark points of every
//! other group (leave one group out). Per label it reports the error of the landmark, of the
//! template and of their midpoint, so the choice in `rig::FROM_TEMPLATE` can be rechecked on
//! any data.

use super::bench_fp::{FpCase, GROUPS, group_of, median};
use faplay::head::Label;
use faplay::landmarks::FaceModels;
use faplay::rig::{FROM_TEMPLATE, landmark_points, points_with_template};
use std::collections::BTreeMap;
use std::fmt;

/// One label's errors (% of the truth's ES0) on one case, by source.
#[derive(Debug, Clone, Copy, Default)]
pub struct SourceErrors {
    pub landmark: Option<f32>,
    pub template: Option<f32>,
    /// Halfway between the two positions, not put back on the surface.
    pub midpoint: Option<f32>,
}

/// Every case's errors per label.
pub struct SourceComparison {
    /// (case name, template kin, errors per label). Kin: the case is the template's mesh.
    pub cases: Vec<(String, bool, BTreeMap<Label, SourceErrors>)>,
    /// Cases whose placement failed, with why.
    pub failed: Vec<(String, String)>,
}

/// Runs the comparison on `cases`.
pub fn compare_sources(cases: &[FpCase]) -> Result<SourceComparison, String> {
    let models = FaceModels::load().map_err(|e| e.to_string())?;
    let (_, template_points) = faplay::rig::ict_head_and_points().map_err(|e| e.to_string())?;
    let mut out = SourceComparison {
        cases: Vec::new(),
        failed: Vec::new(),
    };
    for case in cases {
        let lm = match landmark_points(&case.head, &models) {
            Ok(lm) => lm,
            Err(e) => {
                out.failed.push((case.name.clone(), e.to_string()));
                continue;
            }
        };
        let head = &case.head;
        let Some(es0) = case
            .truth
            .position("3.5", head)
            .zip(case.truth.position("3.6", head))
            .map(|(a, b)| a.distance(b))
        else {
            out.failed
                .push((case.name.clone(), "no pupils in the truth".into()));
            continue;
        };
        let landmarks = points_with_template(head, &lm, &[]).loaded.points;
        let mut template = BTreeMap::new();
        for g in 0..GROUPS.len() {
            let wanted: Vec<Label> = template_points
                .points
                .keys()
                .copied()
                .filter(|l| group_of(*l) == Some(g))
                .collect();
            let fitted = points_with_template(head, &lm, &wanted).loaded.points;
            for l in wanted {
                if let Some(sp) = fitted.points.get(&l) {
                    template.insert(l, sp.position(head));
                }
            }
        }
        let mut errors = BTreeMap::new();
        for (l, t) in case.truth.points.iter() {
            if group_of(*l).is_none() {
                continue;
            }
            let t = t.position(head);
            let lmk = landmarks.position(l.as_str(), head);
            let tpl = template.get(l).copied();
            let err = |p: glam::Vec3| 100.0 * p.distance(t) / es0;
            errors.insert(
                *l,
                SourceErrors {
                    landmark: lmk.map(err),
                    template: tpl.map(err),
                    midpoint: lmk.zip(tpl).map(|(a, b)| err((a + b) * 0.5)),
                },
            );
        }
        out.cases
            .push((case.name.clone(), case.template_kin, errors));
    }
    Ok(out)
}

impl SourceComparison {
    /// Per label over the cases `keep` selects: medians of (landmark, template, midpoint).
    pub fn medians(&self, keep: impl Fn(bool) -> bool) -> BTreeMap<Label, [f32; 3]> {
        let mut per: BTreeMap<Label, [Vec<f32>; 3]> = BTreeMap::new();
        for (_, _, errors) in self.cases.iter().filter(|c| keep(c.1)) {
            for (l, e) in errors {
                let v = per.entry(*l).or_default();
                for (k, x) in [e.landmark, e.template, e.midpoint].into_iter().enumerate() {
                    if let Some(x) = x {
                        v[k].push(x);
                    }
                }
            }
        }
        per.into_iter()
            .map(|(l, mut v)| {
                let m = [median(&mut v[0]), median(&mut v[1]), median(&mut v[2])];
                (l, m)
            })
            .collect()
    }
}

/// The three sources, in the order of every `[f32; 3]` here.
const SOURCES: [&str; 3] = ["landmark", "template", "midpoint"];

/// The source `rig::FROM_TEMPLATE` picks for `label` (an index into [`SOURCES`]).
fn source_now(label: Label) -> usize {
    usize::from(FROM_TEMPLATE.contains(&label.as_str()))
}

/// The source with the lowest of `medians` (NaN: none measured).
fn source_best(medians: [f32; 3]) -> Option<usize> {
    (0..3)
        .filter(|&k| !medians[k].is_nan())
        .min_by(|&a, &b| medians[a].total_cmp(&medians[b]))
}

/// One figure of a table, "-" where there is none (NaN).
fn figure(x: f32) -> String {
    if x.is_nan() {
        "-".to_string()
    } else {
        format!("{x:.1}")
    }
}

impl fmt::Display for SourceComparison {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let judged = self.medians(|kin| !kin);
        let all = self.medians(|_| true);
        let n_judged = self.cases.iter().filter(|c| !c.1).count();
        writeln!(
            f,
            "Where each point should come from: median error, % of ES0, landmark / template \
             (its group left out of the fit's anchors) / midpoint of the two; judged on the {} \
             heads that are not the template's mesh, and on all {}. \"now\": the source \
             `rig::FROM_TEMPLATE` picks.",
            n_judged,
            self.cases.len()
        )?;
        writeln!(
            f,
            "| point | group | now | judged: landmark | template | midpoint | best | all: landmark | template | midpoint |"
        )?;
        writeln!(f, "|---|---|---|---|---|---|---|---|---|---|")?;
        let judged_of = |l: &Label| judged.get(l).copied().unwrap_or([f32::NAN; 3]);
        for (l, a) in &all {
            let j = judged_of(l);
            let best = source_best(j).map_or("-", |k| SOURCES[k]);
            let group = group_of(*l).map_or("-", |g| GROUPS[g]);
            writeln!(
                f,
                "| {l} | {group} | {} | {} | {} | {} | {best} | {} | {} | {} |",
                SOURCES[source_now(*l)],
                figure(j[0]),
                figure(j[1]),
                figure(j[2]),
                figure(a[0]),
                figure(a[1]),
                figure(a[2])
            )?;
        }
        // Where another source looks better, each judged head's own figures: a median of a
        // handful of heads hides whether it wins on all of them or on one.
        let disputed: Vec<Label> = all
            .keys()
            .filter(|l| source_best(judged_of(l)).is_some_and(|b| b != source_now(**l)))
            .copied()
            .collect();
        if !disputed.is_empty() {
            writeln!(
                f,
                "\nPer judged head, where another source has the lower median (landmark / template / midpoint):"
            )?;
            let heads: Vec<_> = self.cases.iter().filter(|c| !c.1).collect();
            write!(f, "| point |")?;
            for (name, _, _) in &heads {
                write!(f, " {name} |")?;
            }
            writeln!(f)?;
            writeln!(f, "|---|{}", "---|".repeat(heads.len()))?;
            let opt = |x: Option<f32>| figure(x.unwrap_or(f32::NAN));
            for l in disputed {
                write!(f, "| {l} |")?;
                for (_, _, errors) in &heads {
                    let e = errors.get(&l).copied().unwrap_or_default();
                    write!(
                        f,
                        " {} / {} / {} |",
                        opt(e.landmark),
                        opt(e.template),
                        opt(e.midpoint)
                    )?;
                }
                writeln!(f)?;
            }
        }
        for (name, why) in &self.failed {
            writeln!(f, "\n{name}: left out: {why}")?;
        }
        Ok(())
    }
}
