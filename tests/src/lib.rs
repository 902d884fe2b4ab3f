//! Workspace-level integration tests of calib; the tests live in `tests/`.
