//! Viscoelastic materials: the macroscopic GK chain at a reference
//! temperature, given directly, as a relaxation Prony series or as a
//! creep Prony series; the shift-factor law that moves it to another
//! temperature; and the response functions (complex modulus, creep
//! compliance, relaxation modulus) a user checks before a run.
//!
//! A scene's contact type names a material (`material = "file.toml"` or
//! an inline `[contacts.<type>.material]` table); the scene's
//! `loading.temperature` picks the temperature, and eq. 20 scales the
//! shifted chain to each contact as it does the GK units given directly.

pub mod chain;
mod file;
pub mod fit;
mod roots;
pub mod shift;

pub use chain::{chain_of_relaxation, GkChain, RelaxationSeries};
pub use file::{Material, RawMaterial, RawPair, TEMPERATURE_RANGE};
pub use shift::ShiftLaw;

#[cfg(test)]
mod tests;
