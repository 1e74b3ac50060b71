//! Cloning FATs from a source head onto a target head (Vila Mani & Ostermann).
mod bspline;
mod clone_error;
mod clone_fat;
mod clone_memo;
mod clone_tables;
mod correspond;
mod correspond_by_fit;
mod feature_pairs;
mod fit_head_frames;
mod fit_mapping;
mod fit_template_points;
mod match_pieces;
mod options;
mod rbf;
mod reclone_incremental;
mod slit_side;
mod smooth_jumps;
#[cfg(test)]
mod test_face;

pub use bspline::BsplineFfd;
pub use clone_error::CloneError;
pub use clone_fat::{CLONE_STAGES, CloneReport, CloneSource, clone_fat, skin_correspondence};
pub use feature_pairs::MIN_PAIRS;
pub use fit_template_points::{TemplatePoint, fit_template_points};
pub use options::{CloneOptions, Distance, Interpolator, Motion};
pub use rbf::{Kernel, Rbf, RbfError};
pub use reclone_incremental::{RecloneReport, Recloner};
pub use slit_side::{SURFACE_BANDS, Slit, SlitSide, SlitSides, still_side};
pub use smooth_jumps::ROUGHER;
