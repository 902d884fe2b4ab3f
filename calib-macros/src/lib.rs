//! Procedural macros of `calib`.
//!
//! This crate will hold the `robot!` macro, which reads an MDH table written inline or a URDF
//! file at compile time and generates a monomorphised robot type. It has no items yet: until
//! the macro lands, robots are built at run time with `calib::MdhModel` (see the `robots` crate).
