//! Feature points placed automatically: MediaPipe landmarks on ray-cast views of a head (feature `auto-points`).
mod face_models;
mod mediapipe_to_mpeg4;
mod place_feature_points;
mod ray_cast_view;

pub use face_models::{DETECTOR_SIZE, Detection, FaceModels, LANDMARK_SIZE, Landmarks, ModelError};
pub use mediapipe_to_mpeg4::{Source, TABLE};
pub use place_feature_points::{
    MIN_FACE_SCORE, PlaceError, PlacedPoint, PlacedPoints, WEAK_CONFIDENCE, place_feature_points,
};
pub use ray_cast_view::{Hit, Scene, View};
