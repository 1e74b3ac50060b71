//! Face Animation Tables: the sparse table, its CSR form, the CPU evaluator, file formats.
mod compile_csr;
mod evaluate;
mod table;

pub use compile_csr::{FatCsr, FatEntry};
pub use evaluate::{FapValues, mesh_transforms, pose, pose_once};
pub use table::{FaceDefMesh, FaceDefTransform, Fat, TransformKind, interval_weight};
