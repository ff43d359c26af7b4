//! One integration-test binary, a module per area.
#![allow(clippy::needless_range_loop)]

mod common;

mod cli;
mod conventions;
mod determinism;
mod error_model;
mod figures;
mod independent_reader;
mod thesis;
