//! The trust rule for files a head names: a reference resolves inside the asset root or not at all.
//!
//! A head file (glTF `buffers[].uri`/`images[].uri`, OBJ `mtllib` and MTL `map_Kd`, VRML
//! `ImageTexture.url`) names other files. A head may come from a stranger (an upload), so what
//! it names must stay within the folder it came in: the head file's folder and below, or the
//! folder `--assets-root` names. Browsers confine glTF the same way; nothing is ever fetched.

use std::path::{Component, Path, PathBuf};

/// Why a reference is not read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AssetRefusal {
    /// `http(s)://` or another scheme: faplay fetches nothing.
    #[error(
        "{reference:?} is a remote URI; faplay never fetches it: download it beside the head and name it by a relative path, or embed it as a data: URI"
    )]
    Remote { reference: String },
    /// An absolute path, a `..` escape, or a symlink out of `root`.
    #[error(
        "{reference:?} resolves to {resolved} outside the asset root {root}; a head may only name files in its own folder or below: move the file there, or allow its folder with --assets-root DIR"
    )]
    Outside {
        reference: String,
        resolved: String,
        root: String,
    },
}

/// Where a reference may point.
#[derive(Debug, Clone)]
pub struct AssetRoot {
    /// Canonical (symlinks resolved) when the folder exists; as given otherwise.
    root: PathBuf,
}

impl AssetRoot {
    /// `wider` (`--assets-root`) if given, else the head file's folder `head_dir`.
    pub fn new(head_dir: &Path, wider: Option<&Path>) -> AssetRoot {
        let dir = wider.unwrap_or(head_dir);
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        let abs = absolute(dir);
        AssetRoot {
            root: std::fs::canonicalize(&abs).unwrap_or_else(|_| lexical_normal(&abs)),
        }
    }

    pub fn path(&self) -> &Path {
        &self.root
    }

    /// The file `reference` names, relative to `base` (the folder of the file that names it).
    /// `Ok(None)`: inside the root but missing (a loader warns, as for any missing file).
    pub fn resolve(&self, reference: &str, base: &Path) -> Result<Option<PathBuf>, AssetRefusal> {
        let named = match reference.strip_prefix("file://") {
            Some(rest) => rest,
            None if has_scheme(reference) => {
                return Err(AssetRefusal::Remote {
                    reference: reference.to_string(),
                });
            }
            None => reference,
        };
        // The backslash is a separator in the OBJ/MTL files Windows tools write.
        let named = named.replace('\\', "/");
        let joined = absolute(&base.join(&named));
        let outside = |resolved: &Path| AssetRefusal::Outside {
            reference: reference.to_string(),
            resolved: resolved.display().to_string(),
            root: self.root.display().to_string(),
        };
        // Lexically first, so a missing file out of the root is still refused, not "not found".
        let lexical = lexical_normal(&joined);
        if !lexical.starts_with(&self.root) && !self.lexically_contains(&lexical) {
            return Err(outside(&lexical));
        }
        // Then with symlinks resolved: a link inside pointing outside is outside.
        match std::fs::canonicalize(&joined) {
            Ok(real) if real.starts_with(&self.root) => Ok(Some(real)),
            Ok(real) => Err(outside(&real)),
            Err(_) => Ok(None),
        }
    }

    /// A root given through a symlinked folder canonicalises away from the spelling heads use;
    /// compare against the root's canonical form of `path`'s longest existing ancestor.
    fn lexically_contains(&self, path: &Path) -> bool {
        let mut probe = path.to_path_buf();
        let mut rest = Vec::new();
        while !probe.exists() {
            let Some(name) = probe.file_name() else {
                return false;
            };
            rest.push(name.to_os_string());
            if !probe.pop() {
                return false;
            }
        }
        let Ok(mut real) = std::fs::canonicalize(&probe) else {
            return false;
        };
        real.extend(rest.iter().rev());
        real.starts_with(&self.root)
    }
}

/// `scheme:` as RFC 3986 spells it (a letter, then letters, digits, `+-.`), of two or more
/// characters so a Windows drive (`C:`) is not one.
fn has_scheme(reference: &str) -> bool {
    let Some((scheme, _)) = reference.split_once(':') else {
        return false;
    };
    scheme.len() >= 2
        && scheme.starts_with(|c: char| c.is_ascii_alphabetic())
        && scheme
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.'))
}

fn absolute(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

/// `path` with `.` dropped and each `..` taking off the component before it (never above `/`).
fn lexical_normal(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A temporary folder, removed when dropped.
    struct Temp(PathBuf);
    impl Temp {
        fn path(&self) -> &Path {
            &self.0
        }
    }
    impl Drop for Temp {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn tree(name: &str) -> (Temp, PathBuf) {
        let dir = std::env::temp_dir().join(format!("faplay-assets-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let t = Temp(dir);
        let head = t.path().join("head");
        std::fs::create_dir_all(head.join("tex")).unwrap();
        std::fs::write(head.join("tex/skin.png"), b"x").unwrap();
        std::fs::write(t.path().join("secret.bin"), b"s").unwrap();
        (t, head)
    }

    #[test]
    fn subfolder_and_inner_dotdot_resolve() {
        let (_t, head) = tree("sub");
        let root = AssetRoot::new(&head, None);
        assert!(root.resolve("tex/skin.png", &head).unwrap().is_some());
        assert!(
            root.resolve("tex/../tex/skin.png", &head)
                .unwrap()
                .is_some()
        );
        assert!(root.resolve("tex\\skin.png", &head).unwrap().is_some());
        assert_eq!(root.resolve("missing.png", &head), Ok(None));
    }

    #[test]
    fn escapes_are_refused_even_when_missing() {
        let (t, head) = tree("esc");
        let root = AssetRoot::new(&head, None);
        let abs = t.path().join("secret.bin").display().to_string();
        for r in [
            "../secret.bin",
            "tex/../../secret.bin",
            "../nothing.bin",
            abs.as_str(),
            &format!("file://{abs}"),
            "/etc/hostname",
        ] {
            assert!(
                matches!(root.resolve(r, &head), Err(AssetRefusal::Outside { .. })),
                "{r}"
            );
        }
    }

    #[test]
    fn remote_uris_are_refused_and_drive_letters_are_not_schemes() {
        let (_t, head) = tree("remote");
        let root = AssetRoot::new(&head, None);
        for r in ["http://example.com/a.bin", "https://x/y.png", "ftp://h/f"] {
            assert!(matches!(
                root.resolve(r, &head),
                Err(AssetRefusal::Remote { .. })
            ));
        }
        assert!(!has_scheme("C:/textures/a.png"));
    }

    #[test]
    fn assets_root_widens() {
        let (t, head) = tree("wide");
        let root = AssetRoot::new(&head, Some(t.path()));
        assert!(root.resolve("../secret.bin", &head).unwrap().is_some());
    }

    #[cfg(unix)]
    #[test]
    fn symlink_out_of_the_root_is_outside() {
        let (t, head) = tree("link");
        std::os::unix::fs::symlink(t.path().join("secret.bin"), head.join("link.bin")).unwrap();
        let root = AssetRoot::new(&head, None);
        assert!(matches!(
            root.resolve("link.bin", &head),
            Err(AssetRefusal::Outside { .. })
        ));
        // A symlinked folder given as the root still holds its own files.
        let alias = t.path().join("alias");
        std::os::unix::fs::symlink(&head, &alias).unwrap();
        let root = AssetRoot::new(&alias, None);
        assert!(root.resolve("tex/skin.png", &alias).unwrap().is_some());
    }
}
