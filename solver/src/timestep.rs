//! Time-step control: the smallest of the acoustic (CFL), viscous and force
//! limits, or a fixed step from the scene.

/// Which limit set a step's dt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DtLimit {
    /// lambda h / (c0 + v_max).
    Acoustic,
    /// 0.125 h^2 / eta.
    Viscous,
    /// 0.25 sqrt(h / |a|max).
    Force,
    /// The scene's fixed dt.
    Fixed,
    /// Shortened to end exactly on an output frame or the end of the run.
    Frame,
}

impl DtLimit {
    pub const ALL: [DtLimit; 5] = [
        DtLimit::Acoustic,
        DtLimit::Viscous,
        DtLimit::Force,
        DtLimit::Fixed,
        DtLimit::Frame,
    ];

    pub fn name(self) -> &'static str {
        match self {
            DtLimit::Acoustic => "acoustic",
            DtLimit::Viscous => "viscous",
            DtLimit::Force => "force",
            DtLimit::Fixed => "fixed",
            DtLimit::Frame => "frame",
        }
    }

    pub fn index(self) -> usize {
        self as usize
    }
}

/// Inputs of the step-size rule; `h` is the particle spacing.
pub struct DtInputs {
    pub h: f32,
    pub cfl: f32,
    pub c0: f32,
    pub v_max: f32,
    pub a_max: f32,
    /// The smallest limit any effect imposes.
    pub effect_limit: Option<f32>,
    pub fixed: Option<f32>,
}

/// The step size and the limit that set it.
pub fn choose_dt(i: &DtInputs) -> (f32, DtLimit) {
    if let Some(dt) = i.fixed {
        return (dt, DtLimit::Fixed);
    }
    let mut best = (i.cfl * i.h / (i.c0 + i.v_max), DtLimit::Acoustic);
    if let Some(dt) = i.effect_limit
        && dt < best.0
    {
        best = (dt, DtLimit::Viscous);
    }
    if i.a_max > 0.0 {
        let dt = 0.25 * (i.h / i.a_max).sqrt();
        if dt < best.0 {
            best = (dt, DtLimit::Force);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_smallest_limit_wins() {
        let base = DtInputs {
            h: 0.01,
            cfl: 0.4,
            c0: 20.0,
            v_max: 0.0,
            a_max: 9.81,
            effect_limit: None,
            fixed: None,
        };
        assert_eq!(choose_dt(&base), (0.4 * 0.01 / 20.0, DtLimit::Acoustic));
        let viscous = DtInputs {
            effect_limit: Some(1e-5),
            ..base
        };
        assert_eq!(choose_dt(&viscous).1, DtLimit::Viscous);
        let violent = DtInputs {
            a_max: 1e6,
            ..DtInputs {
                effect_limit: None,
                ..viscous
            }
        };
        assert_eq!(choose_dt(&violent).1, DtLimit::Force);
        let fixed = DtInputs {
            fixed: Some(1e-3),
            ..violent
        };
        assert_eq!(choose_dt(&fixed), (1e-3, DtLimit::Fixed));
    }
}
