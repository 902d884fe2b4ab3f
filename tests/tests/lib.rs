//! Workspace-level integration tests of calib: one binary, one module per subject.

mod alloc_free;
mod common;
mod jacobian;
mod kinematics;
mod urdf;
