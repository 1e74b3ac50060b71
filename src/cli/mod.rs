//! The command line: raw clap arguments, a validated configuration, one runner per command.
mod args;
mod clone_bar;
mod config;
mod error;
mod run_info;
mod run_pose;

pub use args::Cli;
pub use config::{Config, parse_fap_list};
pub use error::CliError;
pub use run_info::{describe_head, describe_stream};
pub use run_pose::run_pose;

/// Prints the socket load table; a failed requirement is an error after the table.
fn bench_socket_load(options: &crate::bench::LoadOptions) -> Result<(), CliError> {
    let report = crate::bench::socket_load(options)?;
    println!("{report}");
    let failed = report.failures().len();
    if failed > 0 {
        return Err(crate::bench::BenchError::SocketLoad(failed).into());
    }
    Ok(())
}

/// Runs a validated configuration; warnings go to `warn`.
pub fn run(config: Config, warn: &mut dyn FnMut(&str)) -> Result<(), CliError> {
    match config {
        Config::InfoStream { path, stream } => print!("{}", describe_stream(&path, &stream)),
        Config::InfoHead { path, rig, head } => {
            // A head that loads but cannot animate still reports what its loading repaired.
            let warnings = match (&rig, &head) {
                (Ok(r), _) => &r.warnings,
                (Err(_), Some(h)) => &h.warnings,
                (Err(_), None) => &Vec::new(),
            };
            warnings.iter().for_each(|w| warn(w));
            let bare = head.as_ref().map(|h| &h.head);
            print!("{}", describe_head(path.as_deref(), &rig, bare))
        }
        Config::Pose {
            rig,
            values,
            label,
            output,
        } => {
            rig.warnings.iter().for_each(|w| warn(w));
            run_pose(&rig, &values, &output)?;
            eprintln!("wrote {} ({label})", output.display());
        }
        Config::Listen(job, addr) => {
            job.rig.warnings.iter().for_each(|w| warn(w));
            let gpu = crate::gpu::Gpu::headless()?;
            let mut server = crate::player::SocketServer::bind(addr, Default::default())?;
            eprintln!(
                "listening on {} (Ctrl-C to stop); recording to {}/",
                server.local_addr(),
                job.frames_dir.display()
            );
            let stop = crate::player::interrupt_flag();
            let r = crate::player::render_listen(&gpu, &job, &mut server, &stop)?;
            eprintln!(
                "recorded {} frames ({} received from {} clients); stopped by {}",
                r.frames, r.received, r.clients, r.stopped_by
            );
        }
        Config::Clone { rig, output } => {
            rig.warnings.iter().for_each(|w| warn(w));
            let gltf = output
                .extension()
                .is_some_and(|e| !e.eq_ignore_ascii_case("json"));
            if gltf {
                crate::fat::write_gltf(&output, &rig.fat, &rig.head, &rig.feature_points)
            } else {
                crate::fat::write_fat_json(&output, &rig.fat, &rig.head)
            }
            .map_err(|source| CliError::Write {
                file: output.display().to_string(),
                source,
            })?;
            eprintln!(
                "wrote {}: {} FAPs, {} vertex entries, {} transforms for {}",
                output.display(),
                rig.fat.faps().len(),
                rig.fat.entry_count(),
                rig.fat.transforms.len(),
                rig.head.source
            );
        }
        Config::Play(mut job, addr) => {
            job.rig.warnings.iter().for_each(|w| warn(w));
            if let Some((addr, policy, mirror_lips)) = addr {
                let server = crate::player::SocketServer::bind(addr, Default::default())?;
                eprintln!("listening on {}", server.local_addr());
                let state = crate::player::FaceState::new(policy);
                job.live = Some(crate::player::LiveInput {
                    server,
                    state,
                    mirror_lips,
                });
            }
            crate::player::play_window(*job)?;
        }
        Config::BenchClone(options) => {
            let report = crate::bench::run_clone_bench(&options)?;
            println!("{report}");
        }
        Config::Bench(options) => {
            let gpu = crate::gpu::Gpu::headless()?;
            let report = crate::bench::run_bench(&gpu, &options)?;
            println!("{report}");
            let live = crate::bench::bench_socket(&gpu, options.frames.max(20), options.size)?;
            println!("{live}");
            bench_socket_load(&crate::bench::LoadOptions {
                duration: options.socket_load,
                ..Default::default()
            })?;
        }
        Config::BenchSocketLoad(options) => bench_socket_load(&options)?,
        Config::Send {
            stream,
            path,
            to,
            fps,
            looped,
        } => {
            let stop = crate::player::interrupt_flag();
            let r = crate::player::send_stream(&stream, to, fps, looped, &stop)?;
            for line in &r.replies {
                warn(&format!("{to}: {line}"));
            }
            eprintln!("sent {} frames of {} to {to}", r.frames, path.display());
        }
        Config::Render(job) => {
            job.rig.warnings.iter().for_each(|w| warn(w));
            let gpu = crate::gpu::Gpu::headless()?;
            let n = crate::player::render_offscreen(&gpu, &job)?;
            let to: Vec<String> = job
                .frames_dir
                .iter()
                .map(|d| format!("{}/", d.display()))
                .chain(job.video.iter().map(|v| v.display().to_string()))
                .collect();
            eprintln!(
                "rendered {n} frames at {} fps, {}x{}, on {} → {}",
                job.fps,
                job.width,
                job.height,
                gpu.adapter_name(),
                to.join(" and ")
            );
        }
    }
    Ok(())
}
