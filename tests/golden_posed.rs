//! Posed heads at 512² MSAA 4×, the size `faplay bench` measures: the goldens a faster frame
//! must still match (issue 14). Taken before any speed work, on lavapipe.
use crate::common;

use faplay::fat::FapValues;
use faplay::gpu::{Camera, DeformOn, Gpu, HeadPipeline, OFFSCREEN_FORMAT, OffscreenTarget};
use faplay::player::{OffscreenRenderer, RenderSettings};
use faplay::rig::{Rig, song};

const SIZE: u32 = 512;
const BACKGROUND: [f32; 3] = [0.19, 0.2, 0.23];

/// A talking face mid-word: jaw open, lips parted, corners out, brows up, lids half down, the
/// head turned and tilted, eyes aside: deformation, rigid parts and head rotation all move.
fn posed() -> FapValues {
    common::fap_values(&[
        ("open_jaw", 500.0),
        ("lower_t_midlip", 150.0),
        ("raise_b_midlip", -300.0),
        ("stretch_l_cornerlip", 250.0),
        ("stretch_r_cornerlip", 250.0),
        ("raise_l_cornerlip", 120.0),
        ("raise_r_cornerlip", 120.0),
        ("raise_l_i_eyebrow", 200.0),
        ("raise_r_i_eyebrow", 200.0),
        ("close_t_l_eyelid", 400.0),
        ("close_t_r_eyelid", 400.0),
        ("yaw_l_eyeball", 30000.0),
        ("yaw_r_eyeball", 30000.0),
        ("head_yaw", 15000.0),
        ("head_pitch", -8000.0),
    ])
}

fn settings(rig: &Rig) -> RenderSettings {
    RenderSettings {
        width: SIZE,
        height: SIZE,
        camera: Camera::framing(&rig.head, Some(&rig.feature_points)),
        background: BACKGROUND,
    }
}

/// The frame as `render` makes it: the offscreen renderer picks its path for the adapter,
/// culls the backs no outside viewer sees and those its camera never sees in this frame, and
/// leaves out the triangles that camera sees from neither side.
fn render_player(gpu: &Gpu, rig: &Rig, values: &FapValues) -> image::RgbaImage {
    let mut rig = rig.clone();
    faplay::rig::find_hidden_backs(&mut rig, None, &faplay::progress::no_progress);
    assert!(
        rig.hidden_backs
            .as_ref()
            .is_some_and(|b| b.iter().flatten().any(|&h| h))
    );
    let s = settings(&rig);
    let (c, frames) = (&s.camera, std::slice::from_ref(values));
    let eyes = faplay::rig::camera_eyes(&rig.fat, rig.head.meshes.len(), c.eye(), c.target, frames);
    let eyes = eyes.unwrap();
    assert_eq!(eyes.len(), 2, "the camera, and as the turned head sees it");
    let extra = faplay::rig::stream_poses(frames);
    let no_progress = &faplay::progress::no_progress;
    let (backs, _) = faplay::rig::backs_hidden_from_eyes(&rig, &eyes, &extra, None, no_progress);
    let (unseen, _) = faplay::rig::unseen_from_eyes(&rig, &eyes, &extra, &backs, None, no_progress);
    assert!(unseen.iter().flatten().any(|&u| u), "something is left out");
    rig.hidden_backs = Some(backs);
    rig.unseen = Some(unseen);
    let renderer = OffscreenRenderer::culling(gpu, &rig.head, &rig.fat, rig.culling(), s);
    renderer.unwrap().render(values).unwrap()
}

/// The frame as the library's pipeline makes it with deformation `on` the GPU or the CPU.
fn render_pipeline(gpu: &Gpu, rig: &Rig, values: &FapValues, on: DeformOn) -> image::RgbaImage {
    let s = settings(rig);
    let pipeline = HeadPipeline::deforming_on(
        gpu,
        &rig.head,
        &rig.fat,
        OFFSCREEN_FORMAT,
        Default::default(),
        on,
        None,
    )
    .unwrap();
    let target = OffscreenTarget::new(gpu, SIZE, SIZE);
    pipeline
        .render_image(gpu, &target, &rig.fat, values, &s.camera, s.background)
        .unwrap()
}

// Tolerance, as for the neutral golden: lavapipe builds and LLVM versions round shading
// differently; 2 % of pixels may differ by more than 8/255 (anti-aliased edges).
const CHANNEL: u8 = 8;
const BAD_FRACTION: f64 = 0.02;

/// The posed frame of `rig` by every path (the player's, deformation on the GPU, on the CPU)
/// against one golden.
fn check_every_path(rig: &Rig, golden: &str) {
    let gpu = common::gpu();
    let golden = common::repo(golden);
    let images = [
        render_player(&gpu, rig, &posed()),
        render_pipeline(&gpu, rig, &posed(), DeformOn::Gpu),
        render_pipeline(&gpu, rig, &posed(), DeformOn::Cpu),
    ];
    for image in &images {
        common::assert_golden(image, &golden, CHANNEL, BAD_FRACTION);
    }
}

#[test]
fn golden_posed_song_at_512() {
    check_every_path(
        &song(Default::default()).unwrap(),
        "tests/golden/song_posed_512.png",
    );
}

#[test]
fn golden_posed_ict_head_cloned_from_song_at_512() {
    check_every_path(&common::ict_cloned(), "tests/golden/ict_posed_512.png");
}
