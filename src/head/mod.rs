//! Heads: meshes loaded from glTF, OBJ and VRML97, and their feature points.
mod closest_point;
mod feature_points;
mod mesh;
mod surface_point;

pub use closest_point::{ClosestPoint, closest_point_on_head};
pub use feature_points::{
    FeaturePointError, FeaturePoints, Label, LoadedFeaturePoints, feature_points_from_fdp,
    feature_points_from_json, read_feature_points, sidecar_path,
};
pub use mesh::{Head, Image, Material, MaterialRange, Mesh, Texture};
pub use surface_point::{SurfacePoint, barycentric};
