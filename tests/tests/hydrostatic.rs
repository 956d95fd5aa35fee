//! Hydrostatic tank: after settling, the mean pressure of horizontal layers
//! matches rho0 g (H - y) within 5 % in the interior, and the kinetic energy has
//! decayed below 1e-4 of rho0 g H V.

use wcsph_tests::{run_frames, scene};

/// Interior layers must match rho0 g (H - y) within this.
const TOLERANCE: f64 = 0.05;

/// Tank footprint edge, m (scenes/hydrostatic.toml).
const TANK: f64 = 0.2;

#[test]
fn settled_tank_has_hydrostatic_pressure_and_comes_to_rest() {
    let scene = scene("hydrostatic", &["spacing=0.02", "output.duration=2.0"]);
    let mut sim = solver::simulation::Simulation::new(&scene).unwrap();
    let n0 = sim.fluid.len();
    run_frames(&mut sim, 10.0, scene.output.duration, |_| {});
    assert_eq!(sim.fluid.len(), n0, "particle count is conserved");

    let rho0 = scene.physics.rest_density;
    let g = 9.81;
    let dx = scene.spacing;
    let volume = 0.2 * 0.2 * 0.2;
    let h0 = 0.2;
    let ke = sim.kinetic_energy();
    let scale = rho0 * g * h0 * volume;
    assert!(
        ke < 1e-4 * scale,
        "kinetic energy {ke:.3e} J should fall below 1e-4 rho0 g H V = {:.3e} J",
        1e-4 * scale
    );

    // Free surface: the top of the highest layer of particles.
    let ys: Vec<f64> = sim.fluid.x.iter().map(|x| x.y as f64).collect();
    let top = ys.iter().cloned().fold(f64::MIN, f64::max) + 0.5 * dx;
    let layers = (top / dx).round() as usize;
    let mut checked = 0;
    // Interior: more than one support radius (two spacings, plus half a spacing
    // for the particle) from the side walls, and whole layers at least two
    // spacings above the floor and below the free surface, where the kernel is
    // cut off. Along the walls the particles' pressures are checked as a whole:
    // with the default extrapolated boundary pressure they match too (measured
    // +0.5 %; Akinci's single-factor term reads +25 to +33 % there, docs/validation.md).
    let wall_gap = 2.5 * dx;
    let (mut wall_sum, mut wall_ref, mut wall_n) = (0.0, 0.0, 0);
    for (i, x) in sim.fluid.x.iter().enumerate() {
        let (px, pz) = (x.x as f64, x.z as f64);
        if px.min(TANK - px).min(pz).min(TANK - pz) <= wall_gap
            && x.y as f64 > 2.0 * dx
            && (x.y as f64) < top - 2.0 * dx
        {
            wall_sum += sim.params.pressure(sim.fluid.rho[i]) as f64;
            wall_ref += rho0 * g * (top - x.y as f64);
            wall_n += 1;
        }
    }
    let wall_err = wall_sum / wall_ref - 1.0;
    println!(
        "along the side walls: mean pressure {:+.1} % from hydrostatic over {wall_n} particles",
        100.0 * wall_err
    );
    assert!(
        wall_err.abs() < TOLERANCE,
        "along the side walls the pressure is {:+.1} % from hydrostatic",
        100.0 * wall_err
    );
    for layer in 2..layers.saturating_sub(2) {
        let (lo, hi) = (layer as f64 * dx, (layer + 1) as f64 * dx);
        let (mut sum, mut y_sum, mut count) = (0.0, 0.0, 0);
        for (i, x) in sim.fluid.x.iter().enumerate() {
            let (y, px, pz) = (x.y as f64, x.x as f64, x.z as f64);
            let away_from_walls = px.min(TANK - px).min(pz).min(TANK - pz) > wall_gap;
            if y >= lo && y < hi && away_from_walls {
                sum += sim.params.pressure(sim.fluid.rho[i]) as f64;
                y_sum += y;
                count += 1;
            }
        }
        assert!(count > 0, "layer {layer} is empty");
        let p = sum / count as f64;
        let y = y_sum / count as f64;
        let expected = rho0 * g * (top - y);
        let err = (p - expected).abs() / expected;
        println!(
            "layer {layer}: y = {y:.4} m, p = {p:.1} Pa, rho0 g (H - y) = {expected:.1} Pa ({:+.1} %)",
            100.0 * (p - expected) / expected
        );
        assert!(
            err < TOLERANCE,
            "layer {layer} at y = {y:.3}: mean pressure {p:.1} Pa vs rho0 g (H - y) = {expected:.1} Pa ({:.1} %)",
            100.0 * err
        );
        checked += 1;
    }
    assert!(checked >= 4, "only {checked} interior layers were checked");
}

#[test]
fn the_tank_carries_the_weight_of_the_water() {
    // The reaction force on the tank (Akinci 2012) balances the fluid's weight once settled.
    let scene = scene("hydrostatic", &["spacing=0.02", "output.duration=1.5"]);
    let mut sim = solver::simulation::Simulation::new(&scene).unwrap();
    run_frames(&mut sim, 10.0, scene.output.duration, |_| {});
    let weight = sim.fluid.mass as f64 * sim.fluid.len() as f64 * 9.81;
    let fy = -sim.boundary_force[0].y; // the fluid pushes the tank down
    assert!(
        (fy - weight).abs() < 0.05 * weight,
        "tank load {fy:.2} N vs weight {weight:.2} N"
    );
}
