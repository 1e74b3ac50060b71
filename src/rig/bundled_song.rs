//! The bundled default head, Song (thuhcsi/Crystal.TTVS, Apache-2.0; see `assets/README.md`),
//! embedded in the binary so every command works with no head argument.

use super::load_rig::{Rig, RigError, rig_from_fdp};
use crate::fat::FdpTables;
use crate::head;
use crate::head::Label;
use crate::xface;
use glam::Vec3;
use std::collections::BTreeMap;
use std::sync::OnceLock;

pub const SONG_WRL: &str = include_str!("../../assets/song/song.WRL");
pub const SONG_FDP: &str = include_str!("../../assets/song/song.fdp");
const FRONT_TGA: &[u8] = include_bytes!("../../assets/song/front.tga");

/// Name shown for the bundled head in messages and `info`.
pub const SONG_NAME: &str = "song.WRL (bundled)";

/// Song with FATs from its FDP (declared FAPU) and the rigid eyes, teeth and head.
/// `song(XfaceVariant::Crystal.into())` reproduces that Xface exactly; `song(Default::default())`
/// feathers the influences ([`crate::fat::FdpInfluence`]).
pub fn song(variant: FdpTables) -> Result<Rig, RigError> {
    let textures = |url: &str| (url == "front.tga").then(|| FRONT_TGA.to_vec());
    let loaded = head::load_vrml_str(SONG_WRL, SONG_NAME, &textures)?;
    // Only front.tga ships upstream; the other meshes' missing textures are expected here.
    let warnings: Vec<String> = Vec::new();
    let fdp = xface::parse_fdp(SONG_FDP, "song.fdp (bundled)")?;
    let points = head::feature_points_from_fdp(&fdp, &loaded.head);
    let mut all = warnings;
    all.extend(points.warnings);
    rig_from_fdp(loaded.head, points.points, &fdp, variant, all)
}

/// Song's feature points (head frame): the reference the points of other heads are checked
/// against ([`crate::head::check_points`]). Read once.
pub fn reference_points() -> &'static BTreeMap<Label, Vec3> {
    static POINTS: OnceLock<BTreeMap<Label, Vec3>> = OnceLock::new();
    POINTS.get_or_init(|| {
        let no_files = |_: &str| None;
        let (Ok(loaded), Ok(fdp)) = (
            head::load_vrml_str(SONG_WRL, SONG_NAME, &no_files),
            xface::parse_fdp(SONG_FDP, "song.fdp (bundled)"),
        ) else {
            return BTreeMap::new();
        };
        let points = head::feature_points_from_fdp(&fdp, &loaded.head).points;
        points
            .points
            .iter()
            .map(|(l, sp)| (*l, sp.position(&loaded.head)))
            .collect()
    })
}
