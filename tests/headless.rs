//! Offscreen commands touch no window system. Regression: `faplay render` on a machine with no
//! display printed libwayland's `error: XDG_RUNTIME_DIR is invalid or not set in the
//! environment.` twice, because wgpu's Vulkan instance enabled the surface extensions and
//! Mesa's device-select layer then went looking for a Wayland display.
use crate::common;

#[test]
fn render_with_no_display_and_no_runtime_dir_prints_no_errors() {
    let dir = common::scratch("headless-render");
    let stream = common::repo("fap_streams/song/basic_emotion.fap");
    let out = common::faplay()
        .args([
            "render",
            stream.to_str().unwrap(),
            "-o",
            dir.to_str().unwrap(),
        ])
        .args(["--size", "64x64"])
        .env_remove("XDG_RUNTIME_DIR")
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let errors: Vec<&str> = err.lines().filter(|l| l.starts_with("error:")).collect();
    assert!(errors.is_empty(), "stderr has errors: {errors:#?}");
    assert_eq!(faplay::player::existing_frames(&dir), 13);
}
