//! Argument groups several commands share: the head, the view, the stream options.

use super::parse_value::{self, Size};
use clap::{Args, ValueEnum};
use faplay::clone::{CloneOptions, Distance, Interpolator, Motion};
use faplay::fap::MaskedPolicy;
use faplay::fat::{FdpInfluence, FdpTables, XfaceVariant};
use faplay::gpu::{Camera, View};
use faplay::rig::{BundledSource, Rig, RigRequest};
use std::path::{Path, PathBuf};

#[derive(Debug, Args, Clone)]
pub struct HeadArgs {
    /// Head file (.wrl, .obj, .gltf, .glb); default: the bundled Song head.
    #[arg(long, value_name = "H")]
    pub head: Option<PathBuf>,
    /// Feature points: .json (sidecar form) or Xface .fdp/.xml; default: H.fp.json.
    #[arg(long, value_name = "F")]
    pub fp: Option<PathBuf>,
    /// Face Animation Tables (faplay FAT JSON).
    #[arg(long, value_name = "T")]
    pub fat: Option<PathBuf>,
    /// Which Xface the FDP tables reproduce (FAP 19/20 differ).
    #[arg(long, value_enum, default_value_t = Variant::Crystal)]
    pub xface: Variant,
    /// How far an FDP influence reaches: its listed vertices only, exactly as Xface, or
    /// feathered over the surface until its weight is zero (no tear at a ragged list).
    #[arg(long, value_enum, default_value_t = InfluenceArg::Feathered)]
    pub fdp_influence: InfluenceArg,
    /// What to clone FATs from when --head has none: `song` (bundled Song, Xface tables),
    /// `ict` (bundled ICT-FaceKit, artist-made shapes), or a head file with tables
    /// (default: song).
    #[arg(long, value_name = "SOURCE", value_parser = parse_source)]
    pub source: Option<SourceArg>,
    /// Feature points of --source (.json or Xface .fdp); default: SOURCE.fp.json.
    #[arg(long, value_name = "F")]
    pub source_fp: Option<PathBuf>,
    /// Cloning interpolator.
    #[arg(long, value_enum, default_value_t = Interp::Wendland)]
    pub interp: Interp,
    /// Distance the interpolator measures.
    #[arg(long, value_enum, default_value_t = DistanceArg::Euclidean)]
    pub distance: DistanceArg,
    /// Support radius of Wu/Wendland, as a fraction of the feature points' extent.
    #[arg(long, value_name = "R", default_value_t = 1.0, value_parser = parse_value::positive)]
    pub support: f32,
    /// How the source's motion becomes the target's when cloning.
    #[arg(long, value_enum, default_value_t = MotionArg::Transported)]
    pub motion: MotionArg,
    /// Keep every fold the cloned tables make (triangles turned over at a strong expression)
    /// instead of smoothing out those the source does not have; for a head whose truth is the
    /// source's own motion, folds and all (a warp of it).
    #[arg(long)]
    pub keep_folds: bool,
    /// Take each target vertex's source point from the source face fitted onto the target's
    /// by non-rigid ICP (Amberg et al. 2007) instead of from the interpolated mapping: about
    /// a fifth less error with points placed automatically, more with authored ones, and more
    /// tears (README "Feature points placed automatically").
    #[arg(long)]
    pub fit_surface: bool,
    #[command(flatten)]
    pub assets: AssetsArgs,
}

/// Where the files a head names may lie.
#[derive(Debug, Args, Clone)]
pub struct AssetsArgs {
    /// Folder the textures, buffers and MTL files a head names must lie in (default: the
    /// head's own folder); allows absolute paths and `..` references into it.
    #[arg(long, value_name = "DIR", value_parser = parse_value::existing_dir)]
    pub assets_root: Option<PathBuf>,
}

impl HeadArgs {
    pub fn rig_request(&self) -> RigRequest {
        let clone = CloneOptions {
            interpolator: match self.interp {
                Interp::Wu => Interpolator::Wu,
                Interp::Wendland => Interpolator::Wendland,
                Interp::Multiquadric => Interpolator::Multiquadric,
                Interp::Cubic => Interpolator::Cubic,
                Interp::Bspline => Interpolator::Bspline,
            },
            distance: match self.distance {
                DistanceArg::Euclidean => Distance::Euclidean,
                DistanceArg::Surface => Distance::Surface,
            },
            support: self.support,
            motion: match self.motion {
                MotionArg::Transported => Motion::Transported,
                MotionArg::Difference => Motion::Difference,
                MotionArg::Literal => Motion::Literal,
            },
            smoothing: match self.distance {
                DistanceArg::Euclidean => CloneOptions::default().smoothing,
                // NOTE: smoothing was measured with Euclidean distance only; with surface
                // distance it cost a Surrey identity with closed lips FAP 55's motion
                // (tests/clone_sfm.rs), so surface distance interpolates exactly.
                DistanceArg::Surface => 0.0,
            },
            unfold: !self.keep_folds,
            fit_surface: self.fit_surface,
            ..CloneOptions::default()
        };
        let (source, bundled) = match &self.source {
            None => (None, BundledSource::default()),
            Some(SourceArg::Bundled(b)) => (None, *b),
            Some(SourceArg::Head(p)) => (Some(p.clone()), BundledSource::default()),
        };
        RigRequest {
            source,
            bundled,
            source_fp: self.source_fp.clone(),
            clone,
            head: self.head.clone(),
            feature_points: self.fp.clone(),
            fat: self.fat.clone(),
            variant: FdpTables {
                xface: match self.xface {
                    Variant::Crystal => XfaceVariant::Crystal,
                    Variant::Xface10 => XfaceVariant::Xface10,
                },
                influence: match self.fdp_influence {
                    InfluenceArg::Exact => FdpInfluence::Exact,
                    InfluenceArg::Feathered => FdpInfluence::Feathered,
                },
            },
            neutral_without_points: false,
            auto_points: auto_points_cache(),
            assets_root: self.assets.assets_root.clone(),
        }
    }

    /// Is `output` one of the files this head is read from?
    pub fn is_input(&self, output: &Path) -> bool {
        let same = |p: &Option<PathBuf>| {
            p.as_ref().is_some_and(|p| {
                p == output
                    || std::fs::canonicalize(p)
                        .ok()
                        .is_some_and(|c| std::fs::canonicalize(output).ok().is_some_and(|o| o == c))
            })
        };
        same(&self.head) || same(&self.fp) || same(&self.fat)
    }
}

/// `--source`: a bundled source by name, or a head file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SourceArg {
    Bundled(BundledSource),
    Head(PathBuf),
}

/// `song` and `ict` name the bundled sources (a head file always has an extension, so neither
/// can be one); anything else is a head file's path.
fn parse_source(s: &str) -> Result<SourceArg, String> {
    Ok(match s.to_ascii_lowercase().as_str() {
        "song" => SourceArg::Bundled(BundledSource::Song),
        "ict" => SourceArg::Bundled(BundledSource::Ict),
        _ => SourceArg::Head(PathBuf::from(s)),
    })
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum Interp {
    Wu,
    Wendland,
    Multiquadric,
    Cubic,
    /// Weighted cubic B-spline free-form deformation (Euclidean only).
    Bspline,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum MotionArg {
    /// The source's motion per its FAPU is the target's per its FAPU: best on other people.
    Transported,
    /// G(displaced) − G(undisplaced): follows the back-mapping's stretch; best on a head that
    /// is a warp of the source.
    Difference,
    /// G(displaced) − target vertex: the paper's formula.
    Literal,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum DistanceArg {
    Euclidean,
    Surface,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum InfluenceArg {
    /// Xface exactly: an influence stops at its listed vertices.
    Exact,
    /// Grown over the surface until the weight is zero.
    Feathered,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum Variant {
    /// Crystal.TTVS's Xface, which authored Song.
    Crystal,
    /// Xface 1.0 (FBK-irst).
    Xface10,
}

#[derive(Debug, Args, Clone)]
pub struct ViewArgs {
    /// Image size.
    #[arg(long, value_name = "WxH", default_value = "512x512", value_parser = parse_value::size)]
    pub size: Size,
    /// Camera view of the face.
    #[arg(long, value_enum, default_value_t = ViewName::Front)]
    pub view: ViewName,
    /// Camera yaw in degrees (positive shows the face's left side); overrides --view.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub yaw: Option<f32>,
    /// Camera pitch in degrees (positive looks from above).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub pitch: Option<f32>,
    /// Background colour, sRGB hex.
    #[arg(long, value_name = "RRGGBB", default_value = "30343b", value_parser = parse_value::rgb)]
    pub background: [f32; 3],
}

/// How the head is drawn, for the commands that cull (`render`, `play`, `say`); `fp` and
/// `pose` always draw open meshes two-sided, so they do not offer it.
#[derive(Debug, Args, Clone)]
pub struct CullArgs {
    /// Draw every open mesh two-sided and every triangle: skip the tests of which backs no
    /// viewer sees and, for `render` and `say --video`, which backs and which triangles their
    /// camera never sees at the stream's head turns; those cull the backs and leave the
    /// triangles out (run once per head, tables and view, then cached).
    #[arg(long)]
    pub two_sided: bool,
}

impl ViewArgs {
    /// The camera this view asks for, framed on the rig's face.
    pub fn camera(&self, rig: &Rig) -> Camera {
        let mut camera = Camera::framing(&rig.head, Some(&rig.feature_points));
        let named = match self.view {
            ViewName::Front => View::Front,
            ViewName::ThreeQuarter => View::ThreeQuarter,
            ViewName::Profile => View::Profile,
        };
        camera.yaw_deg = self.yaw.unwrap_or(named.yaw_deg());
        camera.pitch_deg = self.pitch.unwrap_or(0.0);
        camera
    }

    pub fn settings(&self, rig: &Rig) -> faplay::player::RenderSettings {
        faplay::player::RenderSettings {
            width: self.size.width,
            height: self.size.height,
            camera: self.camera(rig),
            background: self.background,
        }
    }
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum ViewName {
    Front,
    ThreeQuarter,
    Profile,
}

#[derive(Debug, Args, Clone)]
pub struct StreamArgs {
    /// What a FAP masked off in a frame does: keep its previous value, or return to 0.
    #[arg(long, value_enum, default_value_t = Masked::Hold)]
    pub masked: Masked,
    /// Xface's inner/outer lip mirroring (4↔51 … 11↔58, 12→59, 13→60 when one is 0).
    #[arg(long)]
    pub mirror_lips: bool,
}

impl StreamArgs {
    pub fn policy(&self) -> MaskedPolicy {
        match self.masked {
            Masked::Hold => MaskedPolicy::Hold,
            Masked::Zero => MaskedPolicy::Zero,
        }
    }
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum Masked {
    Hold,
    Zero,
}

/// faplay's cache: `$FAPLAY_CACHE`, else `$XDG_CACHE_HOME/faplay`, else `~/.cache/faplay`;
/// `None` when none of them is set.
fn cache_base() -> Option<PathBuf> {
    let var = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    var("FAPLAY_CACHE")
        .or_else(|| var("XDG_CACHE_HOME").map(|d| d.join("faplay")))
        .or_else(|| var("HOME").map(|d| d.join(".cache/faplay")))
}

/// Where automatically placed feature points are cached: [`cache_base`] +
/// `/feature-points`; `None` (no automatic placement) when there is none.
pub fn auto_points_cache() -> Option<PathBuf> {
    Some(cache_base()?.join("feature-points"))
}

/// Where which backs are hidden is cached: [`cache_base`] + `/hidden-backs`; with none, the
/// test runs at every load.
pub fn hidden_backs_cache() -> Option<PathBuf> {
    Some(cache_base()?.join("hidden-backs"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(clap::Parser)]
    struct Wrap {
        #[command(flatten)]
        head: HeadArgs,
    }

    #[test]
    fn keep_folds_turns_the_unfolding_off() {
        use clap::Parser;
        let request = |args: &[&str]| Wrap::parse_from(args).head.rig_request();
        assert!(request(&["t"]).clone.unfold);
        assert!(!request(&["t", "--keep-folds"]).clone.unfold);
    }

    #[test]
    fn fit_surface_takes_the_correspondence_from_the_fit() {
        use clap::Parser;
        let request = |args: &[&str]| Wrap::parse_from(args).head.rig_request();
        assert!(!request(&["t"]).clone.fit_surface);
        assert!(request(&["t", "--fit-surface"]).clone.fit_surface);
    }

    #[test]
    fn source_names_a_bundled_source_or_a_head_file() {
        let bundled = |b| Ok(SourceArg::Bundled(b));
        assert_eq!(parse_source("ict"), bundled(BundledSource::Ict));
        assert_eq!(parse_source("Song"), bundled(BundledSource::Song));
        assert_eq!(
            parse_source("heads/ict.obj"),
            Ok(SourceArg::Head(PathBuf::from("heads/ict.obj")))
        );
    }
}
