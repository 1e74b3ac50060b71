//! Cloning FATs from a source head onto a target head (Vila Mani & Ostermann).
mod rbf;

pub use rbf::{Kernel, Rbf, RbfError};
