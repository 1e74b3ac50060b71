//! Xface FDP files (XML v0.2): declared FAPU, feature points and raised-cosine influences.
//!
//! Schema as Xface's own readers take it: Xface 1.0 `FDPLoader.cpp` (github bestdpf/xface-new,
//! FBK-irst, MPL 1.1) and the older Xface in Crystal.TTVS, `FDPFile.cpp` (thuhcsi/Crystal.TTVS).

use std::path::Path;

/// Which distance a raised-cosine influence falls off with (Xface `RaisedCosInfluence*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InfluenceKind {
    /// Euclidean distance to the pivot (`RaisedCosInfluenceSph`).
    Sphere,
    /// |Δx|, |Δy|, |Δz| to the pivot (`RaisedCosInfluenceWaveX/Y/Z`): band falloff.
    WaveX,
    WaveY,
    WaveZ,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Influence {
    /// Coefficient c of w = c·(1 + cos(π d / d_max)); may be negative or 0.
    pub weight: f32,
    /// MPEG-4 FAP number: the file's zero-based `fap` attribute + 1.
    pub fap: u8,
    pub kind: InfluenceKind,
}

/// One `<fdp>` element.
#[derive(Debug, Clone, PartialEq)]
pub struct FdpItem {
    /// Feature-point label ("2.1"); several items may share it, on different meshes.
    pub name: String,
    /// Pivot vertex, an index into the positions of mesh `affects`.
    pub index: u32,
    /// Mesh name as the loader names it (`song_head-FACES`).
    pub affects: String,
    /// Area of influence: sorted, de-duplicated vertex indices (Xface stores a `std::set`).
    pub indices: Vec<u32>,
    pub influences: Vec<Influence>,
    /// 1-based line of the element in the file, for messages.
    pub line: usize,
}

/// The FAPU distances (IRISD0, ES0, ENS0, MNS0, MW0) in model units, as declared.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeclaredFapu {
    pub irisd0: f32,
    pub es0: f32,
    pub ens0: f32,
    pub mns0: f32,
    pub mw0: f32,
}

/// The header's `<translation>` and `<rotation>`: how the FDP's author saw the model in
/// XfaceEd.
///
/// Xface 1.0 (`FDPLoader::parseHeader`, github bestdpf/xface-new) reads them into the FDP's
/// global translation and rotation; the editor's view (`wxFaceEd/FaceView.cpp`) draws every
/// mesh through one global transform made of them (`XEngine::Transform::updateLocalTransform`:
/// rotate, then translate). The rotation is a quaternion built from the axis and the angle in
/// radians (`XMath::Quaternion::FromAxisAngle`), and its matrix (`ToRotationMatrix`) is stored
/// column-major as OpenGL reads it, which makes it the transpose of the usual one: Xface turns
/// the model by **minus** `axis_angle` about the axis. The translation is where the camera
/// looks (`FaceView::SetGlobalTransform` makes it the camera's reference point), a viewing
/// distance (Song's z = −2500) rather than a place on the face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FdpPlacement {
    pub translation: [f32; 3],
    /// The axis as written (Xface does not normalise it).
    pub axis: [f32; 3],
    /// Radians.
    pub angle: f32,
}

impl FdpPlacement {
    /// The rotation Xface draws the model with, as a matrix on column vectors: minus the angle
    /// about the normalised axis (see the type). `None` when it turns nothing (an angle of 0,
    /// or an axis of zero length, which Xface would turn into a scaling, not a rotation).
    pub fn rotation(&self) -> Option<glam::Mat4> {
        let axis = glam::Vec3::from(self.axis);
        let turns = self.angle != 0.0 && axis.length() > 1e-6;
        turns.then(|| glam::Mat4::from_axis_angle(axis.normalize(), -self.angle))
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Fdp {
    pub source: String,
    pub fapu: Option<DeclaredFapu>,
    /// The header's placement; `None` when it has neither `<translation>` nor `<rotation>`.
    pub placement: Option<FdpPlacement>,
    /// Mesh files of the `Rest` entity (the animated face), as written.
    pub mesh_files: Vec<String>,
    pub items: Vec<FdpItem>,
}

#[derive(Debug, thiserror::Error)]
pub enum FdpError {
    #[error("{file}: {source}")]
    Io {
        file: String,
        source: std::io::Error,
    },
    #[error("{file}: not well-formed XML: {message}")]
    Xml { file: String, message: String },
    #[error("{file}:{line}: <{element}> attribute `{attribute}`: {message}")]
    Attribute {
        file: String,
        line: usize,
        element: String,
        attribute: String,
        message: String,
    },
    #[error("{file}: no <xfdp> root element (is this an Xface FDP file?)")]
    NotFdp { file: String },
}

impl crate::exit::ExitCode for FdpError {
    /// Always a problem with an input file.
    fn exit_code(&self) -> i32 {
        crate::exit::INPUT
    }
}

/// Reads an FDP file.
pub fn read_fdp(path: &Path) -> Result<Fdp, FdpError> {
    let file = path.display().to_string();
    let text = std::fs::read(path).map_err(|source| FdpError::Io {
        file: file.clone(),
        source,
    })?;
    parse_fdp(&String::from_utf8_lossy(&text), &file)
}

/// Parses FDP XML text; `source` names it in messages.
pub fn parse_fdp(text: &str, source: &str) -> Result<Fdp, FdpError> {
    let file = source.to_string();
    let doc = roxmltree::Document::parse(text).map_err(|e| FdpError::Xml {
        file: file.clone(),
        message: e.to_string(),
    })?;
    let root = doc.root_element();
    if root.tag_name().name() != "xfdp" {
        return Err(FdpError::NotFdp { file });
    }
    let line = |n: roxmltree::Node| doc.text_pos_at(n.range().start).row as usize;
    let attr_err = |n: roxmltree::Node, a: &str, message: String| FdpError::Attribute {
        file: file.clone(),
        line: line(n),
        element: n.tag_name().name().to_string(),
        attribute: a.to_string(),
        message,
    };
    let number = |n: roxmltree::Node, a: &str| -> Result<f32, FdpError> {
        let v = n
            .attribute(a)
            .ok_or_else(|| attr_err(n, a, "missing".into()))?;
        match v.trim().parse::<f32>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(attr_err(
                n,
                a,
                format!("expected a finite number, found {v:?}"),
            )),
        }
    };

    // Xface reads a missing attribute as 0 (`FDPLoader::parseHeader`); a present one must be a
    // number here, where Xface's atof would silently read garbage as 0.
    let or_zero = |n: roxmltree::Node, a: &str| match n.attribute(a) {
        None => Ok(0.0),
        Some(_) => number(n, a),
    };
    let mut fdp = Fdp {
        source: file.clone(),
        fapu: None,
        placement: None,
        mesh_files: Vec::new(),
        items: Vec::new(),
    };
    for n in root.descendants().filter(|n| n.is_element()) {
        match n.tag_name().name() {
            "fapu" => {
                fdp.fapu = Some(DeclaredFapu {
                    irisd0: number(n, "IRISD0")?,
                    es0: number(n, "ES0")?,
                    ens0: number(n, "ENS0")?,
                    mns0: number(n, "MNS0")?,
                    mw0: number(n, "MW0")?,
                })
            }
            "translation" | "rotation"
                if n.parent_element().is_some_and(|p| p.has_tag_name("head")) =>
            {
                let p = fdp.placement.get_or_insert(FdpPlacement {
                    translation: [0.0; 3],
                    axis: [0.0; 3],
                    angle: 0.0,
                });
                if n.has_tag_name("translation") {
                    p.translation = [or_zero(n, "x")?, or_zero(n, "y")?, or_zero(n, "z")?];
                } else {
                    p.axis = [
                        or_zero(n, "axis_x")?,
                        or_zero(n, "axis_y")?,
                        or_zero(n, "axis_z")?,
                    ];
                    p.angle = or_zero(n, "axis_angle")?;
                }
            }
            "entity" if n.attribute("alias") == Some("Rest") => {
                for m in n.children().filter(|c| c.has_tag_name("mesh")) {
                    if let Some(f) = m.attribute("file") {
                        fdp.mesh_files.push(f.to_string());
                    }
                }
            }
            "fdp" => fdp.items.push(read_item(n, &line, &attr_err)?),
            _ => {}
        }
    }
    Ok(fdp)
}

fn read_item<'a>(
    n: roxmltree::Node<'a, 'a>,
    line: &impl Fn(roxmltree::Node) -> usize,
    attr_err: &impl Fn(roxmltree::Node, &str, String) -> FdpError,
) -> Result<FdpItem, FdpError> {
    let text_attr = |a: &str| -> Result<String, FdpError> {
        n.attribute(a)
            .map(str::to_string)
            .ok_or_else(|| attr_err(n, a, "missing".into()))
    };
    let name = text_attr("name")?;
    let index_text = text_attr("index")?;
    let index = index_text.trim().parse::<u32>().map_err(|_| {
        attr_err(
            n,
            "index",
            format!("expected a vertex index, found {index_text:?}"),
        )
    })?;
    let affects = text_attr("affects")?;
    let mut indices = Vec::new();
    let mut influences = Vec::new();
    for c in n.children().filter(|c| c.is_element()) {
        match c.tag_name().name() {
            // Xface splits on spaces only; real files also wrap lines, so split on any whitespace.
            "indices" => {
                for tok in c.text().unwrap_or("").split_whitespace() {
                    let i = tok.parse::<u32>().map_err(|_| {
                        attr_err(
                            c,
                            "indices",
                            format!("expected a vertex index, found {tok:?}"),
                        )
                    })?;
                    indices.push(i);
                }
            }
            "influence" => {
                let w = c.attribute("weight").unwrap_or("");
                let weight = match w.trim().parse::<f32>() {
                    Ok(x) if x.is_finite() => x,
                    _ => {
                        return Err(attr_err(
                            c,
                            "weight",
                            format!("expected a number, found {w:?}"),
                        ));
                    }
                };
                let f = c.attribute("fap").unwrap_or("");
                // Zero-based in the file (`animationParams[fap]`): MPEG-4 FAP = fap + 1.
                let fap = match f.trim().parse::<u8>() {
                    Ok(x) if x < 68 => x + 1,
                    _ => {
                        return Err(attr_err(
                            c,
                            "fap",
                            format!("expected 0..=67 (zero-based FAP), found {f:?}"),
                        ));
                    }
                };
                let t = c.attribute("type").unwrap_or("");
                let kind = match t {
                    "RaisedCosInfluenceSph" => InfluenceKind::Sphere,
                    "RaisedCosInfluenceWaveX" => InfluenceKind::WaveX,
                    "RaisedCosInfluenceWaveY" => InfluenceKind::WaveY,
                    "RaisedCosInfluenceWaveZ" => InfluenceKind::WaveZ,
                    _ => return Err(attr_err(c, "type", format!("unknown influence type {t:?}"))),
                };
                influences.push(Influence { weight, fap, kind });
            }
            _ => {}
        }
    }
    indices.sort_unstable();
    indices.dedup();
    Ok(FdpItem {
        name,
        index,
        affects,
        indices,
        influences,
        line: line(n),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAMPLE: &str = r#"<?xml version="1.0"?>
<xfdp><head><fapu ES0="35.3143" IRISD0="5.66434" ENS0="25.5803" MNS0="13.9485" MW0="24.9496"/></head>
<source><entity alias="Rest" category="Expression"><mesh file="song.WRL" format="WRL"/></entity></source>
<fdp name="2.2" index="18" affects="song_head-FACES">
  <indices>18 174
  212	18 </indices>
  <influence weight="0.1" fap="16" type="RaisedCosInfluenceSph" />
</fdp></xfdp>"#;

    #[test]
    fn fap_attribute_is_zero_based_and_indices_are_a_sorted_set() {
        let fdp = parse_fdp(SAMPLE, "t.fdp").unwrap();
        assert_eq!(fdp.mesh_files, vec!["song.WRL"]);
        assert!((fdp.fapu.unwrap().es0 - 35.3143).abs() < 1e-6);
        let item = &fdp.items[0];
        assert_eq!(item.indices, vec![18, 174, 212]);
        assert_eq!(
            item.influences[0].fap, 17,
            "fap=\"16\" is push_t_lip, FAP 17"
        );
        assert_eq!(item.line, 4);
    }

    #[test]
    fn the_header_placement_turns_by_minus_the_angle_as_xface_draws_it() {
        let fdp = parse_fdp(SAMPLE, "t.fdp").unwrap();
        assert_eq!(fdp.placement, None);
        assert_eq!(fdp.placement.and_then(|p| p.rotation()), None);
        let placed = SAMPLE.replace(
            "</head>",
            r#"<translation x="0" y="-1" z="-659"/><rotation axis_angle="0.5" axis_x="2" axis_y="0" axis_z="0"/></head>"#,
        );
        let p = parse_fdp(&placed, "t.fdp").unwrap().placement.unwrap();
        assert_eq!(p.translation, [0.0, -1.0, -659.0]);
        assert_eq!((p.axis, p.angle), ([2.0, 0.0, 0.0], 0.5));
        // Xface's matrix for q = (sin(a/2)·x̂, cos(a/2)) read column-major: column 1 is
        // (m[4], m[5], m[6]) = (2xy + 2wz, 1 − 2(x² + z²), 2yz − 2wx) = (0, cos a, −sin a).
        let y = p.rotation().unwrap().transform_vector3(glam::Vec3::Y);
        assert!(
            y.distance(glam::Vec3::new(0.0, 0.5f32.cos(), -0.5f32.sin())) < 1e-6,
            "{y}"
        );
        let none = placed.replace("axis_x=\"2\"", "axis_x=\"0\"");
        assert_eq!(
            parse_fdp(&none, "t.fdp")
                .unwrap()
                .placement
                .unwrap()
                .rotation(),
            None
        );
        let bad = placed.replace("z=\"-659\"", "z=\"far\"");
        let e = parse_fdp(&bad, "t.fdp").unwrap_err().to_string();
        assert!(e.contains("<translation> attribute `z`"), "{e}");
    }

    #[test]
    fn bad_attributes_name_line_and_field() {
        let bad = SAMPLE.replace("fap=\"16\"", "fap=\"x\"");
        let e = parse_fdp(&bad, "t.fdp").unwrap_err().to_string();
        assert!(e.starts_with("t.fdp:7: <influence> attribute `fap`"), "{e}");
        assert!(
            parse_fdp("<a/>", "t.fdp")
                .unwrap_err()
                .to_string()
                .contains("no <xfdp>")
        );
        assert!(
            parse_fdp("<xfdp>", "t.fdp")
                .unwrap_err()
                .to_string()
                .contains("XML")
        );
    }
}
