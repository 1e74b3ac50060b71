//! The GPU path on lavapipe (CI has no GPU): deformation equals the CPU reference, frames
//! look right, `faplay render` writes what it promises.
use crate::common;

use faplay::fat::{FapValues, FatCsr, mesh_transforms, pose};
use faplay::gpu::{
    Camera, DeformOn, Deformer, DeformerOptions, HeadPipeline, OFFSCREEN_FORMAT, OffscreenTarget,
    read_buffer,
};
use faplay::rig::{Rig, song};
use glam::{Vec3, Vec4};

fn rig() -> Rig {
    song(Default::default()).unwrap()
}

/// A reproducible FAP vector within the standard's typical ranges (xorshift).
fn random_values(seed: u64) -> FapValues {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f32 / (1u64 << 53) as f32
    };
    let mut v = [0.0; faplay::mpeg4::NUM_CHANNELS];
    for (i, x) in v.iter_mut().enumerate().take(68).skip(2) {
        let range = if (22..26).contains(&i) || (47..50).contains(&i) {
            20000.0
        } else {
            600.0
        };
        *x = (next() * 2.0 - 1.0) * range;
    }
    v
}

/// CPU vertex normals, area-weighted, for comparison with `normals.wgsl`.
fn cpu_normals(rig: &Rig, posed: &[Vec<Vec3>]) -> Vec<Vec3> {
    let mut out = Vec::new();
    for (m, mesh) in rig.head.meshes.iter().enumerate() {
        let mut n = vec![Vec3::ZERO; mesh.positions.len()];
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|i| posed[m][i as usize]);
            let f = (b - a).cross(c - a);
            for &i in t {
                n[i as usize] += f;
            }
        }
        out.extend(n.into_iter().map(|v| v.normalize_or(Vec3::Z)));
    }
    out
}

fn check_gpu_equals_cpu(options: DeformerOptions, expect_chunks: impl Fn(usize) -> bool) {
    let gpu = common::gpu();
    let rig = rig();
    let csr = FatCsr::build(&rig.head, &rig.fat);
    let deformer = Deformer::new(&gpu, &rig.head, &csr, options).unwrap();
    assert!(
        expect_chunks(deformer.chunk_count()),
        "chunks: {}",
        deformer.chunk_count()
    );
    let tolerance = 1e-5 * rig.head.diagonal();
    for seed in 1..=5 {
        let values = random_values(seed);
        let transforms = mesh_transforms(&rig.fat, rig.head.meshes.len(), &values);
        let (positions, normals) = deformer
            .deform_and_read(&gpu, &values, &transforms)
            .unwrap();
        let want: Vec<Vec3> = pose(&rig.head, &rig.fat, &csr, &values).concat();
        let posed = pose(&rig.head, &rig.fat, &csr, &values);
        let want_n = cpu_normals(&rig, &posed);
        assert_eq!(positions.len(), want.len());
        let worst = positions
            .iter()
            .zip(&want)
            .map(|(g, c)| g.truncate().distance(*c))
            .fold(0.0, f32::max);
        assert!(
            worst < tolerance,
            "seed {seed}: GPU and CPU differ by {worst} (> {tolerance})"
        );
        let worst_n = normals
            .iter()
            .zip(&want_n)
            .map(|(g, c)| g.truncate().distance(*c))
            .fold(0.0, f32::max);
        assert!(worst_n < 1e-3, "seed {seed}: normals differ by {worst_n}");
        assert!(positions.iter().all(|p| p.w == 1.0) && normals.iter().all(|n: &Vec4| n.w == 0.0));
    }
}

#[test]
fn gpu_deformation_equals_the_cpu_reference_for_random_fap_vectors() {
    check_gpu_equals_cpu(DeformerOptions::default(), |c| c == 1);
}

/// Posed positions and normals as `pipeline` leaves them in its deformer's buffers.
fn deformed_rows(
    gpu: &faplay::gpu::Gpu,
    pipeline: &HeadPipeline,
    rig: &Rig,
    values: &FapValues,
) -> Vec<Vec4> {
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    pipeline.encode_deformation(gpu, &mut encoder, &rig.fat, values);
    let bytes = pipeline.deformer.rows() as u64 * 16;
    let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: 2 * bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    encoder.copy_buffer_to_buffer(pipeline.deformer.positions(), 0, &staging, 0, bytes);
    encoder.copy_buffer_to_buffer(pipeline.deformer.normals(), 0, &staging, bytes, bytes);
    gpu.queue.submit([encoder.finish()]);
    bytemuck::cast_slice(&read_buffer(gpu, &staging).unwrap()).to_vec()
}

#[test]
fn deformation_on_the_cpu_fills_the_buffers_the_gpu_passes_fill() {
    let gpu = common::gpu();
    let rig = rig();
    let make = |on| {
        HeadPipeline::deforming_on(
            &gpu,
            &rig.head,
            &rig.fat,
            OFFSCREEN_FORMAT,
            DeformerOptions::default(),
            on,
            None,
        )
        .unwrap()
    };
    let (on_gpu, on_cpu) = (make(DeformOn::Gpu), make(DeformOn::Cpu));
    assert!(on_cpu.deforms_on_cpu() && !on_gpu.deforms_on_cpu());
    let rows = on_gpu.deformer.rows() as usize;
    let tolerance = 1e-5 * rig.head.diagonal();
    for seed in 1..=3 {
        let values = random_values(seed);
        let (g, c) = (
            deformed_rows(&gpu, &on_gpu, &rig, &values),
            deformed_rows(&gpu, &on_cpu, &rig, &values),
        );
        let worst =
            |range: std::ops::Range<usize>| range.map(|i| g[i].distance(c[i])).fold(0.0, f32::max);
        let (p, n) = (worst(0..rows), worst(rows..2 * rows));
        assert!(p < tolerance, "seed {seed}: positions differ by {p}");
        assert!(n < 1e-3, "seed {seed}: normals differ by {n}");
        assert!(c[..rows].iter().all(|p| p.w == 1.0) && c[rows..].iter().all(|n| n.w == 0.0));
    }
}

#[test]
fn chunked_tables_give_the_same_result() {
    // 4 KiB bindings split Song's 3360-entry table into many chunks.
    check_gpu_equals_cpu(
        DeformerOptions {
            max_binding_bytes: Some(4096),
        },
        |c| c > 10,
    );
}

#[test]
fn every_wgsl_file_validates_with_naga() {
    let dir = common::repo("shaders");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_some_and(|x| x == "wgsl") {
            let src = std::fs::read_to_string(&path).unwrap();
            let module = naga::front::wgsl::parse_str(&src)
                .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.emit_to_string(&src)));
            naga::valid::Validator::new(
                naga::valid::ValidationFlags::all(),
                naga::valid::Capabilities::all(),
            )
            .validate(&module)
            .unwrap_or_else(|e| panic!("{}: {e:?}", path.display()));
            n += 1;
        }
    }
    assert_eq!(n, 3, "deform, normals, face");
}

/// The branches of `source` whose condition is computed from uniforms (or immediates) and
/// constants alone, as "function: condition" lines.
fn branches_on_uniforms_alone(source: &str) -> Vec<String> {
    use naga::{AddressSpace, Expression as E, Function, Handle, Module, Statement as S};
    // A local variable's load counts as varying: a loop counted up to a uniform is not seen
    // here (the RSS regression test in tests/render_memory.rs catches its effect on lavapipe).
    fn uniform(m: &Module, f: &Function, e: Handle<E>) -> bool {
        let u = |e: &Handle<E>| uniform(m, f, *e);
        match &f.expressions[e] {
            E::Literal(_) | E::Constant(_) | E::Override(_) | E::ZeroValue(_) => true,
            E::GlobalVariable(g) => matches!(
                m.global_variables[*g].space,
                AddressSpace::Uniform | AddressSpace::Immediate
            ),
            E::Load { pointer: x }
            | E::AccessIndex { base: x, .. }
            | E::Splat { value: x, .. }
            | E::Swizzle { vector: x, .. }
            | E::Unary { expr: x, .. }
            | E::As { expr: x, .. }
            | E::Relational { argument: x, .. } => u(x),
            E::Access { base, index } => u(base) && u(index),
            E::Binary { left, right, .. } => u(left) && u(right),
            E::Select {
                condition,
                accept,
                reject,
            } => u(condition) && u(accept) && u(reject),
            E::Compose { components, .. } => components.iter().all(u),
            E::Math {
                arg,
                arg1,
                arg2,
                arg3,
                ..
            } => u(arg) && [arg1, arg2, arg3].into_iter().flatten().all(u),
            _ => false,
        }
    }
    fn walk(m: &Module, f: &Function, block: &naga::Block, out: &mut Vec<String>) {
        let mut flag = |e: Handle<E>| {
            if uniform(m, f, e) {
                out.push(format!(
                    "{}: {:?}",
                    f.name.as_deref().unwrap_or("?"),
                    f.expressions[e]
                ));
            }
        };
        let mut nested = Vec::new();
        for s in block.iter() {
            match s {
                S::If {
                    condition,
                    accept,
                    reject,
                } => {
                    flag(*condition);
                    nested.extend([accept, reject]);
                }
                S::Switch { selector, cases } => {
                    flag(*selector);
                    nested.extend(cases.iter().map(|c| &c.body));
                }
                S::Loop {
                    body,
                    continuing,
                    break_if,
                } => {
                    break_if.map(&mut flag);
                    nested.extend([body, continuing]);
                }
                S::Block(b) => nested.push(b),
                _ => {}
            }
        }
        for b in nested {
            walk(m, f, b, out);
        }
    }
    let module = naga::front::wgsl::parse_str(source).unwrap();
    let mut out = Vec::new();
    let functions = module.functions.iter().map(|(_, f)| f);
    for f in functions.chain(module.entry_points.iter().map(|e| &e.function)) {
        walk(&module, f, &f.body, &mut out);
    }
    out
}

/// Mesa's lavapipe 22.3 (CI's driver) compiles a new shader, and keeps it, for every bind of
/// a uniform buffer that a branch tests alone (shaders/face.wgsl, NOTE): about 6 MB per image.
#[test]
fn no_shader_branches_on_uniforms_alone() {
    for name in ["deform.wgsl", "normals.wgsl", "face.wgsl"] {
        let source = std::fs::read_to_string(common::repo("shaders").join(name)).unwrap();
        let found = branches_on_uniforms_alone(&source);
        assert!(found.is_empty(), "{name}: {found:#?}");
    }
    // The branch face.wgsl had, and a varying one beside it that must not be flagged.
    let before = "struct M { base_color: vec4<f32>, has_texture: u32 };
        @group(0) @binding(0) var<uniform> material: M;
        @fragment fn fs(@location(0) x: f32) -> @location(0) vec4<f32> {
            var c = material.base_color;
            if (material.has_texture != 0u) { c = c * 0.5; }
            if (x > material.base_color.x) { c = c * 2.0; }
            return c;
        }";
    assert_eq!(branches_on_uniforms_alone(before).len(), 1);
}

struct Scene {
    gpu: faplay::gpu::Gpu,
    rig: Rig,
    pipeline: HeadPipeline,
    target: OffscreenTarget,
    camera: Camera,
}

fn scene(size: u32) -> Scene {
    scene_of(rig(), size)
}

fn scene_of(rig: Rig, size: u32) -> Scene {
    let gpu = common::gpu();
    let pipeline = HeadPipeline::offscreen(&gpu, &rig.head, &rig.fat).unwrap();
    let target = OffscreenTarget::new(&gpu, size, size);
    let camera = Camera::framing(&rig.head, Some(&rig.feature_points));
    Scene {
        gpu,
        rig,
        pipeline,
        target,
        camera,
    }
}

impl Scene {
    fn render(&self, values: &FapValues) -> image::RgbaImage {
        self.pipeline
            .render_image(
                &self.gpu,
                &self.target,
                &self.rig.fat,
                values,
                &self.camera,
                [0.1, 0.1, 0.1],
            )
            .unwrap()
    }

    /// Pixel of a feature point on the neutral head.
    fn pixel_of(&self, label: &str) -> (i32, i32) {
        let p = self
            .rig
            .feature_points
            .position(label, &self.rig.head)
            .unwrap();
        let c = self.camera.clip_from_head(1.0).project_point3(p);
        let s = self.target.width as f32;
        (
            ((c.x * 0.5 + 0.5) * s) as i32,
            ((0.5 - c.y * 0.5) * s) as i32,
        )
    }
}

/// Mean absolute channel difference over a square of `r` pixels around `at`.
fn region_difference(a: &image::RgbaImage, b: &image::RgbaImage, at: (i32, i32), r: i32) -> f64 {
    let (mut sum, mut n) = (0f64, 0f64);
    for y in at.1 - r..=at.1 + r {
        for x in at.0 - r..=at.0 + r {
            let (pa, pb) = (
                a.get_pixel(x as u32, y as u32),
                b.get_pixel(x as u32, y as u32),
            );
            sum += (0..3).map(|c| pa[c].abs_diff(pb[c]) as f64).sum::<f64>();
            n += 3.0;
        }
    }
    sum / n
}

#[test]
fn golden_neutral_frame_of_the_bundled_head() {
    let s = scene(256);
    let image = s.render(&[0.0; faplay::mpeg4::NUM_CHANNELS]);
    // Tolerance: lavapipe builds and LLVM versions round shading differently; 2 % of pixels may
    // differ by more than 8/255 (anti-aliased edges), the rest must match.
    common::assert_golden(
        &image,
        &common::repo("tests/golden/song_neutral_256.png"),
        8,
        0.02,
    );
}

#[test]
fn jaw_open_changes_the_mouth_and_leaves_the_forehead() {
    let s = scene(256);
    let neutral = s.render(&[0.0; faplay::mpeg4::NUM_CHANNELS]);
    // raise_b_midlip down: the lips part.
    let v = common::fap_values(&[("open_jaw", 800.0), ("raise_b_midlip", -600.0)]);
    let open = s.render(&v);
    let (chin, mouth, brow) = (s.pixel_of("2.1"), s.pixel_of("2.3"), s.pixel_of("4.3"));
    let forehead = (brow.0, brow.1 - 12);
    assert!(
        region_difference(&neutral, &open, mouth, 4) > 10.0,
        "the mouth changes"
    );
    assert!(
        region_difference(&neutral, &open, chin, 4) > 5.0,
        "the chin changes"
    );
    assert!(
        region_difference(&neutral, &open, forehead, 6) < 0.5,
        "the forehead does not"
    );
}

#[test]
fn head_yaw_moves_the_silhouette() {
    let s = scene(128);
    let mask = |img: &image::RgbaImage| -> Vec<bool> {
        img.pixels()
            .map(|p| p[0] > 40 || p[1] > 40 || p[2] > 40)
            .collect()
    };
    let neutral = mask(&s.render(&[0.0; faplay::mpeg4::NUM_CHANNELS]));
    // 0.35 rad to the face's left.
    let v = common::fap_values(&[("head_yaw", 35000.0)]);
    let turned = mask(&s.render(&v));
    let changed = neutral.iter().zip(&turned).filter(|(a, b)| a != b).count();
    assert!(changed > 200, "only {changed} silhouette pixels changed");
}

#[test]
fn render_writes_one_png_per_frame_at_the_stream_rate_or_at_fps() {
    let stream = common::repo("fap_streams/song/basic_emotion.fap");
    let run = |dir: &std::path::Path, extra: &[&str]| {
        let mut args = vec![
            "render",
            stream.to_str().unwrap(),
            "-o",
            dir.to_str().unwrap(),
            "--size",
            "64x48",
        ];
        args.extend_from_slice(extra);
        let out = common::faplay().args(&args).output().unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).to_string(),
        )
    };
    let count = |dir: &std::path::Path| faplay::player::existing_frames(dir);
    let dir = common::scratch("render-e2e");
    let (code, err) = run(&dir, &[]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(count(&dir), 13, "13 frames at the stream's 25 fps");
    let img = image::open(dir.join("000012.png")).unwrap();
    assert_eq!((img.width(), img.height()), (64, 48));
    let (code, err) = run(&dir, &[]);
    assert_eq!(code, Some(2), "refuses a folder holding frames: {err}");
    assert!(err.contains("--force"));
    let (code, err) = run(&dir, &["--force", "--fps", "50"]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(count(&dir), 25, "0.48 s at 50 fps: frames 0..=24");
    let dir2 = common::scratch("render-e2e-2");
    let (code, err) = run(&dir2, &["--start", "3", "--frames", "4"]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(count(&dir2), 4);
    // Same input, same images.
    let dir3 = common::scratch("render-e2e-3");
    run(&dir3, &["--start", "3", "--frames", "4"]);
    for k in 0..4 {
        let name = format!("{k:06}.png");
        let (a, b) = (
            image::open(dir2.join(&name)).unwrap().to_rgba8(),
            image::open(dir3.join(&name)).unwrap().to_rgba8(),
        );
        assert!(a == b, "{name} differs between two identical runs");
    }
}

#[test]
fn render_of_several_streams_writes_each_into_its_own_folder_as_a_lone_render_would() {
    let a = common::repo("fap_streams/song/basic_emotion.fap");
    let b = common::repo("fap_streams/faplay/showcase.fap");
    let small = ["--size", "64x48", "--frames", "3"];
    let out = common::scratch("render-batch");
    let mut args = vec!["render", a.to_str().unwrap(), b.to_str().unwrap()];
    args.extend(["-o", out.to_str().unwrap(), "--jobs", "2"]);
    args.extend(small);
    let (code, _, err) = common::faplay_output(&args);
    assert_eq!(code, 0, "{err}");
    for name in ["basic_emotion", "showcase"] {
        assert_eq!(
            faplay::player::existing_frames(&out.join(name)),
            3,
            "{name}"
        );
    }
    // The same frames as the stream rendered alone.
    let alone = common::scratch("render-batch-alone");
    let mut args = vec!["render", b.to_str().unwrap(), "-o", alone.to_str().unwrap()];
    args.extend(small);
    let (code, _, err) = common::faplay_output(&args);
    assert_eq!(code, 0, "{err}");
    for k in 0..3 {
        let name = format!("{k:06}.png");
        let (x, y) = (
            image::open(out.join("showcase").join(&name))
                .unwrap()
                .to_rgba8(),
            image::open(alone.join(&name)).unwrap().to_rgba8(),
        );
        assert!(x == y, "{name}: the batch and a lone render differ");
    }
    // Frames already there are not overwritten, and two streams may not share a folder.
    let (code, _, err) = common::faplay_output(
        &[
            &[
                "render",
                a.to_str().unwrap(),
                b.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
            ][..],
            &small[..],
        ]
        .concat(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--force"), "{err}");
    let (code, _, err) = common::faplay_output(
        &[
            &[
                "render",
                a.to_str().unwrap(),
                a.to_str().unwrap(),
                "-o",
                alone.to_str().unwrap(),
            ][..],
            &small[..],
        ]
        .concat(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("also named"), "{err}");
}

#[test]
fn render_video_pipes_every_frame_through_ffmpeg() {
    // scripts/setup installs ffmpeg; without it render refuses --video with a message instead.
    let dir = common::scratch("render-video");
    let video = dir.join("be.mp4");
    let stream = common::repo("fap_streams/song/basic_emotion.fap");
    common::faplay_ok(&[
        "render",
        stream.to_str().unwrap(),
        "--video",
        video.to_str().unwrap(),
        "--size",
        "64x64",
    ]);
    let text = common::probe_video(&video);
    assert_eq!(text, "64,64,25/1,13", "ffprobe says {text}");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "no partial file left beside the video"
    );
}

/// ICT-FaceKit with its authored shapes (no cloning needed to render it).
fn ict_rig() -> Rig {
    let request = faplay::rig::RigRequest {
        head: Some(common::repo("assets/ict-facekit/generic_neutral_mesh.obj")),
        fat: Some(common::repo("assets/ict-facekit/ict_shapes.fat.json")),
        ..Default::default()
    };
    faplay::rig::load_rig(&request, &faplay::progress::no_progress).unwrap()
}

/// Near-black pixels (every channel under 24 of 255) in the box spanned by the two eyes'
/// corners and lids, grown by a quarter of its size.
fn dark_pixels_around_the_eyes(scene: &Scene) -> usize {
    let pixels: Vec<(i32, i32)> = ["3.7", "3.8", "3.11", "3.12", "3.1", "3.2", "3.3", "3.4"]
        .iter()
        .map(|l| scene.pixel_of(l))
        .collect();
    let (x0, x1) = (
        pixels.iter().map(|p| p.0).min().unwrap(),
        pixels.iter().map(|p| p.0).max().unwrap(),
    );
    let (y0, y1) = (
        pixels.iter().map(|p| p.1).min().unwrap(),
        pixels.iter().map(|p| p.1).max().unwrap(),
    );
    let (gx, gy) = ((x1 - x0) / 4, (y1 - y0).max(8) / 2 + 4);
    let image = scene.render(&[0.0; faplay::mpeg4::NUM_CHANNELS]);
    let mut dark = 0;
    for y in (y0 - gy).max(0)..(y1 + gy).min(image.height() as i32) {
        for x in (x0 - gx).max(0)..(x1 + gx).min(image.width() as i32) {
            let p = image.get_pixel(x as u32, y as u32);
            if p[0] < 24 && p[1] < 24 && p[2] < 24 {
                dark += 1;
            }
        }
    }
    dark
}

#[test]
fn ict_alpha_mapped_eye_layers_are_left_out_so_no_black_rim_rings_the_eyes() {
    let rig = ict_rig();
    let overlays: Vec<&str> = rig.head.meshes[0]
        .materials
        .iter()
        .filter(|m| m.base_color[3] == 0.0)
        .map(|m| m.name.as_str())
        .collect();
    assert_eq!(
        overlays,
        ["M_EyeBlend", "M_EyeOcclusion", "M_EyeLashes"],
        "loaded transparent"
    );
    let hidden = dark_pixels_around_the_eyes(&scene_of(rig.clone(), 384));
    // The same head with the overlays drawn opaque, as before: the rims are there.
    let mut opaque = rig;
    for m in &mut opaque.head.meshes[0].materials {
        m.base_color[3] = 1.0;
    }
    let shown = dark_pixels_around_the_eyes(&scene_of(opaque, 384));
    eprintln!("near-black pixels around the eyes: overlays left out {hidden}, drawn {shown}");
    assert!(
        shown > 4 * hidden.max(1) && hidden < 150,
        "left out {hidden}, drawn {shown}"
    );
}

#[test]
fn frames_in_flight_give_exactly_the_images_of_frames_rendered_one_at_a_time() {
    // Frame k + 1 is submitted (its deformation uploaded, its draw recorded) before frame k
    // is read back: a buffer overwritten too early would show the next face in this one.
    let rig = rig();
    let gpu = common::gpu();
    let settings = faplay::player::RenderSettings {
        width: 96,
        height: 96,
        camera: Camera::framing(&rig.head, Some(&rig.feature_points)),
        background: [0.2, 0.2, 0.2],
    };
    let values: Vec<FapValues> = (0..7).map(|k| random_values(100 + k)).collect();
    let mut renderer =
        faplay::player::OffscreenRenderer::new(&gpu, &rig.head, &rig.fat, None, settings).unwrap();
    let alone: Vec<image::RgbaImage> = values.iter().map(|v| renderer.render(v).unwrap()).collect();
    assert!(alone.windows(2).all(|w| w[0] != w[1]), "every face differs");
    use faplay::player::FrameRenderer;
    let mut in_flight = renderer.in_flight();
    assert_eq!(in_flight.in_flight(), faplay::gpu::FRAMES_IN_FLIGHT);
    let mut taken = Vec::new();
    for (k, v) in values.iter().enumerate() {
        in_flight.submit(v).unwrap();
        if k >= 1 {
            taken.push(in_flight.take().unwrap());
        }
    }
    taken.push(in_flight.take().unwrap());
    for (k, (a, b)) in alone.iter().zip(&taken).enumerate() {
        assert!(a == b, "frame {k}: in flight and alone differ");
    }
}

/// The face shader encodes sRGB itself into the UNORM offscreen target (`ENCODE_SRGB`); into
/// an sRGB target the target encodes. Both must give the same image, the background included,
/// but where the MSAA resolve averages encoded rather than linear values: silhouette pixels.
#[test]
fn an_srgb_target_and_the_unorm_target_give_the_same_image_off_the_edges() {
    let gpu = common::gpu();
    let rig = rig();
    let camera = Camera::framing(&rig.head, Some(&rig.feature_points));
    let size = 128;
    let values = random_values(7);
    let image = |format| {
        let pipeline = HeadPipeline::new(
            &gpu,
            &rig.head,
            &rig.fat,
            format,
            DeformerOptions::default(),
            None,
        )
        .unwrap();
        let target = OffscreenTarget::with_format(&gpu, size, size, format);
        pipeline
            .render_image(&gpu, &target, &rig.fat, &values, &camera, [0.19, 0.2, 0.23])
            .unwrap()
    };
    let unorm = image(OFFSCREEN_FORMAT);
    let srgb = image(wgpu::TextureFormat::Rgba8UnormSrgb);
    assert_eq!(unorm.get_pixel(0, 0), srgb.get_pixel(0, 0), "background");
    // An 8-bit sRGB background of 0.19 is 48: the shader path does not encode it twice.
    assert_eq!(unorm.get_pixel(0, 0)[0], (0.19f32 * 255.0).round() as u8);
    let off = |limit: i32| {
        unorm
            .pixels()
            .zip(srgb.pixels())
            .filter(|(a, b)| (0..3).any(|i| (a[i] as i32 - b[i] as i32).abs() > limit))
            .count()
    };
    let pixels = (size * size) as usize;
    // NOTE: the rational fit is within 0.03/255 of the curve, so interior pixels round alike
    // but for the odd code; edges (a few % of a 128² frame of the head) may differ more.
    assert!(
        off(1) * 20 < pixels,
        "{} of {pixels} pixels off by more than 1/255",
        off(1)
    );
    assert!(
        off(40) * 200 < pixels,
        "{} pixels off by more than 40/255",
        off(40)
    );
}
