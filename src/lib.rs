//! # hexaslide
//!
//! Inverse kinematics, forward kinematics and Newton-Euler inverse dynamics of 6-DOF PUS
//! "HexaSlide" parallel manipulators (six sliders on fixed rails, constant-length links, a
//! mobile platform), after "Inverse Kinematic and Dynamic Analyses of 6-DOF PUS Type Parallel
//! Manipulators" (the paper, `../shared/paper.md`), and a motion planner on top of them.
//!
//! ## Where each equation lives
//!
//! | paper | module |
//! |---|---|
//! | Eq. 1 (orientation) | [`frames`] |
//! | Eqs. 2-3 (angular velocity and acceleration), Eqs. 4-5 (B_i, G) | [`kinematics::platform`] |
//! | Eqs. 6-11 (slider), Eqs. 12-19 (link, slender and exact) | [`kinematics::inverse`] |
//! | Jacobian, forward kinematics, T1 condition (Eq. 26) | [`kinematics::forward`] |
//! | Eqs. 20-29 (Newton-Euler), Eqs. 30-32 (friction), Eq. 34 (contributions) | [`dynamics`] |
//! | Appendix A.1 (the built-in machine "paper") | [`model`] |
//! | Section 4 test trajectories (circle, constant acceleration) | [`trajectories`] |
//! | Datasheet figures and workspace maps (issue 14) | [`capacity`] |
//!
//! ## Layers
//!
//! The math core ([`frames`], [`model`], [`calibration`], [`kinematics`], [`dynamics`], [`planner`], [`gcode`], [`capacity`],
//! [`trajectories`], [`cancel`], `linalg`) does no I/O, has no async code and knows no wire format. [`api`] holds the JSON
//! and TOML data-transfer types and their conversion to the core; [`plot`] draws an answer as an
//! SVG figure (pure, on top of `api`'s answer types); the binary (`src/main.rs`) holds the command
//! line.

// `!(x > limit)` is deliberate throughout: it is true for NaN, so a NaN fails every check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod allocator;
pub mod api;
pub mod calibration;
pub mod cancel;
pub mod capacity;
pub mod checks;
pub mod dynamics;
pub mod frames;
pub mod fuzzing;
pub mod gcode;
pub mod kinematics;
pub(crate) mod linalg;
pub mod model;
pub mod planner;
pub mod plot;
pub mod service;
pub mod study;
pub mod trajectories;
