//! `wcsph run`: validates the scene, starts the processes the scene needs and
//! supervises them. Ctrl-C stops them cleanly; a process that fails is named
//! with the last lines of its error output, and the others are stopped.

use std::collections::VecDeque;
use std::io::{BufRead, BufReader};
use std::os::unix::process::CommandExt;
use std::path::PathBuf;
use std::process::{Child, Command, ExitCode, Stdio};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use common::services::{self, PREFIX_ENV, ServicePrefix};

use crate::cli::{RendererChoice, RunArgs};
use crate::roles::{EXIT_INTERRUPTED, load};

/// Lines of a failed process's error output to show.
const TAIL_LINES: usize = 20;
/// How long a process may take to stop after Ctrl-C before it is killed.
const STOP_GRACE: Duration = Duration::from_secs(5);

enum Event {
    Exited(&'static str, std::io::Result<std::process::ExitStatus>),
    Interrupt,
}

/// Default scene: `scenes/default.toml` here, else beside the sources.
fn default_scene() -> PathBuf {
    let here = PathBuf::from("scenes/default.toml");
    if here.is_file() {
        return here;
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml")
}

struct Supervised {
    name: &'static str,
    pid: u32,
    tail: Arc<Mutex<VecDeque<String>>>,
}

/// This binary with `args` (a role of the run).
fn this_binary(args: Vec<String>) -> std::io::Result<Command> {
    let mut c = Command::new(std::env::current_exe()?);
    c.args(args);
    Ok(c)
}

/// Starts `command` as a child whose stderr is forwarded and remembered.
fn spawn(
    name: &'static str,
    command: std::io::Result<Command>,
    prefix: &ServicePrefix,
    events: &mpsc::Sender<Event>,
) -> std::io::Result<Supervised> {
    let mut command = command?;
    // SAFETY: prctl(2) in the child between fork and exec, async-signal-safe. A
    // launcher killed outright (SIGKILL) then still stops its processes: each gets
    // SIGINT, as from Ctrl-C, and stops cleanly after its current step.
    unsafe {
        command.pre_exec(|| {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGINT);
            Ok(())
        });
    }
    let mut child: Child = command
        .env(PREFIX_ENV, prefix.as_str())
        .stdin(Stdio::null())
        .stdout(Stdio::inherit())
        .stderr(Stdio::piped())
        .spawn()?;
    let pid = child.id();
    let tail = Arc::new(Mutex::new(VecDeque::with_capacity(TAIL_LINES)));
    let stderr = child.stderr.take().expect("piped stderr");
    let tail_writer = tail.clone();
    let reader = std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            eprintln!("[{name}] {line}");
            let mut t = tail_writer.lock().expect("tail lock");
            if t.len() == TAIL_LINES {
                t.pop_front();
            }
            t.push_back(line);
        }
    });
    let events = events.clone();
    std::thread::spawn(move || {
        let status = child.wait();
        let _ = reader.join(); // all of its error output is in the tail
        let _ = events.send(Event::Exited(name, status));
    });
    Ok(Supervised { name, pid, tail })
}

/// `proc ROLE --scene SCENE --set K=V ...`: what every role is started with.
fn role_args(role: &str, scene: &std::path::Path, set: &[String]) -> Vec<String> {
    let mut out = vec![
        "proc".into(),
        role.into(),
        "--scene".into(),
        scene.display().to_string(),
    ];
    for s in set {
        out.extend(["--set".into(), s.clone()]);
    }
    out
}

fn signal(pid: u32, sig: i32) {
    // SAFETY: kill(2) with a pid we started; at worst it fails with ESRCH.
    unsafe {
        libc::kill(pid as libc::pid_t, sig);
    }
}

/// `wcsph resume DIR`: the run that wrote DIR's checkpoint, continued.
pub fn resume(args: crate::cli::ResumeArgs) -> ExitCode {
    let info = match solver::checkpoint::CheckpointInfo::read(&args.dir) {
        Ok(i) => i,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(crate::roles::EXIT_BAD_INPUT);
        }
    };
    match std::fs::read_to_string(&info.scene) {
        Ok(text) if solver::checkpoint::text_hash(&text) == info.scene_hash => {}
        Ok(_) => {
            eprintln!(
                "error: {} changed since the checkpoint in {} was written; a resumed run must use the same scene (run it again from the start)",
                info.scene.display(),
                args.dir.display()
            );
            return ExitCode::from(crate::roles::EXIT_BAD_INPUT);
        }
        Err(e) => {
            eprintln!(
                "error: the checkpoint's scene {}: {e}",
                info.scene.display()
            );
            return ExitCode::from(crate::roles::EXIT_BAD_INPUT);
        }
    }
    run(RunArgs {
        scene: Some(info.scene),
        renderer: args.renderer,
        view: args.view,
        export: Some(args.dir),
        video: None,
        common: crate::cli::SceneArgs {
            set: info.set,
            threads: args.threads,
        },
        quiet: args.quiet,
        rigid_in_process: false,
        run_id: None,
        checkpoint_every: Some(info.every),
        resume: true,
    })
}

pub fn run(args: RunArgs) -> ExitCode {
    let scene_path = args.scene.clone().unwrap_or_else(default_scene);
    let scene = match load(&scene_path, &args.common) {
        Ok(s) => s,
        Err(code) => return code,
    };
    // Output folders that cannot be written fail now, before any process starts.
    let headless_out = renderer_out(&args).or_else(|| frames_after_run_out(&args));
    for (dir, what) in [
        (args.export.as_deref(), "export"),
        (headless_out.as_deref(), "frame"),
    ] {
        if let Some(dir) = dir
            && let Err(e) = solver::export::check_writable(dir, what)
        {
            eprintln!("error: {e}");
            return ExitCode::from(crate::roles::EXIT_BAD_INPUT);
        }
    }
    // A video that cannot be made fails now, not after the run.
    if let Some(video) = &args.video {
        if args.export.is_none() {
            eprintln!(
                "error: --video: the video is played from the run's export: add --export DIR"
            );
            return ExitCode::from(crate::roles::EXIT_BAD_INPUT);
        }
        if let Err(e) = renderer::video::check(video) {
            eprintln!("error: --video: {e}");
            return ExitCode::from(crate::roles::EXIT_BAD_INPUT);
        }
    }
    // A checkpoint that cannot be resumed fails now, before any process starts.
    if args.resume
        && let Some(dir) = &args.export
    {
        let checked = solver::checkpoint::State::read(dir).and_then(|state| {
            if scene.body.is_empty() {
                Ok(())
            } else {
                solver::checkpoint::read_rigid(dir, state.step).map(|_| ())
            }
        });
        if let Err(e) = checked {
            eprintln!("error: {e}");
            return ExitCode::from(crate::roles::EXIT_BAD_INPUT);
        }
    }
    // Shared memory that crashed runs left behind would otherwise linger.
    services::remove_dead_nodes();
    let prefix = match args.run_id.as_deref().map(ServicePrefix::new).transpose() {
        Ok(p) => p.unwrap_or_else(ServicePrefix::unique),
        Err(e) => {
            eprintln!("error: --run-id: {e}");
            return ExitCode::from(crate::roles::EXIT_BAD_INPUT);
        }
    };
    if !args.quiet {
        eprintln!("run {prefix}: attach another renderer with `wcsph render --prefix {prefix}`");
    }
    let with_rigid = !scene.body.is_empty() && !args.rigid_in_process;
    let (tx, rx) = mpsc::channel();
    {
        let tx = tx.clone();
        if let Err(e) = ctrlc::set_handler(move || {
            let _ = tx.send(Event::Interrupt);
        }) {
            eprintln!("warning: cannot install the Ctrl-C handler: {e}");
        }
    }
    let mut solver_args = role_args("solver", &scene_path, &args.common.set);
    if let Some(n) = args.common.threads {
        solver_args.extend(["--threads".into(), n.to_string()]);
    }
    if let Some(dir) = &args.export {
        solver_args.extend(["--export".into(), dir.display().to_string()]);
    }
    if args.quiet {
        solver_args.push("--quiet".into());
    }
    if args.rigid_in_process {
        solver_args.push("--rigid-in-process".into());
    }
    if let Some(k) = args.checkpoint_every {
        if args.export.is_none() {
            eprintln!(
                "error: --checkpoint-every: checkpoints are written into the export folder: add --export DIR"
            );
            return ExitCode::from(crate::roles::EXIT_BAD_INPUT);
        }
        solver_args.extend(["--checkpoint-every".into(), k.to_string()]);
    }
    if args.resume {
        solver_args.push("--resume".into());
    }
    let mut running = Vec::new();
    match spawn("solver", this_binary(solver_args), &prefix, &tx) {
        Ok(s) => running.push(s),
        Err(e) => {
            eprintln!("error: cannot start the fluid process: {e}");
            return ExitCode::FAILURE;
        }
    }
    if with_rigid {
        let mut rigid_args = role_args("rigid", &scene_path, &args.common.set);
        if let (Some(dir), Some(_)) = (&args.export, args.checkpoint_every) {
            rigid_args.extend(["--checkpoint-dir".into(), dir.display().to_string()]);
            if args.resume {
                rigid_args.push("--resume".into());
            }
        }
        match spawn("rigid", this_binary(rigid_args), &prefix, &tx) {
            Ok(s) => running.push(s),
            Err(e) => {
                eprintln!("error: cannot start the rigid process: {e}");
                for p in &running {
                    signal(p.pid, libc::SIGINT);
                }
                return ExitCode::FAILURE;
            }
        }
    }

    if let Some(command) = renderer_command(&args) {
        // A renderer that cannot start costs the run nothing: it goes on.
        match spawn(RENDERER, command, &prefix, &tx) {
            Ok(s) => running.push(s),
            Err(e) => eprintln!("warning: cannot start the renderer: {e}; the simulation goes on"),
        }
    }

    let mut interrupted = false;
    let mut failure: Option<String> = None;
    let mut renderer_failure: Option<String> = None;
    while !running.is_empty() {
        let event = if interrupted {
            match rx.recv_timeout(STOP_GRACE) {
                Ok(e) => e,
                Err(_) => {
                    for p in &running {
                        eprintln!(
                            "error: the {} process did not stop within {STOP_GRACE:?}; killing it",
                            p.name
                        );
                        signal(p.pid, libc::SIGKILL);
                    }
                    continue;
                }
            }
        } else {
            match rx.recv() {
                Ok(e) => e,
                Err(_) => break,
            }
        };
        match event {
            Event::Interrupt => {
                if !interrupted {
                    interrupted = true;
                    for p in &running {
                        signal(p.pid, libc::SIGINT);
                    }
                }
            }
            Event::Exited(name, status) => {
                let Some(pos) = running.iter().position(|p| p.name == name) else {
                    continue;
                };
                let p = running.remove(pos);
                let ok = match &status {
                    Ok(s) => {
                        s.success() || (interrupted && s.code() == Some(EXIT_INTERRUPTED as i32))
                    }
                    Err(_) => false,
                };
                if name == RENDERER {
                    // The renderer may be closed (or fail) without stopping the run.
                    if !ok && !interrupted {
                        let how = status.as_ref().map(|s| describe(*s)).unwrap_or_default();
                        eprintln!(
                            "warning: the renderer {how}; the simulation goes on{}",
                            tail_text(&p)
                        );
                        renderer_failure = Some(how);
                    }
                    continue;
                }
                if running.len() == 1 && running[0].name == RENDERER && !interrupted && ok {
                    eprintln!("the simulation has finished; waiting for the renderer to close");
                }
                if !ok && failure.is_none() {
                    let how = match status {
                        Ok(s) => describe(s),
                        Err(e) => format!("could not be waited for: {e}"),
                    };
                    let tail: Vec<String> =
                        p.tail.lock().expect("tail lock").iter().cloned().collect();
                    let mut msg = format!("the {name} process {how}");
                    if !tail.is_empty() {
                        msg.push_str(&format!(
                            "; its last error output:\n  {}",
                            tail.join("\n  ")
                        ));
                    }
                    failure = Some(msg);
                    for other in &running {
                        signal(other.pid, libc::SIGINT);
                    }
                    interrupted = true;
                }
            }
        }
    }
    // A process that was killed leaves its shared memory; remove it now.
    services::remove_dead_nodes();
    // Below the solver's summary, in its format.
    if let Some(how) = renderer_failure {
        eprintln!(
            "renderer       {how} during the run (its warning above has its last error output)"
        );
    }
    if let Some(msg) = failure {
        eprintln!("error: {msg}");
        return ExitCode::FAILURE;
    }
    if interrupted {
        return ExitCode::from(EXIT_INTERRUPTED);
    }
    if let (Some(video), Some(dir)) = (&args.video, &args.export) {
        crate::play::video_of_run(
            dir,
            video,
            frames_after_run_out(&args).as_deref(),
            args.view.size,
            scene.output.fps,
            args.quiet,
        );
    }
    ExitCode::SUCCESS
}

/// The name the renderer runs under.
const RENDERER: &str = "renderer";

fn tail_text(p: &Supervised) -> String {
    let tail: Vec<String> = p.tail.lock().expect("tail lock").iter().cloned().collect();
    if tail.is_empty() {
        String::new()
    } else {
        format!("; its last error output:\n  {}", tail.join("\n  "))
    }
}

/// Whether a window can open here: a display server is named.
pub(crate) fn display_exists() -> bool {
    ["DISPLAY", "WAYLAND_DISPLAY"]
        .iter()
        .any(|v| std::env::var_os(v).is_some_and(|s| !s.is_empty()))
}

/// Whether `auto` leaves the drawing to the video made after the run: without a
/// display, a run with an export and a video draws its frames from the export
/// once it has finished (a live headless renderer would share the CPU with
/// the solver; measured in README).
fn frames_after_run(args: &RunArgs) -> bool {
    args.renderer == RendererChoice::Auto
        && !display_exists()
        && args.video.is_some()
        && args.export.is_some()
}

/// Whether the run's renderer is the headless one.
fn headless_renderer(args: &RunArgs) -> bool {
    match args.renderer {
        RendererChoice::Auto => !display_exists() && !frames_after_run(args),
        RendererChoice::Headless => true,
        _ => false,
    }
}

/// Where the PNG frames drawn after the run go: the frame folder a headless
/// renderer would have used.
fn frames_after_run_out(args: &RunArgs) -> Option<PathBuf> {
    frames_after_run(args).then(|| frame_folder(args))
}

/// The folder for PNG frames: --out, else FRAMES under the export, else out/frames.
fn frame_folder(args: &RunArgs) -> PathBuf {
    args.view.out.clone().unwrap_or_else(|| {
        args.export
            .as_ref()
            .map(|e| e.join("frames"))
            .unwrap_or_else(|| PathBuf::from("out/frames"))
    })
}

/// The headless renderer's frame folder, when the run has one.
fn renderer_out(args: &RunArgs) -> Option<PathBuf> {
    headless_renderer(args).then(|| frame_folder(args))
}

/// The renderer process the run asks for, if any.
fn renderer_command(args: &RunArgs) -> Option<std::io::Result<Command>> {
    if frames_after_run(args) {
        return None;
    }
    let headless = match &args.renderer {
        RendererChoice::None => return None,
        RendererChoice::Command(line) => {
            let mut c = Command::new("sh");
            c.args(["-c", line]);
            return Some(Ok(c));
        }
        _ => headless_renderer(args),
    };
    let mut a = vec!["render".to_string()];
    let mut command = this_binary(Vec::new());
    if let Some(out) = headless.then(|| renderer_out(args)).flatten() {
        a.push("--headless".into());
        a.extend(["--out".into(), out.display().to_string()]);
    }
    if let Some((w, h)) = args.view.size {
        a.extend(["--size".into(), format!("{w}x{h}")]);
    }
    if let Some(n) = args.view.frames {
        a.extend(["--frames".into(), n.to_string()]);
    }
    if let Some(v) = &args.view.view {
        a.extend(["--view".into(), v.clone()]);
    }
    if let Ok(c) = command.as_mut() {
        c.args(a);
    }
    Some(command)
}

fn describe(status: std::process::ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exited with code {c}"),
        (None, Some(s)) => format!("was killed by signal {s}"),
        _ => "ended abnormally".into(),
    }
}
