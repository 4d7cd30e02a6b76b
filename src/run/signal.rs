//! The signal flag of [`crate::io::signal`], where the driver looks for it.

pub use crate::io::signal::{check, install, interrupted, reset};
