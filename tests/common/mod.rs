//! Shared helpers for integration tests: repository paths, a CSV reader, scratch folders.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

pub mod socket_client;

/// A glTF buffer of one unit quad in z = 0: 4 VEC3 positions (0,0 1,0 0,1 1,1), then the 4 VEC2
/// `uvs`, then 6 u16 `indices`, little-endian.
pub fn quad_bin(uvs: [[f32; 2]; 4], indices: [u16; 6]) -> Vec<u8> {
    let positions = [
        [0.0f32, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
    ];
    let mut bin: Vec<u8> = positions
        .iter()
        .flatten()
        .chain(uvs.iter().flatten())
        .flat_map(|x| x.to_le_bytes())
        .collect();
    bin.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    bin
}

/// A `w` × `h` PNG of one colour, as file bytes.
pub fn png(w: u32, h: u32, rgba: [u8; 4]) -> Vec<u8> {
    let img = image::RgbaImage::from_pixel(w, h, image::Rgba(rgba));
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

/// A path inside the repository.
pub fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Rows of a CSV file with a header line, as header → value maps (quoted fields, commas inside).
pub fn read_csv(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().map(split_csv_line);
    let header = lines.next().unwrap();
    lines
        .map(|row| header.iter().cloned().zip(row).collect())
        .collect()
}

fn split_csv_line(line: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// A fresh, empty scratch folder for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("faplay-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The `faplay` binary built for this test run.
pub fn faplay() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_faplay"))
}

/// Runs `faplay args…` and returns (exit code, stdout, stderr), whatever the outcome.
pub fn faplay_output(args: &[&str]) -> (i32, String, String) {
    let out = faplay().args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs `faplay args…`, asserts it succeeded, and
/// returns its standard error.
pub fn faplay_ok(args: &[&str]) -> String {
    let out = faplay().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "faplay {args:?}: {err}");
    err
}

/// Whether `program` is a file in a PATH folder.
pub fn on_path(program: &str) -> bool {
    which(program).is_some()
}

/// Where `program` is on PATH.
pub fn which(program: &str) -> Option<std::path::PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join(program))
        .find(|p| p.is_file())
}

/// Whether a test's external `tool` (ffmpeg, xvfb-run) is there to use. Without it the test is
/// skipped, loudly, on a developer's machine; under CI (`CI` set) that is a failure instead,
/// since scripts/setup installs every such tool.
pub fn require_tool(tool: &str) -> bool {
    if on_path(tool) {
        return true;
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "{tool} is not on PATH, and under CI a test may not skip for it: scripts/setup installs it"
    );
    // Straight to stderr, past the test harness's capture, so the skip shows in a passing run.
    use std::io::Write;
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED: {tool} is not on PATH (scripts/setup installs it); this test did not run"
    );
    false
}

/// The shown values of one frame, zero but for `named` (FAP names as in the MPEG-4 table:
/// `fap_values(&[("open_jaw", 800.0)])`), so tests say which FAP rather than an index.
pub fn fap_values(named: &[(&str, f32)]) -> faplay::fap::FapValues {
    let mut v = [0.0; faplay::mpeg4::NUM_CHANNELS];
    for &(name, value) in named {
        let fap = faplay::mpeg4::fap_by_name(name).unwrap_or_else(|| panic!("no FAP {name:?}"));
        v[fap.number as usize - 1] = value;
    }
    v
}

/// The shipped ICT-FaceKit head, its tables cloned from Song.
pub fn ict_cloned() -> faplay::rig::Rig {
    faplay::rig::load_rig(
        &faplay::rig::RigRequest {
            head: Some(repo("assets/ict-facekit/generic_neutral_mesh.obj")),
            ..Default::default()
        },
        &faplay::progress::no_progress,
    )
    .unwrap()
}

/// A headless GPU for tests (lavapipe on CI); fails with the install hint when there is none.
pub fn gpu() -> faplay::gpu::Gpu {
    faplay::gpu::Gpu::headless().unwrap_or_else(|e| panic!("{e}"))
}

/// A headless GPU whose device asks for `limits(adapter's limits)`: tests lower them to see
/// a head that does not fit.
pub fn gpu_with_limits(limits: impl FnOnce(wgpu::Limits) -> wgpu::Limits) -> faplay::gpu::Gpu {
    let g = gpu();
    let wanted = limits(g.adapter.limits());
    faplay::gpu::Gpu::with_limits(g.instance, g.adapter, wanted).unwrap_or_else(|e| panic!("{e}"))
}

/// Compares `actual` with the golden PNG at `golden`: passes when at most `max_bad_fraction`
/// of pixels differ by more than `channel_tolerance` in any channel. On failure writes
/// `<golden>-actual.png` and `<golden>-difference.png` beside it. A missing golden image is a
/// failure too (with `-actual.png` written); only FAPLAY_BLESS=1 (re)writes golden images.
pub fn assert_golden(
    actual: &image::RgbaImage,
    golden: &Path,
    channel_tolerance: u8,
    max_bad_fraction: f64,
) {
    let stem = golden.with_extension("");
    let actual_path = PathBuf::from(format!("{}-actual.png", stem.display()));
    if std::env::var("FAPLAY_BLESS").is_ok_and(|v| v == "1") {
        actual.save(golden).unwrap();
        eprintln!("FAPLAY_BLESS=1: wrote golden image {}", golden.display());
        return;
    }
    if !golden.exists() {
        actual.save(&actual_path).unwrap();
        panic!(
            "{}: no golden image; wrote {} (look at it, then FAPLAY_BLESS=1 makes it the golden)",
            golden.display(),
            actual_path.display()
        );
    }
    let want = image::open(golden)
        .unwrap_or_else(|e| panic!("{}: {e}", golden.display()))
        .to_rgba8();
    assert_eq!(
        want.dimensions(),
        actual.dimensions(),
        "{}: size",
        golden.display()
    );
    let mut diff = image::RgbaImage::new(want.width(), want.height());
    let mut bad = 0usize;
    for (x, y, a) in actual.enumerate_pixels() {
        let b = want.get_pixel(x, y);
        let d = (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap();
        if d > channel_tolerance {
            bad += 1;
        }
        diff.put_pixel(
            x,
            y,
            image::Rgba([
                d.saturating_mul(4),
                if d > channel_tolerance { 255 } else { 0 },
                0,
                255,
            ]),
        );
    }
    let fraction = bad as f64 / (want.width() * want.height()) as f64;
    if fraction > max_bad_fraction {
        let diff_path = PathBuf::from(format!("{}-difference.png", stem.display()));
        actual.save(&actual_path).unwrap();
        diff.save(&diff_path).unwrap();
        panic!(
            "{}: {:.3} % of pixels differ by more than {channel_tolerance}/255 (allowed {:.3} %); wrote {} and {}",
            golden.display(),
            100.0 * fraction,
            100.0 * max_bad_fraction,
            actual_path.display(),
            diff_path.display()
        );
    }
}

/// Largest motion of a one-mesh head's lower-lip vertices (mesh 0) for an upper-lip FAP at
/// value 300, relative to the motion of that FAP's own point, and that motion. Lower lip: vertices clearly
/// below the line where the lips meet (through 2.5, the middle of 2.2/2.3, and 2.4; margin 2 %
/// of the mouth width) and above the outer lower lip 8.2, inside 80 % of the corners' span, in
/// front of the corners.
pub fn lower_lip_bleed(
    head: &faplay::head::Head,
    fp: &faplay::head::FeaturePoints,
    fat: &faplay::fat::Fat,
    fap: u8,
) -> (f32, f32) {
    let at = |l: &str| fp.position(l, head).unwrap();
    let (lower_out, left, right) = (at("8.2"), at("2.4"), at("2.5"));
    let middle = (at("2.2") + at("2.3")) * 0.5;
    let width = left.x - right.x;
    let line_y = |x: f32| {
        let (a, b) = if x < middle.x {
            (right, middle)
        } else {
            (middle, left)
        };
        a.y + (b.y - a.y) * ((x - a.x) / (b.x - a.x)).clamp(0.0, 1.0)
    };
    let mut v = [0.0; faplay::mpeg4::NUM_CHANNELS];
    v[fap as usize - 1] = 300.0;
    let posed = faplay::fat::pose_once(head, fat, &v);
    let mesh = &head.meshes[0];
    // The upper-lip point this FAP moves (2.2 for FAP 4, 2.6 for 8, 8.1 for 51, ...).
    let label = faplay::mpeg4::fap(fap).unwrap().feature_points[0];
    let up_sp = fp.points[&faplay::head::Label::parse(label).unwrap()];
    let up_motion = up_sp.locate(&posed[0], &mesh.triangles).distance(at(label));
    let mut worst = 0f32;
    let mut count = 0;
    for (i, p) in mesh.positions.iter().enumerate() {
        let lower = (p.x - middle.x).abs() < 0.4 * width
            && p.y < line_y(p.x) - 0.02 * width
            && p.y > lower_out.y
            && p.z > left.z;
        if lower {
            count += 1;
            worst = worst.max(posed[0][i].distance(*p));
        }
    }
    // Surrey's mean has about 60 vertices in this box, ICT-FaceKit more.
    assert!(count > 20, "only {count} lower-lip vertices found");
    (worst / up_motion, up_motion)
}

/// Standard base64 (with padding), for glTF data URIs built in tests.
pub fn base64(data: &[u8]) -> String {
    const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in data.chunks(3) {
        let n = c
            .iter()
            .enumerate()
            .fold(0u32, |n, (i, &b)| n | (b as u32) << (16 - 8 * i));
        for i in 0..4 {
            s.push(if i <= c.len() {
                A[(n >> (18 - 6 * i)) as usize & 63] as char
            } else {
                '='
            });
        }
    }
    s
}

/// `width,height,rate,frames` of the first video stream of `video`, as ffprobe counts them.
pub fn probe_video(video: &Path) -> String {
    let probe = std::process::Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-count_frames",
            "-show_entries",
            "stream=width,height,r_frame_rate,nb_read_frames",
            "-of",
            "csv=p=0",
        ])
        .arg(video)
        .output()
        .expect("ffprobe (installed with ffmpeg by scripts/setup)");
    String::from_utf8_lossy(&probe.stdout).trim().to_string()
}

/// Starts `faplay args…` and returns it with the address it printed after "listening on ";
/// its standard error keeps being drained so it never blocks on a full pipe.
pub fn spawn_listening(args: &[&str]) -> (std::process::Child, std::net::SocketAddr) {
    let mut command = faplay();
    command.args(args);
    spawn_listening_command(command)
}

/// [`spawn_listening`] for a command set up by the caller (its environment, say).
pub fn spawn_listening_command(
    mut command: std::process::Command,
) -> (std::process::Child, std::net::SocketAddr) {
    use std::io::BufRead;
    let mut child = command
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = std::io::BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    loop {
        line.clear();
        assert!(
            err.read_line(&mut line).unwrap() > 0,
            "faplay exited before listening"
        );
        if let Some(rest) = line.strip_prefix("listening on ") {
            let addr = rest.split_whitespace().next().unwrap().parse().unwrap();
            std::thread::spawn(move || for _ in err.lines() {});
            return (child, addr);
        }
    }
}

/// `render STREAM -o file_dir --size 64x64` must have made exactly the `frames` images found in
/// `live_dir`, pixel for pixel.
pub fn assert_same_as_file_render(stream: &Path, live_dir: &Path, file_dir: &Path, frames: usize) {
    faplay_ok(&[
        "render",
        stream.to_str().unwrap(),
        "-o",
        file_dir.to_str().unwrap(),
        "--size",
        "64x64",
    ]);
    assert_eq!(faplay::player::existing_frames(live_dir), frames);
    for k in 0..frames {
        let name = format!("{k:06}.png");
        let a = image::open(live_dir.join(&name)).unwrap().to_rgba8();
        let b = image::open(file_dir.join(&name)).unwrap().to_rgba8();
        assert!(a == b, "{name}: live and file renders differ");
    }
}

/// Waits for `child` to exit and returns its exit code; kills it and fails after `limit`.
pub fn wait_exit(mut child: std::process::Child, limit: std::time::Duration) -> i32 {
    let deadline = std::time::Instant::now() + limit;
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s.code().unwrap_or(-1);
        }
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            panic!("faplay did not stop within {limit:?}");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// Distance between the inner lip midpoints 2.2 and 2.3 of `rig` posed with `values`.
pub fn lip_gap(rig: &faplay::rig::Rig, values: &faplay::fap::FapValues) -> f32 {
    let posed = faplay::fat::pose_once(&rig.head, &rig.fat, values);
    let at = |l: &str| {
        let sp = rig.feature_points.points[&faplay::head::Label::parse(l).unwrap()];
        let mesh = &rig.head.meshes[sp.mesh];
        mesh.head_from_mesh
            .transform_point3(sp.locate(&posed[sp.mesh], &mesh.triangles))
    };
    at("2.2").distance(at("2.3"))
}
