//! A lab test's set-up as validated (issue 37): which standard's index,
//! its end and cut-off, and the rigid fixtures (docs/lab.md).

use serde::Deserialize;

use crate::law::fixture::FixtureShape;

/// The standard a lab scene runs.
#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum LabTest {
    /// Semicircular bend, AASHTO T 393: the flexibility index.
    Scb,
    /// IDEAL-CT, ASTM D8225: the cracking tolerance index.
    IdealCt,
    /// Disk-shaped compact tension, ASTM D7313: the fracture energy.
    Dct,
    /// Indirect tension, AASHTO T 322 / ASTM D6931: the strength.
    Idt,
}

impl LabTest {
    /// The scene-file name.
    pub fn name(self) -> &'static str {
        match self {
            LabTest::Scb => "scb",
            LabTest::IdealCt => "ideal_ct",
            LabTest::Dct => "dct",
            LabTest::Idt => "idt",
        }
    }

    /// The standard's specimen thickness, m (the cut-off's reference).
    pub fn standard_thickness(self) -> f64 {
        match self {
            LabTest::IdealCt => 0.062,
            _ => 0.050,
        }
    }
}

/// One validated fixture.
#[derive(Debug, Clone, PartialEq)]
pub struct FixtureSpec {
    /// Its name.
    pub name: String,
    /// Section.
    pub shape: FixtureShape,
    /// Nominal position `[x, z]` (seated at the start), m.
    pub nominal: [f64; 2],
    /// Moves at `loading.velocity` along `direction` (else fixed).
    pub moving: bool,
    /// Unit direction of motion (the load fixture) or of approach (a
    /// support: opposite to the load's), `[x, z]`.
    pub direction: [f64; 2],
    /// Coulomb friction μ.
    pub friction: f64,
    /// E_w, Pa; `None`: δ·E_m of the mastic.
    pub modulus: Option<f64>,
    /// α_f.
    pub shear_ratio: f64,
    /// ζ of the normal dashpot.
    pub damping_ratio: f64,
}

/// A lab scene's test and fixtures.
#[derive(Debug, Clone, PartialEq)]
pub struct LabSetup {
    /// Which standard.
    pub test: LabTest,
    /// End of the run if the load has not fallen to the cut-off, m.
    pub end_displacement: f64,
    /// The cut-off load, N.
    pub cutoff_load: f64,
    /// Notch depth a of the formulas (SCB, DCT), m (0 otherwise).
    pub notch_depth: f64,
    /// DCT's W, m (0 otherwise).
    pub width_w: f64,
    /// The fixtures, the load fixture among them.
    pub fixtures: Vec<FixtureSpec>,
    /// Index of the load fixture.
    pub load_fixture: usize,
    /// The load fixture's speed rises to `loading.velocity` over this much
    /// travel, m (a lab machine's seating).
    pub seating_ramp: f64,
    /// The clip gauge's two points `[x, z]`, m, at mid-thickness (CMOD:
    /// the change of the distance between the particles nearest them).
    pub gauge: Option<[[f64; 2]; 2]>,
}
