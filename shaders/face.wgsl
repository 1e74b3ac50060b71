// Face shading: vertices from the deformer's posed positions and normals (pulled from storage
// for textured meshes, vertex attributes for untextured ones), a key + fill
// light rig with a soft specular, base colour × texture (or base colour alone, for untextured
// materials). Shading is linear; the output is sRGB-encoded here when the target is not an
// sRGB format (ENCODE_SRGB, set by the renderer from the target's format).
//
// Shading happens in the camera's frame (`shading_from_head`), where the light rig, which
// follows the camera, is made of constants: on lavapipe every uniform a fragment shader reads
// is paid again for each 4×4 block of each triangle, and reading the rig's seven vectors
// from the uniform buffer cost the cloned ICT head 12–20 % of its frame's CPU time (issue 14:
// interleaved A/B runs of the two builds).
//
// Keep in sync with src/gpu/renderer.rs (`FrameUniforms`, `MaterialUniforms`, `RenderVertex`,
// and the untextured pipelines' two Float32x4 vertex buffers: the deformer's rows).

struct FrameUniforms {
    clip_from_head: mat4x4<f32>,
    // Rigid: the eye at the origin, x to the camera's right, y its up, z towards the viewer.
    shading_from_head: mat4x4<f32>,
    // The head's +y in the shading frame (unit), which the ambient's sky and ground follow.
    head_up: vec4<f32>,
};

// The light rig, in the shading frame: a portrait key high on the camera's left and in front,
// a cool fill low on its right, a hemisphere ambient from the head's sky and ground.
const KEY_TOWARDS = vec3<f32>(-0.55, 0.6, 0.6); // towards the key light, not unit
const FILL_TOWARDS = vec3<f32>(0.7, -0.1, 0.7);
const KEY_COLOR = vec3<f32>(1.0, 0.95, 0.88) * 0.85;
const FILL_COLOR = vec3<f32>(0.75, 0.82, 1.0) * 0.3;
const AMBIENT_SKY = vec3<f32>(0.24, 0.24, 0.27);
const AMBIENT_GROUND = vec3<f32>(0.13, 0.11, 0.10);

struct MaterialUniforms {
    base_color: vec4<f32>,
};

// Keep in sync with src/gpu/renderer.rs (`encode_srgb_constant`): 1 when the colour target is
// a UNORM format that holds sRGB-encoded bytes, as the offscreen target does. A pipeline
// constant, not a uniform: resolved before the driver sees the shader (see fs_main's NOTE).
override ENCODE_SRGB: bool = false;

@group(0) @binding(0) var<uniform> frame: FrameUniforms;
@group(0) @binding(1) var<storage, read> positions: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> normals: array<vec4<f32>>;
@group(1) @binding(0) var<uniform> material: MaterialUniforms;
@group(1) @binding(1) var base_texture: texture_2d<f32>;
@group(1) @binding(2) var base_sampler: sampler;

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
};

@vertex
fn vs_main(@location(0) row: u32, @location(1) uv: vec2<f32>) -> VertexOut {
    var out: VertexOut;
    let p = positions[row];
    out.clip = frame.clip_from_head * vec4<f32>(p.xyz, 1.0);
    out.position = (frame.shading_from_head * vec4<f32>(p.xyz, 1.0)).xyz;
    out.normal = (frame.shading_from_head * vec4<f32>(normals[row].xyz, 0.0)).xyz;
    out.uv = uv;
    return out;
}

// An untextured material's corners carry no UV, so they are the deformer's rows themselves:
// positions and normals come in as vertex attributes, which llvmpipe fetches vectorised
// (storage-buffer loads cost the cloned ICT head's frame ~7 %, issue 14), and no UV varying
// goes through its triangle setup.
struct VertexOutUntextured {
    @builtin(position) clip: vec4<f32>,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
};

@vertex
fn vs_untextured(@location(0) p: vec4<f32>, @location(1) n: vec4<f32>) -> VertexOutUntextured {
    var out: VertexOutUntextured;
    out.clip = frame.clip_from_head * vec4<f32>(p.xyz, 1.0);
    out.position = (frame.shading_from_head * vec4<f32>(p.xyz, 1.0)).xyz;
    out.normal = (frame.shading_from_head * vec4<f32>(n.xyz, 0.0)).xyz;
    return out;
}

// Key + fill + hemisphere light and a soft specular on `albedo`, linear RGB; `normal` and
// `position` in the shading frame.
fn shade(albedo: vec3<f32>, normal: vec3<f32>, position: vec3<f32>, front: bool) -> vec3<f32> {
    var n = normalize(normal);
    if (!front) { n = -n; } // open meshes (lashes, mouth) are seen from both sides
    let v = normalize(-position);
    // Constants: folded when the driver compiles the shader.
    let key_dir = normalize(KEY_TOWARDS);
    let fill_dir = normalize(FILL_TOWARDS);
    // Half-Lambert wrap on the key keeps the terminator soft, as skin scatters light.
    let key = max((dot(n, key_dir) + 0.3) / 1.3, 0.0);
    let fill = max(dot(n, fill_dir), 0.0);
    let hemi = mix(AMBIENT_GROUND, AMBIENT_SKY, 0.5 + 0.5 * dot(n, frame.head_up.xyz));
    let h = normalize(key_dir + v);
    // x^24 by squaring: llvmpipe evaluates pow() as exp2(log2()), several times dearer.
    let c = max(dot(n, h), 0.0);
    let c3 = c * c * c;
    let c6 = c3 * c3;
    let c12 = c6 * c6;
    let spec = 0.12 * (c12 * c12) * key;
    return albedo * (hemi + key * KEY_COLOR + fill * FILL_COLOR) + spec * KEY_COLOR;
}

// sRGB's transfer function (IEC 61966-2-1), once per pixel: lavapipe applies it on every
// sample store into an sRGB target instead, four times per pixel with MSAA 4×. Above the
// linear toe, 1.055 c^(1/2.4) − 0.055 is a rational function of t = √c, fitted minimax on
// [0.0031308, 1]: within 0.030/255 of the exact curve, so the bytes match it but for ~1.9 % of
// inputs (a uniform sweep of [0, 1]), off by one. NOTE: `pow` there (exp2 ∘ log2 on llvmpipe) took half of what the
// UNORM target saved; a square root and a division are a fraction of it.
fn output(linear: vec3<f32>) -> vec4<f32> {
    let c = clamp(linear, vec3<f32>(0.0), vec3<f32>(1.0));
    let t = sqrt(c);
    let curve = ((4.53211816 * t + 1.43965454) * t - 0.0438045671)
        / ((0.38164246 * t + 4.54702742) * t + 1.0);
    let encoded = select(curve, 12.92 * c, c <= vec3<f32>(0.0031308));
    // A select, not an `if`: the shaders keep no branch on anything uniform (fs_main's NOTE).
    // With a pipeline constant for its condition the driver may fold it; whether lavapipe does
    // is not measured (the sRGB target is only drawn into by a test).
    return vec4<f32>(select(linear, encoded, ENCODE_SRGB), 1.0);
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    // NOTE: no branch on a uniform here. Mesa's lavapipe 22.3 (Debian 12, CI) "inlines" a
    // uniform that an `if` tests: on every bind of a material it compiles a new fragment
    // shader with the value folded in and never frees it (lvp_execute.c,
    // update_inline_shader_state), about 0.45 MB and an LLVM compile per draw. Textured and
    // untextured materials are two pipelines instead (fs_untextured).
    // tests/gpu.rs (no_shader_branches_on_uniforms_alone) keeps every shader so.
    // Mesh v is bottom-up; texture rows are top-down.
    let albedo = material.base_color
        * textureSample(base_texture, base_sampler, vec2<f32>(in.uv.x, 1.0 - in.uv.y));
    return output(shade(albedo.rgb, in.normal, in.position, front));
}

// The same without the texture: sampling even a 1×1 white texel cost llvmpipe a sixth of the
// cloned ICT head's draw (issue 14), and base_color × white is base_color exactly.
@fragment
fn fs_untextured(in: VertexOutUntextured, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    return output(shade(material.base_color.rgb, in.normal, in.position, front));
}
