//! # nonholo-mpc
//!
//! Optimisation-based controllers (std). This crate holds the models and matrices the MPC
//! formulations of spec `mpc-apf.md` stand on: the unicycle tracking-error model (§8) and the
//! condensed prediction of the quadratic programme (§9.2). The clarabel-backed online MPC and
//! the explicit-MPC builder (§9–§10) are built on these.
#![warn(missing_docs)]

pub mod condensed;
pub mod error_model;
pub mod explicit;
pub mod linalg;
