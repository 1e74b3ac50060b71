//! Heads: meshes loaded from glTF, OBJ and VRML97, and their feature points.
mod cast_ray;
mod check_mesh;
mod check_points;
mod closest_point;
mod fdp_affects;
mod feature_points;
mod load_gltf;
mod load_head;
mod load_obj;
mod load_vrml;
mod mesh;
mod resolve_asset;
mod surface_point;
mod write_feature_points;
mod write_obj;

pub use cast_ray::RayCaster;
pub use check_mesh::{MAX_COORDINATE, MeshStats};
pub use check_points::{
    AFFINE_LIMIT_ES0, Finding, PointChecks, SNAP_LIMIT_ES0, TWINS, check_points,
};
pub use closest_point::{ClosestPoint, closest_point_on_head};
pub use fdp_affects::resolve_fdp_meshes;
pub use feature_points::{
    FeaturePointError, FeaturePoints, Label, LoadedFeaturePoints, feature_points_from_fdp,
    feature_points_from_json, read_feature_points, sidecar_path,
};
pub use load_gltf::load_gltf_slice;
pub use load_head::{
    HeadAnimation, HeadError, LoadedHead, Morph, Resources, load_head, load_head_bytes,
    load_head_in,
};
pub use load_obj::{ALPHA_MAPPED_LAYERS, load_obj_str};
pub use load_vrml::load_vrml_str;
pub use mesh::{Head, Image, Material, MaterialRange, Mesh, Texture};
pub use resolve_asset::{AssetRefusal, AssetRoot};
pub use surface_point::{SurfacePoint, barycentric};
pub use write_feature_points::{
    SidecarNotes, SidecarPoint, feature_points_json, surface_points_json, surface_points_json_with,
};
pub use write_obj::write_obj;
