//! Heightfield formulas: y = f(x, z), evaluated with `evalexpr`.

use evalexpr::{ContextWithMutableVariables, DefaultNumericTypes, HashMapContext, Value};

/// Evaluates the heightfield formula at (x, z). The formula may use `x`, `z`,
/// `pi`, arithmetic, `^`, and functions such as `math::sin`, `math::abs`, `floor`.
pub fn eval_height(formula: &str, x: f64, z: f64) -> Result<f64, String> {
    let mut ctx = HashMapContext::<DefaultNumericTypes>::new();
    let set = |ctx: &mut HashMapContext, k: &str, v: f64| {
        ctx.set_value(k.into(), Value::Float(v))
            .map_err(|e| e.to_string())
    };
    set(&mut ctx, "x", x)?;
    set(&mut ctx, "z", z)?;
    set(&mut ctx, "pi", std::f64::consts::PI)?;
    let v = evalexpr::eval_with_context(formula, &ctx).map_err(|e| {
        format!("cannot evaluate the formula: {e} (use x and z, e.g. \"0.05 * math::sin(10 * x)\")")
    })?;
    let y = match v {
        Value::Float(f) => f,
        Value::Int(i) => i as f64,
        other => return Err(format!("the formula gives {other}, not a number")),
    };
    if y.is_finite() {
        Ok(y)
    } else {
        Err(format!(
            "the formula gives {y} at x = {x}, z = {z}; it must be finite"
        ))
    }
}
