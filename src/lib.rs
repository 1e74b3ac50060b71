//! faplay: a real-time MPEG-4 talking-head player.
//!
//! Data flows one way: MPEG-4 tables ([`mpeg4`]) → FAP streams ([`fap`]) → Face Animation
//! Tables ([`fat`]) applied to a head ([`head`]), cloned from another head when it has none
//! ([`clone`], assembled at load time by [`rig`]) → the [`player`] loop → the GPU ([`gpu`],
//! feature `gpu`) → PNG, video or a window (feature `window`).
//!
//! The core builds without the GPU, window and command-line crates
//! (`default-features = false`). Library code never prints or installs signal handlers:
//! long steps report through [`progress::Progress`] callbacks and every error knows its
//! [`exit::ExitCode`].
pub mod clone;
#[cfg(feature = "editor")]
pub mod editor;
pub mod exit;
pub mod fap;
pub mod fat;
#[cfg(feature = "fuzzing")]
#[doc(hidden)]
pub mod fuzz_entry;
pub mod geometry;
#[cfg(feature = "gpu")]
pub mod gpu;
pub mod head;
pub mod io_atomic;
#[cfg(feature = "auto-points")]
pub mod landmarks;
pub mod mpeg4;
pub mod player;
pub mod progress;
pub mod rig;
pub mod speech;
pub mod xface;
