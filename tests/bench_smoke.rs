//! `faplay bench player` on lavapipe: the quick preset runs end to end and reports its four
//! heads (Song, Song subdivided, ICT-FaceKit cloned with every FAP active and playing joy.fap)
//! with positive numbers. No timing thresholds: CI machines vary. The full benchmark is
//! `cargo bench --bench full_bench`.
use crate::common;
use crate::testkit;

use testkit::{BenchOptions, run_bench};

#[test]
fn quick_bench_reports_every_head_with_positive_numbers() {
    let gpu = common::gpu();
    let options = BenchOptions::quick();
    let report = run_bench(&gpu, &options).unwrap();
    assert_eq!(report.heads.len(), 4);
    let (song, dense, ict) = (&report.heads[0], &report.heads[1], &report.heads[2]);
    let ict_joy = &report.heads[3];
    // Each is culled for the bench's camera (its frames turn the head to few enough views),
    // beyond what every viewer misses.
    for h in &report.heads {
        let (all, any) = (h.culled_share.unwrap(), h.any_view_share.unwrap());
        assert!(
            all > any && h.view_eyes.unwrap() >= 1,
            "{}: {all} {any}",
            h.name
        );
        assert!(h.any_view_fps.unwrap() > 0.0 && h.view_backs_s.unwrap() > 0.0);
    }
    assert_eq!(ict_joy.vertices, ict.vertices);
    // The cloned ICT head carries tables for its face (every FAP active in its frames).
    assert_eq!(ict.vertices, 26_719);
    assert!(ict.fat_entries > song.fat_entries, "{}", ict.fat_entries);
    assert_eq!(song.vertices, 6379);
    assert!(
        dense.vertices >= options.dense_min_vertices,
        "{}",
        dense.vertices
    );
    assert!(dense.fat_entries > song.fat_entries && song.fat_entries > 0);
    for h in &report.heads {
        let times = [
            h.gpu_deform_ms,
            h.gpu_deform_wall_ms,
            h.frame_ms,
            h.png_ms,
            h.cpu_deform_ms,
            h.cpu_deform_threads_ms,
        ];
        assert!(
            times.iter().all(|t| t.is_finite() && *t > 0.0),
            "{}: {times:?}",
            h.name
        );
        assert!(h.fps() > 0.0 && h.cpu_gpu_ratio() > 0.0);
        assert!(h.render_frames >= 1 && h.render_frames <= options.frames);
    }
    let text = report.to_string();
    println!("{text}");
    for s in [
        gpu.adapter_name().as_str(),
        report.cpu_model.as_str(),
        &song.name,
        &dense.name,
        &ict.name,
        &dense.vertices.to_string(),
    ] {
        assert!(text.contains(s), "{s:?} missing from\n{text}");
    }
}

#[test]
fn bench_talk_reports_speech_per_second_of_wall_time() {
    if !(common::require_tool("festival") && common::require_tool("ffmpeg")) {
        return;
    }
    let out = common::faplay()
        .args(["bench", "talk", "--size", "48x48"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let speed: f64 = text
        .lines()
        .find_map(|l| {
            l.trim()
                .split(" s of speech per second")
                .next()?
                .parse()
                .ok()
        })
        .unwrap_or_else(|| panic!("no speed line in\n{text}"));
    assert!(speed > 0.0, "{text}");
}
