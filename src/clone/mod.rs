//! Cloning FATs from a source head onto a target head (Vila Mani & Ostermann).
mod bspline;
mod clone_fat;
mod fast_marching;
mod geodesic;
mod rbf;
mod slit_side;

pub use bspline::BsplineFfd;
pub use clone_fat::{
    CLONE_STAGES, CloneError, CloneOptions, CloneReport, Distance, Interpolator, MIN_PAIRS, Motion,
    clone_fat, clone_fat_with_progress,
};
pub use fast_marching::FastMarching;
pub use geodesic::EdgeGraph;
pub use rbf::{Kernel, Rbf, RbfError};
pub use slit_side::{Slit, SlitSide};
