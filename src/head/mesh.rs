//! A head: named triangle meshes with their materials, in the file's own coordinates.

use glam::{Mat4, Vec2, Vec3};
use std::sync::Arc;

/// An RGBA8 image, shared between meshes that use the same file.
pub type Image = Arc<image::RgbaImage>;

/// Surface colour of one mesh or material range.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    pub name: String,
    /// Linear RGBA base colour (glTF `baseColorFactor`, OBJ `Kd`, VRML `diffuseColor`).
    pub base_color: [f32; 4],
    /// Base-colour texture, multiplied by `base_color`.
    pub texture: Option<Texture>,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            name: String::new(),
            base_color: [0.8, 0.8, 0.8, 1.0],
            texture: None,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    /// Where the image came from (a path, or `embedded image k`), for messages.
    pub source: String,
    pub image: Image,
}

/// A run of triangles drawn with one material (OBJ `usemtl`, glTF primitive).
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialRange {
    /// Triangles `start..end` of the mesh.
    pub start: u32,
    pub end: u32,
    /// Index into `Mesh::materials`.
    pub material: u32,
}

/// One named triangle mesh.
///
/// Vertex order is sacred: `positions` holds exactly the file's vertices, same count, same
/// order, in the file's own (mesh-local) coordinates, so anything written can be compared
/// vertex by vertex with the input. Seams and repairs live in the renderer's index maps.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// VRML IndexedFaceSet DEF name, glTF mesh name (`#k` for the k-th extra primitive), OBJ `o`.
    pub name: String,
    /// #V positions in mesh-local coordinates.
    pub positions: Vec<Vec3>,
    /// #T triangles, counter-clockwise, indices into `positions` (polygons fan-triangulated).
    pub triangles: Vec<[u32; 3]>,
    /// #UV texture coordinates (u right, v up, as in VRML, OBJ; glTF's v is flipped on load).
    pub uvs: Vec<Vec2>,
    /// #T triangles of indices into `uvs` (VRML `texCoordIndex`, OBJ `vt` indices); empty when
    /// the mesh has no texture coordinates.
    pub triangle_uvs: Vec<[u32; 3]>,
    /// Materials used by `material_ranges`; at least one.
    pub materials: Vec<Material>,
    /// Triangle ranges by material, covering every triangle in order.
    pub material_ranges: Vec<MaterialRange>,
    /// Placement of the mesh in the head frame (glTF node transforms, VRML Transforms).
    /// The head frame is the face frame: +x the face's left, +y up, +z towards the viewer.
    pub head_from_mesh: Mat4,
}

impl Mesh {
    /// A mesh with one material and no UVs.
    pub fn new(name: impl Into<String>, positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Mesh {
        let n = triangles.len() as u32;
        Mesh {
            name: name.into(),
            positions,
            triangles,
            uvs: Vec::new(),
            triangle_uvs: Vec::new(),
            materials: vec![Material::default()],
            material_ranges: vec![MaterialRange {
                start: 0,
                end: n,
                material: 0,
            }],
            head_from_mesh: Mat4::IDENTITY,
        }
    }

    /// Positions in the head frame (#V).
    pub fn head_positions(&self) -> Vec<Vec3> {
        self.positions
            .iter()
            .map(|&p| self.head_from_mesh.transform_point3(p))
            .collect()
    }

    /// Mean edge length in the head frame: the yardstick for geometric tolerances.
    pub fn mean_edge_length(&self) -> f32 {
        let p = self.head_positions();
        let (mut sum, mut n) = (0.0f64, 0usize);
        for t in &self.triangles {
            for k in 0..3 {
                sum += p[t[k] as usize].distance(p[t[(k + 1) % 3] as usize]) as f64;
                n += 1;
            }
        }
        if n == 0 { 0.0 } else { (sum / n as f64) as f32 }
    }
}

/// A head: the meshes of one file. The skin is the mesh the feature points lie on.
#[derive(Debug, Clone, PartialEq)]
pub struct Head {
    /// File name the head was loaded from (for messages and output names).
    pub source: String,
    pub meshes: Vec<Mesh>,
}

impl Head {
    pub fn mesh_index(&self, name: &str) -> Option<usize> {
        self.meshes.iter().position(|m| m.name == name)
    }

    pub fn vertex_count(&self) -> usize {
        self.meshes.iter().map(|m| m.positions.len()).sum()
    }

    pub fn triangle_count(&self) -> usize {
        self.meshes.iter().map(|m| m.triangles.len()).sum()
    }

    /// Axis-aligned bounds in the head frame, `None` for a head with no vertices.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut it = self.meshes.iter().flat_map(|m| m.head_positions());
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
    }

    /// Length of the bounding-box diagonal (0 for an empty head).
    pub fn diagonal(&self) -> f32 {
        self.bounds().map_or(0.0, |(lo, hi)| lo.distance(hi))
    }

    /// Moves every vertex of every mesh by `head_from_head`, a map of head-frame points; each
    /// mesh keeps its own `head_from_mesh`.
    pub fn map_positions(&mut self, head_from_head: impl Fn(Vec3) -> Vec3) {
        for m in &mut self.meshes {
            let mesh_from_head = m.head_from_mesh.inverse();
            let head_from_mesh = m.head_from_mesh;
            for p in &mut m.positions {
                *p = mesh_from_head
                    .transform_point3(head_from_head(head_from_mesh.transform_point3(*p)));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mesh placed in the head by its own transform moves as the map says in the head frame,
    /// and keeps that transform.
    #[test]
    fn map_positions_maps_head_frame_points_through_each_meshs_transform() {
        let mut mesh = Mesh::new("m", vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]);
        let placed = Mat4::from_scale_rotation_translation(
            Vec3::splat(2.0),
            glam::Quat::from_rotation_z(0.5),
            Vec3::new(1.0, 2.0, 3.0),
        );
        mesh.head_from_mesh = placed;
        let mut head = Head {
            source: "test".into(),
            meshes: vec![mesh],
        };
        let before = head.meshes[0].head_positions();
        let map = |p: Vec3| Vec3::new(3.0 * p.x, p.y + 1.0, -p.z);
        head.map_positions(map);
        assert_eq!(head.meshes[0].head_from_mesh, placed);
        for (a, b) in before.iter().zip(head.meshes[0].head_positions()) {
            assert!(map(*a).distance(b) < 1e-5, "{} against {b}", map(*a));
        }
    }
}
