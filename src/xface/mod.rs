//! Xface file formats.
mod read_fdp;

pub use read_fdp::{
    DeclaredFapu, Fdp, FdpError, FdpItem, Influence, InfluenceKind, parse_fdp, read_fdp,
};
