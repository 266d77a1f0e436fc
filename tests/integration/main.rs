//! The one integration-test binary (one link step on 2 cores). Each module is one concern.
//! Expected values come from independent computations (closed forms, finite differences,
//! energy balance, a second formulation), never from the code under test.

mod abuse;
mod architecture;
mod bulk;
mod calibration;
mod calibration_example;
mod calibration_poses;
mod calibration_service;
mod cancel;
mod capacity;
mod checks;
mod cli;
mod drive;
mod dynamics;
mod feeds;
mod friction;
mod fuzz;
mod gcode;
mod gcode_frame;
mod gcode_rules;
mod kinematics;
mod leg_geometry;
mod machine;
mod machine_friction;
mod memory;
mod model;
mod openapi;
mod plan;
mod plot;
mod profile;
mod robot_files;
mod security;
mod service;
mod streaming;
mod trajectory;
mod waypoints;
