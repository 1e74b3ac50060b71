//! Median relative error per FAP of every ground-truth cloning case with authored points, at
//! several RBF smoothings (`CloneOptions::smoothing`): `cargo run --release --example
//! smoothing_sweep -- [--data DIR]`, DIR holding `ict-facekit/` (without it: no identities).

#[path = "../testkit/mod.rs"]
#[allow(dead_code)]
mod testkit;

use faplay::clone::CloneOptions;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let data = args
        .iter()
        .position(|a| a == "--data")
        .and_then(|i| args.get(i + 1))
        .map(std::path::PathBuf::from);
    let mut cases = testkit::fidelity_cases(&testkit::CloneBenchOptions {
        quick: false,
        ..Default::default()
    })?;
    if let Some(data) = &data {
        cases.extend(testkit::ict_identity_cases(data, false)?);
    }
    let levels = [0.0f32, 0.03, 0.1, 0.3];
    println!("case | {}", levels.map(|s| format!("{s}")).join(" | "));
    let mut sums = vec![0.0f32; levels.len()];
    for case in &cases {
        let row: Vec<f32> = levels
            .iter()
            .map(|&smoothing| {
                let o = CloneOptions {
                    smoothing,
                    ..CloneOptions::default()
                };
                let score = testkit::score_case(case, &o);
                let bleed = score
                    .faps
                    .iter()
                    .filter_map(|f| f.bleed)
                    .fold(0.0f32, f32::max);
                let max = score.faps.iter().map(|f| f.max_pct).fold(0.0f32, f32::max);
                print!(
                    "[{smoothing}: bleed {:.2} % max {max:.2} %] ",
                    100.0 * bleed
                );
                score.median_relative()
            })
            .collect();
        row.iter().zip(&mut sums).for_each(|(r, s)| *s += r);
        println!(
            "{} | {}",
            case.name,
            row.iter()
                .map(|r| format!("{r:.4}"))
                .collect::<Vec<_>>()
                .join(" | ")
        );
    }
    println!(
        "mean | {}",
        sums.iter()
            .map(|s| format!("{:.4}", s / cases.len() as f32))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    Ok(())
}
