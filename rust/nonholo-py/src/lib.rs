//! Python bindings of nonholo: the private extension module `nonholo._native`.
//!
//! Thin by design: every Python class is a builder of a system-layer spec
//! ([`nonholo_sim::system`]), converted by `spec.rs` (keyword arguments, `to_dict`/`from_dict`,
//! pickling and attribute access all read and write the same spec a scenario file holds);
//! `convert.rs` checks arrays, `errors.rs` maps errors. Every batch call validates and copies its
//! input, computes with the GIL released, and hands its output buffer to NumPy without another
//! copy. The typed Python package `nonholo` wraps this module.
// The doc comments of the classes and methods are Python docstrings (reST, units in plain
// brackets such as `[m]`): rustdoc's link syntax does not apply to them.
#![allow(rustdoc::broken_intra_doc_links)]

use pyo3::prelude::*;

mod controllers;
mod convert;
mod errors;
mod evaluate;
mod explicit_mpc;
mod formation;
mod fuzzy;
mod linear_mpc;
mod models;
mod motions;
mod obstacles;
mod references;
mod scenarios;
mod spec;
mod spherical_laws;
mod spherical_model;
mod system;
mod trajectory;

/// The native module. Import `nonholo` instead; this module is private.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register_errors(m)?;
    models::register_models(m)?;
    spherical_model::register_spherical_model(m)?;
    references::register_references(m)?;
    motions::register_motions(m)?;
    obstacles::register_obstacles(m)?;
    controllers::register_controllers(m)?;
    spherical_laws::register_spherical_laws(m)?;
    fuzzy::register_fuzzy(m)?;
    formation::register_formation(m)?;
    linear_mpc::register_linear_mpc(m)?;
    explicit_mpc::register_explicit_mpc(m)?;
    trajectory::register_trajectory(m)?;
    system::register_system(m)?;
    scenarios::register_scenarios(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
