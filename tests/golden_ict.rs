//! Goldens of what a user sees first with their own head: ICT-FaceKit cloned from the default
//! source (no tables of its own), smiling and at joy.fap frame 35. 256² so CI's lavapipe is
//! quick. Regression guard for issue 16's "drawer" chin and the holes under the nose.
use crate::common;

use faplay::fat::FapValues;
use faplay::gpu::{Camera, HeadPipeline, OffscreenTarget};
use faplay::rig::{FatOrigin, Rig, RigRequest, load_rig};

fn ict_cloned() -> Rig {
    let rig = load_rig(
        &RigRequest {
            head: Some(common::repo("assets/ict-facekit/generic_neutral_mesh.obj")),
            ..Default::default()
        },
        &faplay::progress::no_progress,
    )
    .unwrap();
    assert!(matches!(rig.fat_origin, FatOrigin::Cloned(_)));
    rig
}

fn render(rig: &Rig, values: &FapValues) -> image::RgbaImage {
    let gpu = common::gpu();
    let pipeline = HeadPipeline::offscreen(&gpu, &rig.head, &rig.fat).unwrap();
    let target = OffscreenTarget::new(&gpu, 256, 256);
    let camera = Camera::framing(&rig.head, Some(&rig.feature_points));
    pipeline
        .render_image(&gpu, &target, &rig.fat, values, &camera, [0.1, 0.1, 0.1])
        .unwrap()
}

// Tolerance as the neutral golden's (tests/gpu.rs): lavapipe builds round shading
// differently; 2 % of pixels may differ by more than 8/255 (anti-aliased edges).

#[test]
fn golden_ict_cloned_smile() {
    let rig = ict_cloned();
    let values = common::fap_values(&[("raise_l_cornerlip", 300.0), ("raise_r_cornerlip", 300.0)]);
    common::assert_golden(
        &render(&rig, &values),
        &common::repo("tests/golden/ict_cloned_smile_256.png"),
        8,
        0.02,
    );
}

#[test]
fn golden_ict_cloned_joy_frame_35() {
    let rig = ict_cloned();
    let stream = faplay::fap::read_fap_file(&common::repo("fap_streams/xface/joy.fap")).unwrap();
    let frames = faplay::fap::resolve(&stream.frames, faplay::fap::MaskedPolicy::Hold, false);
    common::assert_golden(
        &render(&rig, &frames[35]),
        &common::repo("tests/golden/ict_cloned_joy35_256.png"),
        8,
        0.02,
    );
}
