//! Validated configuration: every file loaded and every value checked before anything runs.

use super::args::{self, BenchSuite, Cli, Command, HeadArgs, StreamArgs, ViewArgs};
use super::error::CliError;
use crate::fap::{self, FapStream, MaskedPolicy};
use crate::fat::{FapValues, XfaceVariant};
use crate::gpu::{Camera, View};
use crate::mpeg4::{self, NUM_FAPS};
use crate::player::{self, ListenJob, RenderJob};
use crate::rig::{self, Rig, RigRequest};
use std::path::{Path, PathBuf};

pub enum Config {
    InfoStream {
        path: PathBuf,
        stream: FapStream,
    },
    InfoHead {
        path: Option<PathBuf>,
        rig: Result<Rig, CliError>,
        /// The bare head (and its load warnings) when the rig could not be built.
        head: Option<crate::head::LoadedHead>,
    },
    Pose {
        rig: Rig,
        values: FapValues,
        label: String,
        output: PathBuf,
    },
    Render(Box<RenderJob>),
    Listen(Box<ListenJob>, std::net::SocketAddr),
    Bench(crate::bench::BenchOptions),
    BenchClone(crate::bench::CloneBenchOptions),
    /// `bench --socket-load`: only the socket load run.
    BenchSocketLoad(crate::bench::LoadOptions),
    /// The window job, and for `--listen` the address with the masked policy and mirroring.
    Play(
        Box<crate::player::PlayJob>,
        Option<(std::net::SocketAddr, MaskedPolicy, bool)>,
    ),
    Clone {
        rig: Box<Rig>,
        output: PathBuf,
    },
    Send {
        stream: FapStream,
        path: PathBuf,
        to: std::net::SocketAddr,
        fps: Option<f32>,
        looped: bool,
    },
}

impl Config {
    pub fn from_cli(cli: Cli) -> Result<Config, CliError> {
        match cli.command {
            Command::Info { file, fp } => match file {
                Some(path)
                    if path
                        .extension()
                        .is_some_and(|e| e.eq_ignore_ascii_case("fap")) =>
                {
                    let stream = fap::read_fap_file(&path)?;
                    Ok(Config::InfoStream { path, stream })
                }
                Some(path) if rig::is_head_file(&path) => {
                    let request = RigRequest {
                        head: Some(path.clone()),
                        feature_points: fp,
                        ..Default::default()
                    };
                    // A head without feature points or FATs is still worth describing.
                    let rig = super::clone_bar::load_rig(&request).map_err(CliError::from);
                    let head = match &rig {
                        Ok(_) => None,
                        Err(_) => Some(crate::head::load_head(&path)?),
                    };
                    Ok(Config::InfoHead {
                        path: Some(path),
                        rig,
                        head,
                    })
                }
                Some(path) => Err(CliError::Usage(format!(
                    "{}: expected a .fap stream or a head (.wrl, .obj, .gltf, .glb)",
                    path.display()
                ))),
                None => Ok(Config::InfoHead {
                    path: None,
                    rig: super::clone_bar::load_rig(&RigRequest::default()).map_err(CliError::from),
                    head: None,
                }),
            },
            Command::Pose {
                head,
                fap_file,
                frame,
                fap,
                stream,
                output,
                force,
            } => {
                check_output(&output, force, &head)?;
                let rig = super::clone_bar::load_rig(&rig_request(&head))?;
                let mut values = [0.0; NUM_FAPS];
                let mut label = String::from("neutral");
                if let Some(path) = &fap_file {
                    let s = fap::read_fap_file(path)?;
                    let n = frame.unwrap_or(0);
                    if n >= s.frames.len() {
                        return Err(CliError::Usage(format!(
                            "--frame {n}: {} has {} frames (0-based)",
                            path.display(),
                            s.frames.len()
                        )));
                    }
                    // Resolve up to N so masked FAPs carry forward; mirroring comes after overrides.
                    values = fap::resolve(&s.frames[..=n], masked_policy(&stream), false)[n];
                    label = format!("{} frame {n}", path.display());
                }
                if let Some(list) = &fap {
                    for (f, v) in parse_fap_list(list)? {
                        values[f as usize - 1] = v;
                    }
                    label = format!("{label} + {list}");
                }
                if stream.mirror_lips {
                    fap::mirror_lips(&mut values);
                }
                Ok(Config::Pose {
                    rig,
                    values,
                    label,
                    output,
                })
            }
            Command::Clone {
                head,
                motion,
                output,
                force,
            } => {
                check_fat_output(&output, force, &head)?;
                if head.head.is_none() {
                    return Err(CliError::Usage("clone needs --head TARGET".into()));
                }
                if head.fat.is_some() {
                    return Err(CliError::Usage(
                        "clone makes FATs; --fat does not apply".into(),
                    ));
                }
                let mut request = rig_request(&head);
                request.clone.motion = match motion {
                    args::MotionArg::Difference => crate::clone::Motion::Difference,
                    args::MotionArg::Literal => crate::clone::Motion::Literal,
                };
                let rig = super::clone_bar::load_rig(&request)?;
                if !matches!(rig.fat_origin, rig::FatOrigin::Cloned(_)) {
                    return Err(CliError::Usage(format!(
                        "--head {}: the head already has FATs (from its FDP); nothing to clone",
                        rig.head.source
                    )));
                }
                Ok(Config::Clone {
                    rig: Box::new(rig),
                    output,
                })
            }
            Command::Play {
                stream,
                head,
                view,
                listen,
                exit_after,
                screenshot,
                stream_args,
            } => {
                if let Some(p) = &screenshot {
                    if p.exists() {
                        return Err(CliError::Usage(format!(
                            "--screenshot {}: the file exists",
                            p.display()
                        )));
                    }
                }
                let (width, height) = parse_size(&view.size)?;
                let background = parse_color(&view.background)?;
                let addr = match &listen {
                    Some(a) => Some((
                        player::parse_listen_addr(a).map_err(|e| CliError::Usage(e.to_string()))?,
                        masked_policy(&stream_args),
                        stream_args.mirror_lips,
                    )),
                    None => None,
                };
                let mut rig = super::clone_bar::load_rig(&rig_request(&head))?;
                let timeline = match &stream {
                    Some(path) => {
                        let s = fap::read_fap_file(path)?;
                        rig.warnings.extend(s.warnings.iter().cloned());
                        Some(fap::Timeline::new(
                            &s,
                            masked_policy(&stream_args),
                            stream_args.mirror_lips,
                            None,
                        ))
                    }
                    None => None,
                };
                let camera = camera_for(&rig, &view);
                let mut job = crate::player::PlayJob::new(rig, timeline, camera);
                job.width = width;
                job.height = height;
                job.background = background;
                job.exit_after_frames = exit_after;
                job.screenshot = screenshot;
                Ok(Config::Play(Box::new(job), addr))
            }
            Command::Export {
                head,
                output,
                force,
            } => {
                check_fat_output(&output, force, &head)?;
                let rig = super::clone_bar::load_rig(&rig_request(&head))?;
                Ok(Config::Clone {
                    rig: Box::new(rig),
                    output,
                })
            }
            Command::Bench {
                socket_load: Some(seconds),
                ..
            } => {
                if !(seconds.is_finite() && seconds > 0.0 && seconds <= 3600.0) {
                    return Err(CliError::Usage(format!(
                        "--socket-load {seconds}: seconds must be in (0, 3600]"
                    )));
                }
                Ok(Config::BenchSocketLoad(crate::bench::LoadOptions {
                    duration: std::time::Duration::from_secs_f64(seconds),
                    ..Default::default()
                }))
            }
            Command::Bench {
                suite: BenchSuite::Clone,
                quick,
                frames,
                support,
                ..
            } => {
                if frames.is_some() {
                    return Err(CliError::Usage(
                        "--frames times the player; `bench clone` takes --quick only".into(),
                    ));
                }
                let defaults = crate::bench::CloneBenchOptions::default();
                Ok(Config::BenchClone(crate::bench::CloneBenchOptions {
                    quick,
                    support: support.unwrap_or(defaults.support),
                    ..defaults
                }))
            }
            Command::Bench {
                quick,
                frames,
                support,
                ..
            } => {
                if support.is_some() {
                    return Err(CliError::Usage(
                        "--support tunes `bench clone`; the player bench does not clone".into(),
                    ));
                }
                let mut options = if quick {
                    crate::bench::BenchOptions::quick()
                } else {
                    Default::default()
                };
                if let Some(n) = frames {
                    if n == 0 {
                        return Err(CliError::Usage("--frames 0: nothing to time".into()));
                    }
                    options.frames = n;
                }
                Ok(Config::Bench(options))
            }
            Command::Send {
                stream,
                to,
                looped,
                fps,
            } => {
                check_fps(fps)?;
                let to_addr =
                    player::parse_listen_addr(&to).map_err(|e| CliError::Usage(e.to_string()))?;
                let s = fap::read_fap_file(&stream)?;
                Ok(Config::Send {
                    stream: s,
                    path: stream,
                    to: to_addr,
                    fps,
                    looped,
                })
            }
            Command::Render {
                listen: Some(addr),
                idle,
                head,
                output,
                view,
                fps,
                frames,
                force,
                stream_args,
                ..
            } => {
                check_fps(fps)?;
                let dir =
                    output.ok_or_else(|| CliError::Usage("render --listen needs -o DIR".into()))?;
                check_frames_dir(&dir, force)?;
                if let Some(i) = idle {
                    if !(i.is_finite() && i >= 0.0) {
                        return Err(CliError::Usage(format!(
                            "--idle {i}: must be a non-negative number of seconds"
                        )));
                    }
                }
                let addr =
                    player::parse_listen_addr(&addr).map_err(|e| CliError::Usage(e.to_string()))?;
                let (width, height) = parse_size(&view.size)?;
                let background = parse_color(&view.background)?;
                let rig = super::clone_bar::load_rig(&rig_request(&head))?;
                let camera = camera_for(&rig, &view);
                let job = ListenJob {
                    rig,
                    width,
                    height,
                    camera,
                    background,
                    frames_dir: dir,
                    policy: masked_policy(&stream_args),
                    mirror_lips: stream_args.mirror_lips,
                    max_frames: frames,
                    idle: idle.map(std::time::Duration::from_secs_f64),
                    fps,
                };
                Ok(Config::Listen(Box::new(job), addr))
            }
            Command::Render {
                stream,
                head,
                output,
                video,
                view,
                fps,
                frames,
                start,
                force,
                stream_args,
                ..
            } => {
                if output.is_none() && video.is_none() {
                    return Err(CliError::Usage(
                        "render needs -o DIR (PNG frames) and/or --video OUT.mp4".into(),
                    ));
                }
                check_fps(fps)?;
                if frames == Some(0) {
                    return Err(CliError::Usage("--frames 0: nothing to render".into()));
                }
                if let Some(dir) = &output {
                    check_frames_dir(dir, force)?;
                }
                if let Some(v) = &video {
                    if v.exists() && !force {
                        return Err(CliError::Usage(format!(
                            "--video {}: the file exists; pass --force to replace it",
                            v.display()
                        )));
                    }
                    if !player::ffmpeg_available() {
                        return Err(CliError::Usage(format!(
                            "--video {}: ffmpeg is not on PATH (Debian: sudo apt-get install ffmpeg)",
                            v.display()
                        )));
                    }
                }
                let (width, height) = parse_size(&view.size)?;
                let background = parse_color(&view.background)?;
                let rig = super::clone_bar::load_rig(&rig_request(&head))?;
                let (timeline, schedule, rate, warnings) = match &stream {
                    Some(path) => {
                        let s = fap::read_fap_file(path)?;
                        if start >= s.frames.len().max(1) {
                            return Err(CliError::Usage(format!(
                                "--start {start}: {} has {} frames (0-based)",
                                path.display(),
                                s.frames.len()
                            )));
                        }
                        let mut warnings = s.warnings.clone();
                        if s.frames
                            .iter()
                            .any(|f| f.mask.is_set(1) || f.mask.is_set(2))
                        {
                            warnings.push(format!(
                                "{}: uses FAP 1 (viseme) or 2 (expression); these are decoded but not animated yet",
                                path.display()
                            ));
                        }
                        let tl = fap::Timeline::new(
                            &s,
                            masked_policy(&stream_args),
                            stream_args.mirror_lips,
                            None,
                        );
                        let schedule = player::frame_schedule(&tl, fps, start, frames);
                        let rate = fps.unwrap_or(tl.fps());
                        (Some(tl), schedule, rate, warnings)
                    }
                    None => (None, vec![0.0], fps.unwrap_or(25.0), Vec::new()),
                };
                let mut all_warnings = rig.warnings.clone();
                all_warnings.extend(warnings);
                let camera = camera_for(&rig, &view);
                let mut rig = rig;
                rig.warnings = all_warnings;
                Ok(Config::Render(Box::new(RenderJob {
                    rig,
                    timeline,
                    schedule,
                    fps: rate,
                    width,
                    height,
                    camera,
                    background,
                    frames_dir: output,
                    video,
                })))
            }
        }
    }
}

/// A FAT output: not an input, not an existing file without --force, and .json/.gltf/.glb.
fn check_fat_output(output: &Path, force: bool, head: &HeadArgs) -> Result<(), CliError> {
    check_output(output, force, head)?;
    let ext = output
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    if !matches!(ext.as_deref(), Some("json" | "gltf" | "glb")) {
        return Err(CliError::Usage(format!(
            "-o {}: expected OUT.json (faplay FAT JSON), OUT.gltf or OUT.glb (morph targets)",
            output.display()
        )));
    }
    Ok(())
}

fn check_fps(fps: Option<f32>) -> Result<(), CliError> {
    match fps {
        Some(f) if !(f.is_finite() && f > 0.0) => Err(CliError::Usage(format!(
            "--fps {f}: must be a positive number"
        ))),
        _ => Ok(()),
    }
}

/// A frames folder must be a folder, and hold no frames unless `--force`.
fn check_frames_dir(dir: &Path, force: bool) -> Result<(), CliError> {
    if dir.exists() && !dir.is_dir() {
        return Err(CliError::Usage(format!(
            "-o {}: not a folder",
            dir.display()
        )));
    }
    let n = player::existing_frames(dir);
    if n > 0 && !force {
        return Err(CliError::Usage(format!(
            "-o {}: the folder already holds {n} frames; pass --force to overwrite them",
            dir.display()
        )));
    }
    Ok(())
}

/// The camera a view asks for, framed on the rig's face.
pub fn camera_for(rig: &Rig, view: &ViewArgs) -> Camera {
    let mut camera = Camera::framing(&rig.head, Some(&rig.feature_points));
    let named = match view.view {
        args::ViewName::Front => View::Front,
        args::ViewName::ThreeQuarter => View::ThreeQuarter,
        args::ViewName::Profile => View::Profile,
    };
    camera.yaw_deg = view.yaw.unwrap_or(named.yaw_deg());
    camera.pitch_deg = view.pitch.unwrap_or(0.0);
    camera
}

/// `640x480` → (640, 480).
pub fn parse_size(s: &str) -> Result<(u32, u32), CliError> {
    let bad = || {
        CliError::Usage(format!(
            "--size {s:?}: expected WxH, e.g. 512x512 (1..=8192 each)"
        ))
    };
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if !(1..=8192).contains(&w) || !(1..=8192).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

/// `30343b` or `#30343B` → sRGB components in 0..1.
pub fn parse_color(s: &str) -> Result<[f32; 3], CliError> {
    let hex = s.trim().trim_start_matches('#');
    let bad = || {
        CliError::Usage(format!(
            "--background {s:?}: expected RRGGBB hex, e.g. 30343b"
        ))
    };
    if hex.len() != 6 || !hex.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(bad());
    }
    let c = |i: usize| {
        u8::from_str_radix(&hex[i..i + 2], 16)
            .map(|v| v as f32 / 255.0)
            .map_err(|_| bad())
    };
    Ok([c(0)?, c(2)?, c(4)?])
}

pub fn rig_request(h: &HeadArgs) -> RigRequest {
    let clone = crate::clone::CloneOptions {
        interpolator: match h.interp {
            args::Interp::Wu => crate::clone::Interpolator::Wu,
            args::Interp::Wendland => crate::clone::Interpolator::Wendland,
            args::Interp::Multiquadric => crate::clone::Interpolator::Multiquadric,
            args::Interp::Cubic => crate::clone::Interpolator::Cubic,
            args::Interp::Bspline => crate::clone::Interpolator::Bspline,
        },
        distance: match h.distance {
            args::DistanceArg::Euclidean => crate::clone::Distance::Euclidean,
            args::DistanceArg::Surface => crate::clone::Distance::Surface,
        },
        support: h.support,
        motion: crate::clone::Motion::Difference,
    };
    RigRequest {
        source: h.source.clone(),
        source_fp: h.source_fp.clone(),
        clone,
        head: h.head.clone(),
        feature_points: h.fp.clone(),
        fat: h.fat.clone(),
        variant: match h.xface {
            args::Variant::Crystal => XfaceVariant::Crystal,
            args::Variant::Xface10 => XfaceVariant::Xface10,
        },
    }
}

pub fn masked_policy(s: &StreamArgs) -> MaskedPolicy {
    match s.masked {
        args::Masked::Hold => MaskedPolicy::Hold,
        args::Masked::Zero => MaskedPolicy::Zero,
    }
}

/// Never overwrite the input head, nor an existing file without `--force`.
fn check_output(output: &Path, force: bool, head: &HeadArgs) -> Result<(), CliError> {
    let same = |p: &Option<PathBuf>| {
        p.as_ref().is_some_and(|p| {
            p == output
                || (std::fs::canonicalize(p).ok().is_some()
                    && std::fs::canonicalize(p).ok() == std::fs::canonicalize(output).ok())
        })
    };
    if same(&head.head) || same(&head.fp) || same(&head.fat) {
        return Err(CliError::Usage(format!(
            "-o {}: refusing to overwrite an input file",
            output.display()
        )));
    }
    if output.exists() && !force {
        return Err(CliError::Usage(format!(
            "-o {}: the file exists; pass --force to replace it",
            output.display()
        )));
    }
    Ok(())
}

/// `3=500,open_jaw=200, 19 = -30` → (FAP number, value in its FAPU).
pub fn parse_fap_list(list: &str) -> Result<Vec<(u8, f32)>, CliError> {
    let mut out = Vec::new();
    for item in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let bad = |why: String| CliError::Usage(format!("--fap {item:?}: {why}"));
        let (k, v) = item
            .split_once('=')
            .ok_or_else(|| bad("expected FAP=VALUE".into()))?;
        let info = mpeg4::fap_by_name(k).ok_or_else(|| {
            bad(format!(
                "{:?} is no MPEG-4 FAP name or number 1..=68",
                k.trim()
            ))
        })?;
        if info.number <= 2 {
            return Err(bad(
                "FAPs 1 (viseme) and 2 (expression) take several values; use a .fap stream".into(),
            ));
        }
        let value: f32 = v
            .trim()
            .parse()
            .map_err(|_| bad(format!("{:?} is not a number", v.trim())))?;
        if !value.is_finite() {
            return Err(bad("the value must be finite".into()));
        }
        out.push((info.number, value));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_and_colours_parse_or_say_what_they_expect() {
        assert_eq!(parse_size("640x480").unwrap(), (640, 480));
        assert!(
            parse_size("0x10").is_err() && parse_size("10").is_err() && parse_size("ax3").is_err()
        );
        assert_eq!(parse_color("#ff0080").unwrap(), [1.0, 0.0, 128.0 / 255.0]);
        assert!(parse_color("fff").is_err() && parse_color("zzzzzz").is_err());
    }

    #[test]
    fn fap_lists_take_numbers_and_names() {
        assert_eq!(
            parse_fap_list("3=500, open_jaw=200,19=-30").unwrap(),
            vec![(3, 500.0), (3, 200.0), (19, -30.0)]
        );
        for bad in ["3", "99=1", "smile=1", "3=x", "1=4", "3=inf"] {
            assert!(parse_fap_list(bad).is_err(), "{bad}");
        }
    }
}
