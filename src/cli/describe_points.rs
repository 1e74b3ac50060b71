//! `faplay info`'s report on how far each feature point given as a position was snapped.

use faplay::head::SNAP_LIMIT_ES0;
use faplay::rig::{Part, Rig};
use std::fmt::Write;

/// One line per point given as a position: how far snapping moved it, in model units and in
/// % of ES0 (the FAPU used), and onto which part; `!` marks those beyond the warning limit.
pub fn describe_snapping(rig: &Rig) -> String {
    let snapped = &rig.feature_points.snapped;
    if snapped.is_empty() {
        return String::new();
    }
    let es0 = rig.fat.fapu.es * 1024.0;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "  snapped     {} points given as positions (ES0 {es0:.4}; ! beyond {:.0} % of ES0, warned):",
        snapped.len(),
        100.0 * SNAP_LIMIT_ES0
    );
    let lines: Vec<String> = snapped
        .iter()
        .map(|(l, d)| {
            let pct = 100.0 * d / es0;
            let mark = if *d > SNAP_LIMIT_ES0 * es0 { "!" } else { " " };
            format!(
                "{mark}{l:<5} {d:>8.4} ({pct:>5.1} %) onto {}",
                Part::of(*l).name()
            )
        })
        .collect();
    for chunk in lines.chunks(2) {
        let _ = writeln!(o, "    {}", chunk.join("    "));
    }
    o
}
