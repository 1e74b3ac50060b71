//! Files built to hurt: huge claimed counts, endless nesting, out-of-range indices, non-finite
//! or enormous coordinates, broken triangles, empty heads, textures that are not images.
//! Each must give a clear error naming file, line or field, or a documented repair with a
//! warning (README "Hostile files"), never a panic, and the CLI must exit non-zero on errors.
//! Allocations are bounded with the counting allocator's peak on this thread.

use crate::common;
use crate::counting_alloc;

use common::{faplay_output, repo, scratch};
use counting_alloc::peak_during;
use faplay::head::{
    HeadError, LoadedHead, MeshStats, load_gltf_slice, load_head_bytes, load_obj_str, load_vrml_str,
};
use std::path::PathBuf;

fn no_files(_: &str) -> Option<Vec<u8>> {
    None
}

fn err(r: Result<LoadedHead, HeadError>) -> String {
    match r {
        Ok(h) => panic!("loaded, expected an error; warnings {:?}", h.warnings),
        Err(e) => e.to_string(),
    }
}

fn obj(text: &str) -> Result<LoadedHead, HeadError> {
    load_obj_str(text, "h.obj", &no_files)
}

fn vrml(text: &str) -> Result<LoadedHead, HeadError> {
    load_vrml_str(text, "h.wrl", &no_files)
}

/// A VRML IndexedFaceSet with these points and indices.
fn ifs(points: &str, index: &str) -> String {
    format!(
        "#VRML V2.0 utf8\nShape {{ geometry DEF f IndexedFaceSet {{\n coord Coordinate {{ point [ {points} ] }}\n coordIndex [ {index} ] }} }}\n"
    )
}

/// Writes `text` to a scratch file and runs `faplay info` on it: (exit code, stdout, stderr).
fn info(test: &str, name: &str, bytes: &[u8]) -> (i32, String, String) {
    let path = scratch(test).join(name);
    std::fs::write(&path, bytes).unwrap();
    faplay_output(&["info", path.to_str().unwrap()])
}

/// `faplay info` fails with exit code 3 (an input file) and `want` in its message.
fn info_fails(test: &str, name: &str, bytes: &[u8], want: &str) {
    let (code, out, err) = info(test, name, bytes);
    assert_eq!(code, 3, "{name}: stdout {out}\nstderr {err}");
    assert!(
        err.starts_with("error: ") && err.contains(want),
        "{name}: want {want:?} in {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn fap_header_claiming_4_billion_frames_warns_and_plays_the_frames_present() {
    let (code, out, err) = faplay_output(&[
        "info",
        repo("tests/fixtures/fap/huge_count.fap").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("frames      2 (header says 4000000000)")
            && out.contains("header says 4000000000 frames but the stream has 2"),
        "{out}"
    );
}

#[test]
fn obj_index_of_4_billion_is_an_error_naming_the_line() {
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4000000000\n";
    assert_eq!(
        err(obj(text)),
        "h.obj:4: vertex index 4000000000 out of range (file has 3 vertices)"
    );
    let e = err(obj(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n",
    ));
    assert!(e.starts_with("h.obj:4: f: expected a vertex index"), "{e}");
    let e = err(obj(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/4000000000 3/1\n",
    ));
    assert!(
        e.starts_with("h.obj:5: texture coordinate index 4000000000"),
        "{e}"
    );
    info_fails(
        "obj4e9",
        "h.obj",
        text.as_bytes(),
        "h.obj:4: vertex index 4000000000",
    );
}

#[test]
fn vrml_index_of_4_billion_is_an_error_naming_the_line() {
    let e = err(vrml(&ifs("0 0 0, 1 0 0, 0 1 0", "0 1 4000000000")));
    assert_eq!(
        e,
        "h.wrl:4: coordIndex 4000000000 out of range (mesh f has 3 points)"
    );
    let e = err(vrml(&ifs(
        "0 0 0, 1 0 0, 0 1 0",
        "0 1 99999999999999999999",
    )));
    assert!(
        e.contains("h.wrl:4: coordIndex: expected an integer"),
        "{e}"
    );
}

#[test]
fn vrml_with_a_million_entries_loads_in_bounded_memory() {
    // 100 000 points and 300 000 indices: memory is a small multiple of the text.
    let n = 100_000;
    let points: String = (0..n).map(|i| format!("{i} {} 0,", i % 7)).collect();
    let index: String = (0..n - 2)
        .map(|i| format!("{i} {} {} -1 ", i + 1, i + 2))
        .collect();
    let text = ifs(&points, &index);
    let (loaded, peak) = peak_during(|| vrml(&text).unwrap());
    assert_eq!(loaded.head.meshes[0].positions.len(), n);
    assert_eq!(loaded.head.meshes[0].triangles.len(), n - 2);
    assert!(
        peak < 64 * text.len(),
        "{peak} bytes for {} bytes of text",
        text.len()
    );
}

#[test]
fn deeply_nested_vrml_is_an_error_not_a_stack_overflow() {
    // Run on a small stack: the limit must stop the parser long before it runs out.
    let results = std::thread::Builder::new()
        .stack_size(512 * 1024)
        .spawn(|| {
            let mut results = Vec::new();
            // Each Transform and its children list is one level; the Shape, IndexedFaceSet and
            // Coordinate inside take three more.
            for depth in [61, 100_000] {
                let open = "Transform { children [ ".repeat(depth);
                let close = "] } ".repeat(depth);
                let text = format!("{open}{}{close}", ifs_body());
                results.push(vrml(&text).map(|h| h.head.triangle_count()));
            }
            // Endless: never closed, and brackets alone.
            results.push(vrml(&"Group { children [ ".repeat(100_000)).map(|_| 0));
            results.push(vrml(&"[".repeat(100_000)).map(|_| 0));
            results.push(vrml(&"Shape { geometry ".repeat(100_000)).map(|_| 0));
            results
        })
        .unwrap()
        .join()
        .expect("no stack overflow");
    assert_eq!(results[0].as_ref().unwrap(), &1, "64 levels are fine");
    for r in &results[1..] {
        let e = r.as_ref().unwrap_err().to_string();
        assert!(e.starts_with("h.wrl:1: "), "{e}");
    }
    assert!(
        results[1]
            .as_ref()
            .unwrap_err()
            .to_string()
            .contains("nested deeper than 64")
    );
}

fn ifs_body() -> &'static str {
    "Shape { geometry IndexedFaceSet { coord Coordinate { point [ 0 0 0 1 0 0 0 1 0 ] } coordIndex [ 0 1 2 ] } }"
}

#[test]
fn regression_vrml_use_doubling_built_a_million_meshes() {
    // Each level USEs the previous one twice: 2^40 instances from a few lines.
    let mut text = format!("DEF n0 Group {{ children [ {} ] }}\n", ifs_body());
    for k in 1..40 {
        text += &format!(
            "DEF n{k} Group {{ children [ USE n{} USE n{} ] }}\n",
            k - 1,
            k - 1
        );
    }
    let e = err(vrml(&text));
    assert!(e.contains("the head has more than 10000 meshes"), "{e}");
}

#[test]
fn non_finite_and_enormous_coordinates_are_errors() {
    for (text, want) in [
        (
            "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n",
            "h.obj:2: v: nan is not a finite number",
        ),
        (
            "v 0 0 0\nv 1 inf 0\nv 0 1 0\nf 1 2 3\n",
            "h.obj:2: v: inf is not a finite number",
        ),
        (
            "v 0 0 0\nv 1 0 1e39\nv 0 1 0\nf 1 2 3\n",
            "h.obj:2: v: 1e39 is not a finite number",
        ),
        (
            "v 0 0 0\nv 3e38 0 0\nv 0 1 0\nf 1 2 3\n",
            "h.obj: mesh h: vertex 1 lies beyond",
        ),
    ] {
        let e = err(obj(text));
        assert!(e.starts_with(want), "want {want:?}, got {e}");
    }
    let e = err(vrml(&ifs("0 0 0, 1 NaN 0, 0 1 0", "0 1 2")));
    assert!(
        e.starts_with("h.wrl:3: point: NaN is not a finite number"),
        "{e}"
    );
    // Finite coordinates scaled past f32 by nested transforms.
    let big = format!(
        "Transform {{ scale 1e30 1e30 1e30 children [ Transform {{ scale 1e30 1 1 children [ {} ] }} ] }}",
        ifs_body()
    );
    let e = err(vrml(&big));
    assert!(
        e.contains("transform is not finite") || e.contains("lies beyond"),
        "{e}"
    );
    let e = err(load_gltf_slice(
        &gltf(
            &[0.0, 0.0, 0.0, f32::NAN, 0.0, 0.0, 0.0, 1.0, 0.0],
            &[0, 1, 2],
            None,
        ),
        "h.gltf",
        &no_files,
    ));
    assert!(
        e.contains("h.gltf: mesh skin: POSITION has a non-finite coordinate"),
        "{e}"
    );
    info_fails(
        "nan",
        "h.obj",
        b"v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n",
        "h.obj:2: v: nan is not a finite number",
    );
}

/// A one-mesh glTF with a data-URI buffer; `count` overrides the POSITION accessor's count.
fn gltf(positions: &[f32], indices: &[u32], count: Option<u64>) -> Vec<u8> {
    let mut bin: Vec<u8> = positions.iter().flat_map(|f| f.to_le_bytes()).collect();
    let pos_len = bin.len();
    bin.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    let b64 = common::base64(&bin);
    serde_json::json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"name": "skin", "primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "type": "VEC3",
             "count": count.unwrap_or(positions.len() as u64 / 3),
             "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5125, "type": "SCALAR", "count": indices.len()}
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": pos_len},
            {"buffer": 0, "byteOffset": pos_len, "byteLength": bin.len() - pos_len}
        ],
        "buffers": [{"byteLength": bin.len(),
                     "uri": format!("data:application/octet-stream;base64,{b64}")}]
    })
    .to_string()
    .into_bytes()
}

#[test]
fn regression_sparse_gltf_accessor_sized_4_billion_zeros_from_its_count() {
    let tri = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let (r, peak) = peak_during(|| {
        load_gltf_slice(
            &gltf(&tri, &[0, 1, 2], Some(4_000_000_000)),
            "h.gltf",
            &no_files,
        )
    });
    let e = err(r);
    assert!(
        e.contains("POSITION accessor 0: runs past the end of its buffer view"),
        "{e}"
    );
    assert!(peak < 1 << 20, "{peak} bytes");
    // A sparse accessor without a base view is zeros but for a few: a count of 4e9 must not
    // be honoured.
    let doc = String::from_utf8(gltf(&tri, &[0, 1, 2], None)).unwrap();
    let no_view = doc.replacen(
        r#""accessors":[{"bufferView":0,"componentType":5126,"count":3,"#,
        r#""accessors":[{"componentType":5126,"count":4000000000,"sparse":{"count":1,"indices":{"bufferView":1,"componentType":5125},"values":{"bufferView":0}},"#,
        1,
    );
    assert_ne!(doc, no_view, "the fixture has the expected shape");
    let (r, peak) = peak_during(|| load_gltf_slice(no_view.as_bytes(), "h.gltf", &no_files));
    let e = err(r);
    assert!(
        e.contains("POSITION accessor 0") && e.contains("4000000000"),
        "{e}"
    );
    assert!(peak < 1 << 20, "{peak} bytes");
    let e = err(load_gltf_slice(
        &gltf(&tri, &[0, 1, 3], None),
        "h.gltf",
        &no_files,
    ));
    assert!(
        e.contains("mesh skin: index 3 out of range (3 positions)"),
        "{e}"
    );
}

#[test]
fn regression_same_named_objects_took_cubic_time_to_name() {
    // 5000 `o a` sections: naming each by scanning all earlier names for a@2, a@3, … took
    // n³ steps (hours); one more than the mesh cap is an error.
    let section = "o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n";
    let start = std::time::Instant::now();
    let l = obj(&section.repeat(5000)).unwrap();
    assert_eq!(l.head.meshes[4999].name, "a@5000");
    assert!(start.elapsed().as_secs() < 20, "{:?}", start.elapsed());
    let e = err(obj(&section.repeat(10_001)));
    assert!(
        e.contains("mesh a@10001: the head has more than 10000 meshes"),
        "{e}"
    );
}

#[test]
fn regression_gltf_dangling_position_accessor_panicked_in_validation() {
    // Found by `cargo fuzz run gltf`: gltf-json indexes the accessors with POSITION unchecked.
    let tri = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let doc = String::from_utf8(gltf(&tri, &[0, 1, 2], None)).unwrap();
    let dangling = doc.replacen(r#""POSITION":0"#, r#""POSITION":7"#, 1);
    assert_ne!(doc, dangling);
    let e = err(load_gltf_slice(dangling.as_bytes(), "h.gltf", &no_files));
    assert_eq!(
        e,
        "h.gltf: meshes[0].primitives[0].attributes.POSITION: accessor 7 does not exist (2 accessors)"
    );
    let crash = std::fs::read(repo(
        "fuzz/corpus/gltf/regression_dangling_position_accessor.glb",
    ));
    let e = err(load_gltf_slice(&crash.unwrap(), "crash.glb", &no_files));
    assert!(e.contains("accessor 0 does not exist (0 accessors)"), "{e}");
}

#[test]
fn regression_gltf_accessor_of_the_wrong_type_tripped_the_reader() {
    // Found by `cargo fuzz run gltf`: TEXCOORD_0 naming the VEC3 POSITION accessor made the
    // gltf reader assert (debug) or misread the bytes as UVs (release).
    let crash = std::fs::read(repo(
        "fuzz/corpus/gltf/regression_texcoord_of_type_vec3.glb",
    ));
    let l = load_gltf_slice(&crash.unwrap(), "crash.glb", &no_files).unwrap();
    assert!(
        l.warnings
            .iter()
            .any(|w| w
                == "crash.glb: mesh skin: TEXCOORD_0 is not a float or normalized VEC2; dropped"),
        "{:?}",
        l.warnings
    );
    assert!(l.head.meshes[0].uvs.is_empty());
    let tri = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let doc = String::from_utf8(gltf(&tri, &[0, 1, 2], None)).unwrap();
    let float_indices = doc.replacen(r#""componentType":5125"#, r#""componentType":5126"#, 1);
    let e = err(load_gltf_slice(
        float_indices.as_bytes(),
        "h.gltf",
        &no_files,
    ));
    assert!(
        e.contains("indices accessor 1: must be unsigned integer SCALAR"),
        "{e}"
    );
}

#[test]
fn regression_glb_length_below_its_header_overflowed() {
    // Found by `cargo fuzz run gltf`: a GLB header declaring length 0.
    let crash = std::fs::read(repo(
        "fuzz/corpus/gltf/regression_glb_length_below_header.glb",
    ));
    let e = err(load_gltf_slice(&crash.unwrap(), "crash.glb", &no_files));
    assert_eq!(
        e,
        "crash.glb: GLB header: length 0 is shorter than the 12-byte header itself"
    );
}

#[test]
fn regression_gltf_accessor_count_zero_underflowed_in_the_reader() {
    // Found by `cargo fuzz run gltf`: POSITION with "count": 0.
    let crash = std::fs::read(repo("fuzz/corpus/gltf/regression_position_count_zero.gltf"));
    let e = err(load_gltf_slice(&crash.unwrap(), "crash.gltf", &no_files));
    assert_eq!(
        e,
        "crash.gltf: mesh skin: POSITION accessor 0: count is 0 (glTF requires at least 1)"
    );
}

#[test]
fn triangles_with_a_repeated_corner_are_dropped_with_a_warning_keeping_every_vertex() {
    let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 1 4\nf 2 2 2\nf 1 3 4\n";
    let l = obj(text).unwrap();
    let m = &l.head.meshes[0];
    assert_eq!(m.positions.len(), 4);
    assert_eq!(m.triangles, [[0, 1, 2], [0, 2, 3]]);
    assert!(
        l.warnings.iter().any(|w| w.contains(
            "h.obj: mesh h: dropped 2 triangles with a repeated corner (first: triangle 1, vertices [0, 0, 3])"
        )),
        "{:?}",
        l.warnings
    );
    // What is written keeps the file's vertices, in order.
    let mut out = Vec::new();
    faplay::head::write_obj(&mut out, &l.head, &[m.positions.clone()]).unwrap();
    let written = String::from_utf8(out).unwrap();
    let v: Vec<&str> = written.lines().filter(|l| l.starts_with("v ")).collect();
    assert_eq!(v, ["v 0 0 0", "v 1 0 0", "v 1 1 0", "v 0 1 0"]);
    // VRML and glTF get the same repair.
    let l = vrml(&ifs("0 0 0, 1 0 0, 0 1 0", "0 1 2 -1 0 0 1 -1")).unwrap();
    assert_eq!(l.head.meshes[0].triangles.len(), 1);
    assert!(l.warnings.iter().any(|w| w.contains("dropped 1 triangles")));
}

#[test]
fn zero_area_non_manifold_disconnected_and_duplicate_geometry_is_kept_and_counted() {
    // A quad, a zero-area sliver on its edge, a third triangle on the diagonal (non-manifold),
    // a separate triangle far away, and a vertex duplicating vertex 2.
    let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0 0\nv 0 0 1\nv 9 9 9\nv 10 9 9\nv 9 10 9\nv 1 0 0\n\
                f 1 2 3\nf 1 3 4\nf 1 5 2\nf 1 3 6\nf 7 8 9\nf 10 3 4\n";
    let l = obj(text).unwrap();
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
    let m = &l.head.meshes[0];
    assert_eq!((m.positions.len(), m.triangles.len()), (10, 6));
    assert_eq!(
        MeshStats::of(m),
        MeshStats {
            zero_area: 1,
            non_manifold_edges: 1,
            pieces: 2,
            duplicate_vertices: 1,
            unused_vertices: 0,
        }
    );
    let (code, out, err) = info("kept", "odd.obj", text.as_bytes());
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("2 pieces, 1 non-manifold edges, 1 duplicate vertices, 1 zero-area triangles"),
        "{out}"
    );
}

#[test]
fn a_head_with_no_triangles_is_an_error() {
    let cases: [(&str, &[u8]); 4] = [
        ("flat.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n"),
        ("only_degenerate.obj", b"v 0 0 0\nv 1 0 0\nf 1 1 2\n"),
        ("empty.wrl", b"#VRML V2.0 utf8\nGroup { }\n"),
        ("lines.wrl", b"Shape { geometry IndexedFaceSet { coord Coordinate { point [ 0 0 0 1 0 0 ] } coordIndex [ 0 1 -1 ] } }"),
    ];
    for (name, bytes) in cases {
        let e = err(load_head_bytes(bytes, name, &no_files));
        assert!(
            e.starts_with(&format!("{name}: the head has no triangles")),
            "{e}"
        );
        info_fails("notri", name, bytes, "the head has no triangles");
    }
}

#[test]
fn a_texture_that_is_not_an_image_warns_and_draws_untextured() {
    let dir = scratch("badtex");
    std::fs::write(
        dir.join("h.mtl"),
        "newmtl skin\nKd 1 0.5 0.5\nmap_Kd face.png\n",
    )
    .unwrap();
    std::fs::write(dir.join("face.png"), "this is not a PNG").unwrap();
    // A PNG header claiming 60000 × 60000 pixels: 14 GB if believed.
    // A well-formed signature and IHDR chunk (CRC included), so only the size can stop it.
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend(60000u32.to_be_bytes());
    ihdr.extend(60000u32.to_be_bytes());
    ihdr.extend([8, 6, 0, 0, 0]);
    let mut huge = b"\x89PNG\r\n\x1a\n\0\0\0\x0d".to_vec();
    huge.extend(&ihdr);
    huge.extend(crc32(&ihdr).to_be_bytes());
    std::fs::write(dir.join("huge.png"), &huge).unwrap();
    std::fs::write(dir.join("h2.mtl"), "newmtl skin\nmap_Kd huge.png\n").unwrap();
    let obj_text =
        |mtl: &str| format!("mtllib {mtl}\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl skin\nf 1 2 3\n");
    for (name, mtl, want) in [
        (
            "h.obj",
            "h.mtl",
            "texture face.png is not a decodable image",
        ),
        (
            "h2.obj",
            "h2.mtl",
            "texture huge.png is not a decodable image",
        ),
    ] {
        let path: PathBuf = dir.join(name);
        std::fs::write(&path, obj_text(mtl)).unwrap();
        let (l, peak) = peak_during(|| faplay::head::load_head(&path).unwrap());
        assert!(peak < 64 << 20, "{peak} bytes for a texture header");
        assert!(
            l.warnings.iter().any(|w| w.contains(want)),
            "{:?}",
            l.warnings
        );
        let mat = &l.head.meshes[0].materials[0];
        assert!(
            mat.texture.is_none() && mat.base_color[0] == if name == "h.obj" { 1.0 } else { 0.8 }
        );
        // The CLI says so even though the head has no feature points to animate with.
        let (code, out, err) = faplay_output(&["info", path.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        assert!(err.contains(&format!("warning: {name}: {want}")), "{err}");
        assert!(out.contains("not animatable"), "{out}");
    }
}

/// The CRC-32 of PNG chunks (IEEE, reflected).
fn crc32(data: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in data {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xedb8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

#[test]
fn feature_point_fdp_and_fat_indices_of_4_billion_are_errors_or_skipped() {
    let head = faplay::fuzz_entry::fuzz_head();
    let e = faplay::head::feature_points_from_json(
        r#"{"feature_points": {"2.1": {"mesh": "skin", "vertex": 4000000000}}}"#,
        "h.fp.json",
        head,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("h.fp.json: feature point \"2.1\": vertex 4000000000 is out of range"),
        "{e}"
    );
    let fdp = faplay::xface::parse_fdp(
        r#"<xfdp><fdp name="2.1" index="4000000000" affects="skin"><indices>4000000000 1</indices></fdp></xfdp>"#,
        "h.fdp",
    )
    .unwrap();
    let w = faplay::head::feature_points_from_fdp(&fdp, head).warnings;
    assert!(
        w.iter()
            .any(|w| w
                .contains("h.fdp:1: <fdp name=\"2.1\">: pivot vertex 4000000000 is out of range")),
        "{w:?}"
    );
    let fat = r#"{"format":"faplay-fat","version":1,"fapu":{"IRISD0":1,"ES0":1,"ENS0":1,"MNS0":1,"MW0":1},
        "meshes":[{"fap":3,"mesh":"skin","vertices":[4000000000],"displacements":[[0,1,0]]}]}"#;
    let e = faplay::fat::fat_from_json(fat, "h.fat.json", head)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("h.fat.json: meshes[0].vertices[0]: vertex 4000000000 out of range"),
        "{e}"
    );
}
