//! A head with its FATs as glTF 2.0 morph targets, which Blender and three.js open.
//!
//! Each mesh keeps its vertices in file order (one glTF mesh and node per faplay mesh, the
//! node carrying `head_from_mesh`); each FAP with a table on it becomes one morph target named
//! after the FAP (MPEG-4 name), the displacement at FAP value 1024, listed in
//! `mesh.extras.targetNames` with `fapAmplitudes` (1024) and the feature points on that
//! mesh in `featurePoints` (`{"2.1": {"mesh": name, "vertex": i}}`). The first mesh's extras also
//! carry `fapu` (IRISD0, ES0, ENS0, MNS0, MW0) so a head whose points cannot define them (Song
//! has no 9.15) reads back with the same units. A head's own viseme or expression table becomes a
//! target named `viseme_PP` … / `expression_joy` … at weight 1 (amplitude 1).
//!
//! Each vertex carries its rest normal (area-weighted, as faplay's renderer computes them) and
//! each target the change of the normals at that amplitude, so viewers shade it smooth and as
//! it moves. Targets are sparse accessors: only the vertices a FAP moves are stored. Materials are double-sided, as faplay draws
//! every triangle from both sides (open lashes, hair shells).
//!
//! What morph targets cannot hold, and is approximated: piecewise-linear tables become the
//! straight line through their value at 1024; rotations (eyeballs, head) are left out; rigid
//! translations (the lower teeth with the jaw) become targets of that mesh. Each material of a
//! mesh is a primitive of its own sharing the vertices; a vertex with several UVs (a seam) is
//! copied after the file's vertices ([`Seams`]). Base-colour textures are embedded as PNG.

use super::table::{Fat, TransformKind, interval_weight};
use crate::head::{FeaturePoints, Head};
use crate::mpeg4;
use glam::Vec3;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::path::Path;

const AMPLITUDE: f32 = 1024.0;

/// The value a channel's morph target shows: FAPs at [`AMPLITUDE`], a head's own viseme or
/// expression at weight 1 (its table is its displacement at full strength).
fn amplitude(channel: u8) -> f32 {
    match mpeg4::Channel::of(channel).is_some_and(|c| c.is_weight()) {
        true => 1.0,
        false => AMPLITUDE,
    }
}

/// A mesh's vertices as glTF needs them, one UV each: the file's own vertices first, in order
/// (so feature points and vertex indices stay valid), then a copy of every vertex for each
/// further UV it has at a seam; `mesh.extras.seamVertices` lists the original of each copy.
struct Seams {
    /// Original vertex of each written vertex (#V' ≥ #V).
    of: Vec<u32>,
    /// Triangles over the written vertices (#T).
    triangles: Vec<[u32; 3]>,
    /// glTF UVs (v top-down) of the written vertices; `None` without UVs.
    uvs: Option<Vec<[f32; 2]>>,
}

fn split_seams(mesh: &crate::head::Mesh) -> Seams {
    let n = mesh.positions.len();
    let mut of: Vec<u32> = (0..n as u32).collect();
    if mesh.uvs.is_empty() || mesh.triangle_uvs.len() != mesh.triangles.len() {
        return Seams {
            of,
            triangles: mesh.triangles.clone(),
            uvs: None,
        };
    }
    let flip = |u: glam::Vec2| [u.x, 1.0 - u.y]; // glTF's v runs top-down
    let mut uv: Vec<Option<[f32; 2]>> = vec![None; n];
    let mut copies: std::collections::HashMap<(u32, [u32; 2]), u32> = Default::default();
    let mut triangles = mesh.triangles.clone();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            let v = tri[k];
            let u = flip(mesh.uvs[mesh.triangle_uvs[t][k] as usize]);
            match uv[v as usize] {
                None => uv[v as usize] = Some(u),
                Some(first) if first == u => {}
                Some(_) => {
                    let key = (v, u.map(f32::to_bits));
                    let copy = *copies.entry(key).or_insert_with(|| {
                        of.push(v);
                        uv.push(Some(u));
                        of.len() as u32 - 1
                    });
                    triangles[t][k] = copy;
                }
            }
        }
    }
    Seams {
        of,
        triangles,
        uvs: Some(uv.into_iter().map(|u| u.unwrap_or([0.0, 0.0])).collect()),
    }
}

/// What an export adds to the head and its targets.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExportOptions {
    /// Metres per unit of the head file (glTF means metres): the scale of the root node.
    /// `None`: guessed from the head's size ([`guess_unit`]).
    pub metres_per_unit: Option<f32>,
    /// FAP streams as morph-weight animations.
    pub animations: Vec<WeightAnimation>,
}

/// A FAP stream sampled for an animation: frame times (seconds, increasing) and the values of
/// every FAP at each (each FAP in its FAPU).
#[derive(Debug, Clone, PartialEq)]
pub struct WeightAnimation {
    pub name: String,
    pub times: Vec<f32>,
    pub values: Vec<crate::fap::FapValues>,
}

/// Units a head file is likely in, by its height against a human head's (about 0.25 m with
/// the neck): the one that brings it nearest, as (metres per unit, name).
pub fn guess_unit(head: &Head) -> (f32, &'static str) {
    const UNITS: [(f32, &str); 5] = [
        (1.0, "m"),
        (0.1, "dm"),
        (0.0254, "in"),
        (0.01, "cm"),
        (0.001, "mm"),
    ];
    let height = head.bounds().map_or(0.0, |(lo, hi)| hi.y - lo.y);
    if !(height.is_finite() && height > 0.0) {
        return UNITS[0];
    }
    *UNITS
        .iter()
        .min_by(|a, b| {
            let off = |u: f32| (height * u / 0.25).ln().abs();
            off(a.0).total_cmp(&off(b.0))
        })
        .expect("units")
}

/// Builds the glTF JSON and its binary buffer, the unit guessed and no animation.
pub fn gltf_document(fat: &Fat, head: &Head, points: &FeaturePoints) -> (Value, Vec<u8>) {
    gltf_document_with(fat, head, points, &ExportOptions::default())
}

/// Builds the glTF JSON and its binary buffer.
pub fn gltf_document_with(
    fat: &Fat,
    head: &Head,
    points: &FeaturePoints,
    options: &ExportOptions,
) -> (Value, Vec<u8>) {
    let mut bin: Vec<u8> = Vec::new();
    let mut views: Vec<Value> = Vec::new();
    let mut accessors: Vec<Value> = Vec::new();
    // Pushes `bytes` as a buffer view and returns the accessor made on it; with a null
    // accessor, returns the view; an accessor that is sparse is added as it is (no bytes).
    let mut push = |bytes: &[u8], target: Option<u32>, accessor: Value| -> usize {
        if accessor.get("sparse").is_some() {
            accessors.push(accessor);
            return accessors.len() - 1;
        }
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        let mut view = json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len()});
        if let Some(t) = target {
            view["target"] = json!(t);
        }
        bin.extend_from_slice(bytes);
        views.push(view);
        if accessor.is_null() {
            return views.len() - 1;
        }
        let mut a = accessor;
        a["bufferView"] = json!(views.len() - 1);
        accessors.push(a);
        accessors.len() - 1
    };
    let vec3 = |v: &[Vec3], push: &mut dyn FnMut(&[u8], Option<u32>, Value) -> usize| {
        let lo = v.iter().fold(Vec3::splat(f32::MAX), |a, b| a.min(*b));
        let hi = v.iter().fold(Vec3::splat(f32::MIN), |a, b| a.max(*b));
        let (lo, hi) = if v.is_empty() {
            (Vec3::ZERO, Vec3::ZERO)
        } else {
            (lo, hi)
        };
        push(
            bytemuck::cast_slice(v),
            Some(34962),
            json!({"componentType": 5126, "count": v.len(), "type": "VEC3", "min": lo.to_array(), "max": hi.to_array()}),
        )
    };
    // A sparse accessor over `v`: zeros but for the non-zero vectors, stored as (index, value)
    // pairs; min and max over all of `v` (glTF requires them for POSITION, zeros included).
    let sparse_vec3 =
        |v: &[Vec3], tiny: f32, push: &mut dyn FnMut(&[u8], Option<u32>, Value) -> usize| {
            // NOTE: entries shorter than `tiny` are left out (feathered tables and smoothed clones
            // have long tails far below anything visible; a test bounds the pose difference).
            let nonzero: Vec<u32> = (0..v.len() as u32)
                .filter(|&i| v[i as usize].length() > tiny)
                .collect();
            let v: Vec<Vec3> = (0..v.len())
                .map(|i| {
                    if v[i].length() > tiny {
                        v[i]
                    } else {
                        Vec3::ZERO
                    }
                })
                .collect();
            let v = v.as_slice();
            if nonzero.is_empty() {
                return vec3(v, push);
            }
            let lo = v.iter().fold(Vec3::splat(f32::MAX), |a, b| a.min(*b));
            let hi = v.iter().fold(Vec3::splat(f32::MIN), |a, b| a.max(*b));
            let values: Vec<Vec3> = nonzero.iter().map(|&i| v[i as usize]).collect();
            // 16-bit indices where the mesh allows them: a quarter of each entry's bytes.
            let (indices, index_type) = if v.len() <= u16::MAX as usize + 1 {
                let short: Vec<u16> = nonzero.iter().map(|&i| i as u16).collect();
                (push(bytemuck::cast_slice(&short), None, Value::Null), 5123)
            } else {
                (
                    push(bytemuck::cast_slice(&nonzero), None, Value::Null),
                    5125,
                )
            };
            let values = push(bytemuck::cast_slice(&values), None, Value::Null);
            push(
                &[],
                None,
                json!({"componentType": 5126, "count": v.len(), "type": "VEC3",
                   "min": lo.to_array(), "max": hi.to_array(),
                   "sparse": {"count": nonzero.len(),
                              "indices": {"bufferView": indices, "componentType": index_type},
                              "values": {"bufferView": values}}}),
            )
        };
    let mut meshes = Vec::new();
    let mut nodes = Vec::new();
    // The FAPs of each mesh's targets, in target order, for the animations.
    let mut target_faps: Vec<Vec<u8>> = Vec::new();
    let mut materials = Vec::new();
    // Base-colour textures, each image once; written as PNG after the geometry. Their rows are
    // as faplay samples them, which is glTF's top-down v for the UVs written below.
    let mut images: Vec<&crate::head::Texture> = Vec::new();
    // Per mesh, per material: the image index of its base-colour texture.
    let texture_of: Vec<Vec<Option<usize>>> = head
        .meshes
        .iter()
        .map(|mesh| {
            mesh.materials
                .iter()
                .map(|mat| {
                    let tex = mat.texture.as_ref()?;
                    match images
                        .iter()
                        .position(|t| std::sync::Arc::ptr_eq(&t.image, &tex.image))
                    {
                        Some(i) => Some(i),
                        None => {
                            images.push(tex);
                            Some(images.len() - 1)
                        }
                    }
                })
                .collect()
        })
        .collect();
    for (m, mesh) in head.meshes.iter().enumerate() {
        let mesh_from_head = mesh.head_from_mesh.inverse();
        // Per channel, the displacement at its amplitude of every vertex, mesh-local.
        let mut targets: BTreeMap<u8, Vec<Vec3>> = BTreeMap::new();
        for def in fat.meshes.iter().filter(|d| d.mesh == m) {
            let t = targets
                .entry(def.fap)
                .or_insert_with(|| vec![Vec3::ZERO; mesh.positions.len()]);
            let unit = fat.fapu.for_fap(def.fap);
            for (k, &v) in def.vertices.iter().enumerate() {
                let d: Vec3 = (0..def.interval_count())
                    .map(|i| {
                        interval_weight(&def.interval_borders, i, amplitude(def.fap))
                            * def.displacements_of(k)[i]
                    })
                    .sum();
                t[v as usize] += mesh_from_head.transform_vector3(d * unit);
            }
        }
        for tr in fat.transforms.iter().filter(|t| t.meshes.contains(&m)) {
            if let TransformKind::Translation { direction } = tr.kind {
                let d = mesh_from_head
                    .transform_vector3(direction * (AMPLITUDE * fat.fapu.for_fap(tr.fap)));
                let t = targets
                    .entry(tr.fap)
                    .or_insert_with(|| vec![Vec3::ZERO; mesh.positions.len()]);
                t.iter_mut().for_each(|x| *x += d);
            }
        }
        let seams = split_seams(mesh);
        let tiny_motion = {
            let lo = mesh
                .positions
                .iter()
                .fold(Vec3::splat(f32::MAX), |a, b| a.min(*b));
            let hi = mesh
                .positions
                .iter()
                .fold(Vec3::splat(f32::MIN), |a, b| a.max(*b));
            1e-6 * (hi - lo).length().max(0.0)
        };
        let spread =
            |v: &[Vec3]| -> Vec<Vec3> { seams.of.iter().map(|&o| v[o as usize]).collect() };
        let position = vec3(&spread(&mesh.positions), &mut push);
        let rest_normals = crate::geometry::vertex_normals(&mesh.positions, &mesh.triangles);
        let normal = vec3(&spread(&rest_normals), &mut push);
        let mut attributes = json!({"POSITION": position, "NORMAL": normal});
        if let Some(uv) = &seams.uvs {
            let a = push(
                bytemuck::cast_slice(uv),
                Some(34962),
                json!({"componentType": 5126, "count": uv.len(), "type": "VEC2"}),
            );
            attributes["TEXCOORD_0"] = json!(a);
        }
        let morph: Vec<Value> = targets
            .values()
            .map(|t| {
                let posed: Vec<Vec3> = mesh.positions.iter().zip(t).map(|(p, d)| *p + *d).collect();
                let normals = crate::geometry::vertex_normals(&posed, &mesh.triangles);
                let dn: Vec<Vec3> = normals
                    .iter()
                    .zip(&rest_normals)
                    .map(|(n, r)| *n - *r)
                    .collect();
                // Positions to a millionth of the mesh's size; normals to 1e-3 (0.06°, below
                // anything shading shows).
                json!({"POSITION": sparse_vec3(&spread(t), tiny_motion, &mut push),
                       "NORMAL": sparse_vec3(&spread(&dn), 1e-3, &mut push)})
            })
            .collect();
        let names: Vec<String> = targets
            .keys()
            .map(|&f| mpeg4::Channel::of(f).map_or(format!("fap{f}"), |c| c.name()))
            .collect();
        let amplitudes: Vec<f32> = targets.keys().map(|&f| amplitude(f)).collect();
        target_faps.push(targets.keys().copied().collect());
        let mut fps = serde_json::Map::new();
        for (label, sp) in points
            .points
            .iter()
            .chain(points.anchors.iter().map(|(l, s)| (l, s)))
        {
            if sp.mesh == m && !fps.contains_key(&label.to_string()) {
                fps.insert(
                    label.to_string(),
                    json!({"mesh": mesh.name, "vertex": sp.nearest_vertex(head)}),
                );
            }
        }
        let mut extras = json!({"targetNames": names, "fapAmplitudes": amplitudes, "featurePoints": fps, "primitivesShareVertices": true});
        if seams.of.len() > mesh.positions.len() {
            extras["seamVertices"] = json!(&seams.of[mesh.positions.len()..]);
        }
        if m == 0 {
            let f = fat.fapu;
            extras["fapu"] = json!({"IRISD0": f.irisd * 1024.0, "ES0": f.es * 1024.0, "ENS0": f.ens * 1024.0, "MNS0": f.mns * 1024.0, "MW0": f.mw * 1024.0});
        }
        // One primitive per material, all sharing the vertices and their targets.
        let mut primitives = Vec::new();
        for (k, mat) in mesh.materials.iter().enumerate() {
            let indices: Vec<u32> = mesh
                .material_ranges
                .iter()
                .filter(|r| r.material as usize == k)
                .flat_map(|r| {
                    seams.triangles[r.start as usize..r.end as usize]
                        .iter()
                        .flatten()
                })
                .copied()
                .collect();
            if indices.is_empty() && k > 0 {
                continue;
            }
            // 16-bit indices where the vertices allow them, as viewers prefer.
            let index = if seams.of.len() <= u16::MAX as usize {
                let short: Vec<u16> = indices.iter().map(|&i| i as u16).collect();
                push(
                    bytemuck::cast_slice(&short),
                    Some(34963),
                    json!({"componentType": 5123, "count": short.len(), "type": "SCALAR"}),
                )
            } else {
                push(
                    bytemuck::cast_slice(&indices),
                    Some(34963),
                    json!({"componentType": 5125, "count": indices.len(), "type": "SCALAR"}),
                )
            };
            let mut pbr = json!({"baseColorFactor": mat.base_color, "metallicFactor": 0.0, "roughnessFactor": 0.7});
            if let Some(i) = texture_of[m][k] {
                pbr["baseColorTexture"] = json!({"index": i});
            }
            materials
                .push(json!({"name": mat.name, "pbrMetallicRoughness": pbr, "doubleSided": true}));
            let mut primitive = json!({"attributes": attributes, "indices": index, "material": materials.len() - 1, "mode": 4});
            if !morph.is_empty() {
                primitive["targets"] = json!(morph);
            }
            primitives.push(primitive);
        }
        let mut gmesh = json!({"name": mesh.name, "primitives": primitives, "extras": extras});
        if !names.is_empty() {
            gmesh["weights"] = json!(vec![0.0; names.len()]);
        }
        meshes.push(gmesh);
        let mut node = json!({"name": mesh.name, "mesh": m});
        if mesh.head_from_mesh != glam::Mat4::IDENTITY {
            node["matrix"] = json!(mesh.head_from_mesh.to_cols_array());
        }
        nodes.push(node);
    }
    // Morph weights per frame: a FAP's value over its target's amplitude. Viewers widen a
    // shape key's range from its keyframes, so negative FAPs play too.
    let mut animations = Vec::new();
    for anim in &options.animations {
        if anim.times.is_empty() || anim.times.len() != anim.values.len() {
            animations
                .push(json!({"name": anim.name, "samplers": [], "channels": [], "_input": null}));
            continue;
        }
        let lo = anim.times.iter().cloned().fold(f32::MAX, f32::min);
        let hi = anim.times.iter().cloned().fold(f32::MIN, f32::max);
        let input = push(
            bytemuck::cast_slice(&anim.times),
            None,
            json!({"componentType": 5126, "count": anim.times.len(), "type": "SCALAR", "min": [lo], "max": [hi]}),
        );
        let (mut samplers, mut channels) = (Vec::new(), Vec::new());
        for (m, faps) in target_faps.iter().enumerate() {
            if faps.is_empty() {
                continue;
            }
            let weights: Vec<f32> = anim
                .values
                .iter()
                .flat_map(|v| faps.iter().map(|&f| v[f as usize - 1] / amplitude(f)))
                .collect();
            let output = push(
                bytemuck::cast_slice(&weights),
                None,
                json!({"componentType": 5126, "count": weights.len(), "type": "SCALAR"}),
            );
            samplers.push(json!({"input": input, "output": output, "interpolation": "LINEAR"}));
            channels.push(
                json!({"sampler": samplers.len() - 1, "target": {"node": m, "path": "weights"}}),
            );
        }
        animations.push(
            json!({"name": anim.name, "samplers": samplers, "channels": channels, "_input": input}),
        );
    }
    // Meshes the FAT turns (eyeballs, the head) hang under a motion node of their own, at
    // rest the identity, that the animations turn about the pivots: `mesh_transforms` without
    // its translations, which are targets already.
    let turned: Vec<usize> = (0..head.meshes.len())
        .filter(|&m| {
            fat.transforms.iter().any(|t| {
                t.meshes.contains(&m) && !matches!(t.kind, TransformKind::Translation { .. })
            })
        })
        .collect();
    let mut motion_of = vec![None; head.meshes.len()];
    for &m in &turned {
        nodes.push(json!({"name": format!("{}_motion", head.meshes[m].name), "children": [m]}));
        motion_of[m] = Some(nodes.len() - 1);
    }
    let turning = Fat {
        fapu: fat.fapu,
        meshes: Vec::new(),
        transforms: fat
            .transforms
            .iter()
            .filter(|t| !matches!(t.kind, TransformKind::Translation { .. }))
            .cloned()
            .collect(),
    };
    for (anim, json_anim) in options.animations.iter().zip(animations.iter_mut()) {
        if turned.is_empty() || json_anim["_input"].is_null() {
            continue;
        }
        let input = json_anim["_input"].clone();
        let per_frame: Vec<Vec<glam::Mat4>> = anim
            .values
            .iter()
            .map(|v| super::evaluate::mesh_transforms(&turning, head.meshes.len(), v))
            .collect();
        for &m in &turned {
            let (rotations, translations): (Vec<[f32; 4]>, Vec<[f32; 3]>) = per_frame
                .iter()
                .map(|t| {
                    let (_, r, tr) = t[m].to_scale_rotation_translation();
                    (r.to_array(), tr.to_array())
                })
                .unzip();
            let r = push(
                bytemuck::cast_slice(&rotations),
                None,
                json!({"componentType": 5126, "count": rotations.len(), "type": "VEC4"}),
            );
            let t = push(
                bytemuck::cast_slice(&translations),
                None,
                json!({"componentType": 5126, "count": translations.len(), "type": "VEC3"}),
            );
            let node = motion_of[m].expect("turned meshes have a motion node");
            for (output, path) in [(r, "rotation"), (t, "translation")] {
                let samplers = json_anim["samplers"].as_array_mut().expect("samplers");
                samplers.push(json!({"input": input, "output": output, "interpolation": "LINEAR"}));
                let k = samplers.len() - 1;
                json_anim["channels"]
                    .as_array_mut()
                    .expect("channels")
                    .push(json!({"sampler": k, "target": {"node": node, "path": path}}));
            }
        }
    }
    // The head in file units under one node that scales them to metres.
    let (metres, unit) = match options.metres_per_unit {
        Some(s) => (s, "given"),
        None => guess_unit(head),
    };
    let heads: Vec<usize> = (0..head.meshes.len())
        .map(|m| motion_of[m].unwrap_or(m))
        .collect();
    nodes.push(
        json!({"name": "faplay_unit", "scale": [metres, metres, metres], "children": heads,
                      "extras": {"faplayUnit": {"metresPerUnit": metres, "unit": unit}}}),
    );
    let root = nodes.len() - 1;
    let mut image_json = Vec::new();
    for tex in &images {
        let mut png = Vec::new();
        // Encoding an in-memory RGBA image cannot fail but for allocation; skip it if it does.
        let _ = tex
            .image
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png);
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        views.push(json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": png.len()}));
        bin.extend_from_slice(&png);
        image_json.push(
            json!({"bufferView": views.len() - 1, "mimeType": "image/png", "name": tex.source}),
        );
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let mut doc = json!({
        "asset": {"version": "2.0", "generator": "faplay"},
        "scene": 0,
        "scenes": [{"nodes": [root]}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}],
    });
    let animations: Vec<Value> = animations
        .into_iter()
        .filter(|a| a["channels"].as_array().is_some_and(|c| !c.is_empty()))
        .map(|mut a| {
            a.as_object_mut().map(|o| o.remove("_input"));
            a
        })
        .collect();
    if !animations.is_empty() {
        doc["animations"] = json!(animations);
    }
    if !images.is_empty() {
        // Image i is texture i.
        doc["textures"] = json!(
            (0..images.len())
                .map(|i| json!({"source": i, "sampler": 0}))
                .collect::<Vec<_>>()
        );
        doc["samplers"] =
            json!([{"magFilter": 9729, "minFilter": 9729, "wrapS": 10497, "wrapT": 33071}]);
        doc["images"] = json!(image_json);
    }
    (doc, bin)
}

/// Writes `.gltf` (buffer embedded as a data URI) or `.glb`, through a temporary file.
pub fn write_gltf(
    path: &Path,
    fat: &Fat,
    head: &Head,
    points: &FeaturePoints,
) -> std::io::Result<()> {
    write_gltf_with(path, fat, head, points, &ExportOptions::default())
}

/// [`write_gltf`] with a unit and animations.
pub fn write_gltf_with(
    path: &Path,
    fat: &Fat,
    head: &Head,
    points: &FeaturePoints,
    options: &ExportOptions,
) -> std::io::Result<()> {
    let (mut doc, bin) = gltf_document_with(fat, head, points, options);
    let glb = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("glb"));
    let bytes = if glb {
        glb_bytes(&doc, &bin)?
    } else {
        doc["buffers"][0]["uri"] = json!(format!(
            "data:application/octet-stream;base64,{}",
            base64(&bin)
        ));
        serde_json::to_vec(&doc).map_err(std::io::Error::other)?
    };
    crate::io_atomic::write_atomic(path, &bytes)
}

/// A binary glTF: header, JSON chunk (space-padded), BIN chunk.
pub fn glb_bytes(doc: &Value, bin: &[u8]) -> std::io::Result<Vec<u8>> {
    let mut json = serde_json::to_vec(doc).map_err(std::io::Error::other)?;
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(bin);
    Ok(out)
}

/// Standard base64 with padding (RFC 4648 §4).
fn base64(data: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(data.len().div_ceil(3) * 4);
    for c in data.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            if k <= c.len() {
                out.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn base64_matches_rfc4648_vectors() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(super::base64(i.as_bytes()), o);
        }
    }
}
