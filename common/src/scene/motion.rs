//! Prescribed motion of a boundary (moving walls: a piston wave maker, a tank
//! shaken sideways, a rotating paddle or tank), given in the scene as functions of
//! the time t in seconds:
//!
//! ```toml
//! [[boundary]]
//! shape = "tank"
//! min = [0.0, 0.0, 0.0]
//! max = [0.4, 0.3, 0.2]
//! motion = { translate = ["0.02 * math::sin(2 * pi * t)", "0", "0"] }
//! # or: motion = { angle = "3 * t", axis = [0, 1, 0], center = [0.2, 0, 0.1] }
//! ```
//!
//! A point x of the boundary as the scene places it moves to
//!   x(t) = R(angle(t), axis) (x - center) + center + translate(t),
//! with velocity translate'(t) + angle'(t) axis x (x(t) - center - translate(t)).
//! The solver, the rigid process and renderers all evaluate the same [`Trajectory`],
//! so they agree on the pose at every time without exchanging it.

use evalexpr::{ContextWithMutableVariables, DefaultNumericTypes, HashMapContext, Node, Value};
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// The motion table of a boundary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Motion {
    /// Displacement from where the scene places the boundary, m: formulas in t for
    /// x, y and z (e.g. `["0.02 * math::sin(2 * pi * t)", "0", "0"]`).
    #[serde(default)]
    pub translate: Option<[String; 3]>,
    /// Rotation angle, rad, a formula in t (e.g. `"3 * t"` for 3 rad/s).
    #[serde(default)]
    pub angle: Option<String>,
    /// Axis of the rotation (normalised).
    #[serde(default = "y_axis")]
    pub axis: [f64; 3],
    /// A point on the axis, m.
    #[serde(default)]
    pub center: [f64; 3],
}

fn y_axis() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}

/// A rigid pose: x -> rotation x + translation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub rotation: DQuat,
    pub translation: DVec3,
    /// Velocity of the point at `center` (moved), m/s.
    pub linvel: DVec3,
    /// Angular velocity, rad/s.
    pub angvel: DVec3,
    /// Where the rotation centre is at this time.
    pub center: DVec3,
}

impl Pose {
    pub fn apply(&self, x: DVec3) -> DVec3 {
        self.rotation * x + self.translation
    }

    /// Velocity of the moved point `x_moved`.
    pub fn velocity(&self, x_moved: DVec3) -> DVec3 {
        self.linvel + self.angvel.cross(x_moved - self.center)
    }
}

/// A [`Motion`] with its formulas parsed once, ready to evaluate at any time.
#[derive(Debug, Clone)]
pub struct Trajectory {
    translate: Option<[Node<DefaultNumericTypes>; 3]>,
    angle: Option<Node<DefaultNumericTypes>>,
    axis: DVec3,
    center: DVec3,
}

/// Half the interval of the central differences that give the velocities, s.
const DIFF_DT: f64 = 1e-5;

fn parse(formula: &str) -> Result<Node<DefaultNumericTypes>, String> {
    evalexpr::build_operator_tree::<DefaultNumericTypes>(formula)
        .map_err(|e| format!("cannot parse \"{formula}\": {e} (a formula in t, e.g. \"0.02 * math::sin(2 * pi * t)\")"))
}

fn eval(node: &Node<DefaultNumericTypes>, t: f64) -> Result<f64, String> {
    let mut ctx = HashMapContext::<DefaultNumericTypes>::new();
    ctx.set_value("t".into(), Value::Float(t))
        .map_err(|e| e.to_string())?;
    ctx.set_value("pi".into(), Value::Float(std::f64::consts::PI))
        .map_err(|e| e.to_string())?;
    let v = match node.eval_with_context(&ctx) {
        Ok(Value::Float(f)) => f,
        Ok(Value::Int(i)) => i as f64,
        Ok(other) => return Err(format!("gives {other}, not a number")),
        Err(e) => {
            return Err(format!(
                "cannot be evaluated at t = {t}: {e} (use t and pi)"
            ));
        }
    };
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("gives {v} at t = {t}; it must be finite"))
    }
}

impl Trajectory {
    pub fn new(motion: &Motion) -> Result<Self, String> {
        let translate = match &motion.translate {
            Some([x, y, z]) => Some([parse(x)?, parse(y)?, parse(z)?]),
            None => None,
        };
        let angle = motion.angle.as_deref().map(parse).transpose()?;
        let axis = DVec3::from(motion.axis);
        if angle.is_some() && !(axis.length() > 0.0 && axis.is_finite()) {
            return Err("axis must be a non-zero vector".into());
        }
        let t = Self {
            translate,
            angle,
            axis: axis.normalize_or(DVec3::Y),
            center: DVec3::from(motion.center),
        };
        // Every formula must evaluate (at t = 0 at least).
        t.pose(0.0)?;
        Ok(t)
    }

    fn offset(&self, t: f64) -> Result<DVec3, String> {
        match &self.translate {
            Some([x, y, z]) => Ok(DVec3::new(
                eval(x, t).map_err(|e| format!("translate[0] {e}"))?,
                eval(y, t).map_err(|e| format!("translate[1] {e}"))?,
                eval(z, t).map_err(|e| format!("translate[2] {e}"))?,
            )),
            None => Ok(DVec3::ZERO),
        }
    }

    fn angle(&self, t: f64) -> Result<f64, String> {
        match &self.angle {
            Some(a) => eval(a, t).map_err(|e| format!("angle {e}")),
            None => Ok(0.0),
        }
    }

    /// The pose at time `t` and its velocities (central differences of the formulas).
    pub fn pose(&self, t: f64) -> Result<Pose, String> {
        let d = self.offset(t)?;
        let angle = self.angle(t)?;
        let linvel = (self.offset(t + DIFF_DT)? - self.offset(t - DIFF_DT)?) / (2.0 * DIFF_DT);
        let rate = (self.angle(t + DIFF_DT)? - self.angle(t - DIFF_DT)?) / (2.0 * DIFF_DT);
        let rotation = DQuat::from_axis_angle(self.axis, angle);
        Ok(Pose {
            rotation,
            // R (x - c) + c + d = R x + (c - R c + d)
            translation: self.center - rotation * self.center + d,
            linvel,
            angvel: self.axis * rate,
            center: self.center + d,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motion(translate: Option<[&str; 3]>, angle: Option<&str>) -> Motion {
        Motion {
            translate: translate.map(|t| t.map(String::from)),
            angle: angle.map(String::from),
            axis: [0.0, 1.0, 0.0],
            center: [1.0, 0.0, 0.0],
        }
    }

    #[test]
    fn the_protocol_pages_examples_evaluate_to_their_values() {
        // docs/protocol.md, "Motion formulas".
        let at = |f: &str, t: f64| {
            Trajectory::new(&motion(Some([f, "0", "0"]), None))
                .unwrap()
                .pose(t)
                .unwrap()
                .translation
                .x
        };
        let t = 0.3;
        assert!(
            (at("0.01 * math::sin(2 * pi * t)", t) - 0.01 * (0.6 * std::f64::consts::PI).sin())
                .abs()
                < 1e-12
        );
        assert!((at("if(t < 1, 0.2 * t, 0.2)", t) - 0.06).abs() < 1e-12);
        assert!((at("if(t < 1, 0.2 * t, 0.2)", 2.0) - 0.2).abs() < 1e-12);
        assert!((at("0.1 * t ^ 2", t) - 0.009).abs() < 1e-12);
    }

    #[test]
    fn a_sine_translation_has_its_analytic_velocity() {
        let tr = Trajectory::new(&motion(
            Some(["0.1 * math::sin(2 * pi * t)", "0", "0"]),
            None,
        ))
        .unwrap();
        let t = 0.3;
        let p = tr.pose(t).unwrap();
        let w = 2.0 * std::f64::consts::PI;
        assert!((p.translation.x - 0.1 * (w * t).sin()).abs() < 1e-12);
        assert!((p.linvel.x - 0.1 * w * (w * t).cos()).abs() < 1e-6);
        assert_eq!(p.angvel, DVec3::ZERO);
    }

    #[test]
    fn a_rotation_turns_about_its_centre_at_its_rate() {
        let tr = Trajectory::new(&motion(None, Some("2 * t"))).unwrap();
        let t = std::f64::consts::FRAC_PI_4; // angle pi / 2
        let p = tr.pose(t).unwrap();
        // The centre stays; a point 1 m along +x from it goes to -z (right-handed about y).
        assert!((p.apply(DVec3::new(1.0, 0.0, 0.0)) - DVec3::new(1.0, 0.0, 0.0)).length() < 1e-12);
        let moved = p.apply(DVec3::new(2.0, 0.0, 0.0));
        assert!(
            (moved - DVec3::new(1.0, 0.0, -1.0)).length() < 1e-9,
            "{moved}"
        );
        // |v| = w r, tangential.
        let v = p.velocity(moved);
        assert!((v - DVec3::new(-2.0, 0.0, 0.0)).length() < 1e-6, "{v}");
    }

    #[test]
    fn bad_formulas_are_named() {
        let e = Trajectory::new(&motion(Some(["0.1 * sin(", "0", "0"]), None)).unwrap_err();
        assert!(e.contains("cannot parse"), "{e}");
        let e = Trajectory::new(&motion(None, Some("x * 2"))).unwrap_err();
        assert!(e.contains("angle"), "{e}");
    }
}
