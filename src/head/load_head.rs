//! Format dispatch, the module's error type, and the texture cache shared by the loaders.

use super::mesh::{Head, Texture};
use super::resolve_asset::{AssetRefusal, AssetRoot};
use std::cell::RefCell;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

/// A loaded head and the problems that did not stop it loading (missing MTL or textures,
/// skipped geometry), each naming the file concerned.
#[derive(Debug, Clone)]
pub struct LoadedHead {
    pub head: Head,
    pub warnings: Vec<String>,
    /// Morph targets (glTF shape keys), as the file gives them.
    pub morphs: Vec<Morph>,
    /// Feature points the file carries (glTF `mesh.extras.featurePoints`), in the sidecar's
    /// JSON form `{"feature_points": {...}}`.
    pub feature_points: Option<serde_json::Value>,
    /// FAPU the file declares (faplay's glTF export writes `mesh.extras.fapu`).
    pub declared_fapu: Option<crate::mpeg4::Fapu>,
    /// glTF animations of FAP-named morph weights, as FAP streams.
    pub animations: Vec<HeadAnimation>,
}

/// A glTF animation read back as a FAP stream: each FAP-named target's weight times its
/// amplitude, at the animation's keyframe times.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadAnimation {
    pub name: String,
    pub stream: crate::fap::FapStream,
}

impl LoadedHead {
    /// The loaders' common last step: see [`super::check_mesh`].
    pub(crate) fn checked(mut self) -> Result<LoadedHead, HeadError> {
        super::check_mesh::finish_head(&mut self.head, &mut self.warnings)?;
        Ok(self)
    }
}

/// One morph target of one mesh: the displacement of every vertex, mesh-local model units, at
/// FAP value `amplitude` when `name` names a FAP.
#[derive(Debug, Clone, PartialEq)]
pub struct Morph {
    /// Index into `Head::meshes`.
    pub mesh: usize,
    /// `mesh.extras.targetNames[k]`, or `target<k>`.
    pub name: String,
    /// `mesh.extras.fapAmplitudes[k]`, else 1024.
    pub amplitude: f32,
    /// #V displacements.
    pub displacements: Vec<glam::Vec3>,
}

/// Why a head could not be loaded. `file` is the name given as `source` (the file name for
/// [`load_head`]); `line` is 1-based.
#[derive(Debug, thiserror::Error)]
pub enum HeadError {
    #[error("{file}: cannot read: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: unsupported head format {extension:?} (expected .wrl, .obj, .gltf or .glb)")]
    UnsupportedFormat { file: String, extension: String },
    /// A text format (VRML, OBJ, MTL) is malformed at `line`.
    #[error("{file}:{line}: {what}")]
    Syntax {
        file: String,
        line: usize,
        what: String,
    },
    /// Nothing to draw: no mesh has a triangle (after dropping those with a repeated corner).
    #[error("{file}: the head has no triangles ({vertices} vertices, nothing to draw)")]
    NoTriangles { file: String, vertices: usize },
    /// A binary or JSON format (glTF) is malformed; `what` names the element.
    #[error("{file}: {what}")]
    Invalid { file: String, what: String },
    /// The head names a file outside its asset root, or a remote URI (see [`super::resolve_asset`]).
    /// Boxed: every parser frame returns a `HeadError`, and the VRML parser's depth limit is
    /// sized for the error as it was (tests/hostile_files.rs runs it on a 512 KiB stack).
    #[error("{file}: {refusal}")]
    AssetRefused {
        file: String,
        #[source]
        refusal: Box<AssetRefusal>,
    },
}

impl crate::exit::ExitCode for HeadError {
    /// Always a problem with an input file.
    fn exit_code(&self) -> i32 {
        crate::exit::INPUT
    }
}

impl HeadError {
    pub(crate) fn syntax(file: &str, line: usize, what: impl Into<String>) -> HeadError {
        HeadError::Syntax {
            file: file.to_string(),
            line,
            what: what.into(),
        }
    }

    pub(crate) fn invalid(file: &str, what: impl Into<String>) -> HeadError {
        HeadError::Invalid {
            file: file.to_string(),
            what: what.into(),
        }
    }
}

/// Maps a path or URL named inside a head file (relative to that file) to its bytes.
pub type Resources<'a> = &'a dyn Fn(&str) -> Option<Vec<u8>>;

/// Loads a head file, choosing the loader by extension (`.wrl`, `.obj`, `.gltf`, `.glb`, any
/// case). The textures, buffers and MTL files it names are read from its folder or below; see
/// [`load_head_in`] to widen that.
pub fn load_head(path: &Path) -> Result<LoadedHead, HeadError> {
    load_head_in(path, None)
}

/// [`load_head`], with the files the head names confined to `assets_root` (`--assets-root`)
/// instead of the head's folder. A reference outside the root (absolute, `..`, a symlink out)
/// or a remote URI fails the load with [`HeadError::AssetRefused`], and nothing is read.
pub fn load_head_in(path: &Path, assets_root: Option<&Path>) -> Result<LoadedHead, HeadError> {
    let file = path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    // Check the extension before reading so an unsupported file fails without I/O.
    extension_of(&file)?;
    let bytes = std::fs::read(path).map_err(|source| HeadError::Io {
        file: file.clone(),
        source,
    })?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let root = AssetRoot::new(&dir, assets_root);
    // The loaders see a refused reference as missing (so nothing of it is read); the first
    // refusal then replaces whatever the loader made of the head without it.
    let refused: RefCell<Option<AssetRefusal>> = RefCell::new(None);
    let resources = |name: &str| -> Option<Vec<u8>> {
        match root.resolve(name, &dir) {
            Ok(found) => std::fs::read(found?).ok(),
            Err(r) => {
                refused.borrow_mut().get_or_insert(r);
                None
            }
        }
    };
    let loaded = load_head_bytes(&bytes, &file, &resources);
    match refused.into_inner() {
        Some(refusal) => Err(HeadError::AssetRefused {
            file,
            refusal: Box::new(refusal),
        }),
        None => loaded,
    }
}

/// Loads a head from memory (e.g. `include_bytes!`), choosing the loader by the extension of
/// `source`; `resources` supplies the textures and MTL files the head names.
pub fn load_head_bytes(
    bytes: &[u8],
    source: &str,
    resources: Resources,
) -> Result<LoadedHead, HeadError> {
    match extension_of(source)?.as_str() {
        // Lossy: a stray Latin-1 byte in a comment should not reject a whole model.
        "wrl" => super::load_vrml_str(&String::from_utf8_lossy(bytes), source, resources),
        "obj" => super::load_obj_str(&String::from_utf8_lossy(bytes), source, resources),
        _ => super::load_gltf_slice(bytes, source, resources),
    }
}

fn extension_of(file: &str) -> Result<String, HeadError> {
    let ext = Path::new(file)
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "wrl" | "obj" | "gltf" | "glb" => Ok(ext),
        _ => Err(HeadError::UnsupportedFormat {
            file: file.to_string(),
            extension: ext,
        }),
    }
}

/// The file stem of `source`, used to name anonymous meshes.
pub(crate) fn file_stem(source: &str) -> String {
    Path::new(source)
        .file_stem()
        .map_or_else(|| source.to_string(), |s| s.to_string_lossy().into_owned())
}

/// Decodes each image once, so meshes naming the same file share one `Arc`, and turns a
/// missing or undecodable image into one warning rather than an error.
pub(crate) struct TextureCache<'a> {
    source: String,
    resources: Resources<'a>,
    done: HashMap<String, Option<Texture>>,
}

impl<'a> TextureCache<'a> {
    pub(crate) fn new(source: &str, resources: Resources<'a>) -> Self {
        TextureCache {
            source: source.to_string(),
            resources,
            done: HashMap::new(),
        }
    }

    /// The texture at `name` (a path relative to the head file).
    pub(crate) fn get(&mut self, name: &str, warnings: &mut Vec<String>) -> Option<Texture> {
        if let Some(t) = self.done.get(name) {
            return t.clone();
        }
        let t = match (self.resources)(name) {
            None => {
                warnings.push(format!("{}: texture {name} not found", self.source));
                None
            }
            Some(bytes) => self.decode(name, &bytes, warnings),
        };
        self.done.insert(name.to_string(), t.clone());
        t
    }

    /// Decodes image bytes already in hand (glTF buffer views, data URIs); `name` is for
    /// messages and `Texture::source`.
    pub(crate) fn decode(
        &mut self,
        name: &str,
        bytes: &[u8],
        warnings: &mut Vec<String>,
    ) -> Option<Texture> {
        // TGA has no magic number, so trust the extension first, then sniff.
        let by_ext = image::ImageFormat::from_path(name)
            .ok()
            .and_then(|f| image::load_from_memory_with_format(bytes, f).ok());
        match by_ext
            .map(Ok)
            .unwrap_or_else(|| image::load_from_memory(bytes))
        {
            Ok(img) => {
                let mut rgba = img.to_rgba8();
                if is_bottom_up_tga(bytes) {
                    // NOTE: Xface and the OpenGL players MPEG-4 heads were made with upload
                    // TGA rows as stored, ignoring the origin flag; Song's UVs assume that
                    // (decoded upright, its lips land on the forehead). Keep stored order.
                    image::imageops::flip_vertical_in_place(&mut rgba);
                }
                Some(Texture {
                    source: name.to_string(),
                    image: Arc::new(rgba),
                })
            }
            Err(e) => {
                warnings.push(format!(
                    "{}: texture {name} is not a decodable image: {e}",
                    self.source
                ));
                None
            }
        }
    }
}

/// A TGA whose header says its rows run bottom-up (image descriptor bit 5 clear). TGA has no
/// magic number: checks the header's image type and pixel depth too.
fn is_bottom_up_tga(bytes: &[u8]) -> bool {
    bytes.len() >= 18
        && matches!(bytes[2], 1 | 2 | 3 | 9 | 10 | 11)
        && matches!(bytes[16], 8 | 15 | 16 | 24 | 32)
        && bytes[17] & 0x20 == 0
}
