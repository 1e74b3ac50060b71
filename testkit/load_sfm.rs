//! The Surrey Face Model (SFM, `assets/eos-sfm/`): a linear PCA shape model and its expression
//! blendshapes, read from eos's cereal binaries. Tests and benchmarks only: it gives unlimited
//! identities on one fixed topology, so cloning can be checked against the model's own truth.
//!
//! Layouts (cereal portable binary, little-endian; eos `PcaModel` and `Blendshape` @
//! ce984207a51c2edd2e7568a64fec9b98ef61aeed, `include/eos/morphablemodel/`):
//! - `sfm_shape_3448.bin`: u32 class version (1); mean: i32 rows (3·#V), i32 cols (1), f32 ×
//!   rows; orthonormal PCA basis: i32 rows (3·#V), i32 cols (#modes), f32 × rows·cols in Eigen's
//!   default **column-major** order (verified by the `basis_is_column_major` test below);
//!   eigenvalues: i32 rows (#modes), i32 cols (1), f32 × rows (variances, mm²); u64 #T, then
//!   i32 × 3 per triangle; then a colour model and texture coordinates, which are not read.
//! - `expression_blendshapes_3448.bin`: u64 count; per shape u64 name length, name bytes, i32
//!   rows (3·#V), i32 cols (1), f32 × rows (displacements from any identity).
//!
//! Frame: the SFM's own frame already is faplay's face frame — +x the face's left, +y up, +z
//! out of the face, millimetres, triangles counter-clockwise seen from outside — so
//! [`SfmModel::head`] applies no transform (checked by `frame_is_faplays_face_frame`).

use faplay::head::{FeaturePointError, FeaturePoints, Head, Mesh, feature_points_from_json};
use glam::Vec3;
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum SfmError {
    #[error("{file}: {source}")]
    Io {
        file: String,
        source: std::io::Error,
    },
    #[error("{file}: {field}: truncated: needs {needed} bytes at offset {offset}, file has {len}")]
    Truncated {
        file: String,
        field: String,
        offset: usize,
        needed: usize,
        len: usize,
    },
    #[error("{file}: {field}: {message}")]
    Field {
        file: String,
        field: String,
        message: String,
    },
    #[error("{what}: {got} positions given, the model has {want} vertices")]
    VertexCount {
        what: String,
        got: usize,
        want: usize,
    },
}

/// How the basis's f32s are laid out; only [`BasisOrder::ColumnMajor`] is right for the SFM.
/// The other reading exists so the test can show it is wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BasisOrder {
    /// Element (row r, mode k) at `k · rows + r` (Eigen's default storage).
    ColumnMajor,
    /// Element (row r, mode k) at `r · modes + k`.
    RowMajor,
}

/// The SFM shape model: `identity = mean + Σ_k c_k · sqrt(eigenvalue_k) · mode_k`.
#[derive(Debug, Clone, PartialEq)]
pub struct SfmModel {
    /// Where it was read from, for messages.
    pub source: String,
    /// #V mean positions, mm, face frame.
    pub mean: Vec<Vec3>,
    /// Orthonormal PCA basis, (3·#V) × #modes, stored mode after mode (column-major): mode `k`
    /// is `basis[k·3·#V .. (k+1)·3·#V]`, x y z per vertex.
    pub basis: Vec<f32>,
    /// #modes PCA variances (mm²), decreasing.
    pub eigenvalues: Vec<f32>,
    /// #T triangles, counter-clockwise from outside, indices into `mean`.
    pub triangles: Vec<[u32; 3]>,
}

/// Little-endian reader that turns every short read into an error naming the field.
struct Cursor<'a> {
    bytes: &'a [u8],
    offset: usize,
    file: &'a str,
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize, field: &str) -> Result<&'a [u8], SfmError> {
        let end = self
            .offset
            .checked_add(n)
            .filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(SfmError::Truncated {
                file: self.file.into(),
                field: field.into(),
                offset: self.offset,
                needed: n,
                len: self.bytes.len(),
            });
        };
        let s = &self.bytes[self.offset..end];
        self.offset = end;
        Ok(s)
    }

    fn u32(&mut self, field: &str) -> Result<u32, SfmError> {
        let b = self.take(4, field)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn i32(&mut self, field: &str) -> Result<i32, SfmError> {
        Ok(self.u32(field)? as i32)
    }

    fn u64(&mut self, field: &str) -> Result<u64, SfmError> {
        let b = self.take(8, field)?;
        Ok(u64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
    }

    fn field_err(&self, field: &str, message: String) -> SfmError {
        SfmError::Field {
            file: self.file.into(),
            field: field.into(),
            message,
        }
    }

    /// `n` f32s; the length is checked against the file before anything is allocated.
    fn f32s(&mut self, n: usize, field: &str) -> Result<Vec<f32>, SfmError> {
        let bytes = n
            .checked_mul(4)
            .ok_or_else(|| self.field_err(field, format!("{n} values overflow")))?;
        let b = self.take(bytes, field)?;
        Ok(b.chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    }

    /// An Eigen matrix header (i32 rows, i32 cols) and its f32 data.
    fn matrix(&mut self, field: &str) -> Result<(usize, usize, Vec<f32>), SfmError> {
        let rows = self.i32(&format!("{field}.rows"))?;
        let cols = self.i32(&format!("{field}.cols"))?;
        if rows < 0 || cols < 0 {
            return Err(self.field_err(field, format!("negative size {rows} × {cols}")));
        }
        let (rows, cols) = (rows as usize, cols as usize);
        let n = rows
            .checked_mul(cols)
            .ok_or_else(|| self.field_err(field, format!("size {rows} × {cols} overflows")))?;
        let data = self.f32s(n, field)?;
        if let Some(i) = data.iter().position(|x| !x.is_finite()) {
            return Err(self.field_err(field, format!("element {i} is not finite")));
        }
        Ok((rows, cols, data))
    }

    /// A (3·#V) × 1 matrix as #V points.
    fn points(&mut self, field: &str) -> Result<Vec<Vec3>, SfmError> {
        let (rows, cols, data) = self.matrix(field)?;
        if cols != 1 || rows % 3 != 0 {
            return Err(self.field_err(
                field,
                format!("expected a (3·#V) × 1 vector, found {rows} × {cols}"),
            ));
        }
        Ok(data
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect())
    }
}

fn read_file(path: &Path) -> Result<(Vec<u8>, String), SfmError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| SfmError::Io {
        file: file.clone(),
        source,
    })?;
    Ok((bytes, file))
}

impl SfmModel {
    /// Reads `sfm_shape_3448.bin` (or another eos shape-only `PcaModel` binary).
    pub fn read(path: &Path) -> Result<SfmModel, SfmError> {
        let (bytes, file) = read_file(path)?;
        SfmModel::from_bytes(&bytes, &file, BasisOrder::ColumnMajor)
    }

    /// Parses the binary; `source` names it in messages. The basis is stored column-major
    /// whatever `order` says it was written in.
    pub fn from_bytes(bytes: &[u8], source: &str, order: BasisOrder) -> Result<SfmModel, SfmError> {
        let mut c = Cursor {
            bytes,
            offset: 0,
            file: source,
        };
        let version = c.u32("version")?;
        if version != 1 {
            return Err(c.field_err("version", format!("{version}, expected 1")));
        }
        let mean = c.points("mean")?;
        let (rows, modes, raw) = c.matrix("basis")?;
        if rows != 3 * mean.len() {
            return Err(c.field_err(
                "basis",
                format!("{rows} rows, expected 3 × {} vertices", mean.len()),
            ));
        }
        let basis = match order {
            BasisOrder::ColumnMajor => raw,
            BasisOrder::RowMajor => (0..modes)
                .flat_map(|k| (0..rows).map(move |r| (r, k)))
                .map(|(r, k)| raw[r * modes + k])
                .collect(),
        };
        let (n, cols, eigenvalues) = c.matrix("eigenvalues")?;
        if n != modes || cols != 1 {
            return Err(c.field_err(
                "eigenvalues",
                format!("{n} × {cols}, expected {modes} × 1 (one per basis mode)"),
            ));
        }
        if let Some(k) = eigenvalues.iter().position(|&e| e < 0.0) {
            return Err(c.field_err("eigenvalues", format!("eigenvalue {k} is negative")));
        }
        let count = c.u64("triangles.count")?;
        // Each triangle is 12 bytes: refuse a count the file cannot hold before allocating.
        let left = (bytes.len() - c.offset) / 12;
        if count > left as u64 {
            return Err(SfmError::Truncated {
                file: source.into(),
                field: "triangles".into(),
                offset: c.offset,
                needed: (count as usize).saturating_mul(12),
                len: bytes.len(),
            });
        }
        let mut triangles = Vec::with_capacity(count as usize);
        for t in 0..count as usize {
            let mut tri = [0u32; 3];
            for (k, v) in tri.iter_mut().enumerate() {
                let i = c.i32("triangles")?;
                if i < 0 || i as usize >= mean.len() {
                    return Err(c.field_err(
                        "triangles",
                        format!(
                            "triangle {t} corner {k}: vertex {i} outside 0..{}",
                            mean.len()
                        ),
                    ));
                }
                *v = i as u32;
            }
            triangles.push(tri);
        }
        Ok(SfmModel {
            source: source.into(),
            mean,
            basis,
            eigenvalues,
            triangles,
        })
    }

    /// Number of PCA modes.
    pub fn modes(&self) -> usize {
        self.eigenvalues.len()
    }

    /// Mode `k` of the orthonormal basis, 3·#V values (x y z per vertex), unit length.
    pub fn mode(&self, k: usize) -> &[f32] {
        let n = 3 * self.mean.len();
        &self.basis[k * n..(k + 1) * n]
    }

    /// #V positions (mm) of the identity whose k-th PCA coefficient is
    /// `coefficients_in_std_devs[k]` standard deviations; missing ones are 0, extra ones
    /// (beyond [`SfmModel::modes`]) are ignored.
    pub fn identity(&self, coefficients_in_std_devs: &[f32]) -> Vec<Vec3> {
        let mut p = self.mean.clone();
        for (k, &c) in coefficients_in_std_devs
            .iter()
            .enumerate()
            .take(self.modes())
        {
            let s = c * self.eigenvalues[k].sqrt();
            if s == 0.0 {
                continue;
            }
            for (v, d) in p.iter_mut().zip(self.mode(k).chunks_exact(3)) {
                *v += s * Vec3::new(d[0], d[1], d[2]);
            }
        }
        p
    }

    /// A head of one mesh named [`SFM_MESH`] on the model's triangles, from #V positions
    /// (mm, face frame), e.g. [`SfmModel::identity`] plus a blendshape.
    pub fn head(&self, positions: &[Vec3]) -> Result<Head, SfmError> {
        if positions.len() != self.mean.len() {
            return Err(SfmError::VertexCount {
                what: format!("{}: head", self.source),
                got: positions.len(),
                want: self.mean.len(),
            });
        }
        Ok(Head {
            source: self.source.clone(),
            meshes: vec![Mesh::new(
                SFM_MESH,
                positions.to_vec(),
                self.triangles.clone(),
            )],
        })
    }
}

/// Name of the SFM head's one mesh; `sfm_shape_3448.fp.json` refers to it.
pub const SFM_MESH: &str = "sfm_face";

/// `assets/eos-sfm/sfm_shape_3448.fp.json` (made by `cargo run --example sfm_feature_points`):
/// 41 MPEG-4 feature points as vertices or triangle + barycentric, so they hold for every
/// identity and expression of the 3448-vertex model.
pub const SFM_FEATURE_POINTS_JSON: &str = include_str!("../assets/eos-sfm/sfm_shape_3448.fp.json");

/// The SFM's feature points on `head`, a head made by [`SfmModel::head`] (any identity).
pub fn sfm_feature_points(head: &Head) -> Result<FeaturePoints, FeaturePointError> {
    Ok(feature_points_from_json(SFM_FEATURE_POINTS_JSON, "sfm_shape_3448.fp.json", head)?.points)
}

/// Reads `expression_blendshapes_3448.bin`: (name, #V displacements in mm) per expression.
pub fn read_sfm_blendshapes(path: &Path) -> Result<Vec<(String, Vec<Vec3>)>, SfmError> {
    let (bytes, file) = read_file(path)?;
    sfm_blendshapes_from_bytes(&bytes, &file)
}

/// Parses the blendshape binary; `source` names it in messages.
pub fn sfm_blendshapes_from_bytes(
    bytes: &[u8],
    source: &str,
) -> Result<Vec<(String, Vec<Vec3>)>, SfmError> {
    let mut c = Cursor {
        bytes,
        offset: 0,
        file: source,
    };
    let count = c.u64("count")?;
    let mut shapes = Vec::new();
    for k in 0..count {
        let field = format!("blendshape {k}");
        let len = c.u64(&format!("{field}.name_length"))?;
        let len = usize::try_from(len).map_err(|_| c.field_err(&field, "name too long".into()))?;
        let name = c.take(len, &format!("{field}.name"))?;
        let name = String::from_utf8(name.to_vec())
            .map_err(|e| c.field_err(&field, format!("name is not UTF-8: {e}")))?;
        let d = c.points(&format!("{field} ({name}).displacements"))?;
        shapes.push((name, d));
    }
    if let Some((name, d)) = shapes.iter().find(|(_, d)| d.len() != shapes[0].1.len()) {
        return Err(c.field_err(
            name,
            format!(
                "{} vertices, the first shape has {}",
                d.len(),
                shapes[0].1.len()
            ),
        ));
    }
    Ok(shapes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn asset(name: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("assets/eos-sfm")
            .join(name)
    }

    /// Roughness of a displacement field: mean over edges of |d_u − d_v| ÷ mean |d|. A smooth
    /// field (neighbours move alike) is near 0; scattered values are above 1.
    fn roughness(model: &SfmModel, d: &[Vec3]) -> f32 {
        let (mut diff, mut n) = (0.0f64, 0usize);
        for t in &model.triangles {
            for k in 0..3 {
                let (u, v) = (t[k] as usize, t[(k + 1) % 3] as usize);
                diff += d[u].distance(d[v]) as f64;
                n += 1;
            }
        }
        let mean = d.iter().map(|x| x.length() as f64).sum::<f64>() / d.len() as f64;
        (diff / n as f64 / mean) as f32
    }

    fn mean_edge(model: &SfmModel, p: &[Vec3]) -> f32 {
        let m = Mesh::new("m", p.to_vec(), model.triangles.clone());
        m.mean_edge_length()
    }

    #[test]
    fn basis_is_column_major() {
        let bytes = std::fs::read(asset("sfm_shape_3448.bin")).unwrap();
        let col = SfmModel::from_bytes(&bytes, "sfm", BasisOrder::ColumnMajor).unwrap();
        let row = SfmModel::from_bytes(&bytes, "sfm", BasisOrder::RowMajor).unwrap();
        assert_eq!(
            (col.mean.len(), col.modes(), col.triangles.len()),
            (3448, 63, 6736)
        );
        let base = mean_edge(&col, &col.mean);
        for k in [0, 1, 5, 20] {
            let mut c = vec![0.0; k + 1];
            c[k] = 3.0;
            let (pc, pr) = (col.identity(&c), row.identity(&c));
            let dc: Vec<Vec3> = pc.iter().zip(&col.mean).map(|(a, b)| *a - *b).collect();
            let dr: Vec<Vec3> = pr.iter().zip(&col.mean).map(|(a, b)| *a - *b).collect();
            let (rc, rr) = (roughness(&col, &dc), roughness(&col, &dr));
            let (ec, er) = (
                mean_edge(&col, &pc) / base - 1.0,
                mean_edge(&col, &pr) / base - 1.0,
            );
            // Measured at +3 sd (modes 0, 1, 5, 20): column-major roughness 0.11, 0.07, 0.12,
            // 0.18 and mean edge length +17.7 % (mode 0 is mostly size), +8.6 %, +0.5 %, +0.3 %;
            // row-major roughness 1.46, 1.46, 1.43, 1.44 (neighbours move independently) and
            // edges +315 %, +205 %, +50 %, +7.5 %: a crumpled surface, not a face.
            assert!(rc < 0.3 && rr > 1.0, "mode {k}: roughness {rc} vs {rr}");
            assert!(
                ec.abs() < 0.25 && er > 10.0 * ec.abs(),
                "mode {k}: edge change {ec} vs {er}"
            );
        }
        // Column-major columns are orthonormal, as eos's "orthonormal_pca_basis" promises.
        let dot = |a: &[f32], b: &[f32]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f32>();
        assert!((dot(col.mode(0), col.mode(0)) - 1.0).abs() < 1e-4);
        assert!(dot(col.mode(0), col.mode(1)).abs() < 1e-4);
    }

    #[test]
    fn frame_is_faplays_face_frame() {
        let m = SfmModel::read(&asset("sfm_shape_3448.bin")).unwrap();
        // ibug_to_sfm.txt: 658/225 outer eyebrow corners (subject's left/right), 114 nose
        // tip, 33 chin bottom.
        let p = |i: usize| m.mean[i];
        assert!(p(658).x > 40.0 && p(225).x < -40.0, "the face's left is +x");
        assert!(
            p(658).y > p(33).y + 100.0,
            "brows above the chin: +y up, mm"
        );
        let max_z = m.mean.iter().map(|v| v.z).fold(f32::MIN, f32::max);
        assert!(
            (p(114).z - max_z).abs() < 1.0,
            "the nose tip is the front: +z out"
        );
        // Counter-clockwise from outside: the triangles around the nose tip face +z.
        let n: Vec3 = m
            .triangles
            .iter()
            .filter(|t| t.contains(&114))
            .map(|t| {
                (p(t[1] as usize) - p(t[0] as usize)).cross(p(t[2] as usize) - p(t[0] as usize))
            })
            .sum();
        assert!(n.normalize().z > 0.9, "{n}");
        let head = m.head(&m.identity(&[1.0, -1.0])).unwrap();
        assert_eq!(head.meshes[0].name, SFM_MESH);
        assert!(m.head(&m.mean[1..]).is_err());
    }

    #[test]
    fn feature_points_hold_for_every_identity() {
        let m = SfmModel::read(&asset("sfm_shape_3448.bin")).unwrap();
        let mut drawn = vec![0.0f32; 63];
        for (k, c) in drawn.iter_mut().enumerate().take(10) {
            *c = [1.2, -0.8, 0.5, 1.5, -1.1, 0.3, -0.6, 0.9, -1.4, 0.7][k];
        }
        for coefficients in [vec![], drawn] {
            let head = m.head(&m.identity(&coefficients)).unwrap();
            let fp = sfm_feature_points(&head).unwrap();
            assert_eq!(fp.points.len(), 41);
            let at = |l: &str| fp.position(l, &head).unwrap();
            // The face's left is +x; lips and eyelids in order top to bottom.
            for (l, r) in [
                ("2.4", "2.5"),
                ("3.5", "3.6"),
                ("3.7", "3.12"),
                ("4.5", "4.6"),
            ] {
                assert!(at(l).x > at(r).x + 10.0, "{l} / {r}");
            }
            assert!(at("8.1").y > at("2.2").y && at("2.2").y > at("2.3").y);
            assert!(at("2.3").y > at("8.2").y && at("8.2").y > at("2.1").y);
            assert!(at("3.1").y > at("3.5").y && at("3.5").y > at("3.3").y);
            let f = fp.computed_fapu(&head).unwrap();
            // Mean head (mm): ES0 ≈ 64, MW0 ≈ 47, IRISD0 ≈ 8, each a plausible human size.
            assert!((50.0..80.0).contains(&(f.es * 1024.0)), "{f:?}");
            assert!((35.0..65.0).contains(&(f.mw * 1024.0)), "{f:?}");
            assert!((3.0..15.0).contains(&(f.irisd * 1024.0)), "{f:?}");
        }
    }

    #[test]
    fn blendshapes_are_the_six_expressions() {
        let shapes = read_sfm_blendshapes(&asset("expression_blendshapes_3448.bin")).unwrap();
        let names: Vec<&str> = shapes.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "anger",
                "disgust",
                "fear",
                "happiness",
                "sadness",
                "surprise"
            ]
        );
        assert!(shapes.iter().all(|(_, d)| d.len() == 3448));
        let biggest = shapes[5].1.iter().map(|d| d.length()).fold(0.0, f32::max);
        assert!(
            (20.0..40.0).contains(&biggest),
            "surprise moves up to {biggest} mm"
        );
    }

    #[test]
    fn truncated_files_are_errors_naming_the_field() {
        let bytes = std::fs::read(asset("sfm_shape_3448.bin")).unwrap();
        // Cut inside the header, the mean, the basis, the eigenvalues and the triangles.
        for (cut, field) in [
            (2, "version"),
            (10, "mean.cols"),
            (100, "mean"),
            (50_000, "basis"),
            (12 + 4 * 10344 + 8 + 4 * 10344 * 63 + 12, "eigenvalues"),
            (2_700_000, "triangles"),
        ] {
            let e = SfmModel::from_bytes(&bytes[..cut], "sfm.bin", BasisOrder::ColumnMajor)
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("truncated") && e.contains(field),
                "cut {cut}: {e}"
            );
        }
        let mut bad = bytes.clone();
        bad[0] = 7;
        let e = SfmModel::from_bytes(&bad, "sfm.bin", BasisOrder::ColumnMajor).unwrap_err();
        assert!(e.to_string().contains("version: 7"), "{e}");
        let shapes = std::fs::read(asset("expression_blendshapes_3448.bin")).unwrap();
        for cut in [0, 9, 20, 1000, shapes.len() - 1] {
            let e = sfm_blendshapes_from_bytes(&shapes[..cut], "bs.bin").unwrap_err();
            assert!(e.to_string().contains("truncated"), "cut {cut}: {e}");
        }
    }
}
