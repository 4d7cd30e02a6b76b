//! What a calibration records of its runs: each evaluation and each
//! generation (calibration.json).

/// One evaluated point.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Evaluation {
    /// Generation.
    pub generation: usize,
    /// Run folder, relative to the calibration folder.
    pub run: String,
    /// The parameters, SI, in the file's order.
    pub parameters: Vec<f64>,
    /// The objective (+∞: the run failed).
    pub objective: f64,
    /// Each target's misfit.
    pub misfits: Vec<f64>,
}

/// One generation's summary.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Generation {
    /// Index.
    pub generation: usize,
    /// Best objective in this generation.
    pub best: f64,
    /// Median objective.
    pub median: f64,
    /// Best so far.
    pub best_so_far: f64,
    /// The search distribution's mean, SI.
    pub mean: Vec<f64>,
    /// The search distribution's standard deviation, of each parameter's
    /// bounds' span (unit cube).
    pub spread_unit: Vec<f64>,
    /// The search distribution's correlations.
    pub correlation: Vec<Vec<f64>>,
}

/// Correlations of a covariance matrix.
pub(super) fn correlation(cov: &[Vec<f64>]) -> Vec<Vec<f64>> {
    (0..cov.len())
        .map(|i| {
            (0..cov.len())
                .map(|j| {
                    let s = (cov[i][i] * cov[j][j]).sqrt();
                    if s > 0.0 {
                        cov[i][j] / s
                    } else {
                        f64::from(u8::from(i == j))
                    }
                })
                .collect()
        })
        .collect()
}
