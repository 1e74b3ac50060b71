//! Load time: head file + feature points (+ FATs) → a rig ready to pose and play.

use crate::clone::CloneOptions;
use crate::fat::{self, Fat, FdpTables, RigidParts};
use crate::head::{self, FeaturePoints, Head, LoadedFeaturePoints};
use crate::mpeg4::{Fapu, FapuError};
use crate::progress::Progress;
use crate::xface::{self, Fdp};
use std::path::{Path, PathBuf};

/// The RBF smoothing (`CloneOptions::smoothing`) cloning takes at least when the target's
/// points were placed automatically: at load, or read from a sidecar most of whose points say
/// how they were placed (`head::SidecarNotes::placed_automatically`: `fp --auto`'s).
/// NOTE: measured on the cloning benchmark's warped Song with its points placed automatically
/// (examples/auto_points_clone.rs): median relative error 0.84 interpolating them exactly,
/// 0.45 / 0.42 / 0.41 at 0.1 / 0.3 / 1; above 0.3 the authored points' error grows faster.
/// Later, over every case of `faplay bench fp --data` (median relative error per FAP with
/// placed points; authored points keep the default): 0.3 → 1 → 3 → 10 took the ten Surrey
/// identities from 0.144–0.213 to 0.135–0.204, 0.133–0.201 and 0.133–0.203, the warped Songs
/// from 0.420 / 0.424 to 0.416 / 0.375, 0.399 / 0.366 and 0.412 / 0.369, the warped ICT
/// 0.164 → 0.163, 0.165, 0.168. 3 is the best on all but the ICT warp (+0.001).
pub const PLACED_POINTS_SMOOTHING: f32 = 3.0;

/// A head with its feature points and animation tables.
#[derive(Debug, Clone)]
pub struct Rig {
    pub head: Head,
    pub feature_points: FeaturePoints,
    /// The mesh the face lies on (the one most feature points are on).
    pub skin: usize,
    pub fat: Fat,
    /// Where the FATs came from, for `info`.
    pub fat_origin: FatOrigin,
    pub parts: Option<RigidParts>,
    pub warnings: Vec<String>,
    /// Per mesh, per triangle: its back no outside viewer sees, so it is drawn culled
    /// ([`super::find_hidden_backs`] sets it; `None`: open meshes draw two-sided).
    pub hidden_backs: Option<Vec<Vec<bool>>>,
    /// Per mesh, per triangle: neither side is seen from the one camera of a run, so it is
    /// not drawn (`render` sets it, with `hidden_backs` for that camera:
    /// [`super::unseen_from_eyes`]; `None`: every triangle is drawn).
    pub unseen: Option<Vec<Vec<bool>>>,
}

impl Rig {
    /// What the renderer culls and leaves out of this rig's draw.
    #[cfg(feature = "gpu")]
    pub fn culling(&self) -> crate::gpu::Culling<'_> {
        crate::gpu::Culling {
            hidden_backs: self.hidden_backs.as_deref(),
            unseen: self.unseen.as_deref(),
        }
    }

    /// The rig as a source to clone FATs from.
    pub fn clone_source(&self) -> crate::clone::CloneSource<'_> {
        crate::clone::CloneSource {
            head: &self.head,
            fat: &self.fat,
            feature_points: &self.feature_points,
        }
    }

    /// The viseme and expression definitions this head plays FAP 1 and 2 with: its own tables
    /// where it has them, faplay's elsewhere.
    pub fn high_level(&self) -> crate::fap::HighLevel {
        crate::fap::HighLevel::for_channels(&self.fat.faps())
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum FatOrigin {
    /// Xface raised-cosine tables from an FDP, plus faplay's rigid parts.
    Fdp(String),
    /// A faplay FAT JSON file.
    Json(String),
    /// Cloned at load time from a source head.
    Cloned(String),
    /// FAP-named morph targets in the head file.
    Morphs(String),
    /// Expression shapes mapped to FAPs (the bundled ICT-FaceKit).
    Shapes(String),
    /// None: a head without feature points, shown neutral ([`RigRequest::neutral_without_points`]).
    Neutral,
}

/// The sources faplay ships, cloned from when a head has no tables and no `--source` file.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum BundledSource {
    /// Song: Xface FDP tables (Crystal.TTVS), feathered by default.
    #[default]
    Song,
    /// ICT-FaceKit's artist-made ARKit shapes mapped to FAPs.
    Ict,
}

impl BundledSource {
    /// The name it is shown by.
    pub fn name(self) -> &'static str {
        match self {
            BundledSource::Song => super::bundled_song::SONG_NAME,
            BundledSource::Ict => super::bundled_ict::ICT_NAME,
        }
    }
}

/// What to load: a head file, optional feature points, optional FAT JSON.
#[derive(Debug, Clone, Default)]
pub struct RigRequest {
    /// `None` for the bundled Song head.
    pub head: Option<PathBuf>,
    /// `--fp FILE`; else the head's `.fp.json` sidecar.
    pub feature_points: Option<PathBuf>,
    /// `--fat FILE`.
    pub fat: Option<PathBuf>,
    /// Source head to clone FATs from when the head has none (`None`: `bundled`).
    pub source: Option<PathBuf>,
    /// The bundled source cloned from when `source` is `None`.
    pub bundled: BundledSource,
    /// Feature points of `source`.
    pub source_fp: Option<PathBuf>,
    pub clone: crate::clone::CloneOptions,
    /// How tables are made from an FDP (Song's included).
    pub variant: FdpTables,
    /// A head with no feature points (and no `--fat`) loads with no FATs, neutral, and a
    /// warning saying how to add points, instead of an error: it can still be looked at.
    pub neutral_without_points: bool,
    /// A head with no feature points gets them placed automatically (feature `auto-points`),
    /// cached in this folder by the head file's content; `None`, or a build without the
    /// feature: no automatic placement.
    pub auto_points: Option<PathBuf>,
    /// `--assets-root DIR`: the folder the files a head names (textures, buffers, MTL) must
    /// lie in; `None`: the head's own folder (see [`crate::head::load_head_in`]).
    pub assets_root: Option<PathBuf>,
}

#[derive(Debug, thiserror::Error)]
pub enum RigError {
    #[error(transparent)]
    Head(#[from] head::HeadError),
    #[error(transparent)]
    FeaturePoints(#[from] head::FeaturePointError),
    #[error(transparent)]
    Fdp(#[from] xface::FdpError),
    #[error(transparent)]
    Fat(#[from] fat::FatJsonError),
    #[error(transparent)]
    Shapes(#[from] fat::ShapesError),
    #[error(
        "{head}: no feature points: give --fp FILE (.json or Xface .fdp) or put them in {sidecar}"
    )]
    NoFeaturePoints { head: String, sidecar: String },
    #[error("{head}: {source}")]
    Fapu { head: String, source: FapuError },
    #[cfg(feature = "auto-points")]
    #[error("{head}: no feature points given, and placing them automatically failed: {error}")]
    AutoPoints {
        head: String,
        error: super::auto_points::AutoPointsError,
    },
    #[error("{head}: a clone source must carry FATs (an Xface FDP or --fat); this one has none")]
    NoSourceFat { head: String },
    #[error("{head}: cloning FATs from {from}: {error}")]
    Clone {
        head: String,
        from: String,
        error: crate::clone::CloneError,
    },
}

/// Every cause is an input (head, feature points, FDP, FAT file); cloning's own errors say so
/// themselves.
impl crate::exit::ExitCode for RigError {
    fn exit_code(&self) -> i32 {
        match self {
            RigError::Clone { error, .. } => crate::exit::ExitCode::exit_code(error),
            #[cfg(feature = "auto-points")]
            RigError::AutoPoints { error, .. } => crate::exit::ExitCode::exit_code(error),
            RigError::Head(_)
            | RigError::FeaturePoints(_)
            | RigError::Fdp(_)
            | RigError::Fat(_)
            | RigError::Shapes(_)
            | RigError::NoFeaturePoints { .. }
            | RigError::Fapu { .. }
            | RigError::NoSourceFat { .. } => crate::exit::INPUT,
        }
    }
}

/// `options` as cloning takes them onto points placed automatically: the mappings smoothed
/// at least [`PLACED_POINTS_SMOOTHING`].
pub fn placed_points_options(options: CloneOptions) -> CloneOptions {
    CloneOptions {
        smoothing: options.smoothing.max(PLACED_POINTS_SMOOTHING),
        ..options
    }
}

/// Loads the rig `request` describes; cloning, if the head needs it, reports to `progress`.
pub fn load_rig(request: &RigRequest, progress: &dyn Fn(Progress)) -> Result<Rig, RigError> {
    let Some(head_path) = &request.head else {
        let mut rig = super::bundled_song::song(request.variant)?;
        if let Some(fat_path) = &request.fat {
            rig.fat = fat::read_fat_json(fat_path, &rig.head)?;
            rig.fat_origin = FatOrigin::Json(fat_path.display().to_string());
            rig.parts = None;
        }
        return Ok(rig);
    };
    let mut loaded = head::load_head_in(head_path, request.assets_root.as_deref())?;
    let mut warnings = std::mem::take(&mut loaded.warnings);
    let head = std::mem::replace(
        &mut loaded.head,
        Head {
            source: String::new(),
            meshes: Vec::new(),
        },
    );
    let morphs = std::mem::take(&mut loaded.morphs);
    let sidecar = head::sidecar_path(head_path);
    // Feature points: --fp, else the sidecar, else those the file carries (glTF extras).
    let fp_path = match &request.feature_points {
        Some(p) => Some(p.clone()),
        None if sidecar.exists() => Some(sidecar.clone()),
        None => None,
    };
    let is_fdp = fp_path.as_ref().is_some_and(|p| {
        matches!(
            p.extension()
                .and_then(|e| e.to_str())
                .map(|e| e.to_ascii_lowercase())
                .as_deref(),
            Some("fdp" | "xml")
        )
    });
    let fdp = match (&fp_path, is_fdp) {
        (Some(p), true) => {
            let (fdp, w) = head::resolve_fdp_meshes(&xface::read_fdp(p)?, &head);
            warnings.extend(w);
            Some(fdp)
        }
        _ => None,
    };
    // Only the automatic placement below gets past the match with none of the three.
    let placed_automatically =
        matches!((&fdp, &fp_path, &loaded.feature_points), (None, None, None));
    let LoadedFeaturePoints {
        mut points,
        warnings: w,
        given,
        notes,
    } = match (&fdp, &fp_path, &loaded.feature_points) {
        (Some(f), _, _) => head::feature_points_from_fdp(f, &head),
        (None, Some(p), _) => head::read_feature_points(p, &head)?,
        (None, None, Some(json)) => {
            let source = format!("{} (mesh.extras.featurePoints)", head_path.display());
            head::feature_points_from_json(&json.to_string(), &source, &head)?
        }
        #[cfg(feature = "auto-points")]
        (None, None, None) if request.auto_points.is_some() => {
            let cache = request.auto_points.as_deref().expect("matched Some");
            match super::auto_points::cached_auto_points(head_path, &head, cache) {
                Ok(auto) => {
                    warnings.extend(auto.messages);
                    auto.loaded
                }
                Err(error) => {
                    let failed = RigError::AutoPoints {
                        head: head_path.display().to_string(),
                        error,
                    };
                    if !request.neutral_without_points {
                        return Err(failed);
                    }
                    warnings.push(format!(
                        "{failed}; give --fp FILE or put them in {}; shown neutral, FAPs move nothing",
                        sidecar.display()
                    ));
                    return neutral(head, request, warnings).map(|r| with_own_visemes(r, &morphs));
                }
            }
        }
        (None, None, None) => {
            let missing = RigError::NoFeaturePoints {
                head: head_path.display().to_string(),
                sidecar: sidecar.display().to_string(),
            };
            if !request.neutral_without_points {
                return Err(missing);
            }
            warnings.push(format!(
                "{missing}; shown neutral, FAPs move nothing (README \"Bringing your own head\" shows the sidecar)"
            ));
            return neutral(head, request, warnings).map(|r| with_own_visemes(r, &morphs));
        }
    };
    if points.declared_fapu.is_none() {
        points.declared_fapu = loaded.declared_fapu;
    }
    // Points `fp --auto` wrote are as far off as points placed here, so they clone the same
    // way, until most of them have been placed by hand (their notes, read with them, say so).
    let placed_automatically = placed_automatically || notes.placed_automatically(&points);
    warnings.extend(w);
    warnings.extend(super::snap_to_parts(&head, &mut points, &given));
    // Checked against Song's points: FDP heads once turned as their author saw them
    // (`rig_from_fdp`), cloned ones by cloning (which drops what it doubts), the others here.
    let checked = || head::check_points(&head, &points, Some(super::reference_points())).warnings();
    let name = head_path.display().to_string();
    let rig: Result<Rig, RigError> = match (&request.fat, fdp) {
        (Some(fat_path), _) => {
            let fat = fat::read_fat_json(fat_path, &head)?;
            warnings.extend(checked());
            Ok(finish(
                head,
                points,
                fat,
                FatOrigin::Json(fat_path.display().to_string()),
                None,
                warnings,
            ))
        }
        (None, Some(fdp)) => {
            let mut rig = rig_from_fdp(head, points, &fdp, request.variant, warnings)?;
            let checks = head::check_points(
                &rig.head,
                &rig.feature_points,
                Some(super::reference_points()),
            );
            rig.warnings.extend(checks.warnings());
            Ok(rig)
        }
        // A head whose file carries FAP-named morph targets is used as it is.
        (None, None)
            if morphs
                .iter()
                .any(|m| crate::mpeg4::fap_by_name(&m.name).is_some_and(|f| f.number > 2)) =>
        {
            let fapu = points.fapu(&head).map_err(|source| RigError::Fapu {
                head: name.clone(),
                source,
            })?;
            let (mut fat, w) = fat::fat_from_morphs(&head, &morphs, fapu);
            warnings.extend(w);
            warnings.extend(checked());
            let skin = points.skin_mesh(&head);
            let (parts, w) = fat::add_rigid_parts(&mut fat, &head, &points, skin);
            warnings.extend(w);
            Ok(finish(
                head,
                points,
                fat,
                FatOrigin::Morphs(name),
                Some(parts),
                warnings,
            ))
        }
        (None, None) => {
            let source = load_source(request, progress)?;
            let options = match placed_automatically {
                true => placed_points_options(request.clone),
                false => request.clone,
            };
            let cloned =
                crate::clone::clone_fat(&source.clone_source(), &head, &points, &options, progress);
            let (fat, report) = cloned.map_err(|error| RigError::Clone {
                head: name,
                from: source.head.source.clone(),
                error,
            })?;
            warnings.extend(report.dropped.iter().cloned());
            warnings.extend(report.warnings.iter().cloned());
            let origin = FatOrigin::Cloned(source.head.source.clone());
            Ok(finish(head, points, fat, origin, None, warnings))
        }
    };
    Ok(with_own_visemes(rig?, &morphs))
}

/// The head FATs are cloned from: `--source` (with `--source-fp` or its sidecar), else the
/// bundled one `request.bundled` names.
pub fn load_source(request: &RigRequest, progress: &dyn Fn(Progress)) -> Result<Rig, RigError> {
    match &request.source {
        None => match request.bundled {
            BundledSource::Song => super::bundled_song::song(request.variant),
            BundledSource::Ict => super::bundled_ict::ict().map(|(rig, _)| rig),
        },
        Some(path) => load_rig(
            &RigRequest {
                head: Some(path.clone()),
                feature_points: request.source_fp.clone(),
                fat: None,
                source: None,
                bundled: request.bundled,
                source_fp: None,
                variant: request.variant,
                clone: request.clone,
                neutral_without_points: false,
                auto_points: None,
                assets_root: request.assets_root.clone(),
            },
            progress,
        )
        .and_then(|rig| match rig.fat_origin {
            // A source must carry its own tables; cloning from a clone is not offered.
            FatOrigin::Cloned(_) => Err(RigError::NoSourceFat {
                head: path.display().to_string(),
            }),
            _ => Ok(rig),
        }),
    }
}

/// Song-style rig: Xface tables from the FDP in the head's FAPU (declared ones win), plus the
/// rigid parts.
pub fn rig_from_fdp(
    head: Head,
    points: FeaturePoints,
    fdp: &Fdp,
    variant: FdpTables,
    mut warnings: Vec<String>,
) -> Result<Rig, RigError> {
    let mut head = head;
    let turned = super::fdp_placement::place_as_authored(&mut head, fdp);
    let fapu: Fapu = points.fapu(&head).map_err(|source| RigError::Fapu {
        head: head.source.clone(),
        source,
    })?;
    let (mut fat, w) = fat::fat_from_fdp(fdp, &head, fapu, variant);
    if let Some(r) = turned {
        super::fdp_placement::turn_tables(&mut fat, r);
    }
    warnings.extend(w);
    let skin = points.skin_mesh(&head);
    let (parts, w) = fat::add_rigid_parts(&mut fat, &head, &points, skin);
    warnings.extend(w);
    // Informational, not a warning: the head plays as authored, only its eyes read better.
    let _painted = super::paint_missing_eye_textures(&mut head, &parts, &points);
    Ok(finish(
        head,
        points,
        fat,
        FatOrigin::Fdp(fdp.source.clone()),
        Some(parts),
        warnings,
    ))
}

/// A head with no feature points: no FATs unless `--fat` gives them, no rigid parts.
fn neutral(head: Head, request: &RigRequest, warnings: Vec<String>) -> Result<Rig, RigError> {
    let points = FeaturePoints {
        source: "none".into(),
        points: Default::default(),
        anchors: Vec::new(),
        declared_fapu: None,
        snapped: Default::default(),
    };
    let (fat, origin) = match &request.fat {
        Some(path) => (
            fat::read_fat_json(path, &head)?,
            FatOrigin::Json(path.display().to_string()),
        ),
        None => (
            Fat {
                // Any positive unit: there is nothing for it to scale.
                fapu: Fapu::from_distances(1.0, 1.0, 1.0, 1.0, 1.0),
                meshes: Vec::new(),
                transforms: Vec::new(),
            },
            FatOrigin::Neutral,
        ),
    };
    Ok(finish(head, points, fat, origin, None, warnings))
}

/// Adds the head file's own viseme and expression morphs (`viseme_PP`, `expression_joy`, …) to
/// the rig's tables, whichever way its FAPs' tables came (an FDP, a clone, FAP morphs, none), so
/// FAP 1 and 2 play them. Tables already there for a channel are kept.
fn with_own_visemes(mut rig: Rig, morphs: &[crate::head::Morph]) -> Rig {
    let have = rig.fat.faps();
    let own = fat::fat_from_viseme_morphs(&rig.head, morphs, rig.fat.fapu);
    rig.fat
        .meshes
        .extend(own.meshes.into_iter().filter(|d| !have.contains(&d.fap)));
    rig
}

fn finish(
    head: Head,
    feature_points: FeaturePoints,
    fat: Fat,
    fat_origin: FatOrigin,
    parts: Option<RigidParts>,
    warnings: Vec<String>,
) -> Rig {
    let skin = feature_points.skin_mesh(&head);
    Rig {
        head,
        feature_points,
        skin,
        fat,
        fat_origin,
        parts,
        warnings,
        hidden_backs: None,
        unseen: None,
    }
}

/// Is `path` a head file faplay can load (by extension)?
pub fn is_head_file(path: &Path) -> bool {
    matches!(
        path.extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref(),
        Some("wrl" | "obj" | "gltf" | "glb")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::exit::{self, ExitCode};

    #[test]
    fn rig_errors_are_input_errors_and_cloning_ones_say_their_own() {
        let no_fat = RigError::NoSourceFat {
            head: "a.obj".into(),
        };
        assert_eq!(no_fat.exit_code(), exit::INPUT);
        let clone = RigError::Clone {
            head: "a.obj".into(),
            from: "b.obj".into(),
            error: crate::clone::CloneError::NoSkin { which: "target" },
        };
        assert_eq!(clone.exit_code(), exit::INPUT);
    }
}
