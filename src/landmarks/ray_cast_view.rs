//! A head seen through an orthographic camera, by CPU ray casting (parry3d's BVH).
//!
//! Why rays and not the GPU renderer: the landmark models need a shaded picture of the face,
//! and every landmark pixel must map back to a place on the mesh. A ray cast gives both from
//! one query (the pixel's colour and its [`SurfacePoint`]), runs the same everywhere (CI has no
//! GPU), and is deterministic. An orthographic camera keeps the pixel → ray map affine.

use crate::geometry::{par_map, vertex_normals};
use crate::head::{Head, SurfacePoint, barycentric};
use glam::{Vec2, Vec3};
use parry3d::query::{Ray, RayCast};
use parry3d::shape::TriMesh;

/// Every mesh of a head in one BVH, with what shading needs.
pub struct Scene {
    trimesh: TriMesh,
    /// (mesh, triangle) of each BVH triangle.
    owner: Vec<(usize, u32)>,
    /// BVH index of each mesh's first vertex (the meshes' vertices one after another).
    vertex_offset: Vec<u32>,
    /// Per mesh: #V unit vertex normals in the head frame.
    normals: Vec<Vec<Vec3>>,
    /// Per mesh: #T linear RGB albedo (the material's base colour).
    albedo: Vec<Vec<Vec3>>,
    /// Head-frame bounds.
    pub lo: Vec3,
    pub hi: Vec3,
}

/// Where a ray met the head.
#[derive(Debug, Clone, Copy)]
pub struct Hit {
    pub surface: SurfacePoint,
    /// Head frame.
    pub position: Vec3,
    /// Interpolated unit normal, head frame.
    pub normal: Vec3,
    /// Cosine between the normal and the direction back to the camera (1: faces the camera).
    pub facing: f32,
}

/// An orthographic camera: the image square spans `center ± half·right ± half·up`, rays run
/// along `forward`. All head frame, unit vectors, right = forward × up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    pub center: Vec3,
    pub right: Vec3,
    pub up: Vec3,
    pub forward: Vec3,
    pub half: f32,
}

impl View {
    /// Looking along `forward` with `up` (made orthogonal to it) at `center`.
    pub fn looking(center: Vec3, forward: Vec3, up: Vec3, half: f32) -> View {
        let forward = forward.normalize();
        let right = forward.cross(up).normalize();
        let up = right.cross(forward);
        View {
            center,
            right,
            up,
            forward,
            half,
        }
    }

    /// Image-plane point of pixel coordinates `px` (x right, y down, pixel centres at +0.5)
    /// of a `size`×`size` image.
    pub fn point_at(&self, px: Vec2, size: usize) -> Vec3 {
        let s = size as f32;
        let u = px.x / s * 2.0 - 1.0;
        let v = 1.0 - px.y / s * 2.0;
        self.center + self.right * (u * self.half) + self.up * (v * self.half)
    }

    /// Pixel coordinates of a head-frame point in a `size`×`size` image.
    pub fn pixel_of(&self, p: Vec3, size: usize) -> Vec2 {
        let d = p - self.center;
        let s = size as f32;
        Vec2::new(
            (d.dot(self.right) / self.half + 1.0) * 0.5 * s,
            (1.0 - d.dot(self.up) / self.half) * 0.5 * s,
        )
    }
}

impl Scene {
    /// `None` for a head with no triangles.
    pub fn new(head: &Head) -> Option<Scene> {
        let mut vertices = Vec::new();
        let mut triangles = Vec::new();
        let mut owner = Vec::new();
        let mut normals = Vec::new();
        let mut albedo = Vec::new();
        let mut vertex_offset = Vec::new();
        for (m, mesh) in head.meshes.iter().enumerate() {
            let p = mesh.head_positions();
            let base = vertices.len() as u32;
            vertex_offset.push(base);
            normals.push(vertex_normals(&p, &mesh.triangles));
            let mut colour = vec![Vec3::splat(0.8); mesh.triangles.len()];
            for r in &mesh.material_ranges {
                let c = mesh.materials[r.material as usize].base_color;
                for t in r.start..r.end.min(mesh.triangles.len() as u32) {
                    colour[t as usize] = Vec3::new(c[0], c[1], c[2]);
                }
            }
            albedo.push(colour);
            vertices.extend(p);
            for (t, tri) in mesh.triangles.iter().enumerate() {
                triangles.push([tri[0] + base, tri[1] + base, tri[2] + base]);
                owner.push((m, t as u32));
            }
        }
        if triangles.is_empty() {
            return None;
        }
        let (lo, hi) = head.bounds()?;
        let trimesh = TriMesh::new(vertices, triangles).ok()?;
        Some(Scene {
            trimesh,
            owner,
            vertex_offset,
            normals,
            albedo,
            lo,
            hi,
        })
    }

    /// The first surface the ray through pixel `px` meets, front or back facing.
    pub fn cast(&self, view: &View, px: Vec2, size: usize) -> Option<Hit> {
        let far = (self.hi - self.lo).length() + 1.0;
        let on_plane = view.point_at(px, size);
        // Start the ray outside the head's bounds, behind the image plane.
        let back = (self.hi - self.lo).length() + (on_plane - (self.lo + self.hi) * 0.5).length();
        let origin = on_plane - view.forward * back;
        let ray = Ray::new(origin, view.forward);
        let hit = self
            .trimesh
            .cast_local_ray_and_get_normal(&ray, back + far, false)?;
        let (mesh, triangle) = self.owner[hit.subshape as usize];
        let position = ray.point_at(hit.time_of_impact);
        let tri = self.trimesh.triangle(hit.subshape);
        let barycentric = barycentric(position, tri.a, tri.b, tri.c);
        let corners = self.trimesh.indices()[hit.subshape as usize];
        let base = self.vertex_offset[mesh] as usize;
        let n: Vec3 = (0..3)
            .map(|k| self.normals[mesh][corners[k] as usize - base] * barycentric[k])
            .sum();
        let n = if n.length_squared() > 0.0 {
            n.normalize()
        } else {
            hit.normal
        };
        Some(Hit {
            surface: SurfacePoint {
                mesh,
                triangle,
                barycentric,
            },
            position,
            normal: n,
            facing: -n.dot(view.forward),
        })
    }

    /// A `size`×`size` shaded picture, row-major from the top, RGB in [0, 1] (gamma-encoded):
    /// the material colour lit by a light just above the camera, on a dark background.
    pub fn render(&self, view: &View, size: usize) -> Vec<[f32; 3]> {
        let light = (-view.forward + view.up * 0.4).normalize();
        // One ray per pixel, over the cores.
        par_map(size * size, |i| {
            let px = Vec2::new((i % size) as f32 + 0.5, (i / size) as f32 + 0.5);
            let Some(hit) = self.cast(view, px, size) else {
                return [0.05; 3];
            };
            // Two-sided: a back face (an open mesh seen from inside) still shades.
            let n = if hit.facing < 0.0 {
                -hit.normal
            } else {
                hit.normal
            };
            // NOTE: half-Lambert squared plus ambient, as the player's key light: a plain
            // Lambert term leaves the sides of the nose black, which the landmark model
            // reads as holes.
            let lambert = (n.dot(light) * 0.5 + 0.5).powi(2);
            let shade = 0.2 + 0.8 * lambert;
            let a = self.albedo[hit.surface.mesh][hit.surface.triangle as usize];
            // Linear → sRGB-ish (gamma 2.2): the models saw photographs.
            (a * shade)
                .clamp(Vec3::ZERO, Vec3::ONE)
                .powf(1.0 / 2.2)
                .to_array()
        })
    }
}
