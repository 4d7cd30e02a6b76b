//! # gkdem
//!
//! A discrete element simulator for the fracture of asphalt materials, after
//! Câmara et al., *Incremental Viscoelastic Damage Contact Models for Asphalt
//! Mixture Fracture Assessment*, Infrastructures 2024, 9, 118.
//!
//! The physics contract is `../shared/SPEC.md`; decisions beyond it are in
//! `docs/DECISIONS.md`.
//!
//! ## Module map
//!
//! Data flows one way: scene → specimen → model and state → stepper →
//! samples → outputs. A module may use only the modules listed before it
//! (`tests/architecture.rs` checks every `crate::` path in `src/` against
//! this list, so the list is the import graph's order, not a wish):
//!
//! 1. `error` — the error type and the exit codes; uses nothing.
//! 2. `units` — quantities with units in scene files (`"6.12 MPa"`).
//! 3. `io` — atomic writes, folder locks, the framed, checksummed binary format.
//! 4. `law` — the contact laws as pure f64 functions (GK, GK-Brittle, GK-Bilinear, elastic, BRM, BRM-NT, BSM, wall).
//! 5. `material` — viscoelastic materials: the GK chain at a reference temperature (direct, relaxation or creep Prony series), shift factors a_T(T), complex modulus, creep compliance, relaxation modulus.
//! 6. `lab` — the lab's cracking tests: the standards' indices (SCB flexibility index, IDEAL-CT CTindex, DCT fracture energy, IDT strength) from a load–displacement record.
//! 7. `scene` — scene files: parsing, `--set` overrides, validation, the specimen request.
//! 8. `specimen` — packings, the Laguerre tessellation, notches, the specimen file and its cache.
//! 9. `dem` — the model, the state, the f64 CPU stepper, the `Stepper` trait, the Δt_c bound and watchdog, damage measures, checkpoints.
//! 10. `gpu` — the wgpu device, buffers and passes; the GPU stepper.
//! 11. `record` — plain result types: samples, summaries, Table 10 rows.
//! 12. `output` — CSV, JSON, PNG, MCAP, VTK, specimen reports.
//! 13. `run` — the driver: backend choice, budgets, signals, the run loop, resume, bench.
//! 14. `study` — families of runs: parameter studies, error against run time.
//! 15. `calibrate` — fitting scene parameters to measured curves and values: CMA-ES over sweeps, the misfit, the report.
#![warn(missing_docs)]
#![cfg_attr(not(test), deny(clippy::unwrap_used))]

pub mod calibrate;
pub mod dem;
pub mod error;
pub mod gpu;
pub mod io;
pub mod lab;
pub mod law;
pub mod material;
pub mod output;
pub mod record;
pub mod run;
pub mod scene;
pub mod specimen;
pub mod study;
pub mod units;

pub use error::{Error, Result};
