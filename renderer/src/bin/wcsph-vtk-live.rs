//! `wcsph-vtk-live --out DIR`: a second consumer of a run, deliberately unlike
//! the renderer, written against `common` alone (no GPU, no renderer code). It
//! subscribes to the fluid frames and writes each one it receives as a VTK
//! PolyData file (`DIR/fluid_NNNNN.vtp`: points with velocity, density and
//! pressure), and keeps `DIR/fluid.pvd` listing them with their times, so that
//! ParaView can open the series while the run goes on.
//!
//! Start it with a run: `wcsph run SCENE --renderer 'wcsph-vtk-live --out DIR'`
//! (it reads the run's prefix from WCSPH_SERVICE_PREFIX), or attach it to a
//! named run with `--prefix wcsph/<run id>`.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use common::messages::FluidParticle;
use common::services::{self, PREFIX_ENV, ServicePrefix};

struct Args {
    out: PathBuf,
    prefix: ServicePrefix,
    wait: Duration,
}

fn parse_args() -> Result<Args, String> {
    let usage = "usage: wcsph-vtk-live --out DIR [--prefix wcsph/<run id>] [--wait SECONDS]";
    let mut out = None;
    let mut prefix = std::env::var(PREFIX_ENV).ok();
    let mut wait = 30.0;
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = || it.next().ok_or(format!("{a} needs a value; {usage}"));
        match a.as_str() {
            "--out" => out = Some(PathBuf::from(value()?)),
            "--prefix" => prefix = Some(value()?),
            "--wait" => {
                wait = value()?
                    .parse()
                    .map_err(|_| format!("--wait takes seconds; {usage}"))?
            }
            "-h" | "--help" => return Err(usage.to_string()),
            other => return Err(format!("unknown argument `{other}`; {usage}")),
        }
    }
    let out = out.ok_or(format!("--out is required; {usage}"))?;
    let prefix = prefix.ok_or(format!(
        "no run to attach to: set {PREFIX_ENV} or give --prefix; {usage}"
    ))?;
    Ok(Args {
        out,
        prefix: ServicePrefix::from_env_value(&prefix)?,
        wait: Duration::from_secs_f64(wait),
    })
}

/// Writes `bytes` to `path` through a temporary file and a rename.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// One frame as VTK XML PolyData, the arrays appended raw (little-endian,
/// each preceded by its byte count as UInt32).
fn vtp(particles: &[FluidParticle], t: f64) -> Vec<u8> {
    let n = particles.len();
    let arrays: [(&str, usize); 6] = [
        ("Points", 3),
        ("velocity", 3),
        ("rho", 1),
        ("p", 1),
        ("connectivity", 1),
        ("offsets", 1),
    ];
    let mut offsets = Vec::new();
    let mut at = 0usize;
    for (_, comps) in arrays {
        offsets.push(at);
        at += 4 + 4 * comps * n;
    }
    let mut x = format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt32\">\n\
         <PolyData>\n<FieldData><DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{t}</DataArray></FieldData>\n\
         <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\">\n"
    );
    x += &format!(
        "<Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{}\"/></Points>\n",
        offsets[0]
    );
    x += &format!(
        "<PointData Vectors=\"velocity\" Scalars=\"rho\">\n\
         <DataArray type=\"Float32\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{}\"/>\n\
         <DataArray type=\"Float32\" Name=\"rho\" format=\"appended\" offset=\"{}\"/>\n\
         <DataArray type=\"Float32\" Name=\"p\" format=\"appended\" offset=\"{}\"/>\n</PointData>\n",
        offsets[1], offsets[2], offsets[3]
    );
    x += &format!(
        "<Verts>\n<DataArray type=\"Int32\" Name=\"connectivity\" format=\"appended\" offset=\"{}\"/>\n\
         <DataArray type=\"Int32\" Name=\"offsets\" format=\"appended\" offset=\"{}\"/>\n</Verts>\n",
        offsets[4], offsets[5]
    );
    x += "</Piece>\n</PolyData>\n<AppendedData encoding=\"raw\">\n_";
    let mut b = x.into_bytes();
    let mut block = |values: &mut dyn Iterator<Item = [u8; 4]>, count: usize| {
        b.extend_from_slice(&((4 * count) as u32).to_le_bytes());
        for v in values {
            b.extend_from_slice(&v);
        }
    };
    let f = |v: f32| v.to_le_bytes();
    block(&mut particles.iter().flat_map(|p| p.x.map(f)), 3 * n);
    block(&mut particles.iter().flat_map(|p| p.v.map(f)), 3 * n);
    block(&mut particles.iter().map(|p| f(p.rho)), n);
    block(&mut particles.iter().map(|p| f(p.p)), n);
    block(&mut (0..n as i32).map(i32::to_le_bytes), n);
    block(&mut (1..=n as i32).map(i32::to_le_bytes), n);
    b.extend_from_slice(b"\n</AppendedData>\n</VTKFile>\n");
    b
}

/// The ParaView collection listing every frame written so far.
fn pvd(entries: &[(f64, String)]) -> Vec<u8> {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n",
    );
    for (t, file) in entries {
        s += &format!("<DataSet timestep=\"{t}\" part=\"0\" file=\"{file}\"/>\n");
    }
    s += "</Collection>\n</VTKFile>\n";
    s.into_bytes()
}

fn run(args: &Args) -> Result<usize, String> {
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    let node = services::node()?;
    let frames = services::open_fluid_frames(&node, &args.prefix)?;
    let subscriber = frames
        .subscriber_builder()
        .create()
        .map_err(|e| format!("iceoryx2: cannot subscribe to the frames: {e:?}"))?;
    let start = Instant::now();
    let mut seen_publisher = false;
    let mut entries: Vec<(f64, String)> = Vec::new();
    loop {
        let mut newest = None;
        while let Some(s) = subscriber
            .receive()
            .map_err(|e| format!("iceoryx2: cannot receive a frame: {e:?}"))?
        {
            newest = Some(s);
        }
        if let Some(s) = newest {
            let h = *s.user_header();
            if h.count != s.payload().len() as u64 {
                return Err(format!(
                    "malformed frame {}: header says {} particles, payload has {}",
                    h.frame,
                    h.count,
                    s.payload().len()
                ));
            }
            let name = format!("fluid_{:05}.vtp", h.frame);
            write_atomic(&args.out.join(&name), &vtp(s.payload(), h.t))?;
            entries.push((h.t, name));
            write_atomic(&args.out.join("fluid.pvd"), &pvd(&entries))?;
            continue;
        }
        let publishers = services::frame_publishers(&frames);
        if publishers > 0 {
            seen_publisher = true;
        } else if seen_publisher || !entries.is_empty() {
            return Ok(entries.len());
        } else if start.elapsed() > args.wait {
            return Err(format!(
                "no run on {} after {:?}",
                args.prefix.fluid_frames(),
                args.wait
            ));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn main() -> ExitCode {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    match run(&args) {
        Ok(n) => {
            let _ = writeln!(
                std::io::stdout(),
                "wcsph-vtk-live: {n} frames in {}",
                args.out.join("fluid.pvd").display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
