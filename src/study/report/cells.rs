//! The cells and tables every section of the report shares: a metric's
//! value read from a case folder, numbers as the report shows them, a
//! Markdown table, a mean and standard deviation.

use std::fmt::Write as _;
use std::path::Path;

use super::super::case_state::{read_rows, sampled_peak, summary_of};
use super::super::cases::{Metric, MPA};

/// A metric of a published specimen case, in its unit; `root` holds the
/// other cases (for [`Metric::PeakAgainst`]).
pub(crate) fn metric_value(m: &Metric, dir: &Path, root: &Path) -> Option<f64> {
    let m = m.clone();
    let rows = read_rows(dir);
    let Some(s) = summary_of(dir) else {
        // A run under way writes its summary at its end: until then its
        // peak is the sampled curve's (compared once past it).
        return sampled_peak(&m, &rows);
    };
    let last = rows.last();
    let tally = |ty: usize| crate::dem::TALLY_NAMES[ty];
    Some(match m {
        Metric::PeakGross => s["peak_stress_pa"].as_f64()? / MPA,
        Metric::PeakNet => s["peak_stress_net_pa"].as_f64()? / MPA,
        Metric::StrainAtPeak => s["strain_at_peak"].as_f64()? * 100.0,
        Metric::BrokenAtEnd => last?.broken as f64,
        Metric::Over075AtEnd => last?.damaged_over_075 as f64,
        Metric::Over075AtEndPct => {
            let capable = s["table10_whole"]["all"]["contacts"].as_f64()?;
            100.0 * last?.damaged_over_075 as f64 / capable
        }
        Metric::Over075AtPeakPct => {
            let peak_step = s["peak_step"].as_u64()?;
            let near = rows.iter().min_by_key(|r| r.step.abs_diff(peak_step))?;
            let capable = s["table10_whole"]["all"]["contacts"].as_f64()?;
            100.0 * near.damaged_over_075 as f64 / capable
        }
        Metric::DamageAtEndPct(ty) => {
            let r = last?;
            100.0
                * match ty {
                    0 => r.damage_aggregate_aggregate,
                    1 => r.damage_aggregate_mastic,
                    2 => r.damage_mastic_mastic,
                    _ => r.damage_all,
                }
        }
        Metric::NotchZoneDamageAtEndPct => 100.0 * last?.damage_notch_zone,
        Metric::Table10 { ty, notch, broken } => {
            let table = if notch {
                "table10_notch_zone"
            } else {
                "table10_whole"
            };
            let key = if broken { "broken" } else { "damaged_over_075" };
            s[table][tally(ty)][key].as_f64()?
        }
        Metric::PeakAgainst(other) => {
            let o = summary_of(&root.join(other))?;
            let mine = s["peak_stress_pa"].as_f64()?;
            let theirs = o["peak_stress_pa"].as_f64()?;
            100.0 * (mine - theirs) / theirs
        }
    })
}

impl Metric {
    /// A value of this metric as a table shows it: a count as a whole
    /// number at any size ("4", not "4.000"), anything else by [`shown`].
    pub(crate) fn shown(&self, v: f64) -> String {
        let count = matches!(
            self,
            Metric::BrokenAtEnd | Metric::Over075AtEnd | Metric::Table10 { .. }
        );
        if count && v.fract() == 0.0 {
            format!("{v:.0}")
        } else {
            shown(v)
        }
    }
}

pub(crate) fn shown(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() >= 10.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.3}")
    }
}

/// A report section: its heading, text and table head, then the rows;
/// nothing at all without rows.
pub(crate) fn write_table(md: &mut String, head: &str, rows: &[String]) {
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(md, "{head}");
    for r in rows {
        let _ = writeln!(md, "{r}");
    }
}

/// Mean and sample standard deviation.
pub(crate) fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = if x.len() > 1 {
        x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        f64::NAN
    };
    (mean, var.sqrt())
}
