//! The specimen file: a compact, versioned little-endian binary.
//!
//! Layout: a [`crate::io::binary`] frame (magic `GKSPEC\0\0`, format
//! version, length, SHA-256) around the generation parameters and the statistics as JSON (length-prefixed), the counts (u64),
//! then the particles (x, y, z, r as f64, phase u8), the contacts (i, j u32,
//! area, point[3], normal[3], L as f64, type u8, notch-zone u8) and the wall
//! contacts (particle u32, top u8, area, point[3] as f64, type u8).

use std::path::Path;

use super::{Contact, ContactType, Phase, Specimen, SpecimenSpec, SpecimenStats, WallContact};
use crate::error::{Error, Result};
use crate::io::binary::{self, FrameError, R, W};

/// Bumped whenever the layout or the generation algorithm changes, so cached
/// specimens from an older version are regenerated.
pub const FORMAT_VERSION: u32 = 3;

const MAGIC: &[u8; 8] = b"GKSPEC\0\0";

fn kind_from(v: u8) -> std::result::Result<ContactType, String> {
    ContactType::ALL
        .get(v as usize)
        .copied()
        .ok_or_else(|| format!("bad contact type {v}"))
}

/// Write a specimen file (atomically).
pub fn write_specimen(path: &Path, s: &Specimen) -> Result<()> {
    let mut w = W(Vec::with_capacity(
        64 + s.centres.len() * 33 + s.contacts.len() * 90,
    ));
    let json = |r: serde_json::Result<String>| {
        r.map_err(|e| Error::Output {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    };
    w.bytes(json(serde_json::to_string(&s.spec))?.as_bytes());
    w.bytes(json(serde_json::to_string(&s.stats))?.as_bytes());
    w.u64(s.centres.len() as u64);
    w.u64(s.contacts.len() as u64);
    w.u64(s.wall_contacts.len() as u64);
    for k in 0..s.centres.len() {
        for d in 0..3 {
            w.f64(s.centres[k][d]);
        }
        w.f64(s.radii[k]);
        w.u8(s.phases[k] as u8);
    }
    for c in &s.contacts {
        w.u32(c.i);
        w.u32(c.j);
        w.f64(c.area);
        for d in 0..3 {
            w.f64(c.point[d]);
        }
        for d in 0..3 {
            w.f64(c.normal[d]);
        }
        w.f64(c.length);
        w.u8(c.kind as u8);
        w.u8(c.notch_zone as u8);
    }
    for c in &s.wall_contacts {
        w.u32(c.particle);
        w.u8(c.top as u8);
        w.f64(c.area);
        for d in 0..3 {
            w.f64(c.point[d]);
        }
        w.u8(c.kind as u8);
    }
    crate::io::write_atomic(path, &binary::frame(MAGIC, FORMAT_VERSION, &w.0))
}

/// Read a specimen file.
pub fn read_specimen(path: &Path) -> Result<Specimen> {
    let bytes = crate::io::read_bounded(path, crate::io::MAX_BINARY_BYTES)?;
    parse(&bytes).map_err(|m| {
        Error::Run(format!(
            "{}: not a valid specimen file: {m}",
            path.display()
        ))
    })
}

fn parse(bytes: &[u8]) -> std::result::Result<Specimen, String> {
    let b = binary::unframe(bytes, MAGIC, FORMAT_VERSION).map_err(|e| match e {
        FrameError::Version(v) => format!("format version {v}, this build reads {FORMAT_VERSION}"),
        e => e.to_string(),
    })?;
    let mut r = R::new(b);
    let spec: SpecimenSpec = serde_json::from_slice(r.bytes()?).map_err(|e| e.to_string())?;
    let stats: SpecimenStats = serde_json::from_slice(r.bytes()?).map_err(|e| e.to_string())?;
    let (np, nc, nw) = (r.u64()? as usize, r.u64()? as usize, r.u64()? as usize);
    if np > b.len() || nc > b.len() || nw > b.len() {
        return Err("counts larger than the file".into());
    }
    let mut centres = Vec::with_capacity(np);
    let mut radii = Vec::with_capacity(np);
    let mut phases = Vec::with_capacity(np);
    for _ in 0..np {
        centres.push([r.f64()?, r.f64()?, r.f64()?]);
        radii.push(r.f64()?);
        phases.push(match r.u8()? {
            0 => Phase::Mastic,
            1 => Phase::Aggregate,
            x => return Err(format!("bad phase {x}")),
        });
    }
    let mut contacts = Vec::with_capacity(nc);
    for _ in 0..nc {
        let (i, j) = (r.u32()?, r.u32()?);
        if i as usize >= np || j as usize >= np {
            return Err("contact refers to a missing particle".into());
        }
        contacts.push(Contact {
            i,
            j,
            area: r.f64()?,
            point: [r.f64()?, r.f64()?, r.f64()?],
            normal: [r.f64()?, r.f64()?, r.f64()?],
            length: r.f64()?,
            kind: kind_from(r.u8()?)?,
            notch_zone: r.u8()? != 0,
        });
    }
    let mut wall_contacts = Vec::with_capacity(nw);
    for _ in 0..nw {
        let particle = r.u32()?;
        if particle as usize >= np {
            return Err("wall contact refers to a missing particle".into());
        }
        wall_contacts.push(WallContact {
            particle,
            top: r.u8()? != 0,
            area: r.f64()?,
            point: [r.f64()?, r.f64()?, r.f64()?],
            kind: kind_from(r.u8()?)?,
        });
    }
    r.finish()?;
    Ok(Specimen {
        spec,
        centres,
        radii,
        phases,
        contacts,
        wall_contacts,
        stats,
    })
}
