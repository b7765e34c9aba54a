//! nullspace — a planning server that steers a redundant arm so that its end-effector follows a
//! moving target while its body stays clear of moving obstacles (gradient projection on
//! superquadric pseudo-distances).
//!
//! # Layout
//! Dependencies point down this list only; the math core (`frames`, `kinematics`, `geometry`,
//! `planner`) knows nothing of HTTP, JSON transport, clocks or threads.
//!
//! - [`frames`]: poses, twists, rotations, Euler X-Y-Z / Z-Y-X, the rate map N(ψ), prediction.
//! - [`kinematics`]: DH chain, FK of every frame, tool Jacobian, key points and their Jacobians;
//!   [`kinematics::free_floating`]: mass properties, momentum matrices, generalised Jacobian J_g.
//! - [`geometry`]: superquadric primitives (S and ∇S), envelopes, obstacles as rigid bodies,
//!   true solids and exact Euclidean clearance (parry3d).
//! - [`planner`]: pseudo-distances, objective and gradient, adaptive gain, the step, joint limits.
//! - [`sim`]: scenarios, motion models, the stepping loop, Frames, traces and figures.
//! - [`server`]: the planning server — REST, WebSocket, sessions, OpenAPI, persistence, metrics
//!   (uses `sim`; nothing below it knows of HTTP).
//! - [`probe`]: the `nullspace probe` contract (reference-vector cases in, every intermediate out).
//! - [`probe::free_floating`]: the same for free-floating files (mass properties in; H_b, H_bm, J_g… out).
#![warn(missing_docs)]

mod cpu;
pub mod frames;
pub mod geometry;
pub mod kinematics;
pub(crate) mod lane;
pub mod planner;
pub mod probe;
pub mod server;
pub mod sim;
