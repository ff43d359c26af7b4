//! # imubench
//!
//! Simulates the MEMS accelerometers and gyroscopes of phones on a virtual robot arm and
//! checks that calibration and orientation estimators recover the errors it injected: the
//! software form of the robot-arm benchmark of the iPhone 4 and Nokia N97 (An, 2012).
//!
//! The modules follow the data: [`scenario`] (TOML -> validated scenario) -> [`arm`]
//! (trajectory and imperfections) -> [`truth`] (ideal inputs in frame A) -> [`sensor`]
//! (the error chain, with the optional [`sensor::physics`] terms beyond the thesis: lever
//! arm, Earth rate, temperature, output low-pass, time offset between the streams) ->
//! [`generate`] (the sample loop) -> [`pipeline`] (generate, then write) -> [`dataset`]
//! (the files) -> [`estimate`] (the thesis' estimators) -> [`validate`] (imubench's
//! estimates against the truth) and [`score`] (anyone's estimates against the truth, same
//! tolerances) -> [`report`]; [`sweep`] runs the what-if sweeps over all of it.
//!
//! ## Layers
//!
//! A module uses only modules on floors below its own; modules on one floor do not use
//! each other. `tests/architecture.rs` reads this list (the one place the order is
//! written) and fails on any `crate::` path that points up or sideways; a module it lists
//! need not exist yet, but every module declared here must be listed.
//! `docs/architecture.md` walks through adding an error term and an estimator on these
//! floors.
//!
//! - floor 12: `cli`, `fuzzing` — the command line; the fuzz targets' entry points
//! - floor 11: `score`, `sweep` — anyone's estimates against the truth; what-if sweeps
//! - floor 10: `report` — renders the analysis: tables, pages, figures
//! - floor 9: `analysis` — every estimator run on one dataset
//! - floor 8: `validate` — predictions and tolerances: imubench's estimates against the truth
//! - floor 7: `estimate` — the estimators, pure functions of the samples
//! - floor 6: `pipeline` — generate, then write (to disk or in memory)
//! - floor 5: `dataset`, `generate` — the files, written from rows they are handed, and
//!   read; the sample loop
//! - floor 4: `sensor` — the error chain, its optional physics terms included
//! - floor 3: `truth` — the ideal inputs a perfect sensor would read
//! - floor 2: `arm` — trajectories and the arm's imperfections
//! - floor 1: `rng`, `scenario` — named random streams; the validated scenario
//! - floor 0: `frames`, `time`, `xml` — typed frames; integer-ns sample times; text
//!   escaped for XML (page, figures, JUnit)
//!
//! Against the sketch this shape was drawn from, three choices: the one-module-per-floor
//! chain `arm` < `truth` < `sensor` (the optional physics need the arm's imperfections and
//! the ideal inputs, and the ideal inputs need the arm state, so they cannot be peers);
//! `dataset` beside `generate` rather than above it, so the test itself proves the files
//! never call the simulator (the row type they share lives in [`sensor`]); and
//! [`pipeline`] as its own floor instead of inside `cli`, because `sweep` needs the same
//! generate-then-reduce path in memory.
//!
//! ## Conventions
//! - **World frame W**: Z points down along gravity; X, Y horizontal.
//! - **Arm-tip / phone frame A** (thesis Sec. 1): X out of the back of the phone, Y along
//!   the short side (right), Z along the long side (down). At the home pose A = W.
//! - **Sensor frame S**: the sensor's axes, related to A by the mounting rotation `R_SA`
//!   (A -> S) and the axes' non-orthogonality `T`.
//! - **Pose** (thesis Fig. 2.2): axis `u = (cos phi cos psi, cos phi sin psi, sin phi)` in W,
//!   angle theta about it, `R_WA = Rot(u, theta)`; gravity in A is `g_A = R_WA^T e_z`, so
//!   at theta = 0 an ideal accelerometer reads (0, 0, +1) g. `(phi, theta)` and
//!   `(phi +- 180, -theta)` are the same pose.
//! - **Accelerometer sign** (thesis Eq. 2.1): at rest it reads the gravity direction in its
//!   own frame in g; with linear acceleration `a` it reads `g_A - a_A / g`. This is the
//!   opposite of the specific-force convention of EuRoC, Kalibr and Android; exporters
//!   convert (`f = -9.80665 * reading` m/s^2).
//! - **Gyroscope**: the angular velocity of A relative to W, expressed in S, deg/s.
//! - **Quaternions**: `[w, x, y, z]`, Hamilton, unit norm, `w >= 0`
//!   ([`frames::quat_to_wxyz`] is the one conversion from nalgebra).
//! - **Time**: integer nanoseconds; sample k at `round(k * 1e9 / rate_hz)`.
//! - **Random numbers**: ChaCha8, one stream per (seed, sensor, error term, segment)
//!   ([`rng`]). Same scenario + seed + version gives byte-identical output on the same
//!   platform for any thread count; on another platform the maths library (sin, cos,
//!   exp) may differ in the last bit.
//!
//! What the types do not guard: raw nalgebra values inside the kernels carry no frame,
//! and units live in names (`_deg`, `_rad`, `_dps`, `_g`, `_ns`), not in types.
#![deny(missing_docs)]
// Index loops over the three axes read more clearly than iterator chains in numeric code.
#![allow(clippy::needless_range_loop)]

pub mod analysis;
pub mod arm;
pub mod cli;
pub mod dataset;
pub mod estimate;
pub mod frames;
pub mod fuzzing;
pub mod generate;
pub mod pipeline;
pub mod report;
pub mod rng;
pub mod scenario;
pub mod score;
pub mod sensor;
pub mod sweep;
pub mod time;
pub mod truth;
pub mod validate;
pub mod xml;
