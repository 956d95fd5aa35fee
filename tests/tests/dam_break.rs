//! Dam break (Martin & Moyce 1952, n^2 = 2): the surge front follows the
//! experiment within 10 % for 1 <= T <= 3; no particle is lost or leaves the
//! tank.

use wcsph_tests::{root, run_frames, scene};

/// (T, Z) rows of scenes/reference/martin_moyce_1952_front.csv.
fn reference() -> Vec<(f64, f64)> {
    let path = root().join("scenes/reference/martin_moyce_1952_front.csv");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with('T'))
        .map(|l| {
            let (t, z) = l.split_once(',').unwrap();
            (t.trim().parse().unwrap(), z.trim().parse().unwrap())
        })
        .collect()
}

fn interpolate(table: &[(f64, f64)], t: f64) -> f64 {
    let k = table
        .windows(2)
        .position(|w| w[0].0 <= t && t <= w[1].0)
        .expect("T inside the table");
    let ((t0, z0), (t1, z1)) = (table[k], table[k + 1]);
    z0 + (z1 - z0) * (t - t0) / (t1 - t0)
}

#[test]
fn surge_front_follows_martin_and_moyce() {
    let scene = scene("dam_break", &["spacing=0.01", "output.duration=0.23"]);
    let a: f64 = 0.1;
    let dx = scene.spacing as f32;
    let reference = reference();
    let mut sim = solver::simulation::Simulation::new(&scene).unwrap();
    let n0 = sim.fluid.len();
    let mut compared = 0;
    let mut worst: f64 = 0.0;
    run_frames(&mut sim, 100.0, scene.output.duration, |sim| {
        assert_eq!(sim.fluid.len(), n0);
        // No particle leaves the tank: it stays inside the boundary samples' layer,
        // half a spacing outside the walls.
        for x in &sim.fluid.x {
            let inside = x.x >= -0.5 * dx
                && x.x <= 0.5 + 0.5 * dx
                && x.y >= -0.5 * dx
                && x.z >= -0.5 * dx
                && x.z <= 0.05 + 0.5 * dx;
            assert!(inside, "particle at {x} left the tank at t = {}", sim.t);
        }
        let big_t = sim.t * (2.0 * 9.81 / a).sqrt();
        if (1.0..=3.0).contains(&big_t) {
            // Front: the edge of the third-furthest particle (ignores lone droplets).
            let mut xs: Vec<f32> = sim.fluid.x.iter().map(|x| x.x).collect();
            xs.sort_by(f32::total_cmp);
            let z = (xs[xs.len() - 3] + 0.5 * dx) as f64 / a;
            let z_ref = interpolate(&reference, big_t);
            let err = (z - z_ref) / z_ref;
            worst = worst.max(err.abs());
            assert!(
                err.abs() <= 0.10,
                "T = {big_t:.2}: front Z = {z:.3}, Martin & Moyce {z_ref:.3} ({:+.1} %)",
                100.0 * err
            );
            compared += 1;
        }
    });
    assert!(compared >= 10, "only {compared} frames fell in 1 <= T <= 3");
    println!("worst front error over 1 <= T <= 3: {:.1} %", 100.0 * worst);
    assert_eq!(
        sim.stats.left_domain(),
        0,
        "no particle may leave the domain box"
    );
}
