//! One module per subcommand.

pub(crate) mod compensate;
pub(crate) mod demo;
pub(crate) mod evaluate;
pub(crate) mod export;
pub(crate) mod fk;
pub(crate) mod identify;
pub(crate) mod ik;
pub(crate) mod plan;
pub(crate) mod redundancy;
pub(crate) mod robots;
pub(crate) mod simulate;
