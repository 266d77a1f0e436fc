//! Timings of a geometric path: how fast the platform runs along it.
//!
//! * [`coordinate`]: time-optimal under per-pose-coordinate velocity and acceleration limits
//!   and the feed (the phase-plane parametrisation of blended chains; lines and arcs are timed
//!   in closed form by [`crate::planner::profile`]);
//! * [`reachability`]: a generic TOPP-RA solver (Pham & Pham 2018) over constraint rows
//!   affine in (s̈, ṡ²) on a grid of the path parameter;
//! * [`machine`]: the machine's own limits (slider speed, slider acceleration, actuator force
//!   from the full inverse dynamics, feed, optional coordinate limits) turned into those rows,
//!   with Coulomb friction handled by linearise-solve-verify rounds.

pub mod coordinate;
pub mod machine;
pub mod reachability;
