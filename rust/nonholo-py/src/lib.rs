//! Python bindings (`nonholo._native`).
