//! The paper's cases as data: `scenarios/paper/cases.toml`, read and
//! validated once (compiled in, so `gkdem reproduce` needs no file beside
//! the binary to know its cases), with the types that describe a case and
//! what the paper says of it.
//!
//! A case is a two-particle figure study with the §4 trends the paper
//! states (`[[case.trend]]`), or a specimen scene with a named set of
//! comparisons (`compare = "…"`, a `[[compare.NAME]]` list). Adding a case
//! is adding an entry to the file; `tests/reproduce.rs` checks that every
//! case's file exists and loads.

use std::collections::BTreeMap;
use std::sync::LazyLock;

use serde::{Deserialize, Serialize};

/// The catalogue's text, compiled in.
pub const CATALOGUE_TOML: &str = include_str!("../../scenarios/paper/cases.toml");

/// Pa per MPa.
pub(crate) const MPA: f64 = 1e6;

/// Where the catalogue lives in the repository (for messages).
pub const CATALOGUE_PATH: &str = "scenarios/paper/cases.toml";

/// A quantity of one two-particle run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// Peak stress, Pa.
    Peak,
    /// Strain at the end of the run (the contact broke, or the end strain).
    FailureStrain,
    /// Post-peak ductility: the strain from the peak until the stress has
    /// fallen below half the peak (to the run's end if it never does).
    Softening,
}

impl Quantity {
    /// Its column heading.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Peak => "peak stress (MPa)",
            Quantity::FailureStrain => "strain at failure (%)",
            Quantity::Softening => "post-peak strain to half the peak (%)",
        }
    }

    /// A value in the heading's unit.
    pub fn shown(self, v: f64) -> String {
        match self {
            Quantity::Peak => format!("{:.4}", v / 1e6),
            _ => format!("{:.4}", v * 100.0),
        }
    }
}

/// What a quantity does across a figure panel's variants, in file order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Relation {
    /// Strictly increasing.
    Rises,
    /// Strictly decreasing.
    Falls,
    /// Every variant within this relative distance of the first (the reference).
    SameAsFirst(f64),
    /// No variant above the first (the reference).
    NotAboveFirst,
    /// Equal to these values, in order, to 1e-3 relative (the input strengths, Pa).
    Equals(Vec<f64>),
    /// Every variant below this value (Pa).
    Below(f64),
}

impl Relation {
    /// The relation in words.
    pub fn text(&self) -> String {
        match self {
            Relation::Rises => "rises".into(),
            Relation::Falls => "falls".into(),
            Relation::SameAsFirst(t) => format!("within {} % of the reference", t * 100.0),
            Relation::NotAboveFirst => "no higher than the reference".into(),
            Relation::Equals(v) => format!(
                "equals the input ({}) MPa",
                v.iter()
                    .map(|x| format!("{}", x / 1e6))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            Relation::Below(x) => format!("stays below {} MPa", x / 1e6),
        }
    }

    /// Whether `values` (in variant order) satisfy the relation.
    pub fn holds(&self, values: &[f64]) -> bool {
        if values.is_empty() || values.iter().any(|v| !v.is_finite()) {
            return false;
        }
        let first = values[0];
        match self {
            Relation::Rises => values.windows(2).all(|w| w[1] > w[0]),
            Relation::Falls => values.windows(2).all(|w| w[1] < w[0]),
            Relation::SameAsFirst(t) => values.iter().all(|v| (v - first).abs() <= t * first.abs()),
            Relation::NotAboveFirst => values.iter().all(|v| *v <= first * (1.0 + 1e-9)),
            Relation::Equals(want) => {
                want.len() == values.len()
                    && values
                        .iter()
                        .zip(want)
                        .all(|(v, w)| (v - w).abs() <= 1e-3 * w.abs())
            }
            Relation::Below(x) => values.iter().all(|v| v < x),
        }
    }
}

/// One of the paper's §4 statements about a figure panel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Trend {
    /// The study panel it is about (as the study file names it).
    pub panel: String,
    /// The variants (labels, the reference first) it is about; empty: the
    /// whole panel.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub only: Vec<String>,
    /// The quantity.
    pub quantity: Quantity,
    /// What it does across the panel's variants.
    pub relation: Relation,
    /// The paper's words, with the section.
    pub paper: String,
}

/// A number of a specimen run that the paper states.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// Peak of the top-wall stress on the gross section, MPa.
    PeakGross,
    /// Peak on the net (ligament) section, MPa.
    PeakNet,
    /// Strain at the peak, %.
    StrainAtPeak,
    /// Broken contacts at the end.
    BrokenAtEnd,
    /// Contacts with D > 0.75 at the end.
    #[serde(rename = "over_0_75_at_end")]
    Over075AtEnd,
    /// Contacts with D > 0.75 at the sample nearest the peak, % of the
    /// damage-capable contacts.
    #[serde(rename = "over_0_75_at_peak_pct")]
    Over075AtPeakPct,
    /// Contacts with D > 0.75 at the end, % of the damage-capable ones.
    #[serde(rename = "over_0_75_at_end_pct")]
    Over075AtEndPct,
    /// Damage measure of a contact type (index into `dem::TALLY_NAMES`) at the end, %.
    DamageAtEndPct(usize),
    /// Damage measure of the notch zone at the end, %.
    NotchZoneDamageAtEndPct,
    /// A Table 10 cell: contacts of a type (index into `dem::TALLY_NAMES`)
    /// with D = 1 (`broken`) or D > 0.75, in the notch zone or the whole specimen.
    #[serde(rename = "table10")]
    Table10 {
        /// Contact type index.
        ty: usize,
        /// Notch zone (else the whole specimen).
        notch: bool,
        /// Count D = 1 (else D > 0.75).
        broken: bool,
    },
    /// Gross peak against another case's gross peak, % difference.
    PeakAgainst(String),
}

/// What the paper gives for a metric.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PaperValue {
    /// A stated number (in the metric's unit).
    Number(f64),
    /// A stated range.
    Range(f64, f64),
    /// Only drawn in a figure: gkdem's value is shown for reading against it.
    Figure(String),
}

/// A paper figure or number to set beside a specimen case's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Compare {
    /// What is measured.
    pub metric: Metric,
    /// The paper's value.
    pub paper: PaperValue,
    /// Where the paper says it.
    pub source: String,
}

/// What a case runs.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// A two-particle figure study (`[sweep]` file) and the trends the
    /// paper states about it.
    Study(Vec<Trend>),
    /// A specimen scene and what the paper says of its result.
    Specimen(Vec<Compare>),
}

/// One of the paper's cases.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// Folder and command-line name.
    pub id: String,
    /// Group (a command-line name for several cases).
    pub group: String,
    /// What it is.
    pub title: String,
    /// The paper's figures and tables it reproduces.
    pub figures: String,
    /// The scene or study file, relative to the scenarios folder.
    pub file: String,
    /// Overrides (`key=value`, TOML syntax) on top of the file.
    pub set: Vec<String>,
    /// The paper's run time of this case, where it says.
    pub paper_run_time: Option<String>,
    /// What runs and what it is compared with.
    pub kind: Kind,
}

/// One `[[case]]` of the file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseEntry {
    /// [`Case::id`].
    pub id: String,
    /// [`Case::group`].
    pub group: String,
    /// [`Case::title`].
    pub title: String,
    /// [`Case::figures`].
    pub figures: String,
    /// [`Case::file`].
    pub file: String,
    /// [`Case::set`].
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub set: Vec<String>,
    /// [`Case::paper_run_time`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paper_run_time: Option<String>,
    /// A specimen case's comparison set, by name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub compare: Option<String>,
    /// A study case's trends.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub trend: Vec<Trend>,
}

/// The whole file: the named comparison sets, then the cases in the order
/// `gkdem reproduce` runs them.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CatalogueFile {
    /// Comparison sets by name.
    pub compare: BTreeMap<String, Vec<Compare>>,
    /// The cases.
    pub case: Vec<CaseEntry>,
}

/// Read and check a catalogue: every id unique and a plain name, each case
/// either a study (with trends, no `compare`) or a specimen (a `compare`
/// set that exists, no trends), every `set` entry a `key=value`, every
/// `peak_against` naming a case. `what` names the file in errors.
pub fn parse(text: &str, what: &str) -> Result<Vec<Case>, String> {
    let file: CatalogueFile = toml::from_str(text).map_err(|e| format!("{what}: {e}"))?;
    let mut cases: Vec<Case> = Vec::with_capacity(file.case.len());
    for e in file.case {
        let at = format!("{what}: case `{}`", e.id);
        if e.id.is_empty()
            || !e
                .id
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(format!("{at}: an id is letters, digits, `_` and `-`"));
        }
        if cases.iter().any(|c| c.id == e.id) {
            return Err(format!("{at}: the id appears twice"));
        }
        if let Some(bad) = e.set.iter().find(|s| !s.contains('=')) {
            return Err(format!("{at}: set entry `{bad}` is not `key=value`"));
        }
        let kind = match (&e.compare, e.trend.is_empty()) {
            (Some(name), true) => Kind::Specimen(
                file.compare
                    .get(name)
                    .ok_or_else(|| {
                        format!(
                            "{at}: compare = \"{name}\" is not a set; the sets are {}",
                            file.compare.keys().cloned().collect::<Vec<_>>().join(", ")
                        )
                    })?
                    .clone(),
            ),
            (None, false) => Kind::Study(e.trend.clone()),
            (Some(_), false) => {
                return Err(format!(
                    "{at}: give `compare` (a specimen) or trends (a study), not both"
                ))
            }
            (None, true) => {
                return Err(format!(
                    "{at}: give `compare` (a specimen) or `[[case.trend]]` (a study)"
                ))
            }
        };
        cases.push(Case {
            id: e.id,
            group: e.group,
            title: e.title,
            figures: e.figures,
            file: e.file,
            set: e.set,
            paper_run_time: e.paper_run_time,
            kind,
        });
    }
    for c in &cases {
        if let Kind::Specimen(cmp) = &c.kind {
            for m in cmp {
                if let Metric::PeakAgainst(other) = &m.metric {
                    if !cases.iter().any(|x| &x.id == other) {
                        return Err(format!(
                            "{what}: case `{}`: peak_against = \"{other}\" is not a case",
                            c.id
                        ));
                    }
                }
            }
        }
    }
    Ok(cases)
}

static CASES: LazyLock<Vec<Case>> = LazyLock::new(|| {
    // The compiled-in file is checked by this crate's tests; a bad one is a
    // build that must not ship, not a user's input.
    parse(CATALOGUE_TOML, CATALOGUE_PATH).unwrap_or_else(|e| panic!("{e}"))
});

/// Every case, in the order `gkdem reproduce` runs them.
pub fn cases() -> &'static [Case] {
    &CASES
}

/// The case named `id`.
pub fn case(id: &str) -> Option<&'static Case> {
    cases().iter().find(|c| c.id == id)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_compiled_in_catalogue_reads() {
        let c = parse(CATALOGUE_TOML, CATALOGUE_PATH).expect("catalogue");
        assert!(c.len() > 40, "{} cases", c.len());
    }

    #[test]
    fn a_bad_catalogue_is_refused_with_the_case_named() {
        let good = "[compare]\nx = []\n[[case]]\nid='a'\ngroup='g'\ntitle='t'\nfigures='f'\nfile='x.toml'\ncompare='x'\n";
        assert!(parse(good, "c").is_ok());
        for (bad, want) in [
            (good.replace("compare='x'", "compare='y'"), "not a set"),
            (good.replace("compare='x'\n", ""), "give `compare`"),
            (good.replace("id='a'", "id='a b'"), "an id is"),
            (good.replace("file='x.toml'", "file='x.toml'\nset=['nokey']"), "not `key=value`"),
            (good.replace("figures='f'", "figures='f'\ncolour='red'"), "unknown field"),
            (format!("{good}[[case]]\nid='a'\ngroup='g'\ntitle='t'\nfigures='f'\nfile='x.toml'\ncompare='x'\n"), "twice"),
        ] {
            let e = parse(&bad, "c").expect_err(&bad);
            assert!(e.contains(want), "{e}");
        }
    }
}
