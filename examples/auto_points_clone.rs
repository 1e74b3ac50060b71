//! Why cloning with automatically placed points is worse than with authored ones, separated
//! into its causes on the cloning benchmark's warped-Song case: points missing (authored
//! points limited to the labels placed) against points misplaced (placed points, the missing
//! ones filled in from the authored). `cargo run --release --features auto-points --example
//! auto_points_clone`.

#[path = "../testkit/mod.rs"]
#[allow(dead_code)]
mod testkit;

use faplay::clone::CloneOptions;
use faplay::head::FeaturePoints;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut cases = testkit::fidelity_cases(&testkit::CloneBenchOptions {
        quick: true,
        ..Default::default()
    })?;
    cases.truncate(1);
    let case = &cases[0];
    let head = &case.target;
    let models = faplay::landmarks::FaceModels::load()?;
    let auto = faplay::rig::auto_feature_points(head, &models)?;
    let authored = &case.target_points;
    let placed = &auto.loaded.points;
    let es0 = authored.fapu(head)?.es * 1024.0;
    println!("case {}: ES0 {es0:.4}", case.name);
    for w in &auto.loaded.warnings {
        println!("  note: {w}");
    }
    for (i, m) in head.meshes.iter().enumerate() {
        println!("  mesh {i}: {} ({} vertices)", m.name, m.positions.len());
    }
    for (label, sp) in &authored.points {
        let at = sp.position(head);
        match placed.points.get(label) {
            Some(p) => {
                let d = p.position(head) - at;
                println!(
                    "  {label:>6}: {:6.1} % ES0  ({:+.3} {:+.3} {:+.3}) mesh {} vs {}",
                    100.0 * d.length() / es0,
                    d.x,
                    d.y,
                    d.z,
                    p.mesh,
                    sp.mesh
                )
            }
            None => println!("  {label:>6}: not placed"),
        }
    }
    for (label, _) in &placed.points {
        if !authored.points.contains_key(label) {
            println!("  {label:>6}: placed, not authored");
        }
    }
    println!("FAPU authored {:?}", authored.fapu(head));
    println!("FAPU placed   {:?}", placed.fapu(head));
    let limited = FeaturePoints {
        points: authored
            .points
            .iter()
            .filter(|(l, _)| placed.points.contains_key(l))
            .map(|(l, p)| (*l, *p))
            .collect(),
        ..authored.clone()
    };
    let mut filled = placed.clone();
    for (l, p) in &authored.points {
        filled.points.entry(*l).or_insert(*p);
    }
    let options = CloneOptions::default();
    for (name, points) in [
        ("authored", authored),
        ("authored, only the labels placed", &limited),
        ("placed", placed),
        ("placed, missing filled from authored", &filled),
    ] {
        let score = testkit::score_clone_with(case, points, &options);
        let worst: Vec<String> = {
            let mut f: Vec<_> = score.faps.iter().collect();
            f.sort_by(|a, b| b.relative.total_cmp(&a.relative));
            f.iter()
                .take(6)
                .map(|f| format!("{}:{:.2}", f.fap, f.relative))
                .collect()
        };
        println!(
            "{name:>40}: median relative {:.3}  {}  worst {}",
            score.median_relative(),
            score.failed.as_deref().unwrap_or(""),
            worst.join(" ")
        );
    }
    for smoothing in [0.001f32, 0.01, 0.03, 0.1, 0.3, 1.0] {
        let o = CloneOptions {
            smoothing,
            ..options
        };
        let a = testkit::score_clone_with(case, authored, &o).median_relative();
        let p = testkit::score_clone_with(case, placed, &o).median_relative();
        println!("  smoothing {smoothing}: authored {a:.3}, placed {p:.3}");
        if smoothing == 0.3 {
            let score = testkit::score_clone_with(case, placed, &o);
            let mut f: Vec<_> = score.faps.iter().collect();
            f.sort_by(|a, b| b.relative.total_cmp(&a.relative));
            for f in f.iter().take(8) {
                println!(
                    "    FAP {:2} {:>22}: relative {:.2} mean {:.2} % max {:.2} % at {}",
                    f.fap,
                    faplay::mpeg4::fap(f.fap).map_or("", |i| i.name),
                    f.relative,
                    f.mean_pct,
                    f.max_pct,
                    f.worst_at
                );
            }
        }
    }
    // Placed points with groups of them authored instead: what snapping a group would gain.
    for (name, group) in [
        (
            "inner lips",
            &["2.2", "2.3", "2.4", "2.5", "2.6", "2.7", "2.8", "2.9"][..],
        ),
        (
            "inner lips + chin",
            &[
                "2.1", "2.2", "2.3", "2.4", "2.5", "2.6", "2.7", "2.8", "2.9", "2.10",
            ][..],
        ),
        (
            "inner + outer lips",
            &[
                "2.2", "2.3", "2.4", "2.5", "2.6", "2.7", "2.8", "2.9", "8.1", "8.2", "8.3", "8.4",
                "8.5", "8.6", "8.7", "8.8",
            ][..],
        ),
        (
            "lips + nose",
            &[
                "2.2", "2.3", "2.4", "2.5", "2.6", "2.7", "2.8", "2.9", "8.1", "8.2", "8.3", "8.4",
                "8.5", "8.6", "8.7", "8.8", "9.1", "9.2", "9.3", "9.15",
            ][..],
        ),
    ] {
        let mut mixed = filled.clone();
        for l in group {
            let l = faplay::head::Label::parse(l).unwrap();
            if let Some(p) = authored.points.get(&l) {
                mixed.points.insert(l, *p);
            }
        }
        let score = testkit::score_clone_with(case, &mixed, &options);
        println!(
            "  placed but {name} authored: median relative {:.3}",
            score.median_relative()
        );
    }
    // Which placed point does the damage: authored points with one of them placed instead.
    let mut damage: Vec<(f32, String)> = Vec::new();
    for (l, p) in &placed.points {
        if !authored.points.contains_key(l) {
            continue;
        }
        let mut one = authored.clone();
        one.points.insert(*l, *p);
        let score = testkit::score_clone_with(case, &one, &options);
        damage.push((score.median_relative(), l.to_string()));
    }
    damage.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (m, l) in damage.iter().take(12) {
        println!("  authored but {l} placed: median relative {m:.3}");
    }
    Ok(())
}
