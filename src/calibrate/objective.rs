//! The misfit a calibration minimises.
//!
//! **A curve target**: the simulated curve (`stress_strain.csv` of a
//! tension test, `load_displacement.csv` of a lab test) is interpolated at
//! the measured points inside the window; past the run's last point (a run
//! that stopped after its peak) the simulated y is 0. The residuals are
//! relative to the measured peak |y|. The points fall in three parts: the
//! peak (measured y ≥ 90 % of the peak, the contiguous run of points around
//! it), before it and after it; each part's mean squared residual is
//! weighted (`weights`, 1 each by default) and the weighted mean is the
//! target's misfit. Weighting parts rather than points is what fits a
//! brittle curve (few post-peak points) and a ductile one (many) alike.
//!
//! A measured curve that **drops** (from ≥ 50 % of its peak to ≤ 5 % of
//! it between two samples: a brittle break) has no post-peak shape to fit
//! point by point — one sample either side of the break would make the
//! misfit jump as the simulated break crosses it. Its post-peak part is
//! instead the relative distance between the breaks,
//! ((x_b,sim − x_b)/x_b)², x_b the last loaded sample before the drop
//! (of the simulated curve: the same rule on its own samples), which moves
//! smoothly with the parameters; the loading branches are compared where
//! both exist (up to the earlier break).
//!
//! **A scalar target**: ((simulated − measured)/measured)² of a summary
//! field.
//!
//! The objective is Σ w_t·J_t / Σ w_t over the targets; a run that failed
//! or has no value is +∞.

use std::path::Path;

use crate::error::{Error, Result};
use crate::units::{parse_unit, Dim, DIMENSIONLESS};

/// What a curve's axis is: a quantity gkdem writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Quantity {
    /// Strain (dimensionless), `stress_strain.csv`'s `strain`.
    Strain,
    /// Stress, Pa (`stress_pa` of the two-particle test, `stress_gross_pa`
    /// of a specimen).
    Stress,
    /// Load-line displacement, m (`load_displacement.csv`).
    Displacement,
    /// Load, N.
    Load,
    /// Crack mouth opening, m.
    Cmod,
}

const PRESSURE: Dim = Dim {
    mass: 1,
    length: -1,
    time: -2,
};
const LENGTH: Dim = Dim {
    mass: 0,
    length: 1,
    time: 0,
};
const FORCE: Dim = Dim {
    mass: 1,
    length: 1,
    time: -2,
};

impl Quantity {
    /// The quantity called `name` in a calibration file.
    pub fn named(file: &str, key: &str, name: &str) -> Result<Self> {
        Ok(match name {
            "strain" => Quantity::Strain,
            "stress" => Quantity::Stress,
            "displacement" => Quantity::Displacement,
            "load" => Quantity::Load,
            "cmod" => Quantity::Cmod,
            other => {
                return Err(Error::scene(
                    file,
                    key,
                    format!("`{other}`: one of strain, stress, displacement, load, cmod"),
                ))
            }
        })
    }
    fn name(self) -> &'static str {
        match self {
            Quantity::Strain => "strain",
            Quantity::Stress => "stress",
            Quantity::Displacement => "displacement",
            Quantity::Load => "load",
            Quantity::Cmod => "cmod",
        }
    }
    fn dim(self) -> Dim {
        match self {
            Quantity::Strain => DIMENSIONLESS,
            Quantity::Stress => PRESSURE,
            Quantity::Displacement | Quantity::Cmod => LENGTH,
            Quantity::Load => FORCE,
        }
    }
    /// The run's file and the columns that hold the quantity (first found).
    fn columns(self) -> (&'static str, &'static [&'static str]) {
        match self {
            Quantity::Strain => ("stress_strain.csv", &["strain"]),
            Quantity::Stress => ("stress_strain.csv", &["stress_pa", "stress_gross_pa"]),
            Quantity::Displacement => ("load_displacement.csv", &["displacement_m"]),
            Quantity::Load => ("load_displacement.csv", &["load_n"]),
            Quantity::Cmod => ("load_displacement.csv", &["cmod_m"]),
        }
    }
}

/// A measured curve, SI, sorted by x, with the window it is fitted over.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Curve {
    /// The file it came from.
    pub file: String,
    /// The axes.
    pub x: Quantity,
    /// The y axis.
    pub y: Quantity,
    /// (x, y) points inside the window, SI.
    pub points: Vec<(f64, f64)>,
    /// The x window, SI.
    pub window: (f64, f64),
    /// Where a brittle curve breaks (x of its last loaded sample before
    /// the drop), if it drops.
    pub break_x: Option<f64>,
}

/// x of the last loaded sample before an abrupt drop after the peak:
/// from ≥ 50 % of the peak to ≤ 5 % of it between two samples.
pub fn break_x(points: &[(f64, f64)]) -> Option<f64> {
    let peak = points.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    let ip = points.iter().position(|p| p.1.abs() == peak)?;
    let i = (ip + 1..points.len()).find(|&i| points[i].1.abs() <= 0.05 * peak)?;
    (points[i - 1].1.abs() >= 0.5 * peak).then_some(points[i - 1].0)
}

/// One header cell: `name [unit]` → (name, SI factor, dimension).
fn header_cell(cell: &str) -> std::result::Result<(String, f64, Dim), String> {
    let c = cell.trim().trim_start_matches('\u{feff}');
    match c.split_once('[') {
        Some((name, rest)) => {
            let unit = rest
                .trim_end()
                .strip_suffix(']')
                .ok_or(format!("`{c}`: a unit needs its closing ]"))?;
            let (f, d) = parse_unit(unit.trim()).map_err(|e| format!("`{c}`: {e}"))?;
            Ok((name.trim().to_lowercase(), f, d))
        }
        None => Ok((c.to_lowercase(), 1.0, DIMENSIONLESS)),
    }
}

/// The column of `q` among the header's `cells`: its index and SI factor.
fn column(
    cells: &[(String, f64, Dim)],
    q: Quantity,
    header: &str,
) -> std::result::Result<(usize, f64), String> {
    let (i, (_, f, d)) = cells
        .iter()
        .enumerate()
        .find(|(_, (n, _, _))| n == q.name())
        .ok_or_else(|| format!("no `{}` column (the header has: {header})", q.name()))?;
    if *d != q.dim() && !(q == Quantity::Strain && *d == DIMENSIONLESS) {
        return Err(format!(
            "the `{}` column's unit is not a {}",
            q.name(),
            q.name()
        ));
    }
    if q != Quantity::Strain && *d == DIMENSIONLESS {
        let example = match q {
            Quantity::Stress => "MPa",
            Quantity::Load => "kN",
            _ => "mm",
        };
        return Err(format!(
            "the `{}` column needs a unit in the header, e.g. `{} [{example}]`",
            q.name(),
            q.name()
        ));
    }
    Ok((i, *f))
}

impl Curve {
    /// Read `path`: a header naming the columns with their units
    /// (`strain,stress [MPa]`), then numbers; `window` in the CSV's units of x.
    pub fn read(
        file: &str,
        key: &str,
        path: &Path,
        x: Quantity,
        y: Quantity,
        window: Option<[f64; 2]>,
    ) -> Result<Self> {
        let bad = |m: String| Error::scene(file, key, format!("{}: {m}", path.display()));
        let text = crate::io::read_text_bounded(path).map_err(|e| bad(e.to_string()))?;
        let mut lines = text
            .lines()
            .filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
        let header = lines.next().ok_or_else(|| bad("empty".into()))?;
        let cells: Vec<(String, f64, Dim)> = header
            .split(',')
            .map(header_cell)
            .collect::<std::result::Result<_, _>>()
            .map_err(bad)?;
        let find = |q: Quantity| column(&cells, q, header).map_err(bad);
        let ((ix, fx), (iy, fy)) = (find(x)?, find(y)?);
        let mut points = Vec::new();
        for (n, line) in lines.enumerate() {
            let row: Vec<&str> = line.split(',').collect();
            let num = |i: usize| -> Result<f64> {
                row.get(i)
                    .and_then(|v| v.trim().parse::<f64>().ok())
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        bad(format!(
                            "data row {}: `{line}` has no number in column {}",
                            n + 1,
                            i + 1
                        ))
                    })
            };
            points.push((num(ix)? * fx, num(iy)? * fy));
        }
        if points.len() < 3 {
            return Err(bad(format!(
                "{} data rows: a curve needs at least 3",
                points.len()
            )));
        }
        if points.windows(2).any(|w| w[1].0 <= w[0].0) {
            return Err(bad(format!("`{}` must increase down the file", x.name())));
        }
        let (lo, hi) = (points[0].0, points[points.len() - 1].0);
        let window = match window {
            Some([a, b]) => {
                let (a, b) = (a * fx, b * fx);
                if a >= b || a.is_nan() || b.is_nan() {
                    return Err(Error::scene(
                        file,
                        key.replace("curve", "window"),
                        "reversed or empty",
                    ));
                }
                if b < lo || a > hi {
                    return Err(Error::scene(
                        file,
                        key.replace("curve", "window"),
                        format!("[{}, {}] lies outside the curve, whose {} runs from {} to {} (CSV units)", a / fx, b / fx, x.name(), lo / fx, hi / fx),
                    ));
                }
                (a, b)
            }
            None => (lo, hi),
        };
        let inside: Vec<(f64, f64)> = points
            .into_iter()
            .filter(|p| p.0 >= window.0 && p.0 <= window.1)
            .collect();
        if inside.len() < 3 {
            return Err(Error::scene(
                file,
                key.replace("curve", "window"),
                format!(
                    "{} measured points inside: give a wider window",
                    inside.len()
                ),
            ));
        }
        Ok(Curve {
            file: path.display().to_string(),
            x,
            y,
            break_x: break_x(&inside),
            points: inside,
            window,
        })
    }

    /// The measured peak |y|.
    pub fn peak(&self) -> f64 {
        self.points.iter().map(|p| p.1.abs()).fold(0.0, f64::max)
    }

    /// Each point's part: 0 before the peak, 1 the peak, 2 after it.
    fn parts(&self) -> Vec<usize> {
        let peak = self.peak();
        let ip = self
            .points
            .iter()
            .position(|p| p.1.abs() == peak)
            .unwrap_or(0);
        let near = |i: usize| self.points[i].1.abs() >= 0.9 * peak;
        let mut lo = ip;
        while lo > 0 && near(lo - 1) {
            lo -= 1;
        }
        let mut hi = ip;
        while hi + 1 < self.points.len() && near(hi + 1) {
            hi += 1;
        }
        (0..self.points.len())
            .map(|i| {
                if i < lo {
                    0
                } else if i <= hi {
                    1
                } else {
                    2
                }
            })
            .collect()
    }

    /// Each measured point's share ω_i of this curve's misfit (Σω = 1)
    /// under the part weights: the misfit is Σ ω_i·r_i².
    pub fn point_shares(&self, weights: [f64; 3]) -> Vec<f64> {
        let mut parts = self.parts();
        if let Some(b) = self.break_x {
            // The samples past the break count as one: the break term.
            let first_after = self.points.iter().position(|p| p.0 > b);
            parts = parts
                .into_iter()
                .zip(&self.points)
                .filter(|(_, p)| p.0 <= b)
                .map(|(k, _)| k)
                .collect();
            if first_after.is_some() {
                parts.push(2);
            }
        }
        let mut counts = [0usize; 3];
        for &k in &parts {
            counts[k] += 1;
        }
        let den: f64 = (0..3).filter(|&k| counts[k] > 0).map(|k| weights[k]).sum();
        parts
            .iter()
            .map(|&k| {
                if den > 0.0 {
                    weights[k] / (counts[k] as f64 * den)
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// The weighted misfit of `sim` ((x, y) SI, sorted by x) against this
    /// curve, with the part weights.
    pub fn misfit(&self, sim: &[(f64, f64)], weights: [f64; 3]) -> f64 {
        if sim.len() < 2 {
            return f64::INFINITY;
        }
        let peak = self.peak().max(1e-300);
        let mut sums = [0.0; 3];
        let mut counts = [0usize; 3];
        let sim_break = self
            .break_x
            .map(|_| break_x(sim).unwrap_or(sim[sim.len() - 1].0));
        for (p, part) in self.points.iter().zip(self.parts()) {
            if let (Some(b), Some(bs)) = (self.break_x, sim_break) {
                if p.0 > b {
                    continue; // the break term below stands for these
                }
                if p.0 > bs {
                    // Past the simulated break the loading branches are
                    // not compared: the break term measures how early it
                    // broke, smoothly (a point counted unloaded would jump
                    // the misfit as the break crosses it).
                    continue;
                }
            }
            let r = (interpolate(sim, p.0) - p.1) / peak;
            sums[part] += r * r;
            counts[part] += 1;
        }
        if let (Some(b), Some(bs)) = (self.break_x, sim_break) {
            sums[2] = ((bs - b) / b).powi(2);
            counts[2] = 1;
        }
        let (mut num, mut den) = (0.0, 0.0);
        for k in 0..3 {
            if counts[k] > 0 && weights[k] > 0.0 {
                num += weights[k] * sums[k] / counts[k] as f64;
                den += weights[k];
            }
        }
        if den > 0.0 {
            num / den
        } else {
            f64::INFINITY
        }
    }
}

/// y of `sim` at `x`, linear between points; 0 past its end (the run
/// stopped after its peak), its first y before its start.
pub fn interpolate(sim: &[(f64, f64)], x: f64) -> f64 {
    let last = sim[sim.len() - 1];
    if x > last.0 {
        return 0.0;
    }
    if x <= sim[0].0 {
        return sim[0].1;
    }
    let i = sim.partition_point(|p| p.0 < x).max(1);
    let (a, b) = (sim[i - 1], sim[i]);
    if b.0 == a.0 {
        return b.1;
    }
    a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0)
}

/// A target of the objective.
#[derive(Debug, Clone, serde::Serialize)]
pub enum Target {
    /// A measured curve.
    Curve {
        /// The curve.
        curve: Curve,
        /// Weights of the pre-peak, peak and post-peak parts.
        parts: [f64; 3],
        /// The target's weight.
        weight: f64,
    },
    /// A measured scalar of `summary.json`.
    Scalar {
        /// The field (dots go into objects: `index.value`).
        field: String,
        /// The measured value, SI.
        value: f64,
        /// The target's weight.
        weight: f64,
    },
}

/// The effective number of measured points of the objective, 1/Σω_i²
/// over every point's share of it (a scalar target is one point): what a
/// likelihood of the objective counts, so a few heavily weighted points
/// (a brittle curve's peak) count as few.
pub fn effective_points(targets: &[Target]) -> f64 {
    let total: f64 = targets
        .iter()
        .map(|t| match t {
            Target::Curve { weight, .. } | Target::Scalar { weight, .. } => *weight,
        })
        .sum();
    let mut sq = 0.0;
    for t in targets {
        match t {
            Target::Curve {
                curve,
                parts,
                weight,
            } => {
                for w in curve.point_shares(*parts) {
                    sq += (weight / total * w).powi(2);
                }
            }
            Target::Scalar { weight, .. } => sq += (weight / total).powi(2),
        }
    }
    if sq > 0.0 {
        1.0 / sq
    } else {
        0.0
    }
}

/// The simulated (x, y) curve of a run folder for `x`/`y`, SI.
pub fn run_curve(dir: &Path, x: Quantity, y: Quantity) -> Vec<(f64, f64)> {
    let (fx, cx) = x.columns();
    let (fy, cy) = y.columns();
    if fx != fy {
        return Vec::new();
    }
    let Ok(mut r) = csv::Reader::from_path(dir.join(fx)) else {
        return Vec::new();
    };
    let Ok(h) = r.headers().cloned() else {
        return Vec::new();
    };
    let col = |names: &[&str]| names.iter().find_map(|n| h.iter().position(|c| c == *n));
    let (Some(ix), Some(iy)) = (col(cx), col(cy)) else {
        return Vec::new();
    };
    let mut pts: Vec<(f64, f64)> = r
        .records()
        .filter_map(|rec| {
            let rec = rec.ok()?;
            Some((rec.get(ix)?.parse().ok()?, rec.get(iy)?.parse().ok()?))
        })
        .collect();
    // Keep x increasing (a curve read back must interpolate).
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(pts.len());
    for p in pts.drain(..) {
        if out.last().is_none_or(|l: &(f64, f64)| p.0 > l.0) {
            out.push(p);
        }
    }
    out
}

/// A summary field by a dotted path.
pub fn summary_field(summary: &serde_json::Value, field: &str) -> Option<f64> {
    field
        .split('.')
        .try_fold(summary, |v, k| v.get(k))?
        .as_f64()
}

/// Each target's misfit and the weighted objective of the run in `dir`
/// (+∞ when the run has no summary, or a value is missing).
pub fn evaluate(dir: &Path, targets: &[Target]) -> (f64, Vec<f64>) {
    let summary = crate::io::read_text_bounded(&dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok());
    let Some(summary) = summary else {
        return (f64::INFINITY, vec![f64::INFINITY; targets.len()]);
    };
    let mut parts = Vec::with_capacity(targets.len());
    let (mut num, mut den) = (0.0, 0.0);
    for t in targets {
        let (j, w) = match t {
            Target::Curve {
                curve,
                parts,
                weight,
            } => (
                curve.misfit(&run_curve(dir, curve.x, curve.y), *parts),
                *weight,
            ),
            Target::Scalar {
                field,
                value,
                weight,
            } => (
                summary_field(&summary, field)
                    .map_or(f64::INFINITY, |s| ((s - value) / value).powi(2)),
                *weight,
            ),
        };
        parts.push(j);
        num += w * j;
        den += w;
    }
    (
        if num.is_finite() {
            num / den
        } else {
            f64::INFINITY
        },
        parts,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(points: Vec<(f64, f64)>) -> Curve {
        Curve {
            file: String::new(),
            x: Quantity::Strain,
            y: Quantity::Stress,
            window: (points[0].0, points[points.len() - 1].0),
            break_x: break_x(&points),
            points,
        }
    }

    #[test]
    fn a_brittle_curve_is_fitted_by_its_break_not_by_its_one_zero_sample() {
        let c = curve(vec![
            (0.0, 0.0),
            (1.0, 0.5),
            (2.0, 0.9),
            (3.0, 1.0),
            (4.0, 0.0),
        ]);
        assert_eq!(c.break_x, Some(3.0));
        // The same curve breaking 10 % later: only the break term misses.
        let late = vec![
            (0.0, 0.0),
            (1.0, 0.5),
            (2.0, 0.9),
            (3.0, 1.0),
            (3.3, 1.0),
            (3.31, 0.0),
        ];
        assert_eq!(break_x(&late), Some(3.3));
        let j = c.misfit(&late, [0.0, 0.0, 1.0]);
        assert!((j - 0.01).abs() < 1e-12, "{j}");
        assert_eq!(c.misfit(&late, [1.0, 1.0, 0.0]), 0.0);
        // A softening curve has no break.
        assert_eq!(
            break_x(&[(0.0, 0.0), (1.0, 1.0), (2.0, 0.6), (3.0, 0.3), (4.0, 0.04)]),
            None
        );
    }

    #[test]
    fn a_curve_fits_itself_exactly_and_a_scaled_one_by_the_square_of_the_scale() {
        let pts: Vec<(f64, f64)> = (0..50)
            .map(|i| {
                let x = i as f64 * 1e-4;
                (x, 1e6 * (x / 2e-3) * (-x / 2e-3 + 2.0).max(0.0))
            })
            .collect();
        let c = curve(pts.clone());
        assert_eq!(c.misfit(&pts, [1.0; 3]), 0.0);
        // 2 % high everywhere: every residual is 0.02·y/peak.
        let high: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, 1.02 * p.1)).collect();
        let j = c.misfit(&high, [1.0, 0.0, 0.0]);
        let parts = c.parts();
        let pre: Vec<f64> = pts
            .iter()
            .zip(&parts)
            .filter(|(_, k)| **k == 0)
            .map(|(p, _)| (0.02 * p.1 / c.peak()).powi(2))
            .collect();
        let want = pre.iter().sum::<f64>() / pre.len() as f64;
        assert!((j / want - 1.0).abs() < 1e-12, "{j} {want}");
    }

    #[test]
    fn a_run_that_ended_early_counts_zero_past_its_end() {
        let c = curve(vec![(0.0, 0.0), (1.0, 1.0), (2.0, 0.5), (3.0, 0.25)]);
        let sim = vec![(0.0, 0.0), (1.0, 1.0), (1.5, 0.75)];
        assert_eq!(interpolate(&sim, 2.0), 0.0);
        assert_eq!(interpolate(&sim, 1.25), 0.875);
        // Only the post-peak points miss: (0.5² + 0.25²)/2.
        let j = c.misfit(&sim, [0.0, 0.0, 1.0]);
        assert!((j - (0.25 + 0.0625) / 2.0).abs() < 1e-15, "{j}");
        assert_eq!(c.misfit(&sim, [1.0, 1.0, 0.0]), 0.0);
    }

    #[test]
    fn the_peak_part_is_the_run_of_points_within_ten_percent_of_it() {
        let c = curve(vec![
            (0.0, 0.0),
            (1.0, 0.5),
            (2.0, 0.95),
            (3.0, 1.0),
            (4.0, 0.92),
            (5.0, 0.3),
        ]);
        assert_eq!(c.parts(), vec![0, 0, 1, 1, 1, 2]);
        // Parts of 2, 3 and 1 points, equal weights: each part a third.
        let w = c.point_shares([1.0; 3]);
        let want = [
            1.0 / 6.0,
            1.0 / 6.0,
            1.0 / 9.0,
            1.0 / 9.0,
            1.0 / 9.0,
            1.0 / 3.0,
        ];
        for (a, b) in w.iter().zip(want) {
            assert!((a - b).abs() < 1e-15);
        }
        let t = [Target::Curve {
            curve: c,
            parts: [1.0; 3],
            weight: 1.0,
        }];
        let n = 1.0 / want.iter().map(|x| x * x).sum::<f64>();
        assert!((effective_points(&t) - n).abs() < 1e-12);
    }
}
