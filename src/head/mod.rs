//! Heads: meshes loaded from glTF, OBJ and VRML97, and their feature points.
mod mesh;

pub use mesh::{Head, Image, Material, MaterialRange, Mesh, Texture};
