//! Workspace-level integration tests of calib: one binary, one module per subject.

// A std test binary: the no_std import lints of the workspace are for the library crates.
#![allow(clippy::std_instead_of_core, clippy::alloc_instead_of_core)]

mod alloc_free;
mod common;
mod compensate;
mod compliance;
mod dims;
mod identify;
mod ik;
mod jacobian;
mod kinematics;
mod layout;
mod macro_robot;
mod measure;
mod plan;
mod redundancy;
mod robots;
mod ui;
mod urdf;
mod zu18_paper;
