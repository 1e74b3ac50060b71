//! A head reads only files in its own folder or below (issue 18): every loader, every kind of
//! reference a head file makes, every kind of escape. The escape targets exist and hold what
//! would load fine (a PNG, a buffer, an MTL), so a refusal is the rule at work, not a missing
//! file.
use crate::common;

use faplay::head::{AssetRefusal, HeadError, LoadedHead, load_head, load_head_in};
use std::path::{Path, PathBuf};

fn png(w: u32, h: u32) -> Vec<u8> {
    common::png(w, h, [200, 10, 10, 255])
}

/// Positions (4 × VEC3), UVs and indices (6 × u16) of two triangles.
fn mesh_bin() -> Vec<u8> {
    common::quad_bin(
        [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]],
        [0, 1, 2, 2, 1, 3],
    )
}

/// A glTF whose buffer is `buffer` and whose one image is `image` (references as written).
fn gltf(buffer: &str, image: &str) -> String {
    serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"name": "face", "primitives": [
            {"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
        "textures": [{"source": 0}],
        "images": [{"uri": image}],
        "buffers": [{"byteLength": 92, "uri": buffer}],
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
    })
    .to_string()
}

fn obj(mtllib: &str) -> String {
    format!("mtllib {mtllib}\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nusemtl m\nf 1/1 2/1 3/1\n")
}

fn mtl(map_kd: &str) -> String {
    format!("newmtl m\nKd 1 1 1\nmap_Kd -s 1 1 1 {map_kd}\n")
}

fn vrml(url: &str) -> String {
    format!(
        "#VRML V2.0 utf8\nShape {{ appearance Appearance {{ texture ImageTexture {{ url \"{url}\" }} }}\n geometry IndexedFaceSet {{ coord Coordinate {{ point [ 0 0 0, 1 0 0, 0 1 0 ] }}\n coordIndex [ 0 1 2 -1 ] texCoord TextureCoordinate {{ point [ 0 0, 1 0, 0 1 ] }} texCoordIndex [ 0 1 2 -1 ] }} }}\n"
    )
}

/// `root/outside/` holds a real target of every kind; `root/head/` is the head's folder, with
/// `sub/` inside it holding the legitimate copies and symlinks pointing out.
struct Tree {
    root: PathBuf,
    head: PathBuf,
    outside: PathBuf,
}

fn tree(name: &str) -> Tree {
    let root = common::scratch(&format!("assets-{name}"));
    let head = root.join("head");
    let outside = root.join("outside");
    std::fs::create_dir_all(head.join("sub")).unwrap();
    std::fs::create_dir_all(&outside).unwrap();
    for dir in [&outside, &head.join("sub")] {
        std::fs::write(dir.join("skin.png"), png(4, 4)).unwrap();
        std::fs::write(dir.join("mesh.bin"), mesh_bin()).unwrap();
        std::fs::write(dir.join("lib.mtl"), mtl("skin.png")).unwrap();
    }
    #[cfg(unix)]
    for f in ["skin.png", "mesh.bin", "lib.mtl"] {
        std::os::unix::fs::symlink(outside.join(f), head.join(format!("sub/link-{f}"))).unwrap();
    }
    Tree {
        root,
        head,
        outside,
    }
}

/// The ways a reference to `outside/FILE` can be spelled from `head/` (and from `head/sub/`,
/// where a map_Kd is read relative to its MTL): (kind, reference).
fn escapes(t: &Tree, file: &str, from_sub: bool) -> Vec<(&'static str, String)> {
    let up = if from_sub { "../../" } else { "../" };
    let link_dir = if from_sub { "" } else { "sub/" };
    let mut v = vec![
        ("dotdot", format!("{up}outside/{file}")),
        (
            "dotdot inside a subfolder",
            format!("sub/../{up}outside/{file}"),
        ),
        ("absolute", t.outside.join(file).display().to_string()),
        (
            "file URI",
            format!("file://{}", t.outside.join(file).display()),
        ),
        ("http", format!("http://example.com/{file}")),
        ("https", format!("https://example.com/{file}")),
    ];
    if cfg!(unix) {
        v.push(("symlink", format!("{link_dir}link-{file}")));
    }
    v
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The head fails with a refusal naming `reference`; the message says how to allow it.
fn assert_refused(r: Result<LoadedHead, HeadError>, reference: &str, case: &str) {
    let e = match r {
        Ok(_) => panic!("{case}: {reference} loaded"),
        Err(e) => e,
    };
    let msg = e.to_string();
    match &e {
        HeadError::AssetRefused { refusal, .. } => {
            let named = match refusal.as_ref() {
                AssetRefusal::Remote { reference } | AssetRefusal::Outside { reference, .. } => {
                    reference
                }
            };
            assert!(
                named.ends_with(reference),
                "{case}: refusal names {named:?}, not {reference:?}"
            );
            if matches!(refusal.as_ref(), AssetRefusal::Outside { .. }) {
                assert!(msg.contains("--assets-root"), "{case}: {msg}");
            } else {
                assert!(msg.contains("never fetches"), "{case}: {msg}");
            }
        }
        other => panic!("{case}: {reference}: not a refusal: {other}"),
    }
    assert!(
        msg.contains(reference),
        "{case}: {msg} does not name {reference}"
    );
}

#[test]
fn gltf_buffers_and_images_outside_the_folder_are_refused() {
    let t = tree("gltf");
    for (kind, r) in escapes(&t, "mesh.bin", false) {
        let p = write(&t.head, "face.gltf", &gltf(&r, "sub/skin.png"));
        assert_refused(load_head(&p), &r, &format!("glTF buffer, {kind}"));
    }
    for (kind, r) in escapes(&t, "skin.png", false) {
        let p = write(&t.head, "face.gltf", &gltf("sub/mesh.bin", &r));
        assert_refused(load_head(&p), &r, &format!("glTF image, {kind}"));
    }
}

#[test]
fn obj_mtllib_and_map_kd_outside_the_folder_are_refused() {
    let t = tree("obj");
    for (kind, r) in escapes(&t, "lib.mtl", false) {
        let p = write(&t.head, "face.obj", &obj(&r));
        assert_refused(load_head(&p), &r, &format!("OBJ mtllib, {kind}"));
    }
    // map_Kd names its texture relative to the MTL (here in sub/).
    for (kind, r) in escapes(&t, "skin.png", true) {
        write(&t.head.join("sub"), "named.mtl", &mtl(&r));
        let p = write(&t.head, "face.obj", &obj("sub/named.mtl"));
        assert_refused(load_head(&p), &r, &format!("MTL map_Kd, {kind}"));
    }
}

#[test]
fn vrml_texture_urls_outside_the_folder_are_refused() {
    let t = tree("vrml");
    for (kind, r) in escapes(&t, "skin.png", false) {
        let p = write(&t.head, "face.wrl", &vrml(&r));
        assert_refused(load_head(&p), &r, &format!("VRML url, {kind}"));
    }
}

fn textured(l: &LoadedHead) -> bool {
    l.head
        .meshes
        .iter()
        .any(|m| m.materials.iter().any(|mat| mat.texture.is_some()))
}

#[test]
fn references_into_a_subfolder_load_in_every_format() {
    let t = tree("sub");
    let g = write(
        &t.head,
        "face.gltf",
        &gltf("sub/mesh.bin", "./sub/skin.png"),
    );
    let o = write(&t.head, "face.obj", &obj("sub/lib.mtl"));
    let v = write(&t.head, "face.wrl", &vrml("sub/skin.png"));
    for p in [g, o, v] {
        let l = load_head(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(
            textured(&l),
            "{}: no texture ({:?})",
            p.display(),
            l.warnings
        );
        assert!(l.warnings.is_empty(), "{}: {:?}", p.display(), l.warnings);
    }
    // A `..` that stays inside the folder is inside.
    let p = write(
        &t.head,
        "face.gltf",
        &gltf("sub/../sub/mesh.bin", "sub/skin.png"),
    );
    assert!(textured(&load_head(&p).unwrap()));
}

#[test]
fn assets_root_widens_the_folder_and_nothing_more() {
    let t = tree("root");
    let r = "../outside/skin.png".to_string();
    let abs = t.outside.join("mesh.bin").display().to_string();
    let g = write(&t.head, "face.gltf", &gltf(&abs, &r));
    let o = write(&t.head, "face.obj", &obj("../outside/lib.mtl"));
    let v = write(&t.head, "face.wrl", &vrml(&r));
    for p in [&g, &o, &v] {
        let l = load_head_in(p, Some(&t.root)).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(textured(&l), "{}: {:?}", p.display(), l.warnings);
    }
    // Still confined to the wider root, and still never fetching.
    let p = write(&t.head, "face.wrl", &vrml("/etc/hostname"));
    assert_refused(
        load_head_in(&p, Some(&t.root)),
        "/etc/hostname",
        "beyond the root",
    );
    let p = write(&t.head, "face.wrl", &vrml("https://example.com/a.png"));
    assert_refused(
        load_head_in(&p, Some(&t.root)),
        "https://example.com/a.png",
        "remote with a root",
    );
}

/// The bug the issue names: an absolute `map_Kd` was joined onto the MTL's folder
/// (`sub//abs/skin.png`), so it was never found where it was; now it is resolved as written.
#[test]
fn regression_absolute_map_kd_is_not_joined_onto_the_mtl_folder() {
    let t = tree("mapkd");
    let abs = t.head.join("sub/skin.png").display().to_string();
    write(&t.head.join("sub"), "abs.mtl", &mtl(&abs));
    let p = write(&t.head, "face.obj", &obj("sub/abs.mtl"));
    let l = load_head(&p).unwrap();
    assert!(textured(&l), "{:?}", l.warnings);
}

#[test]
fn the_command_line_names_the_reference_and_takes_assets_root() {
    let t = tree("cli");
    let p = write(&t.head, "face.obj", &obj("../outside/lib.mtl"));
    let p = p.to_str().unwrap();
    let (code, _, err) = common::faplay_output(&["info", p]);
    assert_eq!(code, 3, "{err}");
    assert!(
        err.contains("../outside/lib.mtl") && err.contains("--assets-root DIR"),
        "{err}"
    );
    let root = t.root.to_str().unwrap();
    let (code, out, err) = common::faplay_output(&["info", p, "--assets-root", root]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("face.obj"), "{out}");
    let (code, _, err) = common::faplay_output(&["info", p, "--assets-root", "/no/such/dir"]);
    assert_eq!(code, 2, "{err}");
}
