//! The specimen file: a compact, versioned little-endian binary.
//!
//! Layout: magic `GKSPEC\0\0`, format version (u32), the generation
//! parameters and the statistics as JSON (length-prefixed), the counts (u64),
//! then the particles (x, y, z, r as f64, phase u8), the contacts (i, j u32,
//! area, point[3], normal[3], L as f64, type u8, notch-zone u8) and the wall
//! contacts (particle u32, top u8, area, point[3] as f64, type u8).

use std::path::Path;

use super::{Contact, ContactType, Phase, Specimen, SpecimenSpec, SpecimenStats, WallContact};
use crate::error::{Error, Result};

/// Bumped whenever the layout or the generation algorithm changes, so cached
/// specimens from an older version are regenerated.
pub const FORMAT_VERSION: u32 = 2;

const MAGIC: &[u8; 8] = b"GKSPEC\0\0";

/// A little-endian byte writer (also used by checkpoints).
pub(crate) struct W(pub(crate) Vec<u8>);
impl W {
    pub(crate) fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    pub(crate) fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub(crate) fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub(crate) fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub(crate) fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.0.extend_from_slice(b);
    }
}

/// A little-endian byte reader with bounds checks.
pub(crate) struct R<'a> {
    pub(crate) b: &'a [u8],
    pub(crate) at: usize,
}
impl R<'_> {
    pub(crate) fn take(&mut self, n: usize) -> std::result::Result<&[u8], String> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.b.len())
            .ok_or("truncated file")?;
        let s = &self.b[self.at..end];
        self.at = end;
        Ok(s)
    }
    pub(crate) fn u8(&mut self) -> std::result::Result<u8, String> {
        Ok(self.take(1)?[0])
    }
    pub(crate) fn u32(&mut self) -> std::result::Result<u32, String> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().map_err(|_| "bad u32")?,
        ))
    }
    pub(crate) fn u64(&mut self) -> std::result::Result<u64, String> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().map_err(|_| "bad u64")?,
        ))
    }
    pub(crate) fn f64(&mut self) -> std::result::Result<f64, String> {
        Ok(f64::from_le_bytes(
            self.take(8)?.try_into().map_err(|_| "bad f64")?,
        ))
    }
    pub(crate) fn bytes(&mut self) -> std::result::Result<&[u8], String> {
        let n = self.u64()? as usize;
        self.take(n)
    }
}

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
    w.0.extend_from_slice(MAGIC);
    w.u32(FORMAT_VERSION);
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
    crate::output::write_atomic(path, &w.0)
}

/// Read a specimen file.
pub fn read_specimen(path: &Path) -> Result<Specimen> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse(&bytes).map_err(|m| {
        Error::Run(format!(
            "{}: not a valid specimen file: {m}",
            path.display()
        ))
    })
}

fn parse(b: &[u8]) -> std::result::Result<Specimen, String> {
    let mut r = R { b, at: 0 };
    if r.take(8)? != MAGIC {
        return Err("wrong magic".into());
    }
    let v = r.u32()?;
    if v != FORMAT_VERSION {
        return Err(format!(
            "format version {v}, this build reads {FORMAT_VERSION}"
        ));
    }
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
