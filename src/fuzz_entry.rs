//! Entry points shared by the `cargo fuzz` targets (`fuzz/`) and the stable corpus replay
//! (`tests/fuzz_corpus.rs`): each takes arbitrary bytes, feeds them to one input path, and
//! panics only when the library broke a promise (a panic of its own, an output that breaks the
//! [`Head`] invariants, chunked decoding disagreeing with whole-buffer decoding). Errors are the
//! expected outcome for most inputs and are dropped.
//!
//! Not part of the public API; kept in the library so both harnesses run one copy.

use crate::fap::{FapDecoder, MAX_LINE_LEN, decode_all, decode_json_line};
use crate::fat::{FatCsr, XfaceVariant, fat_from_fdp, fat_from_json};
use crate::head::{
    Head, LoadedHead, Mesh, feature_points_from_fdp, feature_points_from_json, load_gltf_slice,
    load_obj_str, load_vrml_str,
};
use crate::mpeg4::Fapu;
use crate::xface::parse_fdp;
use glam::Vec3;
use std::io::{self, BufRead, BufReader, Read};
use std::sync::OnceLock;

/// The fuzz targets, by the name of their `fuzz/fuzz_targets/<name>.rs` and corpus folder.
pub const TARGETS: &[(&str, fn(&[u8]))] = &[
    ("fap_file", fap_file),
    ("fap_socket", fap_socket),
    ("json_lines", json_lines),
    ("vrml", vrml),
    ("obj", obj),
    ("gltf", gltf),
    ("feature_points_json", feature_points_json),
    ("fdp", fdp),
    ("fat_json", fat_json),
    ("phones", phones),
    ("wav_header", wav_header),
    ("auth_line", auth_line),
    ("fdp_affects", fdp_affects),
];

/// Whole-file `.fap` decoding, as `faplay info`/`play` read a file.
pub fn fap_file(data: &[u8]) {
    if let Ok(s) = decode_all(data, "fuzz.fap") {
        for f in &s.frames {
            for fap in f.mask.iter() {
                assert!(
                    f.values[fap as usize - 1].is_finite(),
                    "non-finite FAP value"
                );
            }
        }
    }
}

/// Socket mode: the decoder reads the bytes in pseudo-random chunks (sizes derived from the
/// data, so a crash reproduces) and resumes after every recoverable error, as
/// `faplay play --listen` does. What it yields must equal the same bytes decoded from one
/// buffer: chunk boundaries must not change frames, errors or line numbers.
pub fn fap_socket(data: &[u8]) {
    // Every item consumes at least one line: more than lines + 1 items means no progress.
    let max_items = data.iter().filter(|&&b| b == b'\n').count() + 2;
    let whole = socket_session(data, max_items);
    let mut seed = fnv(data);
    let capacity = 1 + (next(&mut seed) % 64) as usize;
    let chunked = Chunked { data, pos: 0, seed };
    let split = socket_session(BufReader::with_capacity(capacity, chunked), max_items);
    assert_eq!(
        whole, split,
        "chunked decoding differs from whole-buffer decoding"
    );
}

/// Every frame and error (as text) of one socket session, in order.
fn socket_session(reader: impl BufRead, max_items: usize) -> Vec<String> {
    let mut dec = FapDecoder::new(reader, "tcp:fuzz");
    let mut out = Vec::new();
    loop {
        match dec.next_frame() {
            Ok(Some(f)) => out.push(format!("{f:?}")),
            Ok(None) => break,
            Err(e) => {
                out.push(e.to_string());
                if !dec.resume_after(&e) {
                    break;
                }
            }
        }
        assert!(out.len() <= max_items, "decoder makes no progress");
    }
    out.extend(dec.warnings().iter().cloned());
    out
}

/// A reader that hands out `data` in pseudo-random pieces of 1 to 97 bytes, like a socket.
struct Chunked<'a> {
    data: &'a [u8],
    pos: usize,
    seed: u64,
}

impl Read for Chunked<'_> {
    fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
        let left = self.data.len() - self.pos;
        let n = (1 + (next(&mut self.seed) % 97) as usize)
            .min(left)
            .min(out.len());
        out[..n].copy_from_slice(&self.data[self.pos..self.pos + n]);
        self.pos += n;
        Ok(n)
    }
}

fn fnv(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

fn next(seed: &mut u64) -> u64 {
    // xorshift64*: any non-zero state works.
    let mut x = *seed | 1;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    *seed = x;
    x.wrapping_mul(0x2545_f491_4f6c_dd1d)
}

/// The JSON-lines socket protocol: each line as the server hands it to the decoder (lines
/// longer than the server's cap are rejected before decoding, so they are skipped here too).
pub fn json_lines(data: &[u8]) {
    for (k, line) in data.split(|&b| b == b'\n').enumerate() {
        if line.len() > MAX_LINE_LEN {
            continue;
        }
        let text = String::from_utf8_lossy(line);
        if let Ok(j) = decode_json_line(&text, k as i64) {
            for fap in j.frame.mask.iter().filter(|&f| f > 2) {
                assert!(j.frame.values[fap as usize - 1].is_finite());
            }
            assert!(j.t.is_none_or(f64::is_finite));
        }
    }
}

/// Heads load without the file system: resources are never found.
fn no_resources(_: &str) -> Option<Vec<u8>> {
    None
}

pub fn vrml(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    if let Ok(h) = load_vrml_str(&text, "fuzz.wrl", &no_resources) {
        check_head(&h);
    }
}

pub fn obj(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    // The MTL library is the input itself, so MTL parsing is fuzzed along with the OBJ.
    let mtl = |name: &str| name.ends_with(".mtl").then(|| data.to_vec());
    if let Ok(h) = load_obj_str(&text, "fuzz.obj", &mtl) {
        check_head(&h);
    }
}

pub fn gltf(data: &[u8]) {
    if let Ok(h) = load_gltf_slice(data, "fuzz.glb", &no_resources) {
        check_head(&h);
        for m in &h.morphs {
            assert!(m.mesh < h.head.meshes.len());
            assert_eq!(m.displacements.len(), h.head.meshes[m.mesh].positions.len());
        }
    }
}

/// What every loader promises about a head it returns; the renderer and the FAT code index
/// with these numbers unchecked.
pub fn check_head(loaded: &LoadedHead) {
    for m in &loaded.head.meshes {
        let n = m.positions.len();
        assert!(
            m.positions.iter().all(|p| p.is_finite()),
            "{}: non-finite position",
            m.name
        );
        assert!(
            m.head_from_mesh.is_finite(),
            "{}: non-finite transform",
            m.name
        );
        for t in &m.triangles {
            assert!(
                t.iter().all(|&i| (i as usize) < n),
                "{}: index out of range",
                m.name
            );
        }
        if !m.triangle_uvs.is_empty() {
            assert_eq!(
                m.triangle_uvs.len(),
                m.triangles.len(),
                "{}: triangle_uvs",
                m.name
            );
            for t in &m.triangle_uvs {
                assert!(
                    t.iter().all(|&i| (i as usize) < m.uvs.len()),
                    "{}: uv index",
                    m.name
                );
            }
        }
        assert!(!m.materials.is_empty(), "{}: no material", m.name);
        let mut end = 0;
        for r in &m.material_ranges {
            assert_eq!(r.start, end, "{}: material ranges leave a gap", m.name);
            assert!(r.end >= r.start && (r.material as usize) < m.materials.len());
            end = r.end;
        }
        assert_eq!(
            end as usize,
            m.triangles.len(),
            "{}: material ranges",
            m.name
        );
    }
}

/// A small head whose mesh names are the ones the shipped feature-point, FDP and FAT files
/// name, so fuzzed inputs get past the name lookup into the index and geometry checks.
pub fn fuzz_head() -> &'static Head {
    static HEAD: OnceLock<Head> = OnceLock::new();
    HEAD.get_or_init(|| {
        let grid = |name: &str, n: u32, z: f32| {
            let positions = (0..n * n)
                .map(|i| Vec3::new((i % n) as f32, (i / n) as f32, z))
                .collect();
            let mut triangles = Vec::new();
            for y in 0..n - 1 {
                for x in 0..n - 1 {
                    let i = y * n + x;
                    triangles.push([i, i + 1, i + n + 1]);
                    triangles.push([i, i + n + 1, i + n]);
                }
            }
            Mesh::new(name, positions, triangles)
        };
        let mut meshes = vec![
            grid("generic_neutral_mesh", 32, 0.0),
            grid("song_head-FACES", 32, 0.0),
        ];
        for (k, name) in [
            "song_eyeball_left-FACES",
            "song_eyeball_right-FACES",
            "song_eyeblow_lower-FACES",
            "song_eyeblow_upper-FACES",
            "song_teeth_lower-FACES",
            "song_teeth_upper-FACES",
            "song_throat-FACES",
            "song_tongue-FACES",
            "skin",
        ]
        .into_iter()
        .enumerate()
        {
            meshes.push(grid(name, 4, 1.0 + k as f32));
        }
        Head {
            source: "fuzz head".into(),
            meshes,
        }
    })
}

pub fn feature_points_json(data: &[u8]) {
    let head = fuzz_head();
    let text = String::from_utf8_lossy(data);
    if let Ok(fp) = feature_points_from_json(&text, "fuzz.fp.json", head) {
        for sp in fp.points.points.values() {
            assert!(sp.position(head).is_finite());
        }
        let _ = fp.points.computed_fapu(head);
    }
}

pub fn fdp(data: &[u8]) {
    let head = fuzz_head();
    let text = String::from_utf8_lossy(data);
    if let Ok(fdp) = parse_fdp(&text, "fuzz.fdp") {
        let fp = feature_points_from_fdp(&fdp, head);
        for sp in fp.points.points.values() {
            assert!(sp.position(head).is_finite());
        }
        let fapu = Fapu::from_distances(5.0, 30.0, 25.0, 14.0, 25.0);
        for variant in [XfaceVariant::Crystal, XfaceVariant::Xface10] {
            let (fat, _) = fat_from_fdp(&fdp, head, fapu, variant);
            FatCsr::build(head, &fat);
        }
    }
}

pub fn fat_json(data: &[u8]) {
    let head = fuzz_head();
    let text = String::from_utf8_lossy(data);
    if let Ok(fat) = fat_from_json(&text, "fuzz.fat.json", head) {
        // A table that passed the checks must be usable: compile it and pose a frame.
        FatCsr::build(head, &fat);
        let mut values: crate::fat::FapValues = [0.0; crate::mpeg4::NUM_CHANNELS];
        for f in fat.faps() {
            values[f as usize - 1] = 100.0;
        }
        let posed = crate::fat::pose_once(head, &fat, &values);
        assert!(posed.iter().flatten().all(|p| p.is_finite()) || fat_is_extreme(&fat));
    }
}

/// Finite tables can still overflow f32 when posed (1e38 × 100), and a transform's scale or
/// rotation can push any point far out; neither is a decoding bug, so only moderate
/// displacement-only tables must pose to finite positions.
fn fat_is_extreme(fat: &crate::fat::Fat) -> bool {
    fat.meshes
        .iter()
        .flat_map(|m| m.displacements.iter())
        .any(|d| d.abs().max_element() > 1e30)
        || !fat.transforms.is_empty()
}

/// Phone timing files and viseme timelines, read in every format (and the one detected), then
/// turned into visemes and blended by the coarticulation model at a few times.
pub fn phones(data: &[u8]) {
    use crate::speech::{Coarticulation, PhoneFormat, detect_format, read_phones};
    let text = String::from_utf8_lossy(data);
    let detected = detect_format(std::path::Path::new("fuzz.txt"), &text);
    let high_level = crate::fap::HighLevel::faplay();
    let model = Coarticulation::default();
    for format in [
        detected,
        PhoneFormat::Segs,
        PhoneFormat::Crystal,
        PhoneFormat::TextGrid,
        PhoneFormat::Visemes,
        PhoneFormat::Pho,
        PhoneFormat::Rhubarb,
    ] {
        let Ok(timing) = read_phones(&text, "fuzz.txt", format) else {
            continue;
        };
        let end = timing.end();
        assert!(end.is_finite(), "{format:?}: non-finite end");
        let (segments, _) = timing.visemes();
        for s in &segments {
            assert!(
                s.start.is_finite() && s.end.is_finite() && s.start <= s.end,
                "{format:?}: segment {s:?}"
            );
            assert!(s.viseme <= 14, "{format:?}: viseme {}", s.viseme);
        }
        // A few times across the timeline, not a whole stream: the work stays bounded
        // whatever length the file claims.
        for k in 0..=8 {
            let t = end * k as f64 / 8.0;
            let v = model.values_at(&segments, high_level, t);
            assert!(v.iter().all(|x| x.is_finite()), "{format:?}: values at {t}");
        }
    }
}

/// A WAV's header, as `render --audio` and `say` read it to lay a sound beside a video.
pub fn wav_header(data: &[u8]) {
    if let Ok(info) = crate::player::wav_info_from_bytes(data, "fuzz.wav") {
        assert!(info.sample_rate > 0 && info.channels > 0);
        assert!(info.duration.is_finite() && info.duration >= 0.0);
    }
}

/// The first line of an authenticated live connection, and the token rules.
pub fn auth_line(data: &[u8]) {
    use crate::player::{AuthForm, AuthToken, parse_auth_line};
    for line in data.split(|&b| b == b'\n') {
        let Some((form, offered)) = parse_auth_line(line) else {
            continue;
        };
        let Ok(token) = AuthToken::new(&offered, "fuzz") else {
            continue;
        };
        // A valid token round-trips through both line forms, and matches itself only.
        assert!(token.matches(offered.trim().as_bytes()));
        let mut longer = offered.trim().as_bytes().to_vec();
        longer.push(b'x');
        assert!(!token.matches(&longer));
        for (f, l) in [
            (AuthForm::Json, token.json_line()),
            (AuthForm::FapText, token.fap_line()),
        ] {
            let (f2, t2) = parse_auth_line(l.trim_end().as_bytes()).expect("its own line");
            assert_eq!(f, f2);
            assert!(token.matches(t2.as_bytes()));
        }
        let _ = form;
    }
}

/// Heads an FDP's `affects` can point into: several meshes in a file none is named after,
/// one named after the file, and a single mesh.
fn affects_heads() -> &'static [Head; 3] {
    static HEADS: OnceLock<[Head; 3]> = OnceLock::new();
    HEADS.get_or_init(|| {
        let grid = |name: &str, n: u32| {
            let positions = (0..n * n)
                .map(|i| Vec3::new((i % n) as f32, (i / n) as f32, 0.0))
                .collect();
            let triangles = (0..n - 1)
                .flat_map(|y| (0..n - 1).map(move |x| y * n + x))
                .flat_map(|i| [[i, i + 1, i + n + 1], [i, i + n + 1, i + n]])
                .collect();
            Mesh::new(name, positions, triangles)
        };
        let head = |source: &str, meshes: Vec<Mesh>| Head {
            source: source.into(),
            meshes,
        };
        [
            head(
                "dir/head.obj",
                vec![grid("a", 8), grid("b", 6), grid("c", 4)],
            ),
            head("head.obj", vec![grid("head", 8), grid("eye", 4)]),
            head("face.wrl", vec![grid("only", 8)]),
        ]
    })
}

/// Xface FDP `affects` variants (a mesh name, the file's name with or without extension, a
/// file-global index on a many-mesh head) resolved onto each head, then read as feature
/// points and tables as the rig does.
pub fn fdp_affects(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let Ok(fdp) = parse_fdp(&text, "fuzz.fdp") else {
        return;
    };
    for head in affects_heads() {
        let (resolved, _) = crate::head::resolve_fdp_meshes(&fdp, head);
        assert_eq!(resolved.items.len(), fdp.items.len());
        for (before, after) in fdp.items.iter().zip(&resolved.items) {
            if after.affects != before.affects {
                // Re-pointed items land on a mesh of the head, pivot and indices on it.
                let m = head
                    .mesh_index(&after.affects)
                    .expect("re-pointed to a mesh");
                let n = head.meshes[m].positions.len() as u32;
                if head.meshes.len() > 1 && before.index != after.index {
                    assert!(after.index < n, "pivot {} of {n}", after.index);
                    assert!(after.indices.iter().all(|&i| i < n), "indices off the mesh");
                }
            }
        }
        let fp = feature_points_from_fdp(&resolved, head);
        for sp in fp.points.points.values() {
            assert!(sp.position(head).is_finite());
        }
        let fapu = Fapu::from_distances(5.0, 30.0, 25.0, 14.0, 25.0);
        let (fat, _) = fat_from_fdp(&resolved, head, fapu, XfaceVariant::Crystal);
        FatCsr::build(head, &fat);
    }
}
