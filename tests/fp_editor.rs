//! The feature-point editor (`faplay fp`) on a real X display (Xvfb) driven by synthetic
//! events (xdotool): a click lands the selected point on the triangle the library's own ray
//! cast finds under that pixel, a drag moves a point, and saving asks before it replaces a
//! file, then writes.
use crate::common;

use faplay::editor::{head_to_pixel, pixel_ray};
use faplay::gpu::Camera;
use faplay::head::{Label, RayCaster, SurfacePoint, feature_points_from_json};
use faplay::rig::{RigRequest, load_rig};
use glam::Vec3;
use std::io::{BufRead, BufReader, Read};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

// Wide enough that the face is left of the panel (300 points on the right).
const SIZE: (u32, u32) = (960, 640);
/// The editor's pick radius is 10 px: test pixels stay well clear of every drawn point.
const CLEAR_PX: f32 = 30.0;

/// An Xvfb server on a free display, stopped when dropped.
struct Xvfb {
    child: Child,
    display: String,
}

impl Xvfb {
    fn start() -> Xvfb {
        let mut child = Command::new("Xvfb")
            .args([
                "-displayfd",
                "1",
                "-screen",
                "0",
                "1024x768x24",
                "-nolisten",
                "tcp",
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("start Xvfb");
        // -displayfd writes the display number once the server accepts clients.
        let mut number = String::new();
        let mut out = child.stdout.take().unwrap();
        let mut byte = [0u8];
        while out.read(&mut byte).unwrap_or(0) == 1 && byte[0] != b'\n' {
            number.push(byte[0] as char);
        }
        assert!(!number.trim().is_empty(), "Xvfb gave no display number");
        Xvfb {
            child,
            display: format!(":{}", number.trim()),
        }
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn xdotool(display: &str, args: &[&str]) -> String {
    let out = Command::new("xdotool")
        .args(args)
        .env("DISPLAY", display)
        .output()
        .expect("run xdotool");
    assert!(
        out.status.success(),
        "xdotool {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Waits for a line of the editor's stderr containing `what`; returns it.
fn wait_for(
    lines: &Receiver<String>,
    what: &str,
    limit: Duration,
    seen: &mut Vec<String>,
) -> String {
    let deadline = Instant::now() + limit;
    while let Some(left) = deadline.checked_duration_since(Instant::now()) {
        match lines.recv_timeout(left) {
            Ok(line) => {
                seen.push(line.clone());
                if line.contains(what) {
                    return line;
                }
            }
            Err(_) => break,
        }
    }
    panic!(
        "the editor never said {what:?}; it said:\n{}",
        seen.join("\n")
    );
}

/// A pixel of the face, away from every drawn point, with the library's ray-cast hit there.
fn clear_pixel(
    camera: &Camera,
    drawn: &[(f32, f32)],
    caster: &RayCaster,
    around: Vec3,
    reach: f32,
    avoid: &[(f32, f32)],
) -> ((i32, i32), SurfacePoint) {
    for i in 0..64 {
        let a = i as f32 * 2.399; // golden-angle spiral
        let r = reach * (i as f32 / 64.0).sqrt();
        let p = around + Vec3::new(r * a.cos(), r * a.sin(), 0.0);
        let Some((x, y)) = head_to_pixel(camera, SIZE, p) else {
            continue;
        };
        let (x, y) = (x.round(), y.round());
        // Left of the panel (300 points wide on the right).
        if x > SIZE.0 as f32 - 320.0 || x < 10.0 || y < 10.0 || y > SIZE.1 as f32 - 10.0 {
            continue;
        }
        let far = |q: &(f32, f32)| ((q.0 - x).powi(2) + (q.1 - y).powi(2)).sqrt() > CLEAR_PX;
        if !drawn.iter().chain(avoid).all(far) {
            continue;
        }
        let (o, d) = pixel_ray(camera, SIZE, (x, y));
        if let Some((sp, _)) = caster.cast(o, d) {
            return ((x as i32, y as i32), sp);
        }
    }
    panic!("no clear pixel on the face near {around}");
}

#[test]
fn a_click_places_the_point_on_the_triangle_under_the_pixel_a_drag_moves_one_and_saving_asks_then_writes()
 {
    if !common::require_tool("Xvfb") || !common::require_tool("xdotool") {
        return;
    }
    let head_path = common::repo("assets/ict-facekit/generic_neutral_mesh.obj");
    // The editor loads the head the way every command does; so does the test, for its camera.
    let rig = load_rig(
        &RigRequest {
            head: Some(head_path.clone()),
            neutral_without_points: true,
            ..Default::default()
        },
        &faplay::progress::no_progress,
    )
    .unwrap();
    let mut camera = Camera::framing(&rig.head, Some(&rig.feature_points));
    camera.yaw_deg = 0.0;
    camera.pitch_deg = 0.0;
    let caster = RayCaster::new(&rig.head);
    let at = |l: &str| rig.feature_points.points[&Label::parse(l).unwrap()];
    let drawn: Vec<(f32, f32)> = rig
        .feature_points
        .points
        .values()
        .filter_map(|sp| head_to_pixel(&camera, SIZE, sp.position(&rig.head)))
        .collect();
    let es0 = rig.feature_points.fapu(&rig.head).unwrap().es * 1024.0;
    // A: on the right cheek, where 2.1 (the first point of the MPEG-4 list, selected at start)
    // is clicked to. C: on the forehead, where 2.2 is dragged to.
    let cheek = at("9.3").position(&rig.head) + Vec3::new(-0.6 * es0, -0.2 * es0, 0.0);
    let (a_px, a_hit) = clear_pixel(&camera, &drawn, &caster, cheek, 0.3 * es0, &[]);
    let brow = (at("4.1").position(&rig.head) + at("4.2").position(&rig.head)) * 0.5;
    let forehead = brow + Vec3::new(0.0, 0.5 * es0, 0.0);
    let a_f = (a_px.0 as f32, a_px.1 as f32);
    let (c_px, c_hit) = clear_pixel(&camera, &drawn, &caster, forehead, 0.3 * es0, &[a_f]);
    let b = head_to_pixel(&camera, SIZE, at("2.2").position(&rig.head)).unwrap();
    let b_px = (b.0.round() as i32, b.1.round() as i32);

    let dir = common::scratch("fp_editor");
    let out = dir.join("out.fp.json");
    // The points as `fp --auto` writes them: each with how it was placed and how sure, and a
    // label it could not place. Saving keeps that for every point the user leaves alone.
    let sidecar = std::fs::read_to_string(faplay::head::sidecar_path(&head_path)).unwrap();
    let mut auto: serde_json::Value = serde_json::from_str(&sidecar).unwrap();
    for (_, p) in auto["feature_points"].as_object_mut().unwrap() {
        if p.is_array() {
            *p = serde_json::json!({ "position": p.clone() });
        }
        p["method"] = "landmarks:front".into();
        p["confidence"] = 0.9.into();
    }
    let missing = faplay::mpeg4::FEATURE_POINTS
        .iter()
        .map(|f| Label::parse(f.label).unwrap())
        .find(|l| !rig.feature_points.points.contains_key(l))
        .unwrap();
    auto["not_placed"] = serde_json::json!([missing.to_string()]);
    let input = dir.join("auto.fp.json");
    std::fs::write(&input, auto.to_string()).unwrap();
    // An existing file: saving must ask before replacing it.
    std::fs::write(&out, "not yet\n").unwrap();
    let x = Xvfb::start();
    let xdg = dir.join("xdg");
    std::fs::create_dir_all(&xdg).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&xdg, std::fs::Permissions::from_mode(0o700)).unwrap();
    }
    let size = format!("{}x{}", SIZE.0, SIZE.1);
    let mut child = common::faplay()
        .arg("fp")
        .arg(&head_path)
        .arg("--fp")
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .args(["--size", &size])
        .env("DISPLAY", &x.display)
        .env("XDG_RUNTIME_DIR", &xdg)
        // Physical pixels are logical ones: the panel is its 300 points wide whatever DPI
        // Xvfb reports.
        .env("WINIT_X11_SCALE_FACTOR", "1")
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (tx, lines) = channel();
    let err = child.stderr.take().unwrap();
    std::thread::spawn(move || {
        for line in BufReader::new(err).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let mut seen = Vec::new();
    let long = Duration::from_secs(300);
    wait_for(&lines, "editor ready", long, &mut seen);
    // The first frame is presented, so the window is mapped: find it and give it the
    // keyboard (no window manager runs on this display to do either).
    let window = xdotool(
        &x.display,
        &["search", "--sync", "--onlyvisible", "--name", "^faplay fp"],
    );
    let window = window.lines().next().unwrap().trim().to_string();
    xdotool(&x.display, &["windowfocus", "--sync", &window]);
    let px = |p: (i32, i32)| [p.0.to_string(), p.1.to_string()];
    let [ax, ay] = px(a_px);
    // --sync: the pointer is there (winit has had its motion) before the button goes down.
    xdotool(
        &x.display,
        &["mousemove", "--sync", "--window", &window, &ax, &ay],
    );
    xdotool(&x.display, &["click", "1"]);
    let placed = wait_for(&lines, "placed 2.1 ", long, &mut seen);
    // A drag: pick 2.2 up where it is drawn, let it go at C.
    xdotool(&x.display, &["key", "n"]);
    let ([bx, by], [cx, cy]) = (px(b_px), px(c_px));
    // X delivers the press, the motion and the release in order.
    xdotool(
        &x.display,
        &["mousemove", "--sync", "--window", &window, &bx, &by],
    );
    xdotool(&x.display, &["mousedown", "1"]);
    xdotool(
        &x.display,
        &["mousemove", "--sync", "--window", &window, &cx, &cy],
    );
    xdotool(&x.display, &["mouseup", "1"]);
    let dragged = format!(
        "placed 2.2 on mesh {} triangle {}",
        c_hit.mesh, c_hit.triangle
    );
    wait_for(&lines, &dragged, long, &mut seen);
    xdotool(&x.display, &["key", "s"]);
    wait_for(&lines, "exists", long, &mut seen);
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        "not yet\n",
        "nothing replaced before the user agreed"
    );
    xdotool(&x.display, &["key", "y"]);
    wait_for(&lines, "saved", long, &mut seen);
    xdotool(&x.display, &["key", "q"]);
    let code = common::wait_exit(child, Duration::from_secs(60));
    assert_eq!(code, 0, "the editor said:\n{}", seen.join("\n"));

    let text = std::fs::read_to_string(&out).unwrap();
    let saved = feature_points_from_json(&text, "out", &rig.head)
        .unwrap()
        .points;
    let tol = 1e-3 * rig.head.diagonal();
    let check = |label: &str, hit: SurfacePoint| {
        let got = saved.points[&Label::parse(label).unwrap()];
        let (p, q) = (got.position(&rig.head), hit.position(&rig.head));
        assert!(
            got.triangle == hit.triangle || p.distance(q) < tol,
            "{label}: saved on triangle {} at {p}, the ray under its pixel meets triangle {} at {q} ({placed})",
            got.triangle,
            hit.triangle
        );
    };
    check("2.1", a_hit);
    check("2.2", c_hit);
    // Placed by hand now: no automatic placement's notes. The others keep theirs.
    let notes = faplay::head::SidecarNotes::of_json(&text);
    for l in ["2.1", "2.2"] {
        let l = Label::parse(l).unwrap();
        assert!(
            !notes.method.contains_key(&l) && !notes.confidence.contains_key(&l),
            "{l}"
        );
    }
    for l in rig.feature_points.points.keys() {
        if !["2.1", "2.2"].contains(&l.to_string().as_str()) {
            assert_eq!(
                notes.method.get(l).map(String::as_str),
                Some("landmarks:front"),
                "{l}"
            );
            assert_eq!(notes.confidence.get(l), Some(&0.9), "{l}");
        }
    }
    assert_eq!(notes.not_placed, vec![missing]);
    // The rest are as they were.
    for (l, sp) in &rig.feature_points.points {
        if !["2.1", "2.2"].contains(&l.to_string().as_str()) {
            let got = saved.points[l];
            assert!(
                got.position(&rig.head).distance(sp.position(&rig.head))
                    < 1e-5 * rig.head.diagonal(),
                "{l} moved"
            );
        }
    }
}
