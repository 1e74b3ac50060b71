// Vertex normals of the deformed mesh: each vertex gathers the area-weighted normals of its
// incident triangles from a vertex → triangle CSR built at load (no atomics needed).
//
// Keep in sync with src/gpu/deformer.rs (`NormalParams`).

struct NormalParams {
    row_start: u32,
    row_count: u32,
    groups_x: u32,
    groups_y: u32,   // workgroups along y
};

@group(0) @binding(0) var<uniform> params: NormalParams;
@group(0) @binding(1) var<storage, read> deformed: array<vec4<f32>>;    // per row
@group(0) @binding(2) var<storage, read> triangles: array<u32>;         // 3 rows per triangle, all meshes
@group(0) @binding(3) var<storage, read> incident_offsets: array<u32>;  // chunk rows + 1, chunk-relative
@group(0) @binding(4) var<storage, read> incident: array<u32>;          // triangle indices of this chunk
@group(0) @binding(5) var<storage, read_write> normals: array<vec4<f32>>; // per row

@compute @workgroup_size(64)
fn vertex_normals(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_index) li: u32) {
    let local_row = (wg.y * params.groups_x + wg.x) * 64u + li;
    if (local_row >= params.row_count) { return; }
    var n = vec3<f32>(0.0);
    let end = incident_offsets[local_row + 1u];
    for (var i = incident_offsets[local_row]; i < end; i = i + 1u) {
        let t = 3u * incident[i];
        let a = deformed[triangles[t]].xyz;
        let b = deformed[triangles[t + 1u]].xyz;
        let c = deformed[triangles[t + 2u]].xyz;
        n = n + cross(b - a, c - a); // length = 2 × area: area weighting for free
    }
    let len = length(n);
    var out = vec3<f32>(0.0, 0.0, 1.0);
    if (len > 0.0) { out = n / len; }
    normals[params.row_start + local_row] = vec4<f32>(out, 0.0);
}
