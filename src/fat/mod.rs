//! Face Animation Tables: the sparse table, its CSR form, the CPU evaluator, file formats.
mod add_rigid_parts;
mod compile_csr;
mod evaluate;
mod from_fdp;
mod from_morphs;
mod from_shapes;
mod io_gltf;
mod io_json;
mod io_shapes;
mod measure_tears;
mod table;

pub use add_rigid_parts::{RigidParts, add_rigid_parts};
pub use compile_csr::{FatCsr, FatEntry};
pub use evaluate::{FapValues, mesh_transforms, pose, pose_once, pose_row, pose_vertex};
pub use from_fdp::{FEATHER_WIDTH, FdpInfluence, FdpTables, XfaceVariant, fat_from_fdp};
pub use from_morphs::{fat_from_morphs, fat_from_viseme_morphs};
pub use from_shapes::{AmplitudePoint, FapFromShapes, ShapeAmplitude, fat_from_shapes};
pub use io_gltf::{
    ExportOptions, WeightAnimation, glb_bytes, gltf_document, gltf_document_with, guess_unit,
    write_gltf, write_gltf_with,
};
pub use io_json::{FatJsonError, fat_from_json, fat_to_json, read_fat_json, write_fat_json};
pub use io_shapes::{ShapeDelta, Shapes, ShapesError, read_shapes, shapes_to_bytes};
pub use measure_tears::{
    FapTears, TEAR_FRACTION, displacement, fap_tears, one_fap, skin_tears, value_moving,
};
pub use table::{FaceDefMesh, FaceDefTransform, Fat, TransformKind, interval_weight};
