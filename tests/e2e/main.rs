//! End-to-end tests: applications written as XML, loaded with the config crate, run in the
//! built-in simulator through `easyrobots_sim::Session` or the `easyrobots` binary, and
//! checked against ground truth and numbers worked out by hand.

mod accuracy;
mod actuation;
mod api;
mod bridge;
mod chase;
mod cli;
mod conflict;
mod dashboard;
mod determinism;
mod differential;
mod examples;
mod java;
mod loader_limits;
mod plots;
mod readme;
mod run;
mod ssl_vision;
mod swarm;
mod tour;
mod user_code;
mod util;
mod vision_loss;
mod vision_out;
mod wheel_declaration;
