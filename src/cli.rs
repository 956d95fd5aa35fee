//! Command-line interface.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// Weakly compressible SPH fluid simulation.
///
/// With no command, runs the default scene and exports frames to ./out.
#[derive(Debug, Parser)]
#[command(name = "wcsph", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scene: start and supervise the processes it needs.
    Run(RunArgs),
    /// Parse and validate a scene, and print what it would simulate.
    Check(CheckArgs),
    /// Benchmark the solver on the dam break at several sizes.
    Bench(BenchArgs),
    /// Internal: run one role of a run as this process.
    #[command(subcommand, hide = true)]
    Proc(Proc),
}

impl Default for Command {
    fn default() -> Self {
        Command::Run(RunArgs {
            scene: None,
            renderer: RendererChoice::None,
            export: Some(PathBuf::from("out")),
            common: SceneArgs::default(),
            quiet: false,
            rigid_in_process: false,
        })
    }
}

/// Options every command that reads a scene shares.
#[derive(Debug, Clone, Default, Args)]
pub struct SceneArgs {
    /// Override a scene value, e.g. `--set physics.c0_factor=20` or `--set fluid.0.max=[1,2,1]`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Worker threads for the solver (default: all cores).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ValueEnum)]
pub enum RendererChoice {
    /// No renderer: simulate (and export) only.
    #[default]
    None,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// Scene file (TOML). Default: scenes/default.toml.
    pub scene: Option<PathBuf>,
    /// Which renderer to start.
    #[arg(long, value_enum, default_value_t = RendererChoice::None)]
    pub renderer: RendererChoice,
    /// Write one PLY per output frame and frames.csv into DIR.
    #[arg(long, value_name = "DIR")]
    pub export: Option<PathBuf>,
    #[command(flatten)]
    pub common: SceneArgs,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
    /// Testing: step the bodies inside the fluid process instead of a rigid process.
    #[arg(long, hide = true)]
    pub rigid_in_process: bool,
}

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    #[command(flatten)]
    pub common: SceneArgs,
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Target fluid particle counts.
    #[arg(long, value_delimiter = ',', default_values_t = [15_000usize, 60_000, 240_000])]
    pub sizes: Vec<usize>,
    /// Thread counts to measure.
    #[arg(long, value_delimiter = ',', default_values_t = [1usize, 2])]
    pub threads: Vec<usize>,
    /// Measured steps per size (after warm-up).
    #[arg(long, default_value_t = 40)]
    pub steps: u64,
    /// Runs per configuration; the fastest is reported (the machine may be shared).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u16).range(1..))]
    pub repeat: u16,
    /// Boundary pressure treatment of the dam break: `extrapolated` (default) or `akinci`.
    #[arg(long, default_value = "extrapolated", value_parser = ["extrapolated", "akinci"])]
    pub boundary_pressure: String,
    /// Instead, benchmark the coupling: the dam break of about N particles with one
    /// free box, coupled across processes and in one process, and the exchange's round trip.
    #[arg(long, value_name = "N")]
    pub coupling: Option<usize>,
}

#[derive(Debug, Subcommand)]
pub enum Proc {
    /// The fluid process.
    Solver(SolverArgs),
    /// The rigid-body process.
    Rigid(RigidArgs),
}

#[derive(Debug, Args)]
pub struct RigidArgs {
    #[arg(long)]
    pub scene: PathBuf,
    #[command(flatten)]
    pub common: SceneArgs,
    /// iceoryx2 service prefix (`wcsph/<run id>`); default: from WCSPH_SERVICE_PREFIX.
    #[arg(long)]
    pub prefix: Option<String>,
}

#[derive(Debug, Args)]
pub struct SolverArgs {
    #[arg(long)]
    pub scene: PathBuf,
    #[command(flatten)]
    pub common: SceneArgs,
    #[arg(long)]
    pub export: Option<PathBuf>,
    /// iceoryx2 service prefix (`wcsph/<run id>`); default: from WCSPH_SERVICE_PREFIX, else no publishing.
    #[arg(long)]
    pub prefix: Option<String>,
    #[arg(long)]
    pub quiet: bool,
    /// Step the scene's bodies in this process instead of coupling to the rigid process.
    #[arg(long)]
    pub rigid_in_process: bool,
}
