//! glTF 2.0 (`.gltf` with data-URI or external buffers, `.glb`) via the gltf crate.
//!
//! Every primitive of every mesh instance in the default scene becomes one [`Mesh`], placed
//! by its node's world transform. Buffers and images are fetched through the caller's
//! resource closure so embedded heads work without files.

use super::check_mesh::Budget;
use super::load_head::{HeadError, LoadedHead, Resources, TextureCache};
use super::mesh::{Head, Material, MaterialRange, Mesh, Texture};
use glam::{Mat4, Vec2, Vec3};
use gltf::mesh::Mode;
use std::collections::HashMap;

/// Node hierarchy depth accepted; the gltf crate does not reject cycles, so this ends them.
const MAX_DEPTH: usize = 64;
/// Node instances visited at most (instancing can share a node between parents).
const MAX_NODE_VISITS: usize = 100_000;
/// Largest element count accepted for an accessor that no buffer view backs (16 Mi, far
/// beyond any head): its elements would be allocated from the count alone.
const MAX_IMPLIED_COUNT: usize = 1 << 24;

/// Loads a `.gltf` (JSON) or `.glb` (binary) head from memory. `resources` maps external
/// buffer and image URIs (relative to the file) to bytes; data URIs and the GLB chunk are
/// decoded directly.
pub fn load_gltf_slice(
    bytes: &[u8],
    source: &str,
    resources: Resources,
) -> Result<LoadedHead, HeadError> {
    // The gltf crate has panicking arithmetic on some malformed inputs (e.g. zero-length
    // sparse accessors, GLB lengths); a bad file must be an error, not a crash.
    let run = std::panic::AssertUnwindSafe(|| load(bytes, source, resources));
    std::panic::catch_unwind(run).unwrap_or_else(|_| {
        Err(HeadError::invalid(
            source,
            "malformed glTF (the gltf reader panicked)",
        ))
    })
}

struct Loader<'a> {
    file: &'a str,
    buffers: Vec<Vec<u8>>,
    textures: TextureCache<'a>,
    images: HashMap<usize, Option<Texture>>,
    warnings: Vec<String>,
    meshes: Vec<Mesh>,
    /// How often each glTF mesh has been instanced so far.
    instances: HashMap<usize, usize>,
    morphs: Vec<super::load_head::Morph>,
    /// glTF node index → the faplay mesh its first primitive became, for animations.
    node_meshes: HashMap<usize, usize>,
    /// `featurePoints` entries from every mesh's extras, `mesh` filled in.
    feature_points: serde_json::Map<String, serde_json::Value>,
    declared_fapu: Option<crate::mpeg4::Fapu>,
    visits: usize,
    budget: Budget,
}

/// What faplay reads from `mesh.extras`: FAP-named morph targets and feature points.
#[derive(Default)]
struct MeshExtras {
    /// faplay's export: the mesh's primitives (one per material) share its vertices and are
    /// one mesh. Other files' primitives stay meshes of their own (`name#k`), as sidecars
    /// written for them name them.
    one_mesh: bool,
    /// faplay's export: the original vertex of each vertex copied at a UV seam, appended
    /// after the file's own vertices.
    seam_vertices: Vec<u32>,
    target_names: Vec<String>,
    amplitudes: Vec<f32>,
    feature_points: serde_json::Map<String, serde_json::Value>,
    fapu: Option<crate::mpeg4::Fapu>,
}

fn mesh_extras(mesh: &gltf::Mesh) -> MeshExtras {
    let Some(raw) = mesh.extras().as_ref() else {
        return MeshExtras::default();
    };
    let Ok(v) = serde_json::from_str::<serde_json::Value>(raw.get()) else {
        return MeshExtras::default();
    };
    let strings = |k: &str| -> Vec<String> {
        v.get(k).and_then(|a| a.as_array()).map_or(Vec::new(), |a| {
            a.iter()
                .map(|x| x.as_str().unwrap_or("").to_string())
                .collect()
        })
    };
    MeshExtras {
        one_mesh: v.get("primitivesShareVertices").and_then(|b| b.as_bool()) == Some(true),
        seam_vertices: v
            .get("seamVertices")
            .and_then(|a| a.as_array())
            .map_or(Vec::new(), |a| {
                a.iter()
                    .map(|x| {
                        x.as_u64()
                            .and_then(|x| u32::try_from(x).ok())
                            .unwrap_or(u32::MAX)
                    })
                    .collect()
            }),
        target_names: strings("targetNames"),
        amplitudes: v
            .get("fapAmplitudes")
            .and_then(|a| a.as_array())
            .map_or(Vec::new(), |a| {
                a.iter()
                    .map(|x| x.as_f64().unwrap_or(1024.0) as f32)
                    .collect()
            }),
        feature_points: v
            .get("featurePoints")
            .and_then(|f| f.as_object())
            .cloned()
            .unwrap_or_default(),
        fapu: v.get("fapu").and_then(|f| {
            let d = |k: &str| {
                f.get(k)
                    .and_then(|x| x.as_f64())
                    .map(|x| x as f32)
                    .filter(|x| x.is_finite() && *x > 0.0)
            };
            Some(crate::mpeg4::Fapu::from_distances(
                d("IRISD0")?,
                d("ES0")?,
                d("ENS0")?,
                d("MNS0")?,
                d("MW0")?,
            ))
        }),
    }
}

fn load(bytes: &[u8], source: &str, resources: Resources) -> Result<LoadedHead, HeadError> {
    // The gltf crate subtracts the 12-byte header from the GLB's declared length unchecked.
    if let Some(len) = bytes
        .strip_prefix(b"glTF")
        .and_then(|b| b.get(4..8))
        .map(|l| u32::from_le_bytes([l[0], l[1], l[2], l[3]]))
        .filter(|&l| l < 12)
    {
        return Err(HeadError::invalid(
            source,
            format!("GLB header: length {len} is shorter than the 12-byte header itself"),
        ));
    }
    let invalid = |e: gltf::Error| HeadError::invalid(source, format!("not valid glTF: {e}"));
    let gltf::Gltf { document, blob } =
        gltf::Gltf::from_slice_without_validation(bytes).map_err(invalid)?;
    // gltf-json's validation indexes `accessors` with a primitive's POSITION unchecked (a
    // panic on a dangling index), so that one reference is checked first.
    let json = document.into_json();
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (k, prim) in mesh.primitives.iter().enumerate() {
            let pos = prim.attributes.get(&gltf::json::validation::Checked::Valid(
                gltf::Semantic::Positions,
            ));
            if let Some(i) = pos.filter(|i| i.value() >= json.accessors.len()) {
                return Err(HeadError::invalid(
                    source,
                    format!(
                        "meshes[{m}].primitives[{k}].attributes.POSITION: accessor {} does not exist ({} accessors)",
                        i.value(),
                        json.accessors.len()
                    ),
                ));
            }
        }
    }
    let gltf = gltf::Gltf {
        document: gltf::Document::from_json(json).map_err(invalid)?,
        blob,
    };
    let doc = &gltf.document;
    let mut buffers = Vec::new();
    for b in doc.buffers() {
        let data = match b.source() {
            gltf::buffer::Source::Bin => gltf.blob.clone(),
            gltf::buffer::Source::Uri(uri) => match decode_data_uri(uri) {
                Some(d) => Some(d),
                None => resources(uri),
            },
        };
        let Some(data) = data else {
            return Err(HeadError::invalid(
                source,
                format!("buffer {}: data not found", b.index()),
            ));
        };
        if data.len() < b.length() {
            return Err(HeadError::invalid(
                source,
                format!(
                    "buffer {}: {} bytes, but byteLength says {}",
                    b.index(),
                    data.len(),
                    b.length()
                ),
            ));
        }
        buffers.push(data);
    }
    let mut l = Loader {
        file: source,
        buffers,
        textures: TextureCache::new(source, resources),
        images: HashMap::new(),
        warnings: Vec::new(),
        meshes: Vec::new(),
        instances: HashMap::new(),
        morphs: Vec::new(),
        node_meshes: HashMap::new(),
        feature_points: serde_json::Map::new(),
        declared_fapu: None,
        visits: 0,
        budget: Budget::default(),
    };
    let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(s) => s.nodes().collect(),
        None => {
            // No scene: the nodes nobody lists as a child are the roots.
            let children: Vec<usize> = doc
                .nodes()
                .flat_map(|n| n.children().map(|c| c.index()))
                .collect();
            doc.nodes()
                .filter(|n| !children.contains(&n.index()))
                .collect()
        }
    };
    for n in roots {
        l.node(&n, Mat4::IDENTITY, 0)?;
    }
    let animations = l.animations(&doc)?;
    LoadedHead {
        animations,
        head: Head {
            source: source.to_string(),
            meshes: l.meshes,
        },
        warnings: l.warnings,
        morphs: l.morphs,
        declared_fapu: l.declared_fapu,
        feature_points: (!l.feature_points.is_empty())
            .then(|| serde_json::json!({ "feature_points": l.feature_points })),
    }
    .checked()
}

impl Loader<'_> {
    fn err(&self, what: impl Into<String>) -> HeadError {
        HeadError::invalid(self.file, what)
    }

    fn node(&mut self, node: &gltf::Node, parent: Mat4, depth: usize) -> Result<(), HeadError> {
        // A node listed as a child twice at each of 64 levels would be visited 2^64 times.
        self.visits += 1;
        if self.visits > MAX_NODE_VISITS {
            return Err(self.err(format!(
                "node {}: more than {MAX_NODE_VISITS} node instances (nodes shared between parents?)",
                node.index()
            )));
        }
        if depth > MAX_DEPTH {
            return Err(self.err(format!(
                "node {}: hierarchy deeper than {MAX_DEPTH} (a cycle?)",
                node.index()
            )));
        }
        // faplay's export puts the head under a node that only scales file units to metres
        // (`extras.faplayUnit`); the head frame stays in the file's units.
        let unit_node = node
            .extras()
            .as_ref()
            .is_some_and(|e| e.get().contains("\"faplayUnit\""));
        let local = if unit_node {
            Mat4::IDENTITY
        } else {
            Mat4::from_cols_array_2d(&node.transform().matrix())
        };
        let m = parent * local;
        if !m.is_finite() {
            return Err(self.err(format!("node {}: transform is not finite", node.index())));
        }
        if let Some(mesh) = node.mesh() {
            let seen = self.instances.entry(mesh.index()).or_insert(0);
            *seen += 1;
            let suffix = if *seen > 1 {
                format!(
                    "@{}",
                    node.name()
                        .map_or_else(|| format!("node{}", node.index()), str::to_string)
                )
            } else {
                String::new()
            };
            let base = mesh
                .name()
                .map_or_else(|| format!("mesh{}", mesh.index()), str::to_string);
            let extras = mesh_extras(&mesh);
            if self.declared_fapu.is_none() {
                self.declared_fapu = extras.fapu;
            }
            // In faplay's export, primitives that share the first one's vertices (one per
            // material) are one mesh with material ranges.
            let shared = |p: &gltf::Primitive| p.get(&gltf::Semantic::Positions).map(|a| a.index());
            let first_positions = mesh.primitives().next().and_then(|p| shared(&p));
            let mut merged_into: Option<usize> = None;
            for (k, prim) in mesh.primitives().enumerate() {
                let merge = extras.one_mesh && k > 0 && shared(&prim) == first_positions;
                if let (Some(into), true) = (merged_into, merge) {
                    if let Some(part) = self.primitive(&prim, &base, &extras, false)? {
                        merge_primitive(&mut self.meshes[into], part);
                    }
                    continue;
                }
                let name = if k == 0 {
                    format!("{base}{suffix}")
                } else {
                    format!("{base}#{k}{suffix}")
                };
                if k == 0 {
                    // A vertex entry without `mesh` refers to this mesh's first primitive.
                    for (label, p) in &extras.feature_points {
                        let mut p = p.clone();
                        if let Some(o) = p.as_object_mut() {
                            o.entry("mesh")
                                .or_insert_with(|| serde_json::Value::String(name.clone()));
                        }
                        self.feature_points.entry(label.clone()).or_insert(p);
                    }
                }
                if let Some(mut out) = self.primitive(&prim, &name, &extras, true)? {
                    out.head_from_mesh = m;
                    self.budget.add(self.file, &out)?;
                    self.meshes.push(out);
                    if k == 0 {
                        merged_into = Some(self.meshes.len() - 1);
                        self.node_meshes.insert(node.index(), self.meshes.len() - 1);
                    }
                }
            }
            if let Some(into) = merged_into {
                self.fold_seams(into, &extras.seam_vertices, &base);
            }
        }
        for c in node.children() {
            self.node(&c, m, depth + 1)?;
        }
        Ok(())
    }

    /// Checks an accessor lies inside its buffer, since the gltf crate trusts the file.
    fn check(&self, acc: &gltf::Accessor, what: &str, name: &str) -> Result<(), HeadError> {
        let bad = |why: &str| {
            self.err(format!(
                "mesh {name}: {what} accessor {}: {why}",
                acc.index()
            ))
        };
        // glTF requires count ≥ 1, and the reader computes `count - 1` unchecked.
        if acc.count() == 0 {
            return Err(bad("count is 0 (glTF requires at least 1)"));
        }
        if let Some(sp) = acc.sparse() {
            if sp.count() == 0 {
                return Err(bad("sparse count is 0"));
            }
            // The reader computes sparse extents unchecked: keep them far from overflow.
            if sp.count() > acc.count() || sp.count() > MAX_IMPLIED_COUNT {
                return Err(bad(&format!(
                    "sparse count {} exceeds the accessor's count {}",
                    sp.count(),
                    acc.count()
                )));
            }
            let index_size = match sp.indices().index_type() {
                gltf::accessor::sparse::IndexType::U8 => 1,
                gltf::accessor::sparse::IndexType::U16 => 2,
                gltf::accessor::sparse::IndexType::U32 => 4,
            };
            for (view, offset, elem, what) in [
                (
                    sp.indices().view(),
                    sp.indices().offset(),
                    index_size,
                    "sparse indices",
                ),
                (
                    sp.values().view(),
                    sp.values().offset(),
                    acc.size(),
                    "sparse values",
                ),
            ] {
                let buf = self.buffers.get(view.buffer().index()).map_or(0, Vec::len);
                let end = view
                    .stride()
                    .unwrap_or(elem)
                    .checked_mul(sp.count() - 1)
                    .and_then(|x| x.checked_add(offset))
                    .and_then(|x| x.checked_add(elem));
                let view_end = view.offset().checked_add(view.length());
                if end.is_none_or(|e| e > view.length()) || view_end.is_none_or(|e| e > buf) {
                    return Err(bad(&format!(
                        "{what} run past the end of their buffer view"
                    )));
                }
            }
        }
        let Some(view) = acc.view() else {
            // No view means implied zeros: nothing in the file backs the count, so cap it.
            if acc.count() > MAX_IMPLIED_COUNT {
                return Err(bad(&format!(
                    "count {} without a buffer view (implied zeros) exceeds {MAX_IMPLIED_COUNT}",
                    acc.count()
                )));
            }
            return Ok(());
        };
        let buf = self.buffers.get(view.buffer().index()).map_or(0, Vec::len);
        let view_end = view.offset().checked_add(view.length());
        if view_end.is_none_or(|e| e > buf) {
            return Err(bad("buffer view runs past the end of its buffer"));
        }
        let elem = acc.size();
        let stride = view.stride().unwrap_or(elem);
        if stride < elem {
            return Err(bad(&format!(
                "byteStride {stride} is less than its element size {elem}"
            )));
        }
        let end = acc
            .count()
            .checked_sub(1)
            .and_then(|n| n.checked_mul(stride))
            .and_then(|x| x.checked_add(acc.offset()))
            .and_then(|x| x.checked_add(elem));
        match end {
            _ if acc.count() == 0 => Ok(()),
            Some(e) if e <= view.length() => Ok(()),
            _ => Err(bad("runs past the end of its buffer view")),
        }
    }

    /// One primitive as a mesh; its morph targets are kept when `with_morphs` (a primitive
    /// merged into the previous one shares that one's targets).
    fn primitive(
        &mut self,
        prim: &gltf::Primitive,
        name: &str,
        extras: &MeshExtras,
        with_morphs: bool,
    ) -> Result<Option<Mesh>, HeadError> {
        let mode = prim.mode();
        if !matches!(
            mode,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
        ) {
            self.warnings.push(format!(
                "{}: mesh {name}: skipped {mode:?} primitive",
                self.file
            ));
            return Ok(None);
        }
        let Some(pos_acc) = prim.get(&gltf::Semantic::Positions) else {
            self.warnings.push(format!(
                "{}: mesh {name}: primitive without POSITION skipped",
                self.file
            ));
            return Ok(None);
        };
        if pos_acc.data_type() != gltf::accessor::DataType::F32
            || pos_acc.dimensions() != gltf::accessor::Dimensions::Vec3
        {
            return Err(self.err(format!("mesh {name}: POSITION must be float VEC3")));
        }
        self.check(&pos_acc, "POSITION", name)?;
        use gltf::accessor::{DataType as D, Dimensions};
        if let Some(i) = prim.indices() {
            self.check(&i, "indices", name)?;
            if i.dimensions() != Dimensions::Scalar
                || !matches!(i.data_type(), D::U8 | D::U16 | D::U32)
            {
                return Err(self.err(format!(
                    "mesh {name}: indices accessor {}: must be unsigned integer SCALAR",
                    i.index()
                )));
            }
        }
        let uv_acc = prim.get(&gltf::Semantic::TexCoords(0));
        if let Some(a) = &uv_acc {
            self.check(a, "TEXCOORD_0", name)?;
        }
        // The gltf reader trusts each accessor's type (it asserts, or misreads, otherwise), so
        // accessors of the wrong type are not read at all.
        let uv_ok = uv_acc.as_ref().is_none_or(|a| {
            a.dimensions() == Dimensions::Vec2 && matches!(a.data_type(), D::F32 | D::U8 | D::U16)
        });
        let mut morphs_ok = true;
        for t in prim.morph_targets() {
            for (a, what) in [
                (t.positions(), "POSITION"),
                (t.normals(), "NORMAL"),
                (t.tangents(), "TANGENT"),
            ] {
                if let Some(a) = a {
                    self.check(&a, &format!("morph target {what}"), name)?;
                    morphs_ok &= a.dimensions() == Dimensions::Vec3 && a.data_type() == D::F32;
                }
            }
        }
        if !uv_ok {
            self.warnings.push(format!(
                "{}: mesh {name}: TEXCOORD_0 is not a float or normalized VEC2; dropped",
                self.file
            ));
        }
        if !morphs_ok {
            self.warnings.push(format!(
                "{}: mesh {name}: a morph target accessor is not float VEC3; morph targets skipped",
                self.file
            ));
        }
        let buffers = &self.buffers;
        let reader = prim.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
        let positions: Vec<Vec3> = match reader.read_positions() {
            Some(it) => it.map(Vec3::from).collect(),
            None if pos_acc.count() == 0 => Vec::new(),
            None => return Err(self.err(format!("mesh {name}: POSITION data unreadable"))),
        };
        if positions.len() != pos_acc.count() {
            return Err(self.err(format!("mesh {name}: POSITION data shorter than its count")));
        }
        if positions.iter().any(|p| !p.is_finite()) {
            return Err(self.err(format!("mesh {name}: POSITION has a non-finite coordinate")));
        }
        let indices: Vec<u32> = match (prim.indices(), reader.read_indices()) {
            (None, _) => (0..positions.len() as u32).collect(),
            (Some(a), _) if a.count() == 0 => Vec::new(),
            (Some(_), Some(it)) => it.into_u32().collect(),
            (Some(_), None) => return Err(self.err(format!("mesh {name}: index data unreadable"))),
        };
        if let Some(&bad) = indices.iter().find(|&&i| i as usize >= positions.len()) {
            return Err(self.err(format!(
                "mesh {name}: index {bad} out of range ({} positions)",
                positions.len()
            )));
        }
        let mut triangles = Vec::new();
        match mode {
            Mode::Triangles => {
                if !indices.len().is_multiple_of(3) {
                    self.warnings.push(format!(
                        "{}: mesh {name}: {} indices, trailing ones ignored",
                        self.file,
                        indices.len()
                    ));
                }
                triangles.extend(indices.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
            }
            // Odd strip triangles swap their first two corners to stay counter-clockwise.
            Mode::TriangleStrip => {
                for (k, w) in indices.windows(3).enumerate() {
                    triangles.push(if k % 2 == 0 {
                        [w[0], w[1], w[2]]
                    } else {
                        [w[1], w[0], w[2]]
                    });
                }
            }
            _ => {
                for w in indices.get(1..).unwrap_or(&[]).windows(2) {
                    triangles.push([indices[0], w[0], w[1]]);
                }
            }
        }
        let mut uvs = Vec::new();
        if let Some(it) = uv_ok.then(|| reader.read_tex_coords(0)).flatten() {
            // glTF's v runs top-down; the Mesh convention is bottom-up.
            uvs = it.into_f32().map(|[u, v]| Vec2::new(u, 1.0 - v)).collect();
            if uvs.len() != positions.len() || uvs.iter().any(|t| !t.is_finite()) {
                self.warnings.push(format!(
                    "{}: mesh {name}: bad TEXCOORD_0 dropped",
                    self.file
                ));
                uvs.clear();
            }
        }
        let positions_len = positions.len();
        // Morph targets are read before `self.material` borrows the loader mutably.
        let mut morphs = Vec::new();
        for (k, (target, _, _)) in reader
            .read_morph_targets()
            .take(if morphs_ok && with_morphs {
                usize::MAX
            } else {
                0
            })
            .enumerate()
        {
            let Some(it) = target else { continue };
            let displacements: Vec<Vec3> = it.map(Vec3::from).collect();
            if displacements.len() != positions_len || displacements.iter().any(|d| !d.is_finite())
            {
                self.warnings.push(format!(
                    "{}: mesh {name}: morph target {k} has bad POSITION data; skipped",
                    self.file
                ));
                continue;
            }
            let amplitude = extras
                .amplitudes
                .get(k)
                .copied()
                .filter(|a| a.is_finite() && *a != 0.0)
                .unwrap_or(1024.0);
            morphs.push(super::load_head::Morph {
                mesh: self.meshes.len(),
                name: extras
                    .target_names
                    .get(k)
                    .cloned()
                    .unwrap_or_else(|| format!("target{k}")),
                amplitude,
                displacements,
            });
        }
        let material = self.material(&prim.material());
        let mut mesh = Mesh::new(name, positions, triangles);
        if !uvs.is_empty() {
            mesh.triangle_uvs = mesh.triangles.clone();
            mesh.uvs = uvs;
        }
        mesh.materials = vec![material];
        self.morphs.extend(morphs);
        mesh.material_ranges = vec![MaterialRange {
            start: 0,
            end: mesh.triangles.len() as u32,
            material: 0,
        }];
        Ok(Some(mesh))
    }

    /// Animations of FAP-named morph weights as FAP streams: each target's weight times its
    /// amplitude at every keyframe (LINEAR or STEP; a CUBICSPLINE one is read at its keyframe
    /// values). Turns of nodes (eyes, head) and weights of targets that name no FAP are not
    /// read back, and say so.
    fn animations(
        &mut self,
        doc: &gltf::Document,
    ) -> Result<Vec<super::load_head::HeadAnimation>, HeadError> {
        use crate::fap::{FapFrame, FapHeader, FapStream};
        use gltf::accessor::{DataType as D, Dimensions};
        let mut out = Vec::new();
        for (a, anim) in doc.animations().enumerate() {
            let name = anim
                .name()
                .map_or_else(|| format!("animation{a}"), str::to_string);
            let mut times: Option<Vec<f32>> = None;
            // (FAP, value per keyframe)
            let mut tracks: Vec<(u8, Vec<f32>)> = Vec::new();
            let mut skipped_turns = false;
            for ch in anim.channels() {
                if ch.target().property() != gltf::animation::Property::MorphTargetWeights {
                    skipped_turns = true;
                    continue;
                }
                let Some(&m) = self.node_meshes.get(&ch.target().node().index()) else {
                    continue;
                };
                let sampler = ch.sampler();
                let (input, output) = (sampler.input(), sampler.output());
                self.check(&input, "animation input", &name)?;
                self.check(&output, "animation output", &name)?;
                if input.data_type() != D::F32
                    || input.dimensions() != Dimensions::Scalar
                    || output.data_type() != D::F32
                    || output.dimensions() != Dimensions::Scalar
                {
                    self.warnings.push(format!(
                        "{}: animation {name}: a weight channel is not float keyframes; skipped",
                        self.file
                    ));
                    continue;
                }
                let buffers = &self.buffers;
                let reader = ch.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
                let t: Vec<f32> = reader.read_inputs().map_or(Vec::new(), |i| i.collect());
                let w: Vec<f32> = match reader.read_outputs() {
                    Some(gltf::animation::util::ReadOutputs::MorphTargetWeights(w)) => {
                        w.into_f32().collect()
                    }
                    _ => Vec::new(),
                };
                let targets: Vec<&super::load_head::Morph> =
                    self.morphs.iter().filter(|mo| mo.mesh == m).collect();
                let per = targets.len();
                let cubic = sampler.interpolation() == gltf::animation::Interpolation::CubicSpline;
                let stride = if cubic { 3 } else { 1 };
                if t.is_empty()
                    || per == 0
                    || w.len() != t.len() * per * stride
                    || t.iter().any(|x| !x.is_finite())
                    || w.iter().any(|x| !x.is_finite())
                {
                    self.warnings.push(format!(
                        "{}: animation {name}: weights do not match the keyframes and targets; skipped",
                        self.file
                    ));
                    continue;
                }
                if times.as_ref().is_some_and(|x| *x != t) {
                    self.warnings.push(format!(
                        "{}: animation {name}: channels with other keyframe times skipped",
                        self.file
                    ));
                    continue;
                }
                times.get_or_insert(t.clone());
                for (j, target) in targets.iter().enumerate() {
                    let Some(fap) = crate::mpeg4::fap_by_name(&target.name).map(|f| f.number)
                    else {
                        continue;
                    };
                    if fap <= 2 || tracks.iter().any(|(f, _)| *f == fap) {
                        continue;
                    }
                    // Keyframe k holds `per` weights, or for a cubic spline `per` in-tangents,
                    // `per` values and `per` out-tangents.
                    let at = |k: usize| {
                        if cubic {
                            k * 3 * per + per + j
                        } else {
                            k * per + j
                        }
                    };
                    let values = (0..t.len()).map(|k| w[at(k)] * target.amplitude).collect();
                    tracks.push((fap, values));
                }
            }
            if skipped_turns {
                self.warnings.push(format!(
                    "{}: animation {name}: node turns (eyes, head) are not read back; its morph weights are",
                    self.file
                ));
            }
            let (Some(times), false) = (times, tracks.is_empty()) else {
                continue;
            };
            // Frame numbers at the keyframes' mean rate, so the timeline's times are theirs
            // for evenly spaced keyframes (faplay's own export).
            let span = times.last().copied().unwrap_or(0.0) - times[0];
            let fps = if times.len() > 1 && span > 0.0 {
                let f = (times.len() - 1) as f32 / span;
                // NOTE: f32 keyframe times leave 25 fps as 24.999998; a rate that close to a
                // whole number is that number.
                if (f - f.round()).abs() < 1e-3 {
                    f.round()
                } else {
                    f
                }
            } else {
                25.0
            };
            let frames = (0..times.len())
                .map(|k| {
                    let mut f = FapFrame::new(((times[k] - times[0]) * fps).round() as i64);
                    for (fap, v) in &tracks {
                        f.set_value(*fap, v[k]);
                    }
                    f
                })
                .collect::<Vec<_>>();
            out.push(super::load_head::HeadAnimation {
                stream: FapStream {
                    header: Some(FapHeader {
                        version: "2.1".into(),
                        name: name.clone(),
                        fps,
                        frame_count: frames.len() as u64,
                    }),
                    frames,
                    warnings: Vec::new(),
                },
                name,
            });
        }
        Ok(out)
    }

    /// faplay's own export copies a vertex for each further UV it has at a seam, after the
    /// file's vertices: map the copies back, so the mesh has the original vertices in their
    /// order and keeps the UVs per triangle corner. A list that does not fit is ignored.
    fn fold_seams(&mut self, m: usize, seams: &[u32], name: &str) {
        let mesh = &mut self.meshes[m];
        let total = mesh.positions.len();
        let Some(n) = total.checked_sub(seams.len()).filter(|_| !seams.is_empty()) else {
            return;
        };
        let fits = seams.iter().all(|&o| (o as usize) < n)
            && seams
                .iter()
                .enumerate()
                .all(|(k, &o)| mesh.positions[n + k] == mesh.positions[o as usize]);
        if !fits {
            self.warnings.push(format!(
                "{}: mesh {name}: extras.seamVertices does not match its vertices; ignored",
                self.file
            ));
            return;
        }
        let original = |v: u32| {
            if (v as usize) < n {
                v
            } else {
                seams[v as usize - n]
            }
        };
        // UVs stay per written vertex: each corner keeps the UV it was written with.
        if !mesh.uvs.is_empty() {
            mesh.triangle_uvs = mesh.triangles.clone();
        }
        for t in &mut mesh.triangles {
            *t = t.map(original);
        }
        mesh.positions.truncate(n);
        for morph in self.morphs.iter_mut().filter(|mo| mo.mesh == m) {
            morph.displacements.truncate(n);
        }
    }

    fn material(&mut self, m: &gltf::Material) -> Material {
        let pbr = m.pbr_metallic_roughness();
        let name = m
            .name()
            .map(str::to_string)
            .or_else(|| m.index().map(|k| format!("material{k}")))
            .unwrap_or_else(|| "default".to_string());
        let texture = pbr
            .base_color_texture()
            .and_then(|t| self.image(&t.texture().source()));
        Material {
            name,
            base_color: pbr.base_color_factor(),
            texture,
        }
    }

    fn image(&mut self, img: &gltf::Image) -> Option<Texture> {
        if let Some(t) = self.images.get(&img.index()) {
            return t.clone();
        }
        let label = format!("embedded image {}", img.index());
        let t = match img.source() {
            gltf::image::Source::View { view, .. } => {
                let data = self
                    .buffers
                    .get(view.buffer().index())
                    .and_then(|b| b.get(view.offset()..view.offset().checked_add(view.length())?));
                match data.map(<[u8]>::to_vec) {
                    Some(bytes) => self.textures.decode(&label, &bytes, &mut self.warnings),
                    None => {
                        self.warnings
                            .push(format!("{}: {label}: buffer view out of range", self.file));
                        None
                    }
                }
            }
            gltf::image::Source::Uri { uri, .. } => match decode_data_uri(uri) {
                Some(bytes) => self.textures.decode(&label, &bytes, &mut self.warnings),
                None => self.textures.get(uri, &mut self.warnings),
            },
        };
        self.images.insert(img.index(), t.clone());
        t
    }
}

/// Payload of a base64 `data:` URI; `None` for any other URI.
fn decode_data_uri(uri: &str) -> Option<Vec<u8>> {
    let rest = uri.strip_prefix("data:")?;
    let (meta, data) = rest.split_once(',')?;
    if !meta.ends_with(";base64") {
        return Some(data.as_bytes().to_vec());
    }
    let mut out = Vec::with_capacity(data.len() / 4 * 3);
    let (mut acc, mut bits) = (0u32, 0u32);
    for c in data.bytes() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' | b'\r' | b'\n' | b' ' => continue,
            _ => return None,
        };
        acc = (acc << 6) | v as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Some(out)
}

/// Appends the triangles of `part` (a primitive on the same vertices) to `mesh` as one more
/// material range.
fn merge_primitive(mesh: &mut Mesh, part: Mesh) {
    if part.positions.len() != mesh.positions.len() {
        return;
    }
    let start = mesh.triangles.len() as u32;
    let has_uvs = !mesh.triangle_uvs.is_empty();
    mesh.triangles.extend(&part.triangles);
    if has_uvs {
        mesh.triangle_uvs.extend(&part.triangles);
    }
    let material = mesh.materials.len() as u32;
    mesh.materials.extend(part.materials);
    mesh.material_ranges.push(MaterialRange {
        start,
        end: mesh.triangles.len() as u32,
        material,
    });
}
