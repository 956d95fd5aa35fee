//! A full disk during export: the export folder is a 256 KiB tmpfs
//! (in a user and mount namespace, `unshare -rm`), which fills after a few
//! frames of the dam break. The run stops with an error that says the disk is
//! full, and every frame frames.csv lists is complete: a PLY whose header's
//! vertex count matches its size.

use std::process::Command;

use wcsph_tests::{root, temp_dir, wcsph_bin};

/// Vertex count and payload size of a binary PLY of float32 x y z vx vy vz rho p.
fn ply_is_complete(bytes: &[u8]) -> Result<usize, String> {
    let end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .ok_or("no end_header")?
        + 11;
    let header = std::str::from_utf8(&bytes[..end]).map_err(|e| e.to_string())?;
    let n: usize = header
        .lines()
        .find_map(|l| l.strip_prefix("element vertex "))
        .ok_or("no vertex count")?
        .trim()
        .parse()
        .map_err(|e| format!("{e}"))?;
    if bytes.len() - end != 32 * n {
        return Err(format!(
            "{} payload bytes for {n} vertices",
            bytes.len() - end
        ));
    }
    Ok(n)
}

#[test]
fn a_full_disk_stops_the_export_with_a_clear_error_and_intact_frames() {
    let dir = temp_dir("full-disk");
    let mount = dir.join("tmpfs");
    let copy = dir.join("copy");
    std::fs::create_dir_all(&mount).unwrap();
    let script = format!(
        "mount -t tmpfs -o size=256k wcsph-full {m} || exit 90\n\
         {bin} run {scene} --renderer none --quiet --set spacing=0.01 --set output.duration=0.4 \
           --set output.fps=50 --export {m}/out 2> {d}/stderr.txt\n\
         echo $? > {d}/rc\n\
         cp -r {m}/out {c}\n",
        m = mount.display(),
        bin = wcsph_bin().display(),
        scene = root().join("scenes/dam_break.toml").display(),
        d = dir.display(),
        c = copy.display(),
    );
    let status = Command::new("unshare")
        .args(["-rm", "sh", "-c", &script])
        .status();
    match status {
        Ok(s) if s.success() => {}
        other => {
            let why = format!(
                "cannot mount a small tmpfs in a user namespace (`unshare -rm`: {other:?}); \
                 this test needs util-linux's unshare and unprivileged user namespaces or root"
            );
            if std::env::var("CI").is_ok_and(|v| v == "true") {
                panic!("{why}");
            }
            eprintln!("skipped: {why}");
            return;
        }
    }
    let rc: i32 = std::fs::read_to_string(dir.join("rc"))
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    let stderr = std::fs::read_to_string(dir.join("stderr.txt")).unwrap();
    println!("exit {rc}: {stderr}");
    assert_ne!(rc, 0, "the run must fail when the disk is full");
    assert!(
        stderr.contains("disk") && stderr.contains("full"),
        "the error should say the disk is full: {stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    let csv = std::fs::read_to_string(copy.join("frames.csv")).unwrap();
    let listed: Vec<&str> = csv.lines().skip(1).collect();
    assert!(
        listed.len() >= 2,
        "some frames fit before the disk filled: {csv}"
    );
    assert!(
        listed.len() < 21,
        "the disk must fill before the run ends: {csv}"
    );
    for row in &listed {
        let frame: u64 = row.split(',').next().unwrap().parse().unwrap();
        let path = copy.join(format!("fluid_{frame:05}.ply"));
        let bytes = std::fs::read(&path).unwrap();
        if let Err(e) = ply_is_complete(&bytes) {
            panic!("{} is listed but broken: {e}", path.display());
        }
    }
    // No temporary file is left behind.
    for e in std::fs::read_dir(&copy).unwrap() {
        let name = e.unwrap().file_name();
        assert!(
            !name.to_string_lossy().ends_with(".tmp"),
            "{name:?} left behind"
        );
    }
}
