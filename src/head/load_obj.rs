//! Wavefront OBJ with its MTL materials.
//!
//! Our own parser, because tobj re-indexes vertices per (v, vt) pair and the file's vertex
//! order must survive. Each `o` owns the `v` lines between it and the next `o`; faces index
//! the file-global vertex list and are converted to the owning mesh's local indices.

use super::check_mesh::{Budget, UniqueNames};
use super::load_head::{HeadError, LoadedHead, Resources, TextureCache, file_stem};
use super::mesh::{Head, Material, MaterialRange, Mesh};
use glam::{Vec2, Vec3};
use std::collections::HashMap;

/// One `o` section (or the implicit one before the first `o`).
struct Object {
    name: Option<String>,
    /// Global vertex indices `v_start..v_end` belong to this object.
    v_start: usize,
    v_end: usize,
    faces: Vec<Face>,
}

struct Face {
    line: usize,
    /// (global `v` index, global `vt` index) per corner.
    corners: Vec<(usize, Option<usize>)>,
    /// Index into the file's `usemtl` names, `None` before any `usemtl`.
    material: Option<usize>,
}

/// Loads OBJ text. `source` names the file in messages and the mesh of an OBJ without `o`;
/// `resources` maps `mtllib` and `map_Kd` paths (relative to the OBJ) to bytes.
pub fn load_obj_str(
    text: &str,
    source: &str,
    resources: Resources,
) -> Result<LoadedHead, HeadError> {
    let err = |line: usize, what: String| HeadError::syntax(source, line, what);
    let mut warnings = Vec::new();
    let mut textures = TextureCache::new(source, resources);
    let mut positions: Vec<Vec3> = Vec::new();
    let mut uvs: Vec<Vec2> = Vec::new();
    let mut objects = vec![Object {
        name: None,
        v_start: 0,
        v_end: 0,
        faces: Vec::new(),
    }];
    let mut library: Vec<Material> = Vec::new();
    let mut used: Vec<String> = Vec::new();
    let mut current: Option<usize> = None;

    for (line_no, line) in logical_lines(text) {
        let line = line.split('#').next().unwrap_or("");
        let mut words = line.split_whitespace();
        let Some(key) = words.next() else { continue };
        let rest = line.trim_start().get(key.len()..).unwrap_or("").trim();
        match key {
            "v" => {
                let xyz = numbers(words, 3, "v", &err, line_no)?;
                positions.push(Vec3::new(xyz[0], xyz[1], xyz[2]));
            }
            "vt" => {
                let uv = numbers(words, 1, "vt", &err, line_no)?;
                uvs.push(Vec2::new(uv[0], uv.get(1).copied().unwrap_or(0.0)));
            }
            "f" => {
                let mut corners = Vec::new();
                for w in words {
                    let mut parts = w.split('/');
                    let v = index(
                        parts.next().unwrap_or(""),
                        positions.len(),
                        "vertex",
                        &err,
                        line_no,
                    )?;
                    let vt = match parts.next() {
                        Some(s) if !s.is_empty() => {
                            Some(index(s, uvs.len(), "texture coordinate", &err, line_no)?)
                        }
                        _ => None,
                    };
                    corners.push((v, vt));
                }
                if corners.len() < 3 {
                    return Err(err(
                        line_no,
                        format!("f needs at least 3 corners, found {}", corners.len()),
                    ));
                }
                let obj = objects.last_mut().expect("never empty");
                obj.faces.push(Face {
                    line: line_no,
                    corners,
                    material: current,
                });
            }
            "o" => {
                objects.last_mut().expect("never empty").v_end = positions.len();
                let name = (!rest.is_empty()).then(|| rest.to_string());
                let n = positions.len();
                objects.push(Object {
                    name,
                    v_start: n,
                    v_end: n,
                    faces: Vec::new(),
                });
            }
            "usemtl" => {
                current = Some(used.iter().position(|u| u == rest).unwrap_or_else(|| {
                    used.push(rest.to_string());
                    used.len() - 1
                }));
            }
            "mtllib" => {
                for lib in rest.split_whitespace() {
                    match resources(lib) {
                        None => {
                            warnings.push(format!("{source}: material library {lib} not found"))
                        }
                        Some(bytes) => {
                            let text = String::from_utf8_lossy(&bytes);
                            library.extend(parse_mtl(&text, lib, &mut textures, &mut warnings)?);
                        }
                    }
                }
            }
            // Normals are recomputed by the renderer; groups, smoothing, lines and points
            // carry nothing a head needs.
            _ => {}
        }
    }
    objects.last_mut().expect("never empty").v_end = positions.len();

    // Unknown `usemtl` names still get a material, so ranges keep their names.
    let materials: Vec<Material> = used
        .iter()
        .map(|name| {
            library
                .iter()
                .rev()
                .find(|m| &m.name == name)
                .cloned()
                .unwrap_or_else(|| {
                    warnings.push(format!(
                        "{source}: material {name} not defined in any mtllib"
                    ));
                    Material {
                        name: name.clone(),
                        ..Material::default()
                    }
                })
        })
        .collect();

    let stem = file_stem(source);
    let mut meshes: Vec<Mesh> = Vec::new();
    let mut anonymous = 0;
    let mut names = UniqueNames::default();
    let mut budget = Budget::default();
    for (k, obj) in objects.iter().enumerate() {
        if obj.v_start == obj.v_end && obj.faces.is_empty() {
            continue;
        }
        let name = match &obj.name {
            Some(n) => n.clone(),
            None if k == 0 => stem.clone(),
            // Same scheme as VRML's anonymous geometries.
            None => {
                anonymous += 1;
                format!("{stem}_{}", anonymous - 1)
            }
        };
        let unique = names.make(&name);
        let mesh = build_mesh(
            obj,
            unique,
            &positions,
            &uvs,
            &materials,
            &objects,
            source,
            &mut warnings,
        )?;
        budget.add(source, &mesh)?;
        meshes.push(mesh);
    }
    LoadedHead {
        head: Head {
            source: source.to_string(),
            meshes,
        },
        warnings,
        animations: Vec::new(),
        morphs: Vec::new(),
        feature_points: None,
        declared_fapu: None,
    }
    .checked()
}

#[allow(clippy::too_many_arguments)]
fn build_mesh(
    obj: &Object,
    name: String,
    positions: &[Vec3],
    uvs: &[Vec2],
    materials: &[Material],
    objects: &[Object],
    source: &str,
    warnings: &mut Vec<String>,
) -> Result<Mesh, HeadError> {
    let local_v = |g: usize, line: usize| -> Result<u32, HeadError> {
        if g >= positions.len() {
            return Err(HeadError::syntax(
                source,
                line,
                format!(
                    "vertex index {} out of range (file has {} vertices)",
                    g + 1,
                    positions.len()
                ),
            ));
        }
        if !(obj.v_start..obj.v_end).contains(&g) {
            let owner = objects.iter().find(|o| (o.v_start..o.v_end).contains(&g));
            let owner = owner
                .and_then(|o| o.name.as_deref())
                .unwrap_or("(before the first o)");
            return Err(HeadError::syntax(
                source,
                line,
                format!(
                    "face of object {name} uses vertex {} of object {owner}",
                    g + 1
                ),
            ));
        }
        Ok((g - obj.v_start) as u32)
    };
    let any_uv = obj
        .faces
        .iter()
        .any(|f| f.corners.iter().all(|c| c.1.is_some()));
    let mut uv_map: HashMap<usize, u32> = HashMap::new();
    let mut mesh_uvs: Vec<Vec2> = Vec::new();
    let mut missing_uv: Option<u32> = None;
    let mut mats: Vec<Option<usize>> = Vec::new();
    let mut ranges: Vec<MaterialRange> = Vec::new();
    let (mut triangles, mut triangle_uvs) = (Vec::new(), Vec::new());
    for f in &obj.faces {
        let mat = mats
            .iter()
            .position(|m| *m == f.material)
            .unwrap_or_else(|| {
                mats.push(f.material);
                mats.len() - 1
            }) as u32;
        let start = triangles.len() as u32;
        match ranges.last() {
            Some(r) if r.material == mat => {}
            _ => ranges.push(MaterialRange {
                start,
                end: start,
                material: mat,
            }),
        }
        let v: Vec<u32> = f
            .corners
            .iter()
            .map(|c| local_v(c.0, f.line))
            .collect::<Result<_, _>>()?;
        let t: Vec<u32> = if !any_uv {
            Vec::new()
        } else if f.corners.iter().all(|c| c.1.is_some()) {
            let mut t = Vec::with_capacity(v.len());
            for c in &f.corners {
                let g = c.1.expect("checked above");
                if g >= uvs.len() {
                    return Err(HeadError::syntax(
                        source,
                        f.line,
                        format!(
                            "texture coordinate index {} out of range (file has {})",
                            g + 1,
                            uvs.len()
                        ),
                    ));
                }
                // Per-mesh UVs in first-use order: vt lines need not sit inside their `o`.
                t.push(*uv_map.entry(g).or_insert_with(|| {
                    mesh_uvs.push(uvs[g]);
                    mesh_uvs.len() as u32 - 1
                }));
            }
            t
        } else {
            // triangle_uvs must cover every triangle, so faces without vt share a (0, 0).
            let z = *missing_uv.get_or_insert_with(|| {
                warnings.push(format!(
                    "{source}:{}: mesh {name} mixes faces with and without vt",
                    f.line
                ));
                mesh_uvs.push(Vec2::ZERO);
                mesh_uvs.len() as u32 - 1
            });
            vec![z; v.len()]
        };
        for k in 1..v.len() - 1 {
            triangles.push([v[0], v[k], v[k + 1]]);
            if !t.is_empty() {
                triangle_uvs.push([t[0], t[k], t[k + 1]]);
            }
        }
        ranges.last_mut().expect("pushed above").end = triangles.len() as u32;
    }
    let mut mesh = Mesh::new(name, positions[obj.v_start..obj.v_end].to_vec(), triangles);
    if !mats.is_empty() {
        mesh.materials = mats
            .iter()
            .map(|m| m.map_or_else(Material::default, |k| materials[k].clone()))
            .collect();
        ranges.retain(|r| r.end > r.start);
        mesh.material_ranges = ranges;
    }
    mesh.uvs = mesh_uvs;
    mesh.triangle_uvs = triangle_uvs;
    Ok(mesh)
}

/// Lines joined across trailing backslashes, with their 1-based starting line numbers.
fn logical_lines(text: &str) -> impl Iterator<Item = (usize, String)> + '_ {
    let mut lines = text.lines().enumerate().peekable();
    std::iter::from_fn(move || {
        let (k, first) = lines.next()?;
        let mut s = first.trim_end_matches('\r').to_string();
        while s.ends_with('\\') {
            s.pop();
            match lines.next() {
                Some((_, l)) => s.push_str(l.trim_end_matches('\r')),
                None => break,
            }
        }
        Some((k + 1, s))
    })
}

/// At least `min` finite numbers from `words` (extra ones such as `w` or vertex colours are
/// returned too, and ignored by callers).
fn numbers<'a>(
    words: impl Iterator<Item = &'a str>,
    min: usize,
    key: &str,
    err: &dyn Fn(usize, String) -> HeadError,
    line: usize,
) -> Result<Vec<f32>, HeadError> {
    let mut out = Vec::new();
    for w in words {
        match w.parse::<f32>() {
            Ok(x) if x.is_finite() => out.push(x),
            Ok(_) => return Err(err(line, format!("{key}: {w} is not a finite number"))),
            Err(_) => return Err(err(line, format!("{key}: expected a number, found {w:?}"))),
        }
    }
    if out.len() < min {
        return Err(err(
            line,
            format!("{key}: expected {min} numbers, found {}", out.len()),
        ));
    }
    Ok(out)
}

/// A 1-based or negative (relative to the `count` seen so far) OBJ index, made 0-based.
fn index(
    s: &str,
    count: usize,
    what: &str,
    err: &dyn Fn(usize, String) -> HeadError,
    line: usize,
) -> Result<usize, HeadError> {
    let n: i64 = s
        .parse()
        .map_err(|_| err(line, format!("f: expected a {what} index, found {s:?}")))?;
    let i = match n {
        n if n > 0 => Some(n as u64 - 1),
        n if n < 0 => (count as i64)
            .checked_add(n)
            .filter(|&i| i >= 0)
            .map(|i| i as u64),
        _ => None,
    };
    i.and_then(|i| usize::try_from(i).ok()).ok_or_else(|| {
        err(
            line,
            format!("f: {what} index {n} out of range ({count} defined so far)"),
        )
    })
}

/// ICT-FaceKit's layers over the eyes that ICT's own renderer draws with alpha maps the MTL
/// does not carry (`illum 4`): the eye-occlusion and eye-blend shells (a soft shadow in the
/// lid crease, a blend between sclera and lid) and the eyelash cards (hair strips cut out by an
/// alpha texture). Drawn opaque they ring the eyes in black — measured: the eyelash cards,
/// `Kd 0`, make the black rims, the two shells grey ones — so they load fully transparent
/// (alpha 0), which the renderer leaves out; their vertices stay and deform as every other.
pub const ALPHA_MAPPED_LAYERS: [&str; 3] = ["M_EyeOcclusion", "M_EyeBlend", "M_EyeLashes"];

/// A `map_Kd` name as the loader's resources take it (relative to the OBJ): relative names are
/// relative to the MTL's folder `dir`; absolute ones and URIs stand as written.
fn texture_path(dir: &str, file: &str) -> String {
    let absolute = file.starts_with(['/', '\\'])
        || file.contains("://")
        || file.as_bytes().get(1) == Some(&b':');
    if absolute {
        file.to_string()
    } else {
        format!("{dir}{file}")
    }
}

/// Materials of one MTL file; `lib` is its path relative to the OBJ, so textures it names
/// are looked up relative to it.
fn parse_mtl(
    text: &str,
    lib: &str,
    textures: &mut TextureCache,
    warnings: &mut Vec<String>,
) -> Result<Vec<Material>, HeadError> {
    let dir = lib.rfind(['/', '\\']).map_or("", |k| &lib[..=k]);
    let mut out: Vec<Material> = Vec::new();
    for (line_no, line) in logical_lines(text) {
        let line = line.split('#').next().unwrap_or("");
        let mut words = line.split_whitespace();
        let Some(key) = words.next() else { continue };
        let rest = line.trim_start().get(key.len()..).unwrap_or("").trim();
        let err = |what: String| HeadError::syntax(lib, line_no, what);
        if key == "newmtl" {
            let mut material = Material {
                name: rest.to_string(),
                ..Material::default()
            };
            if ALPHA_MAPPED_LAYERS.contains(&rest) {
                material.base_color[3] = 0.0;
            }
            out.push(material);
            continue;
        }
        let Some(m) = out.last_mut() else { continue };
        let num = |w: Option<&str>| -> Result<f32, HeadError> {
            let w = w.unwrap_or("");
            w.parse::<f32>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| err(format!("{key}: expected a number, found {w:?}")))
        };
        match key {
            "Kd" => {
                let ws: Vec<&str> = words.collect();
                if ws.first() == Some(&"spectral") || ws.first() == Some(&"xyz") {
                    continue;
                }
                let r = num(ws.first().copied())?;
                // `Kd r` alone means grey.
                let g = if ws.len() > 1 {
                    num(ws.get(1).copied())?
                } else {
                    r
                };
                let b = if ws.len() > 2 {
                    num(ws.get(2).copied())?
                } else {
                    r
                };
                m.base_color[..3].copy_from_slice(&[r, g, b]);
            }
            "d" => m.base_color[3] = num(words.last())?,
            "Tr" => m.base_color[3] = 1.0 - num(words.last())?,
            "map_Kd" => {
                // Options (-s, -o, ...) come first; the file name is last.
                if let Some(file) = words.last() {
                    m.texture = textures.get(&texture_path(dir, file), warnings);
                }
            }
            _ => {}
        }
    }
    Ok(out)
}
