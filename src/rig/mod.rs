//! Load time: a head, its feature points and its FATs, bundled or from files.
#[cfg(feature = "auto-points")]
mod auto_points;
mod bundled_ict;
mod bundled_song;
mod content_key;
mod fdp_placement;
mod find_hidden_backs;
mod load_rig;
mod paint_eyes;
mod snap_to_parts;

#[cfg(feature = "auto-points")]
pub use auto_points::{
    AutoPoints, AutoPointsError, CachedAutoPoints, FROM_TEMPLATE, LandmarkPoints,
    auto_feature_points, cache_path, cached_auto_points, describe_doubts, landmark_points,
    points_with_template,
};
pub use bundled_ict::{ICT_FAPS, ICT_NAME, ICT_SHAPES, ict, ict_head_and_points, ict_shape_names};
pub use bundled_song::{SONG_FDP, SONG_NAME, SONG_WRL, reference_points, song};
pub use find_hidden_backs::{
    MOST_EYES, NoViewCulling, backs_hidden_from_eyes, camera_eyes, find_hidden_backs,
    opening_poses, stream_poses, unseen_from_eyes,
};
pub use load_rig::{
    BundledSource, FatOrigin, PLACED_POINTS_SMOOTHING, Rig, RigError, RigRequest, is_head_file,
    load_rig, load_source, placed_points_options, rig_from_fdp,
};
pub use paint_eyes::paint_missing_eye_textures;
pub use snap_to_parts::{Part, snap_to_parts};
