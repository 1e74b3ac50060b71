//! faplay's compact shape file: a topology's expression shapes (blendshapes) as sparse,
//! quantized displacements, small enough to ship (ICT-FaceKit's, `assets/ict-facekit/`).
//!
//! Little-endian bytes:
//! ```text
//! b"FPSHAPES" u32 version (1) u32 vertex_count u32 shape_count
//! per shape: u8 name_len, name (UTF-8), f32 step (model units per quantum), u32 count,
//!            count vertex indices as LEB128 gaps (first: the index, then index − previous − 1),
//!            count × 3 i16 (dx dy dz in steps)
//! ```
//! A displacement is `step · (dx, dy, dz)`, in the head file's units; vertices not listed do
//! not move.

use glam::Vec3;

/// One shape: the vertices it moves and by how much (model units, the mesh's frame).
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeDelta {
    pub name: String,
    /// Strictly increasing vertex indices.
    pub vertices: Vec<u32>,
    /// One displacement per listed vertex.
    pub displacements: Vec<Vec3>,
}

impl ShapeDelta {
    /// The displacement of every vertex of a mesh of `vertex_count` (#V), zero where unlisted.
    pub fn dense(&self, vertex_count: usize) -> Vec<Vec3> {
        let mut out = vec![Vec3::ZERO; vertex_count];
        for (&v, d) in self.vertices.iter().zip(&self.displacements) {
            if let Some(slot) = out.get_mut(v as usize) {
                *slot = *d;
            }
        }
        out
    }
}

/// Shapes of one topology.
#[derive(Debug, Clone, PartialEq)]
pub struct Shapes {
    /// Vertices of the mesh they deform.
    pub vertex_count: u32,
    pub shapes: Vec<ShapeDelta>,
}

impl Shapes {
    pub fn get(&self, name: &str) -> Option<&ShapeDelta> {
        self.shapes.iter().find(|s| s.name == name)
    }
}

#[derive(Debug, thiserror::Error)]
#[error("{file}: byte {offset}: {what}")]
pub struct ShapesError {
    pub file: String,
    pub offset: usize,
    pub what: String,
}

impl crate::exit::ExitCode for ShapesError {
    fn exit_code(&self) -> i32 {
        crate::exit::INPUT
    }
}

const MAGIC: &[u8; 8] = b"FPSHAPES";

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
    file: &'a str,
}

impl Reader<'_> {
    fn err(&self, what: impl Into<String>) -> ShapesError {
        ShapesError {
            file: self.file.into(),
            offset: self.at,
            what: what.into(),
        }
    }
    fn take(&mut self, n: usize) -> Result<&[u8], ShapesError> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(self.err(format!("file ends inside a {n}-byte field")));
        };
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u32(&mut self) -> Result<u32, ShapesError> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().unwrap_or([0; 4]),
        ))
    }
    fn leb128(&mut self) -> Result<u32, ShapesError> {
        let mut value: u64 = 0;
        for shift in (0..35).step_by(7) {
            let b = self.take(1)?[0];
            value |= u64::from(b & 0x7f) << shift;
            if b & 0x80 == 0 {
                return u32::try_from(value).map_err(|_| self.err("vertex gap beyond u32"));
            }
        }
        Err(self.err("vertex gap longer than 5 bytes"))
    }
}

/// Reads a shape file; `file` names it in errors.
pub fn read_shapes(bytes: &[u8], file: &str) -> Result<Shapes, ShapesError> {
    let mut r = Reader { bytes, at: 0, file };
    if r.take(8)? != MAGIC {
        return Err(ShapesError {
            file: file.into(),
            offset: 0,
            what: "not a faplay shape file (no FPSHAPES magic)".into(),
        });
    }
    let version = r.u32()?;
    if version != 1 {
        return Err(r.err(format!("version {version}, only 1 is known")));
    }
    let vertex_count = r.u32()?;
    let count = r.u32()?;
    let mut shapes = Vec::new();
    for _ in 0..count {
        let n = r.take(1)?[0] as usize;
        let name = std::str::from_utf8(r.take(n)?).map(str::to_string);
        let name = name.map_err(|_| r.err("shape name is not UTF-8"))?;
        let step = f32::from_le_bytes(r.take(4)?.try_into().unwrap_or([0; 4]));
        if !step.is_finite() || step < 0.0 {
            return Err(r.err(format!(
                "{name}: step {step} is not a finite, positive size"
            )));
        }
        let m = r.u32()? as usize;
        if m > vertex_count as usize {
            return Err(r.err(format!("{name}: {m} vertices of {vertex_count}")));
        }
        let mut vertices = Vec::with_capacity(m);
        let mut next: u64 = 0;
        for _ in 0..m {
            let v = next + u64::from(r.leb128()?);
            if v >= u64::from(vertex_count) {
                return Err(r.err(format!("{name}: vertex {v} of {vertex_count}")));
            }
            vertices.push(v as u32);
            next = v + 1;
        }
        let raw = r.take(m * 6)?;
        let displacements = raw
            .chunks_exact(6)
            .map(|c| {
                let q = |k: usize| f32::from(i16::from_le_bytes([c[2 * k], c[2 * k + 1]]));
                step * Vec3::new(q(0), q(1), q(2))
            })
            .collect();
        shapes.push(ShapeDelta {
            name,
            vertices,
            displacements,
        });
    }
    if r.at != bytes.len() {
        return Err(r.err(format!("{} bytes after the last shape", bytes.len() - r.at)));
    }
    Ok(Shapes {
        vertex_count,
        shapes,
    })
}

/// Encodes `shapes` (names up to 255 bytes; each shape's vertices increasing); each shape is
/// quantized to 16 bits of its largest component, so a component is off by at most half a step
/// (largest / 65534).
pub fn shapes_to_bytes(shapes: &Shapes) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&1u32.to_le_bytes());
    out.extend_from_slice(&shapes.vertex_count.to_le_bytes());
    out.extend_from_slice(&(shapes.shapes.len() as u32).to_le_bytes());
    for s in &shapes.shapes {
        let name = &s.name.as_bytes()[..s.name.len().min(255)];
        out.push(name.len() as u8);
        out.extend_from_slice(name);
        let largest = s
            .displacements
            .iter()
            .map(|d| d.abs().max_element())
            .fold(0.0, f32::max);
        let step = if largest > 0.0 {
            largest / 32767.0
        } else {
            1.0
        };
        out.extend_from_slice(&step.to_le_bytes());
        out.extend_from_slice(&(s.vertices.len() as u32).to_le_bytes());
        let mut next = 0u32;
        for &v in &s.vertices {
            let mut gap = v - next;
            next = v + 1;
            loop {
                let b = (gap & 0x7f) as u8;
                gap >>= 7;
                if gap == 0 {
                    out.push(b);
                    break;
                }
                out.push(b | 0x80);
            }
        }
        for d in &s.displacements {
            for c in d.to_array() {
                out.extend_from_slice(
                    &((c / step).round().clamp(-32767.0, 32767.0) as i16).to_le_bytes(),
                );
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Shapes {
        Shapes {
            vertex_count: 400,
            shapes: vec![
                ShapeDelta {
                    name: "jawOpen".into(),
                    vertices: vec![0, 1, 130, 399],
                    displacements: vec![
                        Vec3::new(0.0, -2.0, 0.5),
                        Vec3::new(0.1, -1.5, 0.0),
                        Vec3::new(-0.3, 0.0, 1e-4),
                        Vec3::new(0.0, 0.0, -0.25),
                    ],
                },
                ShapeDelta {
                    name: "none".into(),
                    vertices: vec![],
                    displacements: vec![],
                },
            ],
        }
    }

    #[test]
    fn shapes_read_back_within_half_a_step() {
        let s = sample();
        let back = read_shapes(&shapes_to_bytes(&s), "t").unwrap();
        assert_eq!(back.vertex_count, 400);
        assert_eq!(back.shapes.len(), 2);
        assert_eq!(back.shapes[0].vertices, s.shapes[0].vertices);
        let step = 2.0 / 32767.0;
        for (a, b) in back.shapes[0]
            .displacements
            .iter()
            .zip(&s.shapes[0].displacements)
        {
            assert!(
                (*a - *b).abs().max_element() <= 0.5 * step + 1e-7,
                "{a} {b}"
            );
        }
        assert!(back.get("none").unwrap().vertices.is_empty());
        assert_eq!(
            back.shapes[0].dense(400)[130],
            back.shapes[0].displacements[2]
        );
    }

    #[test]
    fn damaged_shape_files_name_the_byte() {
        let bytes = shapes_to_bytes(&sample());
        for cut in [3, 20, 30, bytes.len() - 1] {
            let e = read_shapes(&bytes[..cut], "cut.bin").unwrap_err();
            assert!(e.to_string().starts_with("cut.bin: byte "), "{e}");
        }
        let mut bad = bytes.clone();
        bad[12..16].copy_from_slice(&100u32.to_le_bytes()); // fewer vertices than listed
        assert!(read_shapes(&bad, "v").unwrap_err().what.contains("vertex"));
        let mut long = bytes;
        long.push(0);
        assert!(read_shapes(&long, "l").unwrap_err().what.contains("after"));
        assert!(
            read_shapes(b"NOTSHAPE", "m")
                .unwrap_err()
                .what
                .contains("magic")
        );
    }
}
