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
    /// Inclination of the ground plane `theta` [rad] (docs/model.md section 10).
    pub slope_angle: f64,
    /// Earth-axes heading of the uphill direction `chi` [rad], from X toward Y like `psi`.
    pub slope_heading: f64,
    /// Running resistance per unit normal load of each track `f_r` [1].
    pub rolling_resistance: f64,
    /// Centre of mass ahead of the plan centre of the contact patches `a` [m].
    pub cg_offset: f64,
    /// Pitch balance shifts the load along the tracks (longitudinal weight transfer).
    pub longitudinal_weight_transfer: bool,
    /// The right track's friction is `mu * mu_right_factor` (split mu) [1].
    pub mu_right_factor: f64,
    /// Track model: 0 Coulomb (the paper), 1 shear displacement (Wong and Chiang 2001).
    pub track_model: u32,
    /// `K` of the shear-displacement law `1 - exp(-j / K)` [m].
    pub shear_modulus: f64,
    /// The relative tolerance the shear law's continuous limit is computed to (below a tenth
    /// of it): the integrator's, which the FMU sets at the end of initialization [1].
    pub shear_tolerance: f64,
}

/// Most sections a track may have: 1000 are within 2e-6 of the continuous limit (`0`; the
/// difference falls as `1/N^2`), and beyond a few thousand the cost of a step makes a tight
/// tolerance outgrow the work bound of one fmi2DoStep (`fmus::tracked_vehicle::max_steps`).
pub const MAX_SECTIONS: u32 = 1000;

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
            slope_angle: 0.0,
            slope_heading: 0.0,
            rolling_resistance: 0.0,
            cg_offset: 0.0,
            longitudinal_weight_transfer: false,
            mu_right_factor: 1.0,
            track_model: 0,
            shear_modulus: 0.025,
            shear_tolerance: 1e-6,
        }
    }
}

/// A parameter outside its allowed range.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    /// The field of [`Params`] (or the drive's parameters).
    pub field: &'static str,
    pub value: f64,
    pub range: Range,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} = {:?} must be {}",
            self.field, self.value, self.range
        )
    }
}

impl std::error::Error for ParamError {}

/// A closed interval `[min, max]` of allowed values: what an FMU declares as `min`/`max` is
/// exactly what it accepts (FMI bounds are inclusive). NaN is in no range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    pub min: f64,
    pub max: f64,
}

impl Range {
    pub const fn new(min: f64, max: f64) -> Self {
        Range { min, max }
    }

    /// `[-limit, limit]`.
    pub const fn symmetric(limit: f64) -> Self {
        Range::new(-limit, limit)
    }

    pub fn contains(&self, x: f64) -> bool {
        x >= self.min && x <= self.max
    }

    /// `Err` in words, for the one log line of a refused value.
    pub fn check(&self, x: f64) -> Result<(), String> {
        if self.contains(x) {
            Ok(())
        } else {
            Err(format!("must be {self}"))
        }
    }

    fn check_field(&self, field: &'static str, value: f64) -> Result<(), ParamError> {
        if self.contains(value) {
            Ok(())
        } else {
            Err(ParamError {
                field,
                value,
                range: *self,
            })
        }
    }
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "in [{}, {}]", Readable(self.min), Readable(self.max))
    }
}

/// A bound as a user reads it: the shortest decimal that reads back as the same `f64` (`0`,
/// `0.001`, `-0.999`, `100000`), in exponent form where that would run long (`1e-6`, `1e9`).
struct Readable(f64);

impl fmt::Display for Readable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x == 0.0 || (1e-3..1e6).contains(&x.abs()) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

/// The allowed ranges: physically generous, but finite so that no product of parameters
/// overflows (`mass * gravity`, `mu * cgHeight / trackGauge`), and with a positive lower bound
/// where zero has no meaning (a massless vehicle, a track without length).
pub mod ranges {
    use super::{Range, MAX_SECTIONS};
    pub const MASS: Range = Range::new(1e-3, 1e9);
    pub const YAW_INERTIA: Range = Range::new(1e-6, 1e12);
    pub const TRACK_GAUGE: Range = Range::new(1e-3, 100.0);
    pub const CONTACT_LENGTH: Range = Range::new(1e-3, 100.0);
    pub const CG_HEIGHT: Range = Range::new(0.0, 100.0);
    pub const MU: Range = Range::new(1e-3, 10.0);
    pub const SPROCKET_RADIUS: Range = Range::new(1e-3, 10.0);
    pub const GRAVITY: Range = Range::new(1e-3, 1000.0);
    pub const N_SECTIONS: Range = Range::new(0.0, MAX_SECTIONS as f64);
    /// Not below 1e-9: eps^2 must not underflow, or a track sliding nowhere divides 0 by 0.
    pub const SLIP_REGULARIZATION: Range = Range::new(1e-9, 10.0);
    /// Short of a wall: the tracks keep a positive share `cos(theta)` of the weight.
    pub const SLOPE_ANGLE: Range = Range::new(-1.5, 1.5);
    /// Any heading; bounded so `psi - chi` keeps its digits.
    pub const SLOPE_HEADING: Range = Range::symmetric(1e3);
    pub const ROLLING_RESISTANCE: Range = Range::new(0.0, 1.0);
    /// As far as a contact patch reaches ([`CONTACT_LENGTH`] / 2); where it lies beyond the
    /// patch of the vehicle at hand, the centre of pressure is held at the patch's end.
    pub const CG_OFFSET: Range = Range::symmetric(50.0);
    /// `mu * muRightFactor` within 1e-6 and 1e4: every product stays finite.
    pub const MU_RIGHT_FACTOR: Range = Range::new(1e-3, 1e3);
    pub const TRACK_MODEL: Range = Range::new(0.0, 1.0);
    /// Positive: `K -> 0` is Coulomb (trackModel 0), and `j / K` stays finite.
    pub const SHEAR_MODULUS: Range = Range::new(1e-6, 100.0);
}

impl Params {
    /// `C`, half the track gauge [m].
    pub fn half_gauge(&self) -> f64 {
        0.5 * self.track_gauge
    }

    /// `L`, half the contact length [m].
    pub fn half_length(&self) -> f64 {
        0.5 * self.contact_length
    }

    /// Checks every parameter against [`ranges`]; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ParamError> {
        use ranges::*;
        MASS.check_field("mass", self.mass)?;
        YAW_INERTIA.check_field("yaw_inertia", self.yaw_inertia)?;
        TRACK_GAUGE.check_field("track_gauge", self.track_gauge)?;
        CONTACT_LENGTH.check_field("contact_length", self.contact_length)?;
        CG_HEIGHT.check_field("cg_height", self.cg_height)?;
        MU.check_field("mu", self.mu)?;
        SPROCKET_RADIUS.check_field("sprocket_radius", self.sprocket_radius)?;
        GRAVITY.check_field("gravity", self.gravity)?;
        N_SECTIONS.check_field("n_sections", self.n_sections as f64)?;
        SLIP_REGULARIZATION.check_field("slip_regularization", self.slip_regularization)?;
        SLOPE_ANGLE.check_field("slope_angle", self.slope_angle)?;
        SLOPE_HEADING.check_field("slope_heading", self.slope_heading)?;
        ROLLING_RESISTANCE.check_field("rolling_resistance", self.rolling_resistance)?;
        CG_OFFSET.check_field("cg_offset", self.cg_offset)?;
        MU_RIGHT_FACTOR.check_field("mu_right_factor", self.mu_right_factor)?;
        TRACK_MODEL.check_field("track_model", self.track_model as f64)?;
        SHEAR_MODULUS.check_field("shear_modulus", self.shear_modulus)
    }

    /// `(sin, cos)` of the slope angle, by the heading's own `sin_cos` (one call, the same bits
    /// on every platform).
    pub fn slope_sin_cos(&self) -> (f64, f64) {
        crate::integrator::sin_cos(self.slope_angle)
    }

    /// True where every option beyond the paper (docs/model.md section 10) is at its default:
    /// the paper's model, which has a code path of its own, so the options change none of its
    /// bits.
    pub fn is_paper(&self) -> bool {
        self.slope_angle == 0.0
            && self.rolling_resistance == 0.0
            && self.cg_offset == 0.0
            && !self.longitudinal_weight_transfer
            && self.mu_right_factor == 1.0
            && self.track_model == 0
    }

    /// Which code path a rhs takes, asked once a rhs: [`Params::is_paper`], else the options'
    /// with the slope's `(sin, cos)` (the forces read one, the accelerations the other).
    pub fn path(&self) -> Path {
        if self.is_paper() {
            Path::Paper
        } else {
            Path::Options {
                slope: self.slope_sin_cos(),
            }
        }
    }

    /// True with the shear-displacement law (trackModel 1).
    pub fn is_shear(&self) -> bool {
        self.track_model == 1
    }

    /// `mu` of the left and the right track.
    pub fn track_mu(&self) -> (f64, f64) {
        (self.mu, self.mu * self.mu_right_factor)
    }
}

/// The right-hand side's code path ([`Params::path`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Path {
    /// The paper's model ([`Params::is_paper`]): a code path of its own.
    Paper,
    /// Any option set; `slope`: `(sin, cos)` of the slope angle.
    Options { slope: (f64, f64) },
}

/// Checks `value` against `range`, naming `field` (for parameter structs beside [`Params`]).
pub fn check_field(range: Range, field: &'static str, value: f64) -> Result<(), ParamError> {
    range.check_field(field, value)
}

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
    fn the_paper_is_every_option_at_its_default_and_no_other_value() {
        let p = Params::default();
        assert!(p.is_paper());
        assert_eq!(p.path(), Path::Paper);
        assert!(Params {
            cg_offset: -0.0,
            slope_angle: -0.0,
            ..p
        }
        .is_paper());
        type Change = fn(&mut Params);
        let changes: [Change; 9] = [
            |p| p.slope_angle = 5e-324,
            |p| p.rolling_resistance = -1e-300,
            |p| p.cg_offset = f64::NAN,
            |p| p.longitudinal_weight_transfer = true,
            |p| p.mu_right_factor = 1.0f64.next_up(),
            |p| p.mu_right_factor = -1.0,
            |p| p.mu_right_factor = 0.0,
            |p| p.track_model = 1,
            |p| p.track_model = 1 << 31,
        ];
        for (i, change) in changes.iter().enumerate() {
            let mut q = p;
            change(&mut q);
            assert!(!q.is_paper(), "change {i}");
            // The options' path carries the slope's own sin_cos (5e-324: its sine, not 0).
            let want = Path::Options {
                slope: q.slope_sin_cos(),
            };
            assert_eq!(q.path(), want, "change {i}");
        }
        let (s, c) = crate::integrator::sin_cos(0.3);
        let q = Params {
            slope_angle: 0.3,
            ..p
        };
        assert_eq!(q.path(), Path::Options { slope: (s, c) });
    }

    #[test]
    fn each_bad_parameter_is_named_with_its_value() {
        type Spoil = fn(&mut Params);
        let cases: [(Spoil, &str); 12] = [
            (|p| p.mass = f64::NAN, "mass"),
            (|p| p.yaw_inertia = 0.0, "yaw_inertia"),
            (|p| p.track_gauge = -1.0, "track_gauge"),
            (|p| p.contact_length = f64::INFINITY, "contact_length"),
            (|p| p.sprocket_radius = 0.0, "sprocket_radius"),
            (|p| p.gravity = -9.81, "gravity"),
            (|p| p.mu = 0.0, "mu"),
            (|p| p.slip_regularization = 0.0, "slip_regularization"),
            (|p| p.cg_height = -0.1, "cg_height"),
            (|p| p.n_sections = MAX_SECTIONS + 1, "n_sections"),
            (|p| p.mass = 1e300, "mass"),
            // Found by the C-API fuzzer: eps^2 underflowed and a resting track gave 0/0.
            (|p| p.slip_regularization = 1e-300, "slip_regularization"),
        ];
        for (spoil, name) in cases {
            let mut p = Params::default();
            spoil(&mut p);
            let err = p.validate().unwrap_err();
            assert_eq!(err.field, name);
            assert!(err.to_string().contains(name));
        }
    }

    #[test]
    fn ranges_print_their_bounds_as_a_user_reads_them() {
        let text = |min, max| Range::new(min, max).to_string();
        assert_eq!(text(0.0, 1e5), "in [0, 100000]");
        assert_eq!(text(0.0, MAX_SECTIONS as f64), "in [0, 1000]");
        assert_eq!(text(1e-3, 10.0), "in [0.001, 10]");
        assert_eq!(text(-0.999, 1e6), "in [-0.999, 1e6]");
        assert_eq!(text(1e-12, 1e-2), "in [1e-12, 0.01]");
        assert_eq!(text(-1e15, 2.5e-4), "in [-1e15, 2.5e-4]");
        // Every bound reads back as itself.
        for x in [1.0 / 3.0, 9.80665, 123456.789, 1e-300, f64::MAX, -1.5e-3] {
            let s = Readable(x).to_string();
            assert_eq!(s.parse::<f64>(), Ok(x), "{s}");
        }
    }

    #[test]
    fn ranges_are_closed_intervals() {
        let r = ranges::MASS;
        assert!(r.contains(r.min) && r.contains(r.max));
        assert!(!r.contains(r.min.next_down()) && !r.contains(r.max.next_up()));
        assert!(!r.contains(f64::NAN));
    }
}
