//! The long-lived renderer (pipeline, layouts, sampler) and the per-head draw data.

use super::camera::Camera;
use super::context::{Gpu, GpuError};
use super::deformer::Deformer;
use crate::head::{Head, Image};
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};
use std::collections::HashMap;
use wgpu::util::DeviceExt;

pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
pub const SAMPLE_COUNT: u32 = 4;

/// face.wgsl's `ENCODE_SRGB` for a colour target of `format` (keep in sync with face.wgsl): a
/// non-sRGB target gets sRGB-encoded values from the shader, an sRGB one encodes them itself.
fn encode_srgb_constant(format: wgpu::TextureFormat) -> f64 {
    if format.is_srgb() { 0.0 } else { 1.0 }
}

/// Keep in sync with `shaders/face.wgsl` (`FrameUniforms`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct FrameUniforms {
    clip_from_head: Mat4,
    /// Rigid: the eye at the origin, x to the camera's right, y its up, z towards the viewer;
    /// the light rig is constant in this frame (face.wgsl's `KEY_TOWARDS` …).
    shading_from_head: Mat4,
    /// The head's +y in the shading frame, w 0.
    head_up: Vec4,
}

/// The frame face.wgsl shades in, which the light rig follows: the eye at the origin, x to
/// the camera's right, y its up (the head's +y kept upright), z from the target to the eye.
fn shading_from_head(camera: &Camera) -> Mat4 {
    let eye = camera.eye();
    let forward = (camera.target - eye).normalize();
    let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
    let up = right.cross(forward);
    let head_from_shading = Mat4::from_cols(
        right.extend(0.0),
        up.extend(0.0),
        (-forward).extend(0.0),
        eye.extend(1.0),
    );
    head_from_shading.inverse()
}

/// Keep in sync with `shaders/face.wgsl` (`MaterialUniforms`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct MaterialUniforms {
    base_color: [f32; 4],
}

/// One corner of a textured mesh: which deformed row it shows and its UV. Rows repeat where
/// UV seams split a vertex; the file's vertex order is never touched. (Untextured triangles
/// index the deformer's rows themselves, see `HeadDraw::indices`.)
/// Keep in sync with `shaders/face.wgsl` (`vs_main` inputs).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct RenderVertex {
    row: u32,
    uv: [f32; 2],
}

/// Pipeline and layouts for one colour format; shared by every head and target.
pub struct Renderer {
    /// `[textured, untextured][two-sided, back faces culled]`: untextured materials skip the
    /// UV varying and the texture fetch.
    pipelines: [[wgpu::RenderPipeline; 2]; 2],
    frame_layout: wgpu::BindGroupLayout,
    material_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    pub format: wgpu::TextureFormat,
}

/// Which of a head's triangles a draw culls or leaves out: per mesh, per triangle.
#[derive(Debug, Clone, Copy, Default)]
pub struct Culling<'a> {
    /// Its back is never seen, so it is drawn with back faces culled
    /// ([`crate::geometry::hidden_backs`], or for one camera
    /// [`crate::geometry::hidden_backs_from_eyes`]); `None`: only closed meshes are culled.
    pub hidden_backs: Option<&'a [Vec<bool>]>,
    /// Neither side is ever seen from the one camera of a run
    /// ([`crate::rig::unseen_from_eyes`]), so it is not drawn; `None`: every triangle is.
    pub unseen: Option<&'a [Vec<bool>]>,
}

impl<'a> Culling<'a> {
    /// Culling the backs `hidden_backs` marks, leaving nothing out.
    pub fn backs(hidden_backs: Option<&'a [Vec<bool>]>) -> Culling<'a> {
        Culling {
            hidden_backs,
            unseen: None,
        }
    }
}

/// A head's GPU draw data: render vertices, indices, materials, frame uniforms.
pub struct HeadDraw {
    /// Corners of textured triangles.
    vertices: wgpu::Buffer,
    /// Per triangle corner: a `vertices` index for textured triangles, a deformer row for
    /// untextured ones, whose draws take `positions` and `normals` as vertex attributes.
    indices: wgpu::Buffer,
    positions: wgpu::Buffer,
    normals: wgpu::Buffer,
    frame_uniforms: wgpu::Buffer,
    frame_bind_group: wgpu::BindGroup,
    materials: Vec<(wgpu::BindGroup, wgpu::Buffer)>,
    _textures: Vec<wgpu::Texture>,
    /// (index range, material) per draw call.
    draws: Vec<(std::ops::Range<u32>, usize)>,
    /// Per draw: back faces are culled (a closed surface wound outward, or triangles whose
    /// backs no outside viewer sees).
    cull_back: Vec<bool>,
    /// Per draw: its material has a texture.
    textured: Vec<bool>,
    /// Rest-pose centre of each draw's mesh, head frame.
    centres: Vec<Vec3>,
    /// Draws nearest the camera first, set with the camera: later, hidden fragments (the hair
    /// behind the face) fail the depth test before shading, which llvmpipe charges for.
    order: std::sync::Mutex<Vec<usize>>,
}

impl Renderer {
    pub fn new(gpu: &Gpu, format: wgpu::TextureFormat) -> Renderer {
        let device = &gpu.device;
        let buffer_entry = |binding, ty, visibility| wgpu::BindGroupLayoutEntry {
            binding,
            visibility,
            ty: wgpu::BindingType::Buffer {
                ty,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let storage = wgpu::BufferBindingType::Storage { read_only: true };
        let both = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("Renderer::frame_layout"),
            entries: &[
                buffer_entry(0, wgpu::BufferBindingType::Uniform, both),
                buffer_entry(1, storage, wgpu::ShaderStages::VERTEX),
                buffer_entry(2, storage, wgpu::ShaderStages::VERTEX),
            ],
        });
        let material_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("Renderer::material_layout"),
            entries: &[
                buffer_entry(
                    0,
                    wgpu::BufferBindingType::Uniform,
                    wgpu::ShaderStages::FRAGMENT,
                ),
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("Renderer::face_shader"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../../shaders/face.wgsl").into()),
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("Renderer::pipeline_layout"),
            bind_group_layouts: &[Some(&frame_layout), Some(&material_layout)],
            immediate_size: 0,
        });
        let attributes = wgpu::vertex_attr_array![0 => Uint32, 1 => Float32x2];
        let corner = [Some(wgpu::VertexBufferLayout {
            array_stride: size_of::<RenderVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &attributes,
        })];
        // Keep in sync with `shaders/face.wgsl` (`vs_untextured` inputs): the deformer's
        // positions (w = 1) and normals (w = 0), one vec4 per row.
        let position = wgpu::vertex_attr_array![0 => Float32x4];
        let normal = wgpu::vertex_attr_array![1 => Float32x4];
        let rows = [
            Some(wgpu::VertexBufferLayout {
                array_stride: 16,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &position,
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: 16,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &normal,
            }),
        ];
        let encode_srgb = [("ENCODE_SRGB", encode_srgb_constant(format))];
        let make_pipeline = |textured: bool, cull_mode| {
            let (vs, fs, buffers): (_, _, &[Option<wgpu::VertexBufferLayout>]) = match textured {
                true => ("vs_main", "fs_main", &corner),
                false => ("vs_untextured", "fs_untextured", &rows),
            };
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("Renderer::pipeline"),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState {
                    cull_mode,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: SAMPLE_COUNT,
                    ..Default::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(fs),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &encode_srgb,
                        ..Default::default()
                    },
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        // No culling where a mesh is open (Song's lashes and mouth are single-sided): its back
        // faces can show, except on the triangles `geometry::hidden_backs` clears. A closed
        // mesh's back faces never do, and llvmpipe would still rasterise and depth-test them.
        let culled = Some(wgpu::Face::Back);
        let pipelines = [
            [make_pipeline(true, None), make_pipeline(true, culled)],
            [make_pipeline(false, None), make_pipeline(false, culled)],
        ];
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("Renderer::sampler"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        Renderer {
            pipelines,
            frame_layout,
            material_layout,
            sampler,
            format,
        }
    }

    /// Uploads `head`'s render vertices, indices and materials; positions and normals come
    /// from `deformer` every frame. `culling` says which triangles are drawn with back faces
    /// culled and which are left out (see [`Culling`]).
    pub fn prepare_head(
        &self,
        gpu: &Gpu,
        head: &Head,
        deformer: &Deformer,
        culling: Culling<'_>,
    ) -> Result<HeadDraw, GpuError> {
        let device = &gpu.device;
        let mut vertices: Vec<RenderVertex> = Vec::new();
        let mut indices: Vec<u32> = Vec::new();
        let mut draws = Vec::new();
        let mut centres = Vec::new();
        let mut cull_back = Vec::new();
        let mut textured = Vec::new();
        let mut materials = Vec::new();
        let mut textures: Vec<wgpu::Texture> = Vec::new();
        let mut texture_of: HashMap<*const image::RgbaImage, usize> = HashMap::new();
        let white = std::sync::Arc::new(image::RgbaImage::from_pixel(1, 1, image::Rgba([255; 4])));
        let mut row_base = 0u32;
        for (mesh_index, mesh) in head.meshes.iter().enumerate() {
            let mut corner: HashMap<(u32, u32), u32> = HashMap::new();
            let with_uv = !mesh.uvs.is_empty() && mesh.triangle_uvs.len() == mesh.triangles.len();
            let mut mesh_material_index = Vec::new();
            for mat in &mesh.materials {
                let image: &Image = mat.texture.as_ref().map_or(&white, |t| &t.image);
                let key = std::sync::Arc::as_ptr(image);
                let t = match texture_of.get(&key) {
                    Some(&t) => t,
                    None => {
                        let limit = device.limits().max_texture_dimension_2d;
                        let side = image.width().max(image.height());
                        if side > limit {
                            return Err(GpuError::TextureTooLarge {
                                what: format!("the texture of mesh {}", mesh.name),
                                size: side,
                                limit,
                            });
                        }
                        textures.push(upload_texture(gpu, image));
                        texture_of.insert(key, textures.len() - 1);
                        textures.len() - 1
                    }
                };
                // Untextured: drawn by the untextured pipeline, which reads no texture; the
                // white texel only fills the layout's binding.
                let uniforms = MaterialUniforms {
                    base_color: mat.base_color,
                };
                let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("HeadDraw::material_uniforms"),
                    contents: bytemuck::bytes_of(&uniforms),
                    usage: wgpu::BufferUsages::UNIFORM,
                });
                let view = textures[t].create_view(&Default::default());
                let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("HeadDraw::material_bind_group"),
                    layout: &self.material_layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: buffer.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: wgpu::BindingResource::TextureView(&view),
                        },
                        wgpu::BindGroupEntry {
                            binding: 2,
                            resource: wgpu::BindingResource::Sampler(&self.sampler),
                        },
                    ],
                });
                materials.push((bind_group, buffer));
                mesh_material_index.push(materials.len() - 1);
            }
            let is_textured = |m: u32| {
                let m = mesh.materials.get(m as usize);
                m.is_some_and(|m| m.texture.is_some())
            };
            // Which triangles a textured material draws: only their corners carry a UV.
            let mut textured_triangle = vec![false; mesh.triangles.len()];
            for r in mesh
                .material_ranges
                .iter()
                .filter(|r| is_textured(r.material))
            {
                // Clamped as the draw's ranges are below.
                let end = (r.end as usize).min(textured_triangle.len());
                if let Some(t) = textured_triangle.get_mut(r.start as usize..end) {
                    t.fill(true);
                }
            }
            let p = mesh.head_positions();
            // A mask from `hidden_backs` already holds every triangle of a closed mesh, so the
            // closedness test runs only without one. In the head frame: a mirroring
            // head_from_mesh turns the winding over.
            // A mask for another head's triangles is ignored.
            fn of_mesh(mask: Option<&[Vec<bool>]>, mesh: usize, count: usize) -> Option<&[bool]> {
                let m = mask?.get(mesh)?;
                (m.len() == count).then_some(&m[..])
            }
            let count = mesh.triangles.len();
            let hidden = of_mesh(culling.hidden_backs, mesh_index, count);
            let unseen = of_mesh(culling.unseen, mesh_index, count);
            let mesh_closed =
                hidden.is_none() && crate::geometry::is_closed_outward(&p, &mesh.triangles);
            // Each material range's drawn triangles, those whose backs are hidden first, so
            // the range draws as two calls: culled, then two-sided.
            let ranges: Vec<(Vec<usize>, u32)> = mesh
                .material_ranges
                .iter()
                .map(|r| {
                    let end = (r.end as usize).min(mesh.triangles.len());
                    let mut o: Vec<usize> = (r.start as usize..end)
                        .filter(|&t| !unseen.is_some_and(|u| u[t]))
                        .collect();
                    let culled = match hidden {
                        Some(hidden) => {
                            o.sort_by_key(|&t| !hidden[t]);
                            o.iter().filter(|&&t| hidden[t]).count() as u32
                        }
                        None => 0,
                    };
                    (o, culled)
                })
                .collect();
            let mut range_starts = Vec::with_capacity(ranges.len());
            for (o, _) in &ranges {
                range_starts.push(indices.len() as u32);
                for &t in o {
                    let tri = &mesh.triangles[t];
                    if !textured_triangle[t] {
                        // Untextured: the deformer's rows themselves (`vs_untextured`).
                        indices.extend(tri.map(|v| row_base + v));
                        continue;
                    }
                    for k in 0..3 {
                        let uv_index = if with_uv {
                            mesh.triangle_uvs[t][k]
                        } else {
                            u32::MAX
                        };
                        let id = *corner.entry((tri[k], uv_index)).or_insert_with(|| {
                            let uv = mesh
                                .uvs
                                .get(uv_index as usize)
                                .map_or([0.0; 2], |u| u.to_array());
                            vertices.push(RenderVertex {
                                row: row_base + tri[k],
                                uv,
                            });
                            vertices.len() as u32 - 1
                        });
                        indices.push(id);
                    }
                }
            }
            let centre = p.iter().copied().sum::<Vec3>() / p.len().max(1) as f32;
            for ((r, (o, culled)), &start) in
                mesh.material_ranges.iter().zip(&ranges).zip(&range_starts)
            {
                let (range, culled) = (start..start + 3 * o.len() as u32, *culled);
                // A fully transparent material (alpha 0: MTL `d 0`, ICT's eye overlays) is
                // left out rather than drawn opaque.
                let invisible = mesh
                    .materials
                    .get(r.material as usize)
                    .is_some_and(|m| m.base_color[3] <= 0.0);
                if let Some(&m) = mesh_material_index.get(r.material as usize) {
                    let split = range.start + 3 * culled;
                    let parts = if mesh_closed {
                        [(range, true), (0..0, false)]
                    } else {
                        [(range.start..split, true), (split..range.end, false)]
                    };
                    for (range, cull) in parts {
                        if !range.is_empty() && !invisible {
                            draws.push((range, m));
                            centres.push(centre);
                            cull_back.push(cull);
                            textured.push(is_textured(r.material));
                        }
                    }
                }
            }
            row_base += mesh.positions.len() as u32;
        }
        if vertices.is_empty() {
            vertices.push(RenderVertex {
                row: 0,
                uv: [0.0; 2],
            });
        }
        gpu.check_buffer_size(
            "the head's render vertices",
            size_of_val(&vertices[..]) as u64,
        )?;
        gpu.check_buffer_size(
            "the head's triangle indices",
            size_of_val(&indices[..]) as u64,
        )?;
        let vertices_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("HeadDraw::vertices"),
            contents: bytemuck::cast_slice(&vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
        indices.resize(indices.len().max(3), 0);
        let indices_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("HeadDraw::indices"),
            contents: bytemuck::cast_slice(&indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        let frame_uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("HeadDraw::frame_uniforms"),
            size: size_of::<FrameUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let frame_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("HeadDraw::frame_bind_group"),
            layout: &self.frame_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: frame_uniforms.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: deformer.positions().as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: deformer.normals().as_entire_binding(),
                },
            ],
        });
        Ok(HeadDraw {
            vertices: vertices_buf,
            indices: indices_buf,
            positions: deformer.positions().clone(),
            normals: deformer.normals().clone(),
            frame_uniforms,
            frame_bind_group,
            materials,
            _textures: textures,
            order: std::sync::Mutex::new((0..draws.len()).collect()),
            draws,
            cull_back,
            textured,
            centres,
        })
    }

    /// Writes the camera and lights for this frame.
    pub fn set_camera(&self, gpu: &Gpu, draw: &HeadDraw, camera: &Camera, aspect: f32) {
        let eye = camera.eye();
        if let Ok(mut order) = draw.order.lock() {
            order.sort_by(|&a, &b| {
                draw.centres[a]
                    .distance_squared(eye)
                    .total_cmp(&draw.centres[b].distance_squared(eye))
            });
        }
        let shading_from_head = shading_from_head(camera);
        let u = FrameUniforms {
            clip_from_head: camera.clip_from_head(aspect),
            shading_from_head,
            head_up: shading_from_head.transform_vector3(Vec3::Y).extend(0.0),
        };
        gpu.queue
            .write_buffer(&draw.frame_uniforms, 0, bytemuck::bytes_of(&u));
    }

    /// Records the draw of `draw` into a render pass on `color` (MSAA) resolving to `resolve`.
    pub fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        draw: &HeadDraw,
        color: &wgpu::TextureView,
        resolve: &wgpu::TextureView,
        depth: &wgpu::TextureView,
        background: [f32; 3],
    ) {
        self.encode_draw(encoder, draw, color, Some(resolve), depth, background);
    }

    /// [`encode`](Self::encode), or with no `resolve` the samples are stored in `color` for a
    /// resolve of its own (`OffscreenTarget::encode_resolve`: the benchmark times the passes
    /// apart).
    pub fn encode_draw(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        draw: &HeadDraw,
        color: &wgpu::TextureView,
        resolve: Option<&wgpu::TextureView>,
        depth: &wgpu::TextureView,
        background: [f32; 3],
    ) {
        // The clear colour is given in sRGB like `--background`: an sRGB target wants it
        // linear, a UNORM one holding sRGB bytes (see `encode_srgb_constant`) as it is.
        let srgb_target = self.format.is_srgb();
        let lin = |c: f32| {
            if !srgb_target {
                c
            } else if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("Renderer::pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: color,
                depth_slice: None,
                resolve_target: resolve,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: lin(background[0]) as f64,
                        g: lin(background[1]) as f64,
                        b: lin(background[2]) as f64,
                        a: 1.0,
                    }),
                    store: if resolve.is_some() {
                        wgpu::StoreOp::Discard
                    } else {
                        wgpu::StoreOp::Store
                    },
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &draw.frame_bind_group, &[]);
        pass.set_index_buffer(draw.indices.slice(..), wgpu::IndexFormat::Uint32);
        let order = draw.order.lock().map(|o| o.clone()).unwrap_or_default();
        // Vertex buffers are bound again only where a draw's kind differs from the last one's.
        let mut bound: Option<bool> = None;
        for i in order {
            let (range, m) = &draw.draws[i];
            let textured = draw.textured[i];
            if bound != Some(textured) {
                if textured {
                    pass.set_vertex_buffer(0, draw.vertices.slice(..));
                } else {
                    pass.set_vertex_buffer(0, draw.positions.slice(..));
                    pass.set_vertex_buffer(1, draw.normals.slice(..));
                }
                bound = Some(textured);
            }
            let untextured = usize::from(!textured);
            pass.set_pipeline(&self.pipelines[untextured][usize::from(draw.cull_back[i])]);
            pass.set_bind_group(1, &draw.materials[*m].0, &[]);
            pass.draw_indexed(range.clone(), 0, 0..1);
        }
    }
}

fn upload_texture(gpu: &Gpu, image: &image::RgbaImage) -> wgpu::Texture {
    let size = wgpu::Extent3d {
        width: image.width().max(1),
        height: image.height().max(1),
        depth_or_array_layers: 1,
    };
    let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("HeadDraw::texture"),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8UnormSrgb,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    gpu.queue.write_texture(
        wgpu::TexelCopyTextureInfo {
            texture: &texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        image.as_raw(),
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(4 * size.width),
            rows_per_image: Some(size.height),
        },
        size,
    );
    texture
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The light rig face.wgsl holds as constants in the shading frame is the portrait rig it
    /// was in the head frame: key high on the camera's left and in front, fill low on its
    /// right, from any view; the frame is rigid with the eye at its origin.
    #[test]
    fn the_shading_frame_carries_the_light_rig_that_follows_the_camera() {
        for (yaw, pitch) in [
            (0.0, 0.0),
            (35.0, 0.0),
            (-100.0, 20.0),
            (60.0, -45.0),
            (180.0, 80.0),
        ] {
            let camera = Camera {
                target: Vec3::new(0.3, 1.2, -0.4),
                radius: 5.0,
                yaw_deg: yaw,
                pitch_deg: pitch,
                fov_y_deg: 30.0,
                zoom: 1.0,
            };
            let s = shading_from_head(&camera);
            let eye = camera.eye();
            assert!(
                s.transform_point3(eye).length() < 1e-4,
                "the eye at the origin"
            );
            let forward = (camera.target - eye).normalize();
            let right = forward.cross(Vec3::Y).normalize();
            let up = right.cross(forward);
            // face.wgsl's KEY_TOWARDS and FILL_TOWARDS, as the head-frame rig defined them.
            let key = (-0.55 * right + 0.6 * up - 0.6 * forward).normalize();
            let fill = (0.7 * right - 0.1 * up - 0.7 * forward).normalize();
            let key_s = Vec3::new(-0.55, 0.6, 0.6).normalize();
            let fill_s = Vec3::new(0.7, -0.1, 0.7).normalize();
            // The hemisphere follows the head's +y, which stays upright in this frame.
            let up_s = s.transform_vector3(Vec3::Y);
            assert!(up_s.x.abs() < 1e-5 && (up_s.length() - 1.0).abs() < 1e-5);
            assert!(
                (up_s.y - up.y).abs() < 1e-5,
                "the camera's up sees the head's +y"
            );
            assert!(
                (s.transform_vector3(key) - key_s).length() < 1e-5,
                "key at {yaw}, {pitch}"
            );
            assert!((s.transform_vector3(fill) - fill_s).length() < 1e-5);
            // Rigid: lengths and the target's side kept (the target in front, -z).
            for v in [Vec3::X, Vec3::Y, Vec3::new(0.3, -2.0, 0.7)] {
                assert!((s.transform_vector3(v).length() - v.length()).abs() < 1e-5);
            }
            assert!(s.transform_point3(camera.target).z < 0.0);
        }
        // And the shader holds those constants, and the colours the head-frame rig had.
        let shader = include_str!("../../shaders/face.wgsl");
        for line in [
            "const KEY_TOWARDS = vec3<f32>(-0.55, 0.6, 0.6);",
            "const FILL_TOWARDS = vec3<f32>(0.7, -0.1, 0.7);",
            "const KEY_COLOR = vec3<f32>(1.0, 0.95, 0.88) * 0.85;",
            "const FILL_COLOR = vec3<f32>(0.75, 0.82, 1.0) * 0.3;",
            "const AMBIENT_SKY = vec3<f32>(0.24, 0.24, 0.27);",
            "const AMBIENT_GROUND = vec3<f32>(0.13, 0.11, 0.10);",
        ] {
            assert!(shader.contains(line), "face.wgsl lost `{line}`");
        }
    }
}
