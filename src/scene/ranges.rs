//! Plausible ranges of a scene's physical inputs (issue 36, item 7).
//!
//! Every physical value a scene carries is checked against the range of
//! its quantity here, after the other checks of the validation (so a more
//! specific refusal, such as a run of too many steps, still comes first).
//! A value outside is refused (exit 2) with the value, the range and the
//! reason — unless the scene lists its key (or a prefix of it) in
//! `scene.allow_out_of_range`, which turns the refusal into a warning that
//! `gkdem check` prints and `summary.json` keeps.
//!
//! The ranges are decades wide: they catch 1e-300 and 1e300, a missing
//! unit (`"2.0"` for `"2.0 MPa"`) and values no material has, not a
//! research choice. docs/DECISIONS.md "Plausible ranges" points here.

/// The plausible range of one quantity, in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlausibleRange {
    /// What the quantity is (for messages).
    pub quantity: &'static str,
    /// Smallest plausible value, SI, inclusive.
    pub min: f64,
    /// Largest plausible value, SI, inclusive.
    pub max: f64,
    /// The SI unit (empty for dimensionless ratios).
    pub unit: &'static str,
    /// Why these bounds, in a few words (shown in the refusal).
    pub why: &'static str,
}

impl PlausibleRange {
    /// Whether `v` lies in the range (bounds included).
    pub fn contains(&self, v: f64) -> bool {
        v >= self.min && v <= self.max
    }

    /// `"1e3 Pa to 1e12 Pa"`.
    pub fn describe(&self) -> String {
        format!(
            "{} to {}",
            with_unit(self.min, self.unit),
            with_unit(self.max, self.unit)
        )
    }

    /// Why `v` is refused: the value, the range with units and the reason.
    pub fn complaint(&self, v: f64) -> String {
        format!(
            "{} is not a plausible {}: the plausible range is {} ({})",
            with_unit(v, self.unit),
            self.quantity,
            self.describe(),
            self.why
        )
    }
}

/// A number and its unit as a message shows it: plain from 1e-3 to below
/// 1e3, else in exponent form (`1e-30 Pa`, `1e3 Pa`, `6.12e6 Pa`).
pub fn with_unit(v: f64, unit: &str) -> String {
    let a = v.abs();
    let n = if a == 0.0 || (1e-3..1e3).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    };
    if unit.is_empty() {
        n
    } else {
        format!("{n} {unit}")
    }
}

/// Elastic moduli: the Maxwell and Kelvin springs of the GK laws, the
/// modulus of the elastic laws and of the walls. 1 kPa is about the
/// relaxation modulus of asphalt binder at high temperature and long
/// times, the softest a bonded contact can be; 1 TPa is diamond's
/// Test temperatures, K. −60 °C is below any low-temperature cracking
/// test (DCT and IDT run down to about −36 °C), +100 °C above the
/// hottest binder grade's test (PG 82); a bare 25 reads as 25 K and is
/// refused here.
pub const TEMPERATURE: PlausibleRange = PlausibleRange {
    quantity: "temperature",
    // The materials' range (a hair wide: "-60 °C" is 213.149999… K).
    min: *crate::material::TEMPERATURE_RANGE.start(),
    max: *crate::material::TEMPERATURE_RANGE.end(),
    unit: "K",
    why: "−60 °C to +100 °C spans the asphalt tests; write °C as \"25 °C\" (a bare number is K)",
};

/// (≈1.1 TPa), the stiffest solid. The paper's values: 0.19–61 GPa.
pub const MODULUS: PlausibleRange = PlausibleRange {
    quantity: "modulus",
    min: 1e3,
    max: 1e12,
    unit: "Pa",
    why: "1 kPa is a hot binder's long-time modulus, 1 TPa diamond's; the paper's are 0.19–61 GPa",
};

/// Dashpot viscosities of the GK laws. 1 mPa·s is water's: no phase of
/// an asphalt, not even the binder at its mixing temperature (≈0.2 Pa·s),
/// is thinner. Above 1e16 Pa·s (glass at its transition ≈1e12) a dashpot
/// on a contact of the paper's moduli relaxes over ≳ 1e5 s: it never moves
/// within a run (leave the Maxwell viscosity out for no dashpot). The
/// paper's values: 1.9e8–2.5e10 Pa·s.
pub const VISCOSITY: PlausibleRange = PlausibleRange {
    quantity: "viscosity",
    min: 1e-3,
    max: 1e16,
    unit: "Pa·s",
    why: "1 mPa·s is water's; above 1e16 Pa·s a dashpot never moves within a run; the paper's are 1.9e8–2.5e10 Pa·s",
};

/// Contact strengths: the tensile strength σ_t and the cohesion τ. 1 kPa
/// is about a weak soil's cohesion; 1 GPa a high-strength steel's tensile
/// strength, far above any rock's. The paper's values: 1–49 MPa.
pub const STRENGTH: PlausibleRange = PlausibleRange {
    quantity: "strength",
    min: 1e3,
    max: 1e9,
    unit: "Pa",
    why: "1 kPa is a weak soil's cohesion, 1 GPa a steel's tensile strength; the paper's are 1–49 MPa",
};

/// Fracture energies G_I and G_II. 1e-3 J/m² is below twice the surface
/// energy of any solid (≳ 0.1 J/m²); 1e6 J/m² is above the toughest
/// steels' J_Ic (≈1e5–1e6). The paper's values: 33–350 J/m² in mode I,
/// 56,440 J/m² in mode II.
pub const FRACTURE_ENERGY: PlausibleRange = PlausibleRange {
    quantity: "fracture energy",
    min: 1e-3,
    max: 1e6,
    unit: "J/m²",
    why: "below any solid's surface energy, or above the toughest steel's; the paper's are 33–56,440 J/m², i.e. 0.033–56.44 N/mm",
};

/// Particle densities. From a rigid foam's ≈100 kg/m³ to osmium's
/// 22,590 kg/m³ (granite 2,650, mastic 2,200). Mass scaling belongs in
/// `time.mass_scaling`, not in the density.
pub const DENSITY: PlausibleRange = PlausibleRange {
    quantity: "density",
    min: 100.0,
    max: 25_000.0,
    unit: "kg/m³",
    why:
        "from a rigid foam's to osmium's 22,590 kg/m³; scale masses with time.mass_scaling instead",
};

/// The adjustment coefficient δ of eq. 20 (κ = E·A_c/L·δ). It calibrates
/// the contact stiffness and is of order 1 (the paper's 1, 1.88, 2, 3.15);
/// a factor of 1000 either way is a unit slip in E, to be fixed there.
pub const ADJUSTMENT: PlausibleRange = PlausibleRange {
    quantity: "adjustment coefficient δ",
    min: 1e-3,
    max: 1e3,
    unit: "",
    why: "δ calibrates κ = E·A_c/L·δ and is of order 1, the paper's 1–3.15; a factor 1000 is a unit slip in E",
};

/// The shear-to-normal stiffness ratio α (0 = no shear). DEM practice
/// uses 0–1 (the paper 0.10); above 1 the shear spring is stiffer than
/// the normal one, a negative Poisson ratio in random packings. 10 leaves
/// room for what-ifs.
pub const SHEAR_RATIO: PlausibleRange = PlausibleRange {
    quantity: "shear ratio α",
    min: 0.0,
    max: 10.0,
    unit: "",
    why: "α = k_s/k_n is 0–1 in DEM practice, the paper's 0.10; above 1 shear is stiffer than tension",
};

/// Friction coefficients μ (0 = frictionless). Rock, asphalt and most
/// dry contacts slide at 0.1–1.5, rubber on a rough surface at up to
/// about 3; 10 is far beyond any measured one (the paper's 0.5).
pub const FRICTION: PlausibleRange = PlausibleRange {
    quantity: "friction coefficient μ",
    min: 0.0,
    max: 10.0,
    unit: "",
    why: "measured dry friction lies in 0.1–1.5, rubber's up to about 3; the paper's is 0.5",
};

/// The mass scaling factor (SPEC §7). At least 1 by definition; ×1e6 mass
/// lets Δt grow 1000×, far beyond where inertia stays negligible (the
/// reproductions use up to 512, each checked against a slower setting).
pub const MASS_SCALING: PlausibleRange = PlausibleRange {
    quantity: "mass scaling factor",
    min: 1.0,
    max: 1e6,
    unit: "",
    why: "×1e6 mass lets Δt grow ×1000, far beyond quasi-static; the reproductions use up to 512",
};

/// Velocities: the prescribed loading velocity and the random initial
/// speed (0 is allowed where it means none). 1 nm/s takes a day to open
/// a 2 mm contact by 4 %; 10 km/s is above the wave speed of any rock
/// (granite ≈6 km/s): a shock, not a fracture test. The paper's 2e-5 to
/// 8e-4 m/s; the lattice verification imposes its strain in one step at
/// 1,200 m/s.
pub const VELOCITY: PlausibleRange = PlausibleRange {
    quantity: "velocity",
    min: 1e-9,
    max: 1e4,
    unit: "m/s",
    why: "1 nm/s takes days to load a specimen, 10 km/s is above any rock's wave speed; the paper's are 2e-5–8e-4 m/s",
};

/// The time step Δt. 1 ps is below the critical step of the stiffest,
/// lightest, smallest particle the other ranges allow (r·√(ρ/E) ≈ 0.5 µm
/// × √(100 / 1e12) ≈ 5e-12 s); above 10 s a step resolves no retardation
/// time of an asphalt (Table 1's lie between 0.03 and 24 s), even in the
/// kinematic two-particle test. The paper's: 1.98e-7–5.69e-7 s.
pub const TIME_STEP: PlausibleRange = PlausibleRange {
    quantity: "time step",
    min: 1e-12,
    max: 10.0,
    unit: "s",
    why: "below any critical step the other ranges allow, or longer than any retardation time; the paper's are 2e-7–6e-7 s",
};

/// Particle sizes: the two-particle diameter, the mastic diameters, the
/// lattice spacing, the aggregate sieves and the diameters of the
/// aggregate classes' mean volumes. Mineral filler is no finer than about
/// 1 µm; the largest aggregates (ballast, rip-rap) are below 1 m. The
/// paper's: 1.5–12.5 mm.
pub const PARTICLE_SIZE: PlausibleRange = PlausibleRange {
    quantity: "particle size",
    min: 1e-6,
    max: 1.0,
    unit: "m",
    why: "filler is no finer than about 1 µm, no aggregate is a metre; the paper's are 1.5–12.5 mm",
};

/// The specimen's sides. At least a few of the smallest particles (10 µm);
/// at most a 10 m pavement section (the memory budget refuses far smaller
/// ones on most machines). The paper's: 6.25–80 mm.
pub const SPECIMEN_SIZE: PlausibleRange = PlausibleRange {
    quantity: "specimen size",
    min: 1e-5,
    max: 10.0,
    unit: "m",
    why:
        "a few of the smallest particles up to a 10 m pavement section; the paper's are 6.25–80 mm",
};

/// The notch depth and height (0 = no notch). A notch finer than the
/// smallest particle (1 µm) cuts nothing; none is longer than the largest
/// specimen (10 m). The paper's: 8 mm.
pub const NOTCH_SIZE: PlausibleRange = PlausibleRange {
    quantity: "notch size",
    min: 1e-6,
    max: 10.0,
    unit: "m",
    why: "finer than any particle cuts nothing, no specimen is longer than 10 m; the paper's is 8 mm, and 0 means no notch",
};

/// Volumes: the total mastic volume and each aggregate class's volume.
/// From one 1 µm particle (1e-18 m³) to a 10 m cube (1e3 m³), the
/// particle and specimen ranges' extremes. The paper's mixture: 2.1e-5–6.1e-5 m³.
pub const VOLUME: PlausibleRange = PlausibleRange {
    quantity: "volume",
    min: 1e-18,
    max: 1e3,
    unit: "m³",
    why: "one 1 µm particle up to a 10 m cube; the paper's mixture has 2.1e-5–6.1e-5 m³",
};

/// Every range, for the docs and the tests.
pub const ALL: &[PlausibleRange] = &[
    MODULUS,
    VISCOSITY,
    STRENGTH,
    FRACTURE_ENERGY,
    DENSITY,
    ADJUSTMENT,
    SHEAR_RATIO,
    FRICTION,
    MASS_SCALING,
    VELOCITY,
    TIME_STEP,
    PARTICLE_SIZE,
    SPECIMEN_SIZE,
    NOTCH_SIZE,
    VOLUME,
];

/// The keys (or key prefixes) a scene's `scene.allow_out_of_range` lists.
/// `contacts.mastic_mastic` allows every value of that section;
/// `kelvin[0]` and `kelvin.0` are the same key.
#[derive(Debug, Clone, Default)]
pub struct AllowList(Vec<String>);

impl AllowList {
    /// The list as the scene gives it (entries already checked non-empty).
    pub fn new(entries: &[String]) -> Self {
        Self(entries.iter().map(|e| normalise(e)).collect())
    }

    /// Whether `key` is allowed: an entry equals it or is a prefix of it
    /// ending at a `.`.
    pub fn allows(&self, key: &str) -> bool {
        let key = normalise(key);
        self.0.iter().any(|e| {
            key == *e
                || key
                    .strip_prefix(e.as_str())
                    .is_some_and(|rest| rest.starts_with('.'))
        })
    }
}

/// `a.kelvin[0].modulus` → `a.kelvin.0.modulus`, trimmed.
fn normalise(key: &str) -> String {
    key.trim()
        .replace('[', ".")
        .replace(']', "")
        .trim_end_matches('.')
        .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_are_ordered_and_explained() {
        for r in ALL {
            assert!(r.min >= 0.0 && r.min < r.max, "{}", r.quantity);
            assert!(r.max.is_finite());
            assert!(!r.why.is_empty());
        }
        assert!(MODULUS.contains(3.12e9) && !MODULUS.contains(1e-297));
        assert!(STRENGTH
            .complaint(1e-30)
            .contains("1e-30 Pa is not a plausible strength"));
        assert!(STRENGTH.complaint(1e-30).contains("1e3 Pa to 1e9 Pa"));
        assert_eq!(with_unit(6.12e6, "Pa"), "6.12e6 Pa");
        assert_eq!(ADJUSTMENT.describe(), "0.001 to 1e3");
        assert_eq!(with_unit(0.5, ""), "0.5");
    }

    #[test]
    fn an_allow_list_matches_keys_and_prefixes() {
        let a = AllowList::new(&["contacts.mastic_mastic.kelvin.0".into(), "dynamics".into()]);
        assert!(a.allows("contacts.mastic_mastic.kelvin[0].modulus"));
        assert!(a.allows("dynamics.mastic_density"));
        assert!(!a.allows("contacts.mastic_mastic.kelvin[1].modulus"));
        assert!(!a.allows("dynamicsx.mastic_density"));
        assert!(!a.allows("contacts.mastic_mastic.maxwell.modulus"));
        let b = AllowList::new(&["contacts.mastic_mastic.kelvin[0].modulus".into()]);
        assert!(b.allows("contacts.mastic_mastic.kelvin.0.modulus"));
    }
}
