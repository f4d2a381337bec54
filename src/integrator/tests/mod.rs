//! Each test states what it checks. Problems sit next to their exact solutions ([`problems`]);
//! work counts are snapshot as ranges so a change in cost shows up in review.
//!
//! - `tableau.rs`: the ROS34PW2 coefficients (order conditions, L-stability);
//! - `accuracy.rs`: observed order, tolerance proportionality, exact landing;
//! - `bdf.rs`: the BDF and the vehicle's method (`Auto`): accuracy inside its steps, cost, restarts, state;
//! - `cost.rs`: stiff problems at a stiff method's cost, Jacobian reuse across calls;
//! - `memory.rs`: the step size and the Jacobian carried across calls; propose and commit;
//! - `state.rs`: a clone or a serde round trip continues bit for bit;
//! - `errors.rs`: every error leaves the caller's state and the solver as they were;
//! - `dense.rs`: stepping over the points a caller asks for, and interpolating;
//! - `end_slope.rs`: a landing after new inputs that leaves the slope at its end to the next call;
//! - `pose.rs`: the pose by quadrature, through the solver;
//! - `two_stage.rs`: the two-stage step a landing tries first: order, damping, back-off;
//! - `verbs.rs`: `start`, `step`, `set_stop_time` and `interpolate`, and the drivers built on them.
mod accuracy;
mod bdf;
mod cost;
mod dense;
mod end_slope;
mod errors;
mod memory;
mod parts;
mod pose;
mod problems;
mod state;
mod tableau;
mod two_stage;
mod verbs;
