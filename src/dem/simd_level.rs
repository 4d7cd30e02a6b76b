//! Which loop steps the CPU's contacts: the scalar reference or the
//! blocks of eight, at the widest SIMD level this CPU has (detected at run
//! time, so a release build runs on any x86-64).

/// Which loop steps the contacts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SimdLevel {
    /// The scalar reference, one contact at a time.
    Scalar,
    /// Blocks of eight, compiled for the binary's baseline (SSE2 on x86-64).
    Baseline,
    /// Blocks of eight, compiled for AVX2 + FMA (x86-64-v3).
    Avx2,
    /// Blocks of eight, compiled for AVX-512 F/DQ/VL (x86-64-v4).
    Avx512,
}

impl SimdLevel {
    /// Its name in summaries and `GKDEM_SIMD`.
    pub fn name(self) -> &'static str {
        match self {
            SimdLevel::Scalar => "scalar",
            SimdLevel::Baseline => "baseline",
            SimdLevel::Avx2 => "avx2",
            SimdLevel::Avx512 => "avx512",
        }
    }

    /// Whether this CPU can run the level.
    pub fn supported(self) -> bool {
        match self {
            SimdLevel::Scalar | SimdLevel::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            SimdLevel::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            SimdLevel::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512dq")
                    && std::arch::is_x86_feature_detected!("avx512vl")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// Every level this CPU runs, widest last.
    pub fn available() -> Vec<SimdLevel> {
        [
            SimdLevel::Scalar,
            SimdLevel::Baseline,
            SimdLevel::Avx2,
            SimdLevel::Avx512,
        ]
        .into_iter()
        .filter(|l| l.supported())
        .collect()
    }

    /// The level to use: `GKDEM_SIMD` if set (and supported), else AVX2
    /// where the CPU has it, else the baseline blocks. AVX2 rather than
    /// AVX-512 by default: on the 2-core Xeon this was built on, the
    /// reduced mastic GK-Bilinear bench ran at 3.1e7 contact updates/s with
    /// AVX2 and 2.6e7 with AVX-512 (the block's working set spills more
    /// from the 512-bit registers, and the core may lower its clock).
    pub fn detect() -> Result<SimdLevel, String> {
        match std::env::var("GKDEM_SIMD") {
            Ok(v) if !v.is_empty() && v != "auto" => {
                let level = [
                    SimdLevel::Scalar,
                    SimdLevel::Baseline,
                    SimdLevel::Avx2,
                    SimdLevel::Avx512,
                ]
                .into_iter()
                .find(|l| l.name() == v)
                .ok_or_else(|| {
                    format!("GKDEM_SIMD={v}: expected auto, scalar, baseline, avx2 or avx512")
                })?;
                if !level.supported() {
                    return Err(format!("GKDEM_SIMD={v}: this CPU does not support it"));
                }
                Ok(level)
            }
            _ => Ok(if SimdLevel::Avx2.supported() {
                SimdLevel::Avx2
            } else {
                SimdLevel::Baseline
            }),
        }
    }
}
