// Sparse FAT deformation: one thread per vertex gathers its (FAP, interval displacements)
// entries from a CSR by vertex, then applies its mesh's rigid transform. Cost follows the
// number of non-zero FAT entries, not 68 × vertices.
//
// Keep in sync with src/gpu/deformer.rs (`DeformParams`) and src/fat/compile_csr.rs (`FatEntry`).

struct FatEntry {
    fap: u32,                // channel index 0..90: FAP number − 1, then visemes, expressions
    border_start: u32,       // into `borders`
    border_count: u32,       // interior borders; border_count + 1 displacements
    displacement_start: u32, // into `displacements`, relative to this chunk
};

struct DeformParams {
    row_start: u32,   // first vertex row of this chunk
    row_count: u32,   // rows in this chunk
    groups_x: u32,    // workgroups along x (dispatches wrap into y past 65535)
    groups_y: u32,   // workgroups along y
};

@group(0) @binding(0) var<uniform> params: DeformParams;
@group(0) @binding(1) var<storage, read> faps: array<f32>;                 // per channel: 68 FAPs (FAP units), then head viseme/expression weights (mpeg4::Channel)
@group(0) @binding(2) var<storage, read> transforms: array<mat4x4<f32>>;   // per mesh, posed_from_deformed
@group(0) @binding(3) var<storage, read> vertex_mesh: array<u32>;          // per row: mesh index
@group(0) @binding(4) var<storage, read> rest: array<vec4<f32>>;           // per row: head-frame rest position
@group(0) @binding(5) var<storage, read> row_offsets: array<u32>;          // chunk rows + 1, chunk-relative
@group(0) @binding(6) var<storage, read> entries: array<FatEntry>;         // this chunk's entries
@group(0) @binding(7) var<storage, read> borders: array<f32>;              // interval borders, FAP units
@group(0) @binding(8) var<storage, read> displacements: array<f32>;        // xyz packed, model units per FAP unit
@group(0) @binding(9) var<storage, read_write> deformed: array<vec4<f32>>; // per row: posed position

// Signed length of [0, f] ∩ interval k (ISO/IEC 14496-1 FaceDefMesh); same as
// `fat::interval_weight` on the CPU.
fn interval_weight(e: FatEntry, k: u32, f: f32) -> f32 {
    var lo = -3.0e38;
    var hi = 3.0e38;
    if (k > 0u) { lo = borders[e.border_start + k - 1u]; }
    if (k < e.border_count) { hi = borders[e.border_start + k]; }
    return clamp(f, lo, hi) - clamp(0.0, lo, hi);
}

@compute @workgroup_size(64)
fn deform(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_index) li: u32) {
    let local_row = (wg.y * params.groups_x + wg.x) * 64u + li;
    if (local_row >= params.row_count) { return; }
    let row = params.row_start + local_row;
    var p = rest[row].xyz;
    let end = row_offsets[local_row + 1u];
    for (var i = row_offsets[local_row]; i < end; i = i + 1u) {
        let e = entries[i];
        let f = faps[e.fap];
        if (f == 0.0) { continue; }
        for (var k = 0u; k <= e.border_count; k = k + 1u) {
            let w = interval_weight(e, k, f);
            let d = 3u * (e.displacement_start + k);
            p = p + w * vec3<f32>(displacements[d], displacements[d + 1u], displacements[d + 2u]);
        }
    }
    deformed[row] = transforms[vertex_mesh[row]] * vec4<f32>(p, 1.0);
}
