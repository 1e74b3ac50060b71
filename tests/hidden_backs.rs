//! Culling the backs `geometry::hidden_backs` clears (issue 14) leaves what a viewer sees as
//! it was: the culled image against the two-sided one, over views from every side (below
//! included) and poses from rest to a wide-open mouth, on Song (textured, hair cards and brows
//! seen from behind) and ICT-FaceKit cloned from Song (one open skin with mouth socket and
//! eye holes).
use crate::common;

use faplay::fat::FapValues;
use faplay::gpu::{Camera, Culling, HeadPipeline, OffscreenTarget};
use faplay::rig::Rig;

const SIZE: u32 = 160;

/// (yaw, pitch) in degrees: front, both three-quarters and profiles, above, below, behind.
const VIEWS: [(f32, f32); 9] = [
    (0.0, 0.0),
    (35.0, 0.0),
    (-35.0, 0.0),
    (80.0, 0.0),
    (-80.0, 0.0),
    (0.0, 35.0),
    (0.0, -45.0),
    (35.0, -30.0),
    (180.0, 0.0),
];

/// Pixels whose channels differ by more than 8/255 (anti-aliased edges round either way).
fn changed(a: &image::RgbaImage, b: &image::RgbaImage) -> usize {
    a.pixels()
        .zip(b.pixels())
        .filter(|(p, q)| p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > 8))
        .count()
}

/// Rest, joy.fap frames 20 and 35, a smile, the jaw dropped alone, and jaw and lids opened
/// together (neither is one of the poses the test probes; beyond these the cloned lips tear
/// open, and either image shows the tear).
fn poses(rig: &Rig) -> Vec<(String, FapValues)> {
    let frames = joy_frames();
    let opened = |faps: &[(u8, f32)], share: f32| {
        let mut v = [0.0; faplay::mpeg4::NUM_CHANNELS];
        for &(fap, sign) in faps {
            v[fap as usize - 1] = sign * faplay::fat::value_moving(&rig.head, &rig.fat, fap, share);
        }
        v
    };
    let lids = [(3, 1.0), (19, -1.0), (20, -1.0), (21, -1.0), (22, -1.0)];
    vec![
        ("rest".into(), [0.0; faplay::mpeg4::NUM_CHANNELS]),
        ("joy 20".into(), frames[20]),
        ("joy 35".into(), frames[35]),
        (
            "smile".into(),
            common::fap_values(&[("raise_l_cornerlip", 300.0), ("raise_r_cornerlip", 300.0)]),
        ),
        ("jaw dropped".into(), opened(&[(3, 1.0)], 0.06)),
        ("jaw and lids open".into(), opened(&lids, 0.045)),
    ]
}

// NOTE: the bound is 0.25 % of the image (64 of 25,600 pixels): the sampled test misses backs
// seen only through gaps narrower than its directions, a few pixels each. Culling every open
// back instead changed up to 12 % of Song's pixels (its hair), so the bound still catches a
// wrong mask.
const MOST_CHANGED: usize = (SIZE * SIZE) as usize / 400;

/// Culling `rig`'s hidden backs culls more than `least_share` of its triangles and changes at
/// most [`MOST_CHANGED`] pixels in any view and pose.
fn assert_culling_keeps_the_image(mut rig: Rig, name: &str, least_share: f64) {
    let gpu = common::gpu();
    let two_sided = HeadPipeline::offscreen(&gpu, &rig.head, &rig.fat).unwrap();
    faplay::rig::find_hidden_backs(&mut rig, None, &faplay::progress::no_progress);
    let backs = rig.hidden_backs.as_deref();
    let culled = HeadPipeline::offscreen_culling(&gpu, &rig.head, &rig.fat, backs).unwrap();
    let culled_count = backs.unwrap().iter().flatten().filter(|&&h| h).count();
    let share = culled_count as f64 / rig.head.triangle_count() as f64;
    let target = OffscreenTarget::new(&gpu, SIZE, SIZE);
    let (mut worst, mut at) = (0, String::new());
    for (pose, values) in poses(&rig) {
        for (yaw, pitch) in VIEWS {
            let mut camera = Camera::framing(&rig.head, Some(&rig.feature_points));
            camera.yaw_deg = yaw;
            camera.pitch_deg = pitch;
            let draw = |p: &HeadPipeline| {
                p.render_image(&gpu, &target, &rig.fat, &values, &camera, [0.1, 0.1, 0.1])
                    .unwrap()
            };
            let n = changed(&draw(&two_sided), &draw(&culled));
            if n > worst {
                (worst, at) = (n, format!("{pose}, yaw {yaw}°, pitch {pitch}°"));
            }
        }
    }
    let percent = 100.0 * share;
    eprintln!("{name}: {percent:.0} % culled; at most {worst} pixels changed ({at})");
    assert!(
        share > least_share,
        "only {percent:.0} % of {name}'s triangles culled"
    );
    assert!(
        worst <= MOST_CHANGED,
        "{name}: {worst} pixels changed at {at}"
    );
}

/// joy.fap's frames, resolved as `render` resolves them.
fn joy_frames() -> Vec<FapValues> {
    let stream = faplay::fap::read_fap_file(&common::repo("fap_streams/xface/joy.fap")).unwrap();
    faplay::fap::resolve(&stream.frames, faplay::fap::MaskedPolicy::Hold, false)
}

/// The frame of `frames` that turns the head most about FAP `fap` (48 pitch, 49 yaw, 50 roll).
fn most_turned(frames: &[FapValues], fap: usize) -> FapValues {
    *frames
        .iter()
        .max_by(|a, b| a[fap - 1].abs().total_cmp(&b[fap - 1].abs()))
        .unwrap()
}

/// Culling what one camera never sees while `render` plays joy.fap (its head turns included)
/// culls more than `least_share`, leaves out more than `least_left_out` (the triangles it sees
/// from neither side), and changes at most [`MOST_CHANGED`] pixels from that camera, in the
/// poses of [`poses`] and joy's most turned frames, for three cameras.
fn assert_culling_for_a_view_keeps_the_image(
    mut rig: Rig,
    name: &str,
    least_share: f64,
    least_left_out: f64,
) {
    let gpu = common::gpu();
    let two_sided = HeadPipeline::offscreen(&gpu, &rig.head, &rig.fat).unwrap();
    faplay::rig::find_hidden_backs(&mut rig, None, &faplay::progress::no_progress);
    let anywhere = rig
        .hidden_backs
        .as_ref()
        .unwrap()
        .iter()
        .flatten()
        .filter(|&&h| h)
        .count();
    let mut joy = joy_frames();
    let mut shown = poses(&rig);
    for (fap, turn) in [(48, "pitch"), (49, "yaw"), (50, "roll")] {
        shown.push((format!("joy's largest {turn}"), most_turned(&joy, fap)));
    }
    // And one frame turned further (as the posed goldens are: 8.6° yaw, 4.6° pitch down,
    // 2.9° roll), so a turn applied the wrong way round shows.
    let mut turned = joy[35];
    for (name, value) in [
        ("head_yaw", 15000.0),
        ("head_pitch", -8000.0),
        ("head_roll", 5000.0),
    ] {
        turned[faplay::mpeg4::fap_slot(name).unwrap()] = value;
    }
    joy.push(turned);
    shown.push(("joy 35 turned further".into(), turned));
    let target = OffscreenTarget::new(&gpu, SIZE, SIZE);
    for (yaw, pitch) in [(0.0, 0.0), (35.0, 0.0), (0.0, -45.0)] {
        let mut camera = Camera::framing(&rig.head, Some(&rig.feature_points));
        camera.yaw_deg = yaw;
        camera.pitch_deg = pitch;
        let eyes = faplay::rig::camera_eyes(
            &rig.fat,
            rig.head.meshes.len(),
            camera.eye(),
            camera.target,
            &joy,
        )
        .expect("joy.fap turns the head a few degrees");
        assert!(eyes.len() > 1, "joy's head turns give one eye");
        let extra = faplay::rig::stream_poses(&joy);
        let (backs, _) = faplay::rig::backs_hidden_from_eyes(
            &rig,
            &eyes,
            &extra,
            None,
            &faplay::progress::no_progress,
        );
        let (unseen, _) = faplay::rig::unseen_from_eyes(
            &rig,
            &eyes,
            &extra,
            &backs,
            None,
            &faplay::progress::no_progress,
        );
        let triangles = rig.head.triangle_count() as f64;
        let count = |m: &[Vec<bool>]| m.iter().flatten().filter(|&&h| h).count() as f64;
        let share = count(&backs) / triangles;
        let left_out = count(&unseen) / triangles;
        let culling = Culling {
            hidden_backs: Some(&backs),
            unseen: Some(&unseen),
        };
        let culled = HeadPipeline::offscreen_for(&gpu, &rig.head, &rig.fat, culling).unwrap();
        let (mut worst, mut at) = (0, String::new());
        for (pose, values) in &shown {
            let draw = |p: &HeadPipeline| {
                p.render_image(&gpu, &target, &rig.fat, values, &camera, [0.1, 0.1, 0.1])
                    .unwrap()
            };
            let n = changed(&draw(&two_sided), &draw(&culled));
            if n > worst {
                (worst, at) = (n, pose.clone());
            }
        }
        let percent = 100.0 * share;
        eprintln!(
            "{name} from yaw {yaw}°, pitch {pitch}°: {} eyes, {percent:.0} % culled ({:.0} % \
             from anywhere), {:.0} % left out; at most {worst} pixels changed ({at})",
            eyes.len(),
            100.0 * anywhere as f64 / triangles,
            100.0 * left_out,
        );
        assert!(
            share > least_share,
            "{name} from yaw {yaw}°, pitch {pitch}°: only {percent:.0} % culled"
        );
        assert!(
            left_out > least_left_out,
            "{name} from yaw {yaw}°, pitch {pitch}°: only {:.0} % left out",
            100.0 * left_out
        );
        assert!(
            worst <= MOST_CHANGED,
            "{name} from yaw {yaw}°, pitch {pitch}°: {worst} pixels changed at {at}"
        );
    }
}

#[test]
fn culling_what_one_camera_never_sees_of_song_changes_almost_no_pixel_from_it() {
    let song = faplay::rig::song(Default::default()).unwrap();
    assert_culling_for_a_view_keeps_the_image(song, "Song", 0.7, 0.2);
}

#[test]
fn culling_what_one_camera_never_sees_of_ict_facekit_changes_almost_no_pixel_from_it() {
    assert_culling_for_a_view_keeps_the_image(common::ict_cloned(), "ICT", 0.7, 0.3);
}

#[test]
fn culling_songs_hidden_backs_changes_almost_no_pixel_from_any_side() {
    assert_culling_keeps_the_image(faplay::rig::song(Default::default()).unwrap(), "Song", 0.4);
}

#[test]
fn culling_ict_facekits_hidden_backs_changes_almost_no_pixel_from_any_side() {
    assert_culling_keeps_the_image(common::ict_cloned(), "ICT", 0.5);
}

#[test]
fn render_finds_the_hidden_backs_once_caches_them_by_content_and_two_sided_skips_them() {
    let dir = common::scratch("hidden-backs-cache");
    let cache = dir.join("cache");
    let answers = cache.join("hidden-backs");
    let render = |extra: &[&str], out: &str| {
        let frames = dir.join(out);
        let o = common::faplay()
            .env("FAPLAY_CACHE", &cache)
            .args(["render", "--size", "48x48", "-o", frames.to_str().unwrap()])
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read(frames.join("000000.png")).unwrap()
    };
    let listed = || -> Vec<std::path::PathBuf> {
        let mut files: Vec<_> = std::fs::read_dir(&answers)
            .map(|d| d.map(|e| e.unwrap().path()).collect())
            .unwrap_or_default();
        files.sort();
        files
    };
    let with = |files: &[std::path::PathBuf], suffix: &str| -> Vec<std::path::PathBuf> {
        let f = files
            .iter()
            .filter(|f| f.to_string_lossy().ends_with(suffix));
        f.cloned().collect()
    };
    render(&["--two-sided"], "two-sided");
    assert!(listed().is_empty(), "--two-sided wrote {:?}", listed());
    let first = render(&[], "first");
    let files = listed();
    // One answer for every viewer; for this camera, its backs and what it never sees.
    assert_eq!(files.len(), 3, "{files:?}");
    assert_eq!(with(&files, ".backs").len(), 1, "{files:?}");
    assert_eq!(with(&files, ".view-backs").len(), 1, "{files:?}");
    assert_eq!(with(&files, ".view-unseen").len(), 1, "{files:?}");
    assert_eq!(
        render(&[], "again"),
        first,
        "the cached answers draw the same image"
    );
    assert_eq!(listed(), files);
    // A damaged answer is not trusted: found again and written over.
    for (i, f) in files.iter().enumerate() {
        let answer = std::fs::read(f).unwrap();
        std::fs::write(f, b"not an answer").unwrap();
        let again = render(&[], &format!("repaired-{i}"));
        assert_eq!(again, first, "{}", f.display());
        assert_eq!(std::fs::read(f).unwrap(), answer, "{}", f.display());
    }
    // Another camera is another view-answer beside the first, for the same answer from
    // anywhere.
    render(&["--yaw", "35"], "turned");
    let turned = listed();
    assert_eq!(with(&turned, ".backs").len(), 1, "{turned:?}");
    assert_eq!(with(&turned, ".view-backs").len(), 2, "{turned:?}");
    assert_eq!(with(&turned, ".view-unseen").len(), 2, "{turned:?}");
    // Other tables (Xface 1.0's FAP 19/20) are other poses: a second answer beside the first.
    render(&["--xface", "xface10"], "other-tables");
    assert_eq!(with(&listed(), ".backs").len(), 2, "{:?}", listed());
}
