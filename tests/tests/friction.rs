//! Boundary friction: a film flowing down an incline (gravity tilted 30 degrees
//! against a flat tank floor) moves measurably slower when the tank is no-slip
//! than when it is free-slip, with everything else equal.

use common::scene::parse_scene;
use solver::simulation::Simulation;

fn scene(slip: &str) -> String {
    format!(
        r#"
spacing = 0.005
[domain]
min = [-0.01, -0.01, -0.01]
max = [0.41, 0.1, 0.06]
[physics]
# g sin 30 along the incline (+x), g cos 30 into it.
gravity = [4.905, -8.496, 0.0]
max_speed = 1.5
[effects.viscosity]
fluid = 1e-4
boundary = 5e-3
[[fluid]]
shape = "box"
min = [0.0, 0.0, 0.0]
max = [0.1, 0.02, 0.05]
# The incline under test: the tank's floor (its walls hold the film at the sides).
[[boundary]]
shape = "tank"
min = [0.0, 0.0, 0.0]
max = [0.4, 0.09, 0.05]
slip = "{slip}"
[output]
duration = 0.15
"#
    )
}

/// Mean velocity down the incline after 0.15 s.
fn mean_speed(slip: &str) -> f64 {
    let s = parse_scene(&scene(slip), std::path::Path::new("incline.toml"), &[]).unwrap();
    let mut sim = Simulation::new(&s).unwrap();
    while sim.t < 0.15 {
        sim.step(0.15 - sim.t).unwrap_or_else(|e| panic!("{e}"));
    }
    let n = sim.fluid.v.len() as f64;
    sim.fluid.v.iter().map(|v| v.x as f64).sum::<f64>() / n
}

#[test]
fn a_film_flows_slower_over_a_no_slip_incline_than_over_a_free_slip_one() {
    let free = mean_speed("free_slip");
    let no_slip = mean_speed("no_slip");
    eprintln!("mean speed down the incline: free-slip {free:.3} m/s, no-slip {no_slip:.3} m/s");
    // Free fall along the incline would give 4.905 * 0.15 = 0.74 m/s; the
    // free-slip film keeps most of it.
    assert!(free > 0.5, "free-slip film at {free} m/s");
    assert!(
        no_slip < 0.8 * free,
        "no-slip {no_slip} m/s against free-slip {free} m/s"
    );
}
