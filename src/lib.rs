//! # gkdem
//!
//! A discrete element simulator for the fracture of asphalt materials, after
//! Câmara et al., *Incremental Viscoelastic Damage Contact Models for Asphalt
//! Mixture Fracture Assessment*, Infrastructures 2024, 9, 118.
//!
//! The data flows one way: scene file ([`scene`]) → contact laws ([`law`]) →
//! steps ([`run`]) → samples → outputs ([`output`]); [`study`] runs families
//! of scenes. The physics contract is `../shared/SPEC.md`.
#![warn(missing_docs)]
#![cfg_attr(not(test), deny(clippy::unwrap_used))]

pub mod dem;
pub mod error;
pub mod gpu;
pub mod io;
pub mod law;
pub mod output;
pub mod run;
pub mod scene;
pub mod specimen;
pub mod study;
pub mod units;

pub use error::{Error, Result};
