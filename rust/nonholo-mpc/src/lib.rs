//! # nonholo-mpc
//!
//! Optimisation-based controllers (std). This crate holds the models and matrices the MPC
//! formulations of spec `mpc-apf.md` stand on: the unicycle tracking-error model (§8) and the
//! condensed prediction of the quadratic programme (§9.2). The clarabel-backed online MPC and
//! the explicit-MPC builder (§9–§10) are built on these: [`online`] (linear / LTV MPC on
//! clarabel, with an exact active-set polish), [`explicit`] (the mpQP builder). [`supervisor`] holds the MPC + APF
//! avoidance supervisor (§12) over a pluggable TRACK law.
#![warn(missing_docs)]

pub mod condensed;
mod dense;
pub mod dual_active;
pub mod error_model;
pub mod explicit;
pub mod linalg;
pub mod nmpc;
pub mod online;
pub mod polish;
pub mod prediction;
pub mod qp;
pub mod safety;
pub mod supervisor;
