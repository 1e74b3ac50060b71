//! faplay: a real-time MPEG-4 talking-head player.
//!
//! Data flows one way: MPEG-4 tables ([`mpeg4`]) → FAP streams ([`fap`]) → Face Animation
//! Tables ([`fat`]) applied to a head ([`head`]).
pub mod bench;
pub mod cli;
pub mod clone;
pub mod exit;
pub mod fap;
pub mod fat;
#[doc(hidden)]
pub mod fuzz_entry;
pub mod geometry;
pub mod gpu;
pub mod head;
pub mod io_atomic;
pub mod mpeg4;
pub mod player;
pub mod progress;
pub mod rig;
pub mod xface;
