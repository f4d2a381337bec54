//! Vehicle and model parameters, defaults = the CVR(T) of the paper's Table 1.
use serde::{Deserialize, Serialize};
use std::fmt;

/// All parameters of the model. Defaults are the CVR(T) (Purdy & Wormell 2003, Table 1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Params {
    /// Vehicle mass `m_v` [kg].
    pub mass: f64,
    /// Yaw moment of inertia about the centre of mass `I_z` [kg.m2].
    pub yaw_inertia: f64,
    /// Distance between the track centre lines `2C` [m].
    pub track_gauge: f64,
    /// Length of each track in contact with the ground `2L` [m].
    pub contact_length: f64,
    /// Height of the centre of mass above the ground `H` [m] (paper: estimated).
    pub cg_height: f64,
    /// Coulomb friction coefficient between track and ground `mu` [1].
    pub mu: f64,
    /// Sprocket pitch radius `R_s` [m] (not in the paper; an assumption).
    pub sprocket_radius: f64,
    /// Acceleration due to gravity `g` [m/s2].
    pub gravity: f64,
    /// Sections per track (`0` = the continuous limit, `N -> infinity`).
    pub n_sections: u32,
    /// Lateral weight transfer (eqs. 14-15) on or off.
    pub weight_transfer: bool,
    /// Regularising sliding velocity `eps` in `|V_s| = sqrt(u_s^2 + v_s^2 + eps^2)` [m/s].
    pub slip_regularization: f64,
    /// Relative error tolerance of the integrator inside each communication step [1].
    pub relative_tolerance: f64,
}

/// Most sections a track may have; beyond this the cost grows with no gain in accuracy.
pub const MAX_SECTIONS: u32 = 100_000;

impl Default for Params {
    fn default() -> Self {
        Self {
            mass: 7938.0,
            yaw_inertia: 14000.0,
            track_gauge: 1.716,
            contact_length: 2.62,
            cg_height: 0.9,
            mu: 0.9,
            sprocket_radius: 0.3,
            gravity: 9.81,
            n_sections: 0,
            weight_transfer: true,
            // 1 mm/s: forces within ~1e-6 of pure Coulomb at turning slip speeds, time
            // constant eps/(mu g) ~ 0.1 ms in straight running (stiff, handled by the integrator).
            slip_regularization: 1e-3,
            relative_tolerance: 1e-6,
        }
    }
}

/// A parameter outside its allowed range.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    /// The parameter's name as in modelDescription.xml.
    pub name: &'static str,
    pub value: f64,
    /// The allowed range, in words.
    pub allowed: &'static str,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "parameter {} = {} is invalid: must be {}",
            self.name, self.value, self.allowed
        )
    }
}

impl std::error::Error for ParamError {}

impl Params {
    /// `C`, half the track gauge [m].
    pub fn half_gauge(&self) -> f64 {
        0.5 * self.track_gauge
    }

    /// `L`, half the contact length [m].
    pub fn half_length(&self) -> f64 {
        0.5 * self.contact_length
    }

    /// Checks every parameter against [`RANGES`]; the error names the first bad one, its value
    /// and the range.
    pub fn validate(&self) -> Result<(), ParamError> {
        let values = [
            self.mass,
            self.yaw_inertia,
            self.track_gauge,
            self.contact_length,
            self.cg_height,
            self.mu,
            self.sprocket_radius,
            self.gravity,
            self.n_sections as f64,
            self.slip_regularization,
            self.relative_tolerance,
        ];
        for (range, value) in RANGES.iter().zip(values) {
            range.check(value)?;
        }
        Ok(())
    }
}

/// The allowed range of a numeric parameter: physically generous, but finite so that no product
/// of parameters can overflow (`mass * gravity`, `mu * cgHeight / trackGauge`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    pub name: &'static str,
    pub min: f64,
    /// Whether `min` itself is allowed (`false`: the value must be strictly greater).
    pub min_inclusive: bool,
    pub max: f64,
    pub max_inclusive: bool,
    pub allowed: &'static str,
}

impl Range {
    pub fn check(&self, value: f64) -> Result<(), ParamError> {
        let above = if self.min_inclusive {
            value >= self.min
        } else {
            value > self.min
        };
        let below = if self.max_inclusive {
            value <= self.max
        } else {
            value < self.max
        };
        if above && below {
            Ok(())
        } else {
            Err(ParamError {
                name: self.name,
                value,
                allowed: self.allowed,
            })
        }
    }
}

/// A range closed at `max`.
const fn range(
    name: &'static str,
    min: f64,
    min_inclusive: bool,
    max: f64,
    allowed: &'static str,
) -> Range {
    Range {
        name,
        min,
        min_inclusive,
        max,
        max_inclusive: true,
        allowed,
    }
}

/// Ranges of the numeric parameters, in the order [`Params::validate`] checks them. NaN fails
/// every comparison and so every range.
pub const RANGES: [Range; 11] = [
    range("mass", 0.0, false, 1e9, "in (0, 1e9] kg"),
    range("yawInertia", 0.0, false, 1e12, "in (0, 1e12] kg.m2"),
    range("trackGauge", 0.0, false, 100.0, "in (0, 100] m"),
    range("contactLength", 0.0, false, 100.0, "in (0, 100] m"),
    range("cgHeight", 0.0, true, 100.0, "in [0, 100] m"),
    range("mu", 0.0, false, 10.0, "in (0, 10]"),
    range("sprocketRadius", 0.0, false, 10.0, "in (0, 10] m"),
    range("gravity", 0.0, false, 1000.0, "in (0, 1000] m/s2"),
    range(
        "nSections",
        0.0,
        true,
        MAX_SECTIONS as f64,
        "0 (continuous limit) to 100000",
    ),
    // Not below 1e-9: eps^2 must not underflow, or a track sliding nowhere divides 0 by 0.
    range("slipRegularization", 1e-9, true, 10.0, "in [1e-9, 10] m/s"),
    Range {
        name: "relativeTolerance",
        min: 0.0,
        min_inclusive: false,
        max: 0.1,
        max_inclusive: false,
        allowed: "in (0, 0.1)",
    },
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_cvrt_and_valid() {
        let p = Params::default();
        assert_eq!(
            (p.mass, p.yaw_inertia, p.track_gauge, p.contact_length),
            (7938.0, 14000.0, 1.716, 2.62)
        );
        assert_eq!(p.validate(), Ok(()));
    }

    #[test]
    fn each_bad_parameter_is_named_with_its_value() {
        type Spoil = fn(&mut Params);
        let cases: [(Spoil, &str); 13] = [
            (|p| p.mass = f64::NAN, "mass"),
            (|p| p.yaw_inertia = 0.0, "yawInertia"),
            (|p| p.track_gauge = -1.0, "trackGauge"),
            (|p| p.contact_length = f64::INFINITY, "contactLength"),
            (|p| p.sprocket_radius = 0.0, "sprocketRadius"),
            (|p| p.gravity = -9.81, "gravity"),
            (|p| p.mu = 0.0, "mu"),
            (|p| p.slip_regularization = 0.0, "slipRegularization"),
            (|p| p.cg_height = -0.1, "cgHeight"),
            (|p| p.n_sections = MAX_SECTIONS + 1, "nSections"),
            (|p| p.relative_tolerance = 0.1, "relativeTolerance"),
            (|p| p.mass = 1e300, "mass"),
            // Found by the C-API fuzzer: eps^2 underflowed and a resting track gave 0/0.
            (|p| p.slip_regularization = 1e-300, "slipRegularization"),
        ];
        for (spoil, name) in cases {
            let mut p = Params::default();
            spoil(&mut p);
            let err = p.validate().unwrap_err();
            assert_eq!(err.name, name);
            assert!(err.to_string().contains(name));
        }
    }
}
