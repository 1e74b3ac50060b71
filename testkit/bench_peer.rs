//! `faplay bench player --peer DIR`: the three.js morph-target player (`DIR/run.sh`, headless
//! Chromium on Mesa llvmpipe) run right after faplay's own table, on the same ICT-FaceKit head
//! at 512² MSAA 4×, and the ratios issue 14 sets goals for.

use super::bench_player::BenchError;
use super::table::BenchReport;
use std::fmt;
use std::path::Path;
use std::process::Command;

/// Goals of issue 14: faplay's cloned ICT head with every FAP active against the peer.
pub const GOAL_OVER_K0: f64 = 1.5;
pub const GOAL_OVER_K66: f64 = 3.0;

/// The peer's frames per second (median of its runs) with no morph targets and with 66.
#[derive(Debug, Clone, PartialEq)]
pub struct PeerResult {
    pub k0_fps: f64,
    pub k66_fps: f64,
    /// The WebGL renderer string the peer reports (which rasteriser it ran on).
    pub renderer: String,
    /// Cores other processes used while the peer ran (its own measure of a noisy machine).
    pub foreign_cores: f64,
}

/// Runs `dir/run.sh --gl llvmpipe --ks 0,66 --runs 1` and reads its results.
pub fn run_peer(dir: &Path) -> Result<PeerResult, BenchError> {
    let script = dir.join("run.sh");
    if !script.is_file() {
        return Err(BenchError::Options(format!(
            "--peer {}: no run.sh there (the three.js peer's folder holds run.sh)",
            dir.display()
        )));
    }
    let out = std::env::temp_dir().join(format!("faplay-peer-{}.json", std::process::id()));
    let status = Command::new("bash")
        .arg(&script)
        .args(["--gl", "llvmpipe", "--ks", "0,66", "--runs", "1", "--out"])
        .arg(&out)
        .status()
        .map_err(|e| BenchError::Options(format!("{}: {e}", script.display())))?;
    if !status.success() {
        return Err(BenchError::Options(format!(
            "{} failed ({status})",
            script.display()
        )));
    }
    let text = std::fs::read_to_string(&out)
        .map_err(|e| BenchError::Options(format!("{}: {e}", out.display())))?;
    let _ = std::fs::remove_file(&out);
    parse_peer(&text).map_err(|e| BenchError::Options(format!("{}: {e}", out.display())))
}

/// The peer's `results.json`: `summary[]` rows with `K` and `fps_median`.
fn parse_peer(text: &str) -> Result<PeerResult, String> {
    let json: serde_json::Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
    let summary = json["summary"].as_array().ok_or("no summary")?;
    let row = |k: u64| {
        summary
            .iter()
            .find(|r| r["K"].as_u64() == Some(k))
            .ok_or(format!("no row for K = {k}"))
    };
    let fps = |k: u64| -> Result<f64, String> {
        row(k)?["fps_median"]
            .as_f64()
            .ok_or(format!("K = {k}: no fps_median"))
    };
    let foreign = summary
        .iter()
        .flat_map(|r| {
            r["foreign_cpu_cores"]
                .as_array()
                .cloned()
                .unwrap_or_default()
        })
        .filter_map(|c| c.as_f64())
        .fold(0.0, f64::max);
    Ok(PeerResult {
        k0_fps: fps(0)?,
        k66_fps: fps(66)?,
        renderer: json["webgl"]["renderer"]
            .as_str()
            .unwrap_or("unknown")
            .to_string(),
        foreign_cores: foreign,
    })
}

/// faplay's cloned ICT head against the peer, from one run.
pub struct PeerComparison<'r> {
    pub report: &'r BenchReport,
    pub peer: PeerResult,
}

impl PeerComparison<'_> {
    /// faplay's ICT head playing the bundled stream (small head turns, so culled for the
    /// bench's camera), frames in flight.
    pub fn joy_fps(&self) -> Option<f64> {
        self.report
            .heads
            .iter()
            .find(|h| h.name.starts_with("ICT-FaceKit") && h.name.ends_with("joy.fap"))
            .map(|h| h.in_flight_fps)
    }

    /// faplay's ICT head with every FAP active, frames in flight (`render`'s own path).
    pub fn faplay_fps(&self) -> Option<f64> {
        self.report
            .heads
            .iter()
            .find(|h| h.name.starts_with("ICT-FaceKit"))
            .map(|h| h.in_flight_fps)
    }
}

impl fmt::Display for PeerComparison<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = &self.peer;
        writeln!(
            f,
            "against three.js (the peer, run right after; ICT-FaceKit 512² MSAA 4×, render + readback):"
        )?;
        writeln!(
            f,
            "  peer renderer: {} (other processes used up to {:.2} cores)",
            p.renderer, p.foreign_cores
        )?;
        writeln!(
            f,
            "  three.js, no morph targets (K = 0)      {:7.1} frames/s",
            p.k0_fps
        )?;
        writeln!(
            f,
            "  three.js, 66 morph targets (K = 66)     {:7.1} frames/s",
            p.k66_fps
        )?;
        let Some(ours) = self.faplay_fps() else {
            return writeln!(f, "  faplay: the ICT head was not measured");
        };
        writeln!(
            f,
            "  faplay, ICT cloned, every FAP active    {ours:7.1} frames/s (frames in flight)"
        )?;
        for (what, peer, goal) in [
            ("K = 0", p.k0_fps, GOAL_OVER_K0),
            ("K = 66", p.k66_fps, GOAL_OVER_K66),
        ] {
            let ratio = ours / peer;
            let verdict = if ratio >= goal { "PASS" } else { "FAIL" };
            writeln!(
                f,
                "  faplay ÷ three.js at {what}: {ratio:.2}× (goal ≥ {goal}×): {verdict}"
            )?;
        }
        if let Some(joy) = self.joy_fps() {
            writeln!(
                f,
                "  (not the goals' case) faplay, ICT cloned, playing joy.fap, culled for its \
                 camera: {joy:.1} frames/s, {:.2}× three.js at K = 0",
                joy / p.k0_fps
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_peers_results_give_its_two_rates() {
        let text = r#"{"webgl": {"renderer": "ANGLE (Mesa, llvmpipe)"},
            "summary": [{"K": 0, "fps_median": 24.1, "foreign_cpu_cores": [0.1]},
                        {"K": 66, "fps_median": 8.3, "foreign_cpu_cores": [0.25]}]}"#;
        let p = parse_peer(text).unwrap();
        assert_eq!((p.k0_fps, p.k66_fps), (24.1, 8.3));
        assert_eq!(p.foreign_cores, 0.25);
        assert!(p.renderer.contains("llvmpipe"));
        assert!(
            parse_peer(r#"{"summary": [{"K": 0, "fps_median": 1}]}"#)
                .unwrap_err()
                .contains("K = 66")
        );
        assert!(parse_peer("not json").is_err());
    }
}
