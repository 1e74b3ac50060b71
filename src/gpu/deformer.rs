//! GPU deformation: uploads the head and its sparse FAT once; per frame takes 68 FAP values
//! and the per-mesh transforms, and leaves posed positions and normals in GPU buffers.

use super::context::{Gpu, GpuError};
use crate::fat::{FapValues, FatCsr, FatEntry};
use crate::head::Head;
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec4};
use wgpu::util::DeviceExt;

/// Keep in sync with `shaders/deform.wgsl` (`DeformParams`) and `shaders/normals.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct ChunkParams {
    row_start: u32,
    row_count: u32,
    groups_x: u32,
    groups_y: u32,
}

/// Options for tests and benchmarks.
#[derive(Debug, Clone, Copy, Default)]
pub struct DeformerOptions {
    /// Split tables at this many bytes per storage binding instead of the device's limit
    /// (tests lower it to exercise chunking).
    pub max_binding_bytes: Option<u64>,
}

struct Chunk {
    params: ChunkParams,
    bind_group: wgpu::BindGroup,
    // Owned so they live as long as the bind group.
    _buffers: Vec<wgpu::Buffer>,
}

/// Long-lived GPU deformer for one head: pipelines, layouts and the head's static buffers.
pub struct Deformer {
    deform_pipeline: wgpu::ComputePipeline,
    normals_pipeline: wgpu::ComputePipeline,
    faps: wgpu::Buffer,
    transforms: wgpu::Buffer,
    deformed: wgpu::Buffer,
    normals: wgpu::Buffer,
    deform_chunks: Vec<Chunk>,
    normal_chunks: Vec<Chunk>,
    rows: u32,
    mesh_count: usize,
    entry_count: usize,
}

const WORKGROUP: u32 = 64;
const MAX_GROUPS: u32 = 65535;

fn storage_entry(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn uniform_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// Row ranges such that each range's per-row arrays stay within `limit` bytes:
/// `row_bytes` per row plus `item_bytes` for each of `items_of(row)`.
fn split_rows(
    rows: usize,
    limit: u64,
    row_bytes: u64,
    items: &[&dyn Fn(usize) -> u64],
    item_bytes: &[u64],
) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = 0;
    let mut used = vec![0u64; items.len()];
    let mut row_used = row_bytes; // the + 1 offset
    for r in 0..rows {
        let add: Vec<u64> = items
            .iter()
            .zip(item_bytes)
            .map(|(f, b)| f(r) * b)
            .collect();
        let over =
            row_used + row_bytes > limit || used.iter().zip(&add).any(|(u, a)| u + a > limit);
        if over && r > start {
            out.push((start, r));
            start = r;
            used.iter_mut().for_each(|u| *u = 0);
            row_used = row_bytes;
        }
        used.iter_mut().zip(&add).for_each(|(u, a)| *u += a);
        row_used += row_bytes;
    }
    if rows > start || out.is_empty() {
        out.push((start, rows));
    }
    out
}

impl ChunkParams {
    /// Rows `a..b`, with the dispatch wrapped into y past 65535 workgroups along x.
    fn rows(a: usize, b: usize) -> ChunkParams {
        let n = ((b - a) as u32).div_ceil(WORKGROUP).max(1);
        let x = n.min(MAX_GROUPS);
        ChunkParams {
            row_start: a as u32,
            row_count: (b - a) as u32,
            groups_x: x,
            groups_y: n.div_ceil(x),
        }
    }
}

/// Vertex → incident triangles as CSR, for the normals gather: #rows + 1 offsets into the
/// triangle indices (in triangle order) of each row; `triangles` holds 3 rows per triangle.
pub(super) fn vertex_triangles(rows: usize, triangles: &[u32]) -> (Vec<u32>, Vec<u32>) {
    let mut offsets = vec![0u32; rows + 1];
    for &v in triangles {
        offsets[v as usize + 1] += 1;
    }
    for r in 0..rows {
        offsets[r + 1] += offsets[r];
    }
    let mut fill = offsets.clone();
    let mut incident = vec![0u32; triangles.len()];
    for (i, &v) in triangles.iter().enumerate() {
        incident[fill[v as usize] as usize] = (i / 3) as u32;
        fill[v as usize] += 1;
    }
    (offsets, incident)
}

fn bind(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}

impl Deformer {
    /// Uploads `head`'s rest positions, triangles and the CSR of its FAT.
    pub fn new(
        gpu: &Gpu,
        head: &Head,
        csr: &FatCsr,
        options: DeformerOptions,
    ) -> Result<Deformer, GpuError> {
        let device = &gpu.device;
        let device_limit = device.limits().max_storage_buffer_binding_size as u64;
        let limit = options
            .max_binding_bytes
            .unwrap_or(device_limit)
            .min(device_limit);
        let rows = *csr.mesh_offsets.last().unwrap_or(&0) as usize;
        let whole = |what: &str, bytes: u64| {
            if bytes > device_limit {
                Err(GpuError::TooLarge {
                    what: what.to_string(),
                    bytes,
                    limit: device_limit,
                })
            } else {
                Ok(())
            }
        };
        whole("the head's vertex positions", rows as u64 * 16)?;

        let mut rest = Vec::with_capacity(rows);
        let mut vertex_mesh = Vec::with_capacity(rows);
        let mut triangles: Vec<u32> = Vec::new();
        for (m, mesh) in head.meshes.iter().enumerate() {
            let base = csr.mesh_offsets[m];
            rest.extend(
                mesh.positions
                    .iter()
                    .map(|&p| mesh.head_from_mesh.transform_point3(p).extend(1.0)),
            );
            vertex_mesh.extend(std::iter::repeat_n(m as u32, mesh.positions.len()));
            triangles.extend(mesh.triangles.iter().flat_map(|t| t.map(|v| v + base)));
        }
        whole("the head's triangles", triangles.len() as u64 * 4)?;
        whole(
            "the FAT's border table",
            std::mem::size_of_val(&csr.borders[..]) as u64,
        )?;
        let (incident_offsets, incident) = vertex_triangles(rows, &triangles);

        let storage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
        let init = |label: &str, contents: &[u8], usage: wgpu::BufferUsages| {
            // Checked before wgpu sees it: past the limit wgpu reports only a validation error.
            gpu.check_buffer_size(label, contents.len() as u64)?;
            // wgpu rejects zero-sized bindings: pad empty arrays to one element.
            let padded: &[u8] = if contents.is_empty() {
                &[0u8; 16]
            } else {
                contents
            };
            Ok::<_, GpuError>(
                device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents: padded,
                    usage,
                }),
            )
        };
        let faps = init(
            "Deformer::faps",
            bytemuck::cast_slice(&[0f32; crate::mpeg4::NUM_CHANNELS]),
            storage,
        )?;
        let transforms = init(
            "Deformer::transforms",
            bytemuck::cast_slice(&vec![Mat4::IDENTITY; head.meshes.len().max(1)]),
            storage,
        )?;
        let rest_buf = init("Deformer::rest", bytemuck::cast_slice(&rest), storage)?;
        let vertex_mesh_buf = init(
            "Deformer::vertex_mesh",
            bytemuck::cast_slice(&vertex_mesh),
            storage,
        )?;
        let borders = init(
            "Deformer::borders",
            bytemuck::cast_slice(&csr.borders),
            storage,
        )?;
        let triangles_buf = init(
            "Deformer::triangles",
            bytemuck::cast_slice(&triangles),
            storage,
        )?;
        // COPY_DST: on a CPU adapter the CPU deformer writes them instead (`deform_cpu.rs`).
        let out_usage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::VERTEX;
        let deformed = init("Deformer::deformed", bytemuck::cast_slice(&rest), out_usage)?;
        gpu.check_buffer_size("Deformer::normals", (rows.max(1) * 16) as u64)?;
        let normals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("Deformer::normals"),
            size: (rows.max(1) * 16) as u64,
            usage: out_usage,
            mapped_at_creation: false,
        });

        let deform_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("Deformer::deform_layout"),
            entries: &[
                uniform_entry(0),
                storage_entry(1, true),
                storage_entry(2, true),
                storage_entry(3, true),
                storage_entry(4, true),
                storage_entry(5, true),
                storage_entry(6, true),
                storage_entry(7, true),
                storage_entry(8, true),
                storage_entry(9, false),
            ],
        });
        let normals_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("Deformer::normals_layout"),
            entries: &[
                uniform_entry(0),
                storage_entry(1, true),
                storage_entry(2, true),
                storage_entry(3, true),
                storage_entry(4, true),
                storage_entry(5, false),
            ],
        });
        let pipeline = |label: &str, layout: &wgpu::BindGroupLayout, source: &str, entry: &str| {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
            let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: &[Some(layout)],
                immediate_size: 0,
            });
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(label),
                layout: Some(&pl),
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let deform_pipeline = pipeline(
            "Deformer::deform_pipeline",
            &deform_layout,
            include_str!("../../shaders/deform.wgsl"),
            "deform",
        );
        let normals_pipeline = pipeline(
            "Deformer::normals_pipeline",
            &normals_layout,
            include_str!("../../shaders/normals.wgsl"),
            "vertex_normals",
        );

        let entries_of = |r: usize| (csr.row_offsets[r + 1] - csr.row_offsets[r]) as u64;
        let disp_of = |r: usize| {
            csr.entries[csr.row_offsets[r] as usize..csr.row_offsets[r + 1] as usize]
                .iter()
                .map(|e| 3 * (e.border_count as u64 + 1))
                .sum::<u64>()
        };
        let mut deform_chunks = Vec::new();
        for (a, b) in split_rows(
            rows,
            limit,
            4,
            &[&entries_of, &disp_of],
            &[size_of::<FatEntry>() as u64, 4],
        ) {
            let (e0, e1) = (csr.row_offsets[a] as usize, csr.row_offsets[b] as usize);
            let d0 = csr.entries[e0..e1]
                .first()
                .map_or(0, |e| e.displacement_start as usize);
            let d1 = csr.entries[e0..e1]
                .last()
                .map_or(d0, |e| (e.displacement_start + e.border_count + 1) as usize);
            let offsets: Vec<u32> = csr.row_offsets[a..=b]
                .iter()
                .map(|o| o - e0 as u32)
                .collect();
            let entries: Vec<FatEntry> = csr.entries[e0..e1]
                .iter()
                .map(|e| FatEntry {
                    displacement_start: e.displacement_start - d0 as u32,
                    ..*e
                })
                .collect();
            let disp: &[f32] = csr.displacements[d0..d1].as_flattened();
            let params = ChunkParams::rows(a, b);
            let bufs = vec![
                init(
                    "Deformer::chunk_params",
                    bytemuck::bytes_of(&params),
                    wgpu::BufferUsages::UNIFORM,
                )?,
                init(
                    "Deformer::row_offsets",
                    bytemuck::cast_slice(&offsets),
                    storage,
                )?,
                init("Deformer::entries", bytemuck::cast_slice(&entries), storage)?,
                init(
                    "Deformer::displacements",
                    bytemuck::cast_slice(disp),
                    storage,
                )?,
            ];
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("Deformer::deform_bind_group"),
                layout: &deform_layout,
                entries: &[
                    bind(0, &bufs[0]),
                    bind(1, &faps),
                    bind(2, &transforms),
                    bind(3, &vertex_mesh_buf),
                    bind(4, &rest_buf),
                    bind(5, &bufs[1]),
                    bind(6, &bufs[2]),
                    bind(7, &borders),
                    bind(8, &bufs[3]),
                    bind(9, &deformed),
                ],
            });
            deform_chunks.push(Chunk {
                params,
                bind_group,
                _buffers: bufs,
            });
        }
        let incident_of = |r: usize| (incident_offsets[r + 1] - incident_offsets[r]) as u64;
        let mut normal_chunks = Vec::new();
        for (a, b) in split_rows(rows, limit, 4, &[&incident_of], &[4]) {
            let (i0, i1) = (incident_offsets[a] as usize, incident_offsets[b] as usize);
            let offsets: Vec<u32> = incident_offsets[a..=b]
                .iter()
                .map(|o| o - i0 as u32)
                .collect();
            let params = ChunkParams::rows(a, b);
            let bufs = vec![
                init(
                    "Deformer::normal_params",
                    bytemuck::bytes_of(&params),
                    wgpu::BufferUsages::UNIFORM,
                )?,
                init(
                    "Deformer::incident_offsets",
                    bytemuck::cast_slice(&offsets),
                    storage,
                )?,
                init(
                    "Deformer::incident",
                    bytemuck::cast_slice(&incident[i0..i1]),
                    storage,
                )?,
            ];
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("Deformer::normals_bind_group"),
                layout: &normals_layout,
                entries: &[
                    bind(0, &bufs[0]),
                    bind(1, &deformed),
                    bind(2, &triangles_buf),
                    bind(3, &bufs[1]),
                    bind(4, &bufs[2]),
                    bind(5, &normals),
                ],
            });
            normal_chunks.push(Chunk {
                params,
                bind_group,
                _buffers: bufs,
            });
        }
        // The static buffers stay alive through the bind groups that reference them.
        drop((rest_buf, vertex_mesh_buf, borders, triangles_buf));
        Ok(Deformer {
            deform_pipeline,
            normals_pipeline,
            faps,
            transforms,
            deformed,
            normals,
            deform_chunks,
            normal_chunks,
            rows: rows as u32,
            mesh_count: head.meshes.len(),
            entry_count: csr.entries.len(),
        })
    }

    /// Per-frame upload: the 68 FAP values and the per-mesh transforms (`posed_from_deformed`).
    pub fn set_frame(&self, gpu: &Gpu, values: &FapValues, transforms: &[Mat4]) {
        debug_assert_eq!(transforms.len(), self.mesh_count);
        gpu.queue
            .write_buffer(&self.faps, 0, bytemuck::cast_slice(values));
        if !transforms.is_empty() {
            gpu.queue
                .write_buffer(&self.transforms, 0, bytemuck::cast_slice(transforms));
        }
    }

    /// Records the deformation and the normals passes.
    pub fn encode(&self, encoder: &mut wgpu::CommandEncoder) {
        self.encode_passes(encoder, None);
    }

    /// Like [`encode`](Self::encode), with timestamps written around the deformation pass
    /// (query indices 0 and 1 of `queries`).
    pub fn encode_passes(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        queries: Option<&wgpu::QuerySet>,
    ) {
        self.encode_deform_pass(encoder, queries);
        self.encode_normals_pass(encoder);
    }

    /// The deformation pass alone (positions), timestamps 0 and 1 of `queries` around it.
    pub fn encode_deform_pass(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        queries: Option<&wgpu::QuerySet>,
    ) {
        let timestamp_writes = queries.map(|q| wgpu::ComputePassTimestampWrites {
            query_set: q,
            beginning_of_pass_write_index: Some(0),
            end_of_pass_write_index: Some(1),
        });
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("Deformer::deform_pass"),
            timestamp_writes,
        });
        pass.set_pipeline(&self.deform_pipeline);
        for c in &self.deform_chunks {
            pass.set_bind_group(0, &c.bind_group, &[]);
            pass.dispatch_workgroups(c.params.groups_x, c.params.groups_y, 1);
        }
    }

    /// The normals pass alone (reads the posed positions).
    pub fn encode_normals_pass(&self, encoder: &mut wgpu::CommandEncoder) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("Deformer::normals_pass"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&self.normals_pipeline);
        for c in &self.normal_chunks {
            pass.set_bind_group(0, &c.bind_group, &[]);
            pass.dispatch_workgroups(c.params.groups_x, c.params.groups_y, 1);
        }
    }

    /// Posed positions, #rows × vec4 (w = 1), head frame; rows are meshes concatenated.
    pub fn positions(&self) -> &wgpu::Buffer {
        &self.deformed
    }

    /// Unit normals, #rows × vec4 (w = 0).
    pub fn normals(&self) -> &wgpu::Buffer {
        &self.normals
    }

    pub fn rows(&self) -> u32 {
        self.rows
    }

    /// Number of table chunks (1 unless a table exceeds one storage binding).
    pub fn chunk_count(&self) -> usize {
        self.deform_chunks.len()
    }

    pub fn entry_count(&self) -> usize {
        self.entry_count
    }

    /// Deforms for `values` and reads positions and normals back (tests, `pose --gpu`).
    pub fn deform_and_read(
        &self,
        gpu: &Gpu,
        values: &FapValues,
        transforms: &[Mat4],
    ) -> Result<(Vec<Vec4>, Vec<Vec4>), GpuError> {
        self.set_frame(gpu, values, transforms);
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("Deformer::read"),
            });
        self.encode(&mut encoder);
        let bytes = self.rows.max(1) as u64 * 16;
        let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("Deformer::staging"),
            size: 2 * bytes,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        encoder.copy_buffer_to_buffer(&self.deformed, 0, &staging, 0, bytes);
        encoder.copy_buffer_to_buffer(&self.normals, 0, &staging, bytes, bytes);
        gpu.queue.submit([encoder.finish()]);
        let data = super::readback::read_buffer(gpu, &staging)?;
        let all: &[Vec4] = bytemuck::cast_slice(&data);
        let n = self.rows as usize;
        Ok((all[..n].to_vec(), all[n.max(1)..n.max(1) + n].to_vec()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_split_where_a_chunk_would_overflow() {
        let per_row = |r: usize| [3u64, 1, 4, 1, 5][r];
        let chunks = split_rows(5, 40, 4, &[&per_row], &[8]);
        // 8 bytes per item: rows 0+1 (32 bytes; +32 would be 64 > 40), 2+3 (40), 4 (40).
        assert_eq!(chunks, vec![(0, 2), (2, 4), (4, 5)]);
        assert_eq!(split_rows(0, 40, 4, &[&per_row], &[8]), vec![(0, 0)]);
        assert_eq!(split_rows(5, 1 << 20, 4, &[&per_row], &[8]), vec![(0, 5)]);
    }
}
