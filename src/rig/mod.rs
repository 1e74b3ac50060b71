//! Load time: a head, its feature points and its FATs, bundled or from files.
mod bundled_song;
mod load_rig;
mod paint_eyes;

pub use bundled_song::{SONG_FDP, SONG_NAME, SONG_WRL, song};
pub use load_rig::{
    FatOrigin, Rig, RigError, RigRequest, is_head_file, load_rig, load_source, rig_from_fdp,
};
pub use paint_eyes::paint_missing_eye_textures;
