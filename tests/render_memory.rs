//! Memory over a long offscreen render: once warm, the process keeps nothing per image. Alone
//! in its own test binary, so no other test's allocations show in the process's RSS.
mod common;

use faplay::gpu::Camera;
use faplay::player::{OffscreenRenderer, RenderSettings};
use faplay::rig::song;

/// The process's resident set (VmRSS in /proc/self/status), bytes.
fn rss_bytes() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    let kib: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or_else(|| panic!("no VmRSS in /proc/self/status"));
    kib * 1024
}

/// Lavapipe 22.3 (Debian 12, CI's driver) compiled a fragment shader for every material bind
/// while face.wgsl branched on a uniform, and kept each one: about 6 MB per image of the
/// bundled head (README, "Memory of a long render").
#[test]
#[cfg(target_os = "linux")]
fn regression_rss_grew_6_mb_per_image_rendered_on_lavapipe() {
    const SIZE: u32 = 128;
    // RSS is read after N, 2N, 3N and 4N images: the first N fill wgpu's and the driver's
    // pools, and a pool that grows once more later shows in one interval only, where a leak
    // shows in all three.
    const N: usize = 15;
    let gpu = common::gpu();
    let rig = song(Default::default()).unwrap();
    let settings = RenderSettings {
        width: SIZE,
        height: SIZE,
        camera: Camera::framing(&rig.head, Some(&rig.feature_points)),
        background: [0.19, 0.2, 0.23],
    };
    let renderer = OffscreenRenderer::new(&gpu, &rig.head, &rig.fat, None, settings).unwrap();
    // A face that moves, so every image is new work.
    let values = |k: usize| {
        let t = k as f32 * 0.3;
        common::fap_values(&[
            ("open_jaw", 400.0 * t.sin().abs()),
            ("stretch_l_cornerlip", 200.0 * t.cos()),
            ("head_yaw", 10000.0 * (0.7 * t).sin()),
        ])
    };
    let mut rss = Vec::new();
    for k in 0..4 * N {
        renderer.render(&values(k)).unwrap();
        if (k + 1) % N == 0 {
            rss.push(rss_bytes());
        }
    }
    let least = rss
        .windows(2)
        .map(|w| w[1].saturating_sub(w[0]))
        .min()
        .unwrap();
    // Bound: one image's pixels per image, what keeping every returned frame would cost; a
    // flat renderer stays far below it.
    let per_image = least / N as u64;
    let bound = 4 * SIZE as u64 * SIZE as u64;
    let mib: Vec<String> = rss
        .iter()
        .map(|&b| format!("{:.1}", b as f64 / (1024.0 * 1024.0)))
        .collect();
    assert!(
        per_image < bound,
        "RSS after {N}, {}, {} and {} images: {} MiB; at least {} KiB per image, bound {} KiB ({})",
        2 * N,
        3 * N,
        4 * N,
        mib.join(", "),
        per_image / 1024,
        bound / 1024,
        gpu.adapter.get_info().driver_info,
    );
}
