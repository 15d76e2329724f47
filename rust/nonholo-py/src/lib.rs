//! Python bindings of nonholo: the private extension module `nonholo._native`.
//!
//! Thin by design: conversion and validation ([`convert`]), the error mapping ([`errors`]) and
//! one `register_*` per area. Every batch call validates and copies its input, dispatches the
//! model/controller enum once, computes with the GIL released, and hands its output buffer to
//! NumPy without another copy. The typed Python package `nonholo` wraps this module.

use pyo3::prelude::*;

mod controllers;
mod convert;
mod errors;
mod models;
mod mpc;
mod obstacles;
mod references;
mod scenarios;
mod sim;
mod spherical;

/// The native module. Import `nonholo` instead; this module is private.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register_errors(m)?;
    models::register_models(m)?;
    references::register_references(m)?;
    controllers::register_controllers(m)?;
    sim::register_sim(m)?;
    scenarios::register_scenarios(m)?;
    obstacles::register_obstacles(m)?;
    spherical::register_spherical(m)?;
    mpc::register_mpc(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
