//! GPU faults end a run with a clear message and an exit code, never a panic or a hang: no
//! adapter at all, a head too large for the device's limits, an error outside any scope, a
//! lost device.
use crate::common;

use faplay::gpu::{Camera, GpuError, HeadPipeline, OffscreenTarget};
use faplay::rig::song;
use std::time::Duration;

/// Vulkan only (wgpu honours WGPU_BACKEND), and a Vulkan loader that finds no driver: no
/// adapter. (Without WGPU_BACKEND, wgpu falls back to Mesa's GL driver.)
fn without_adapter(args: &[&str]) -> (Option<i32>, String) {
    let out = common::faplay()
        .args(args)
        .env("WGPU_BACKEND", "vulkan")
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn no_adapter_exits_7_with_the_mesa_install_hint() {
    let dir = common::scratch("no-adapter");
    let frames = dir.join("frames");
    for args in [
        vec!["render", "-o", frames.to_str().unwrap(), "--size", "32x32"],
        vec!["bench", "player", "--quick"],
    ] {
        let (code, err) = without_adapter(&args);
        assert_eq!(code, Some(7), "{args:?}: {err}");
        assert!(err.starts_with("error: no GPU adapter found"), "{err}");
        assert!(
            err.contains(
                "apt-get install -y --no-install-recommends mesa-vulkan-drivers libvulkan1"
            ),
            "{err}"
        );
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    assert!(!frames.exists(), "nothing written without a GPU");
}

#[test]
fn a_head_beyond_the_devices_buffer_limit_is_a_clear_error_not_a_panic() {
    // Song's 6379 rest positions take 102 064 bytes: more than a 64 KiB buffer.
    let gpu = common::gpu_with_limits(|l| wgpu::Limits {
        max_buffer_size: 64 * 1024,
        ..l
    });
    let rig = song(Default::default()).unwrap();
    let err = HeadPipeline::offscreen(&gpu, &rig.head, &rig.fat)
        .err()
        .expect("the head does not fit");
    assert!(
        matches!(&err, GpuError::BufferTooLarge { bytes, limit: 65536, .. } if *bytes > 65536),
        "{err:?}"
    );
    assert!(err.to_string().contains("max_buffer_size"), "{err}");
    gpu.check()
        .expect("the check came before wgpu saw the buffer");
}

#[test]
fn a_texture_beyond_the_devices_limit_is_a_clear_error_not_a_panic() {
    let rig = song(Default::default()).unwrap();
    let gpu = common::gpu_with_limits(|l| wgpu::Limits {
        max_texture_dimension_2d: 64,
        ..l
    });
    let err = HeadPipeline::offscreen(&gpu, &rig.head, &rig.fat)
        .err()
        .expect("Song's texture is wider than 64 pixels");
    assert!(
        matches!(err, GpuError::TextureTooLarge { limit: 64, .. }),
        "{err:?}"
    );
    // The offscreen image too.
    assert!(OffscreenTarget::try_new(&gpu, 64, 64).is_ok());
    let err = OffscreenTarget::try_new(&gpu, 65, 8)
        .err()
        .expect("65 > 64");
    assert!(
        err.to_string().contains("the 65×8 offscreen image"),
        "{err}"
    );
    gpu.check().expect("checked before wgpu saw it");
}

#[test]
fn an_invalid_resource_is_an_error_at_the_next_wait_not_a_panic() {
    let gpu = common::gpu();
    let huge = gpu.device.limits().max_buffer_size.saturating_add(4);
    let descriptor = wgpu::BufferDescriptor {
        label: Some("test::too_large"),
        size: huge,
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    };
    // Inside a scope: an error naming what was being made, and the device stays usable.
    let err = gpu
        .scoped("a test buffer", || gpu.device.create_buffer(&descriptor))
        .err()
        .expect("a validation error");
    assert!(
        err.to_string().starts_with("GPU error: a test buffer: "),
        "{err}"
    );
    gpu.wait().expect("the scope caught it");
    // Outside any scope: wgpu would panic by default; here the next wait reports it.
    let _b = gpu.device.create_buffer(&descriptor);
    let err = gpu.wait().err().expect("reported at the wait");
    assert!(matches!(err, GpuError::Wgpu(_)), "{err:?}");
}

#[test]
fn a_lost_device_is_an_error_not_a_hang_or_a_panic() {
    let gpu = common::gpu();
    let rig = song(Default::default()).unwrap();
    let pipeline = HeadPipeline::offscreen(&gpu, &rig.head, &rig.fat).unwrap();
    let target = OffscreenTarget::new(&gpu, 32, 32);
    let camera = Camera::framing(&rig.head, Some(&rig.feature_points));
    let values = [0.0; faplay::mpeg4::NUM_CHANNELS];
    let bg = [0.0; 3];
    pipeline
        .render_image(&gpu, &target, &rig.fat, &values, &camera, bg)
        .unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        gpu.device.destroy();
        let r = pipeline.render_image(&gpu, &target, &rig.fat, &values, &camera, bg);
        let _ = tx.send(r.map(|_| ()));
    });
    let r = rx
        .recv_timeout(Duration::from_secs(60))
        .expect("rendering on a lost device hung (or panicked)");
    let err = r.err().expect("a lost device renders nothing");
    assert!(matches!(err, GpuError::DeviceLost(_)), "{err:?}");
    assert!(err.to_string().contains("device was lost"), "{err}");
}
