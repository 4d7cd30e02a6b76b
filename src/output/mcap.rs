//! `run.mcap`, for Foxglove: JSON channels `/stress_strain` and `/damage`
//! (one message per sample) and `/particles` (a `foxglove.PointCloud` per
//! snapshot, coloured by damage, with a `damage` field to colour by in the
//! 3D panel). Log times are simulated time in nanoseconds.
//!
//! Built at the end of a run (and at every checkpoint) from the samples and
//! the snapshot clouds under `vtk/`, so a resumed run's file is complete.

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;

use base64::Engine as _;
use serde_json::json;

use super::write_atomic;

/// Bytes per point of the snapshot clouds: x, y, z, D (f32), r, g, b, a (u8).
pub const CLOUD_STRIDE: usize = 20;
use crate::error::{Error, Result};
use crate::record::SpecimenSample;

const SAMPLE_SCHEMA: &str = r#"{"type":"object","title":"gkdem.StressStrain","properties":{"step":{"type":"integer"},"time_s":{"type":"number"},"strain":{"type":"number"},"stress_gross_mpa":{"type":"number"},"stress_net_mpa":{"type":"number"},"kinetic_energy_j":{"type":"number"}}}"#;

const DAMAGE_SCHEMA: &str = r#"{"type":"object","title":"gkdem.Damage","properties":{"strain":{"type":"number"},"aggregate_aggregate":{"type":"number"},"aggregate_mastic":{"type":"number"},"mastic_mastic":{"type":"number"},"all":{"type":"number"},"notch_zone":{"type":"number"},"damaged_over_075":{"type":"integer"},"broken":{"type":"integer"}}}"#;

/// The JSON schema of foxglove.PointCloud (the fields this file uses).
const POINT_CLOUD_SCHEMA: &str = r#"{"title":"foxglove.PointCloud","type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}},"frame_id":{"type":"string"},"pose":{"type":"object","properties":{"position":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"orientation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}}},"point_stride":{"type":"integer","minimum":0},"fields":{"type":"array","items":{"type":"object","properties":{"name":{"type":"string"},"offset":{"type":"integer","minimum":0},"type":{"type":"integer"}}}},"data":{"type":"string","contentEncoding":"base64"}}}"#;

/// foxglove NumericType values.
const UINT8: u32 = 1;
const FLOAT32: u32 = 7;

fn mcap_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// The snapshot clouds under `dir/vtk/`: (step, bytes), by step.
fn clouds(dir: &Path, particles: usize, last_step: u64) -> Vec<(u64, Vec<u8>)> {
    let mut v = Vec::new();
    let Ok(rd) = std::fs::read_dir(dir.join("vtk")) else {
        return v;
    };
    for e in rd.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        let Some(step) = name
            .strip_prefix("cloud_")
            .and_then(|s| s.strip_suffix(".bin"))
            .and_then(|s| s.parse::<u64>().ok())
        else {
            continue;
        };
        if step > last_step {
            continue;
        }
        if let Ok(b) = std::fs::read(e.path()) {
            if b.len() == particles * CLOUD_STRIDE {
                v.push((step, b));
            }
        }
    }
    v.sort_by_key(|c| c.0);
    v
}

fn ns(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

/// Write `dir/run.mcap` from the samples and the snapshot clouds.
pub fn write_run(dir: &Path, samples: &[SpecimenSample], particles: usize, dt: f64) -> Result<()> {
    let path = dir.join("run.mcap");
    let e = |x| mcap_err(&path, x);
    let mut buf = Cursor::new(Vec::new());
    {
        let mut w = mcap::Writer::with_options(
            &mut buf,
            mcap::WriteOptions::new().compression(None).profile(""),
        )
        .map_err(e)?;
        let meta = BTreeMap::new();
        let s1 = w
            .add_schema("gkdem.StressStrain", "jsonschema", SAMPLE_SCHEMA.as_bytes())
            .map_err(e)?;
        let c1 = w
            .add_channel(s1, "/stress_strain", "json", &meta)
            .map_err(e)?;
        let s2 = w
            .add_schema("gkdem.Damage", "jsonschema", DAMAGE_SCHEMA.as_bytes())
            .map_err(e)?;
        let c2 = w.add_channel(s2, "/damage", "json", &meta).map_err(e)?;
        let s3 = w
            .add_schema(
                "foxglove.PointCloud",
                "jsonschema",
                POINT_CLOUD_SCHEMA.as_bytes(),
            )
            .map_err(e)?;
        let c3 = w.add_channel(s3, "/particles", "json", &meta).map_err(e)?;
        let mut seq = 0u32;
        let mut put =
            |w: &mut mcap::Writer<&mut Cursor<Vec<u8>>>, ch: u16, t: u64, v: serde_json::Value| {
                seq += 1;
                w.write_to_known_channel(
                    &mcap::records::MessageHeader {
                        channel_id: ch,
                        sequence: seq,
                        log_time: t,
                        publish_time: t,
                    },
                    v.to_string().as_bytes(),
                )
            };
        let last_step = samples.last().map_or(0, |s| s.step);
        let clouds = clouds(dir, particles, last_step);
        let mut ci = 0;
        for s in samples {
            let t = ns(s.time_s);
            // Clouds in time order among the samples.
            while ci < clouds.len() && clouds[ci].0 <= s.step {
                let (step, ref b) = clouds[ci];
                let tc = ns(step as f64 * dt);
                let msg = json!({
                    "timestamp": {"sec": tc / 1_000_000_000, "nsec": tc % 1_000_000_000},
                    "frame_id": "specimen",
                    "pose": {"position": {"x": 0.0, "y": 0.0, "z": 0.0},
                             "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
                    "point_stride": CLOUD_STRIDE,
                    "fields": [
                        {"name": "x", "offset": 0, "type": FLOAT32},
                        {"name": "y", "offset": 4, "type": FLOAT32},
                        {"name": "z", "offset": 8, "type": FLOAT32},
                        {"name": "damage", "offset": 12, "type": FLOAT32},
                        {"name": "red", "offset": 16, "type": UINT8},
                        {"name": "green", "offset": 17, "type": UINT8},
                        {"name": "blue", "offset": 18, "type": UINT8},
                        {"name": "alpha", "offset": 19, "type": UINT8},
                    ],
                    "data": base64::engine::general_purpose::STANDARD.encode(b),
                });
                put(&mut w, c3, tc, msg).map_err(e)?;
                ci += 1;
            }
            put(
                &mut w,
                c1,
                t,
                json!({"step": s.step, "time_s": s.time_s, "strain": s.strain,
                       "stress_gross_mpa": s.stress_gross_pa / 1e6, "stress_net_mpa": s.stress_net_pa / 1e6,
                       "kinetic_energy_j": s.kinetic_energy_j}),
            )
            .map_err(e)?;
            put(
                &mut w,
                c2,
                t,
                json!({"strain": s.strain, "aggregate_aggregate": s.damage[0], "aggregate_mastic": s.damage[1],
                       "mastic_mastic": s.damage[2], "all": s.damage[3], "notch_zone": s.damage_notch_zone,
                       "damaged_over_075": s.damaged_over_075, "broken": s.broken}),
            )
            .map_err(e)?;
        }
        w.finish().map_err(e)?;
    }
    write_atomic(&path, buf.get_ref())
}
