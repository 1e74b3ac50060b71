//! Head loaders against the shipped Song head, small fixtures, and hostile input.

use crate::common;

use faplay::head::{
    HeadError, LoadedHead, load_gltf_slice, load_head, load_head_bytes, load_obj_str, load_vrml_str,
};
use glam::{Mat4, Vec2, Vec3};
use proptest::prelude::*;
use std::path::Path;

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/head");

fn no_files(_: &str) -> Option<Vec<u8>> {
    None
}

fn png(w: u32, h: u32) -> Vec<u8> {
    common::png(w, h, [255, 0, 0, 255])
}

fn err_text(r: Result<LoadedHead, HeadError>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

/// Every `point [...]` list of the file's Coordinate nodes, parsed naively from the text.
fn song_points(text: &str, mesh: &str) -> Vec<Vec3> {
    let key = format!(
        "DEF {}-COORD Coordinate {{ point [",
        mesh.trim_end_matches("-FACES")
    );
    let start = text.find(&key).unwrap() + key.len();
    let end = start + text[start..].find(']').unwrap();
    let nums: Vec<f32> = text[start..end]
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    nums.chunks(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect()
}

#[test]
fn song_loads_with_the_files_vertices() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/song/song.WRL");
    let loaded = load_head(&path).unwrap();
    let head = &loaded.head;
    assert_eq!(head.source, "song.WRL");
    let expected = [
        ("song_head-FACES", 2916, 5708),
        ("song_eyeblow_upper-FACES", 110, 160),
        ("song_eyeblow_lower-FACES", 90, 128),
        ("song_throat-FACES", 71, 120),
        ("song_eyeball_right-FACES", 145, 264),
        ("song_eyeball_left-FACES", 145, 264),
        ("song_hair3-FACES", 2707, 5040),
        ("song_tongue-FACES", 117, 216),
        ("song_teeth_upper-FACES", 39, 48),
        ("song_teeth_lower-FACES", 39, 48),
    ];
    let got: Vec<(&str, usize, usize)> = head
        .meshes
        .iter()
        .map(|m| (m.name.as_str(), m.positions.len(), m.triangles.len()))
        .collect();
    // Song's polygons are all triangles, so triangle counts equal its polygon counts.
    assert_eq!(got, expected);

    let text = std::fs::read_to_string(&path).unwrap();
    for m in &head.meshes {
        assert_eq!(m.positions, song_points(&text, &m.name), "{}", m.name);
        assert_eq!(m.triangle_uvs.len(), m.triangles.len(), "{}", m.name);
        assert_eq!(m.head_from_mesh, Mat4::IDENTITY);
        assert_eq!(m.material_ranges.len(), 1);
    }
    let skin = &head.meshes[0];
    assert_eq!(skin.positions[0], Vec3::new(0.0, 42.12, 39.9));
    assert_eq!(
        *skin.positions.last().unwrap(),
        Vec3::new(-34.78, -11.59, -3.548)
    );
    assert_eq!(skin.uvs[0], Vec2::new(0.4922, 0.7926));
    assert_eq!(skin.materials[0].base_color, [1.0, 0.8039, 0.651, 1.0]);
    let tex = skin.materials[0]
        .texture
        .as_ref()
        .expect("front.tga is shipped");
    assert_eq!(tex.source, "front.tga");
    assert_eq!(tex.image.dimensions(), (512, 512));

    for missing in ["eyeblow.tga", "throat.tga", "hair.tga", "teeth.tga"] {
        assert!(
            loaded.warnings.iter().any(|w| w.contains(missing)),
            "{missing}: {:?}",
            loaded.warnings
        );
    }
    // One warning per missing file, however many meshes share it.
    assert_eq!(
        loaded
            .warnings
            .iter()
            .filter(|w| w.contains("teeth.tga"))
            .count(),
        1
    );
}

#[test]
fn vrml_transforms_names_materials_and_polygons() {
    let text = std::fs::read_to_string(format!("{FIXTURES}/tri.wrl")).unwrap();
    let textures = |url: &str| (url == "checker.png").then(|| png(4, 2));
    let loaded = load_vrml_str(&text, "tri.wrl", &textures).unwrap();
    let h = &loaded.head;
    assert_eq!(h.meshes.len(), 2);
    let m = &h.meshes[0];
    assert_eq!(m.name, "tri-FACES");
    // Quad fanned into two triangles, then a last polygon without -1.
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 2, 1]]);
    assert_eq!(m.triangle_uvs, m.triangles);
    assert_eq!(m.materials[0].name, "skin");
    assert_eq!(m.materials[0].base_color, [1.0, 0.5, 0.25, 0.5]);
    assert_eq!(
        m.materials[0].texture.as_ref().unwrap().image.dimensions(),
        (4, 2)
    );
    // translate(1,2,3) · rotate_z(90°) · scale(2): (1,0,0) → (0,2,0) → (1,4,3).
    let p = m.head_from_mesh.transform_point3(Vec3::X);
    assert!(p.distance(Vec3::new(1.0, 4.0, 3.0)) < 1e-5, "{p}");
    // The anonymous second geometry takes the Transform's DEF; USE shares the points.
    assert_eq!(h.meshes[1].name, "tri");
    assert_eq!(h.meshes[1].positions, m.positions);
    assert!(h.meshes[1].uvs.is_empty() && h.meshes[1].triangle_uvs.is_empty());
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);

    // From a file the texture is missing: a warning naming it, not an error.
    let from_file = load_head(Path::new(&format!("{FIXTURES}/tri.wrl"))).unwrap();
    assert!(from_file.warnings.iter().any(|w| w.contains("checker.png")));
    assert!(from_file.head.meshes[0].materials[0].texture.is_none());

    // Undecodable bytes are a warning too.
    let junk = |_: &str| Some(b"not an image".to_vec());
    let l = load_vrml_str(&text, "tri.wrl", &junk).unwrap();
    assert!(
        l.warnings
            .iter()
            .any(|w| w.contains("checker.png") && w.contains("decodable"))
    );
}

#[test]
fn vrml_anonymous_meshes_and_ccw_false() {
    let text = "Shape { geometry IndexedFaceSet { ccw FALSE coord Coordinate { point [0 0 0 1 0 0 0 1 0] } coordIndex [0 1 2 -1] } }\n\
                Group { children [ Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0] } } } ] }";
    let h = load_vrml_str(text, "dir/anon.wrl", &no_files).unwrap().head;
    let names: Vec<&str> = h.meshes.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["anon_0", "anon_1"]);
    assert_eq!(h.meshes[0].triangles, vec![[0, 2, 1]]);
}

#[test]
fn obj_objects_ranges_and_materials() {
    let loaded = load_head(Path::new(&format!("{FIXTURES}/two_objects.obj"))).unwrap();
    let h = &loaded.head;
    assert_eq!(h.meshes.len(), 2);
    let (quad, tri) = (&h.meshes[0], &h.meshes[1]);
    assert_eq!(quad.name, "quad");
    assert_eq!(quad.positions.len(), 4);
    assert_eq!(quad.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(quad.triangle_uvs, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(quad.uvs[2], Vec2::new(1.0, 1.0));
    let names: Vec<&str> = quad.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["red", "blue"]);
    assert_eq!(quad.materials[0].base_color, [1.0, 0.0, 0.0, 0.5]);
    assert_eq!(quad.materials[1].base_color, [0.0, 0.0, 1.0, 0.75]);
    let ranges: Vec<(u32, u32, u32)> = quad
        .material_ranges
        .iter()
        .map(|r| (r.start, r.end, r.material))
        .collect();
    assert_eq!(ranges, [(0, 1, 0), (1, 2, 1)]);
    // Negative indices are relative; `v//vn` carries no UVs; the material carries over.
    assert_eq!(tri.name, "tri");
    assert_eq!(tri.positions[0], Vec3::new(5.0, 0.0, 0.0));
    assert_eq!(tri.triangles, vec![[0, 1, 2]]);
    assert!(tri.uvs.is_empty() && tri.triangle_uvs.is_empty());
    assert_eq!(tri.materials[0].name, "blue");
    // map_Kd names a missing file: warned, the MTL's other fields still apply.
    assert!(
        loaded
            .warnings
            .iter()
            .any(|w| w.contains("missing_blue.png")),
        "{:?}",
        loaded.warnings
    );
}

#[test]
fn obj_without_o_is_one_mesh_named_after_the_file() {
    let loaded = load_head(Path::new(&format!("{FIXTURES}/generic_quads.obj"))).unwrap();
    assert_eq!(loaded.head.meshes.len(), 1);
    let m = &loaded.head.meshes[0];
    assert_eq!(m.name, "generic_quads");
    assert_eq!(m.positions.len(), 6);
    assert_eq!(
        m.triangles,
        vec![[0, 1, 2], [0, 2, 3], [1, 4, 5], [1, 5, 2]]
    );
    let ranges: Vec<(u32, u32, u32)> = m
        .material_ranges
        .iter()
        .map(|r| (r.start, r.end, r.material))
        .collect();
    assert_eq!(ranges, [(0, 2, 0), (2, 4, 1)]);
    assert_eq!(m.materials[1].name, "M_Back");
    assert!(
        loaded.warnings.iter().any(|w| w.contains("not_there.mtl")),
        "{:?}",
        loaded.warnings
    );
}

#[test]
fn obj_texture_through_resources() {
    let obj = "mtllib sub/m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nusemtl a\nf 1/1 2/1 3/1\n";
    let res = |p: &str| match p {
        "sub/m.mtl" => Some(b"newmtl a\nKd 0.5\nmap_Kd skin.png\n".to_vec()),
        "sub/skin.png" => Some(png(3, 3)),
        _ => None,
    };
    let l = load_obj_str(obj, "face.obj", &res).unwrap();
    let mat = &l.head.meshes[0].materials[0];
    assert_eq!(mat.base_color, [0.5, 0.5, 0.5, 1.0]);
    assert_eq!(mat.texture.as_ref().unwrap().image.dimensions(), (3, 3));
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
}

/// A glTF with one two-primitive mesh (indexed triangles + a non-indexed strip), placed by a
/// translated parent node and instanced twice; the first primitive has UVs and a texture.
fn gltf_fixture(index: u16) -> Vec<u8> {
    gltf_parts(index, false).0
}

/// The same scene as a `.glb`: the buffer in the BIN chunk instead of a data URI.
fn glb_fixture() -> Vec<u8> {
    let (mut json, mut bin) = gltf_parts(3, true);
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let mut glb = b"glTF".to_vec();
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&(12 + 8 + json.len() as u32 + 8 + bin.len() as u32).to_le_bytes());
    for (chunk, kind) in [(&json, b"JSON"), (&bin, b"BIN\0")] {
        glb.extend_from_slice(&(chunk.len() as u32).to_le_bytes());
        glb.extend_from_slice(kind);
        glb.extend_from_slice(chunk);
    }
    glb
}

/// (JSON, binary buffer); with `glb` the buffer has no URI (it is the BIN chunk).
fn gltf_parts(index: u16, glb: bool) -> (Vec<u8>, Vec<u8>) {
    let bin = common::quad_bin(
        [[0.0, 0.0], [1.0, 0.0], [0.0, 0.25], [1.0, 1.0]],
        [0, 1, 2, 2, 1, index],
    );
    let image = format!("data:image/png;base64,{}", common::base64(&png(2, 8)));
    let mut json = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 2]}],
        "nodes": [
            {"name": "root", "translation": [0.0, 0.0, 5.0], "children": [1]},
            {"name": "headnode", "mesh": 0, "scale": [2.0, 2.0, 2.0]},
            {"name": "copy", "mesh": 0}
        ],
        "meshes": [{"name": "face", "primitives": [
            {"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0},
            {"attributes": {"POSITION": 0}, "mode": 5}
        ]}],
        "materials": [{"name": "skin", "pbrMetallicRoughness": {
            "baseColorFactor": [1.0, 0.5, 0.5, 1.0], "baseColorTexture": {"index": 0}}}],
        "textures": [{"source": 0}],
        "images": [{"uri": image}],
        "buffers": [{"byteLength": bin.len(), "uri": format!("data:application/octet-stream;base64,{}", common::base64(&bin))}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 32},
            {"buffer": 0, "byteOffset": 80, "byteLength": 12}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
             "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}
        ]
    });
    if glb {
        json["buffers"][0].as_object_mut().unwrap().remove("uri");
    }
    (serde_json::to_vec(&json).unwrap(), bin)
}

#[test]
fn gltf_primitives_nodes_uvs_and_instances() {
    let loaded = load_gltf_slice(&gltf_fixture(3), "face.gltf", &no_files).unwrap();
    let names: Vec<&str> = loaded.head.meshes.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["face", "face#1", "face@copy", "face#1@copy"]);
    let m = &loaded.head.meshes[0];
    assert_eq!(m.positions.len(), 4);
    assert_eq!(m.triangles, vec![[0, 1, 2], [2, 1, 3]]);
    assert_eq!(m.triangle_uvs, m.triangles);
    // v flipped to bottom-up.
    assert_eq!(m.uvs[2], Vec2::new(0.0, 0.75));
    assert_eq!(
        m.head_from_mesh,
        Mat4::from_translation(Vec3::Z * 5.0) * Mat4::from_scale(Vec3::splat(2.0))
    );
    assert_eq!(m.materials[0].name, "skin");
    assert_eq!(m.materials[0].base_color, [1.0, 0.5, 0.5, 1.0]);
    assert_eq!(
        m.materials[0].texture.as_ref().unwrap().image.dimensions(),
        (2, 8)
    );
    // Strip: odd triangles swap their first corners to keep the winding.
    assert_eq!(loaded.head.meshes[1].triangles, vec![[0, 1, 2], [2, 1, 3]]);
    assert!(loaded.head.meshes[1].uvs.is_empty());
    assert_eq!(loaded.head.meshes[2].head_from_mesh, Mat4::IDENTITY);

    let from_glb = load_head_bytes(&glb_fixture(), "face.glb", &no_files).unwrap();
    assert_eq!(from_glb.head.meshes, loaded.head.meshes);

    let bad = err_text(load_gltf_slice(&gltf_fixture(9), "face.gltf", &no_files));
    assert!(
        bad.contains("face.gltf") && bad.contains("index 9 out of range"),
        "{bad}"
    );
}

#[test]
fn errors_name_file_line_and_field() {
    let ifs = |coords: &str, index: &str| {
        format!(
            "#VRML V2.0 utf8\nShape {{ geometry DEF tri-FACES IndexedFaceSet {{\n coord Coordinate {{ point [ {coords} ] }}\n coordIndex [\n {index} ] }} }}\n"
        )
    };
    let e = err_text(load_vrml_str(
        &ifs("0 0 0, 1 0 0, 0 1 0", "0 1 3 -1"),
        "t.wrl",
        &no_files,
    ));
    assert_eq!(
        e,
        "t.wrl:5: coordIndex 3 out of range (mesh tri-FACES has 3 points)"
    );
    let e = err_text(load_vrml_str(
        &ifs("0 0 0, 1 zero 0, 0 1 0", "0 1 2"),
        "t.wrl",
        &no_files,
    ));
    assert!(e.starts_with("t.wrl:3:") && e.contains("zero"), "{e}");
    let e = err_text(load_vrml_str(
        &ifs("0 0 0, 1 nan 0, 0 1 0", "0 1 2"),
        "t.wrl",
        &no_files,
    ));
    assert!(e.starts_with("t.wrl:3:") && e.contains("finite"), "{e}");
    let e = err_text(load_vrml_str(
        "Shape { geometry IndexedFaceSet {\ncoord Coordinate { point [ 0 0 0\n",
        "t.wrl",
        &no_files,
    ));
    assert!(
        e.starts_with("t.wrl:2:") && e.contains("unterminated ["),
        "{e}"
    );
    let deep = "Group { children [ ".repeat(200);
    let e = err_text(load_vrml_str(&deep, "deep.wrl", &no_files));
    assert!(e.contains("deeper"), "{e}");

    let e = err_text(load_obj_str("v 0 0 0\nv 1 NaN 0\n", "n.obj", &no_files));
    assert!(e.starts_with("n.obj:2:") && e.contains("finite"), "{e}");
    let e = err_text(load_obj_str(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n",
        "r.obj",
        &no_files,
    ));
    assert!(
        e.starts_with("r.obj:4:") && e.contains("out of range"),
        "{e}"
    );
    let e = err_text(load_obj_str(
        "o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\no b\nv 2 2 2\nf 1 2 4\n",
        "x.obj",
        &no_files,
    ));
    assert!(e.starts_with("x.obj:7:") && e.contains("object a"), "{e}");
    let l = load_obj_str(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\no\nv 1 1 1\nv 2 1 1\nv 1 2 1\nf 4 5 6\n",
        "anon.obj",
        &no_files,
    )
    .unwrap();
    let names: Vec<&str> = l.head.meshes.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["anon", "anon_0"]);
    let e = err_text(load_obj_str("v 0 0 x\n", "c.obj", &no_files));
    assert!(e.starts_with("c.obj:1:"), "{e}");

    let e = err_text(load_head(Path::new("head.fbx")));
    assert!(e.contains("head.fbx") && e.contains("unsupported"), "{e}");
    let e = err_text(load_head(Path::new("/nonexistent/head.obj")));
    assert!(e.contains("head.obj") && e.contains("cannot read"), "{e}");
    let e = err_text(load_head_bytes(b"{not json", "h.gltf", &no_files));
    assert!(e.starts_with("h.gltf:"), "{e}");
    let e = err_text(load_head_bytes(
        b"glTF\x02\0\0\0\x04\0\0\0",
        "h.glb",
        &no_files,
    ));
    assert!(e.starts_with("h.glb:"), "{e}");
}

const SOUP: &[&str] = &[
    "DEF",
    "USE",
    "a",
    "b",
    "Transform",
    "Group",
    "Shape",
    "IndexedFaceSet",
    "Coordinate",
    "TextureCoordinate",
    "ImageTexture",
    "Appearance",
    "Material",
    "children",
    "geometry",
    "coord",
    "point",
    "coordIndex",
    "texCoord",
    "texCoordIndex",
    "url",
    "\"x.png\"",
    "rotation",
    "scale",
    "{",
    "}",
    "[",
    "]",
    "-1",
    "0",
    "1",
    "2",
    "1e40",
    "nan",
    "-0.5",
    ",",
    "#",
    "\n",
    "PROTO",
    "ROUTE",
    "Switch",
    "whichChoice",
    "LOD",
    "level",
    "o",
    "v",
    "vt",
    "f",
    "1/1",
    "-1//2",
    "usemtl",
    "mtllib",
    "g",
    "\"",
];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        for name in ["r.wrl", "r.obj", "r.gltf", "r.glb"] {
            let _ = load_head_bytes(&bytes, name, &no_files);
        }
        let mut glb = b"glTF\x02\0\0\0".to_vec();
        glb.extend_from_slice(&bytes);
        let _ = load_head_bytes(&glb, "r.glb", &no_files);
    }

    #[test]
    fn token_soup_never_panics(words in proptest::collection::vec(proptest::sample::select(SOUP), 0..120)) {
        let text = words.join(" ");
        let _ = load_vrml_str(&text, "s.wrl", &no_files);
        let lines = words.join(" ").replace(" o ", "\no ").replace(" v ", "\nv ").replace(" f ", "\nf ");
        let _ = load_obj_str(&lines, "s.obj", &|_| Some(lines.as_bytes().to_vec()));
    }

    #[test]
    fn mutated_gltf_never_panics(pos in 0usize..2000, byte in any::<u8>()) {
        let mut g = gltf_fixture(3);
        if pos < g.len() { g[pos] = byte; }
        let _ = load_gltf_slice(&g, "m.gltf", &no_files);
        let mut b = glb_fixture();
        if pos < b.len() { b[pos] = byte; }
        let _ = load_gltf_slice(&b, "m.glb", &no_files);
    }
}
