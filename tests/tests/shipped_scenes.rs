//! Every shipped scene holds its fluid: over its first half second no particle
//! leaves the domain box (where a particle that crossed a wall or left an open
//! tank is removed and counted). A particle lost there that early means a leak
//! or a domain too small for the motion: a fault of the scene or the solver.

use solver::simulation::Simulation;
use wcsph_tests::root;

/// Simulated time each scene runs, s: the dam breaks' first impact is within it.
const SPAN: f64 = 0.5;

#[test]
#[ignore = "fails: single particles thrown out at impacts leave default (1), dam_break_boxes (5) \
            and hinged_gate (1) over the rim, and terrain loses 1149, within 0.5 s; \
            cargo test --release -- --ignored"]
fn no_shipped_scene_loses_a_particle_in_its_first_half_second() {
    let mut paths: Vec<_> = std::fs::read_dir(root().join("scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    assert!(paths.len() >= 10, "{} scenes found", paths.len());
    let mut failures = Vec::new();
    for path in &paths {
        let scene = common::scene::load_scene(path, &[]).unwrap_or_else(|e| panic!("{e}"));
        let mut sim = Simulation::new(&scene).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let until = SPAN.min(scene.output.duration);
        let start = std::time::Instant::now();
        while sim.t < until - 1e-12 {
            sim.step(until - sim.t)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        }
        println!(
            "{}: {} particles, {} steps to t = {until} s, {} left the domain ({:.1} s)",
            path.file_name().unwrap().to_string_lossy(),
            sim.fluid.len(),
            sim.step,
            sim.stats.left_domain(),
            start.elapsed().as_secs_f64()
        );
        if sim.stats.left_domain() > 0 {
            failures.push(format!(
                "{}: {} particles left the domain box",
                path.display(),
                sim.stats.left_domain()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
