#![doc = include_str!("../../README.md")]
//!
//! (This crate holds the workspace-level integration tests in `tests/`; its documentation is the
//! README, so that the README's examples run as doctests.)
