//! The MPEG-4 face animation tables: FAPs, feature points, FAPU.
mod coding_range;
mod fap_table;
mod fapu;
mod feature_point_table;
mod lookup;
mod table_channels;

pub use coding_range::{CODING_RANGE, LIVE_RANGE_FACTOR, live_bound};
pub use fap_table::{FAPS, FapInfo};
pub use fapu::{AU_RADIANS, Fapu, FapuError, FapuKind};
pub use feature_point_table::{FEATURE_POINTS, FeaturePointInfo};
pub use lookup::{NUM_FAPS, fap, fap_by_name, fap_slot, fap_vector, feature_point};
pub use table_channels::{
    Channel, EXPRESSION_KEYS, EXPRESSIONS, NUM_CHANNELS, OCULUS_VISEMES, VISEMES,
};
