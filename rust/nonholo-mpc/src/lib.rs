//! # nonholo-mpc
//!
//! Optimisation-based controllers (std): linear / LTV MPC on clarabel, NMPC, and the
//! explicit-MPC builder. This crate starts with the unicycle tracking-error model of
//! spec `mpc-apf.md` §8 that the MPC formulations are built on.
#![warn(missing_docs)]

pub mod error_model;
