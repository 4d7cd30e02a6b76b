//! Checkpoints: the whole [`State`] bit for bit, plus the run's own
//! bookkeeping as JSON (samples, peak, the scene it belongs to), so that
//! `N steps + checkpoint + resume + N steps` equals `2N steps` exactly.
//!
//! Layout: a [`crate::io::binary`] frame (magic `GKCKPT\0\0`, version,
//! length, SHA-256) around the metadata JSON (length-prefixed), step (u64),
//! wall work (f64), particle count (u64), x, v, ω (3 f64 each), contact
//! count (u64), each contact's state words, then the damage of every
//! contact at the run's highest sample (count u64, f32 each; the damage
//! map "at the peak"), and from version 4 the fixtures (issue 37): next
//! rebuild (u64), work, slip, dashpot and stored energy (f64), the
//! reactions (count u64, 3 f64 each) and the candidates (count u64;
//! particle and fixture u32, shear 3 f64 each). Version 3 files (no
//! fixtures) still read, with none. One file, written atomically, so the state and the
//! map it is drawn beside cannot come from two moments or two runs (they
//! were two files up to version 2). A damaged checkpoint is refused (exit
//! 2, naming the file), never used.

use std::path::Path;

use super::State;
use crate::error::{Error, Result};
use crate::io::binary::{self, R, W};
use crate::law::{ContactState, CONTACT_STATE_WORDS};

const MAGIC: &[u8; 8] = b"GKCKPT\0\0";
/// Bumped when the layout changes.
pub const CHECKPOINT_VERSION: u32 = 4;

/// The last version without the fixtures' section (still read).
const VERSION_WITHOUT_FIXTURES: u32 = 3;

/// Write a checkpoint with `meta` (any JSON), `state` and the damage map
/// at the peak (`peak_damage`, one value a contact, or empty before the
/// first sample) to `path`, atomically.
pub fn write(
    path: &Path,
    meta: &serde_json::Value,
    state: &State,
    peak_damage: &[f32],
) -> Result<()> {
    let mut w = W(Vec::with_capacity(
        64 + state.x.len() * 72 + state.contacts.len() * (CONTACT_STATE_WORDS * 8 + 4),
    ));
    let text = serde_json::to_vec(meta).map_err(|e| Error::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    w.bytes(&text);
    w.u64(state.step);
    w.f64(state.wall_work);
    w.u64(state.x.len() as u64);
    for arr in [&state.x, &state.v, &state.w] {
        for p in arr.iter() {
            for &c in p {
                w.f64(c);
            }
        }
    }
    w.u64(state.contacts.len() as u64);
    for c in &state.contacts {
        for v in c.to_words() {
            w.f64(v);
        }
    }
    w.u64(peak_damage.len() as u64);
    for &d in peak_damage {
        w.f32(d);
    }
    write_fixtures(&mut w, &state.fixtures);
    crate::io::write_atomic(path, &binary::frame(MAGIC, CHECKPOINT_VERSION, &w.0))
}

/// Read a checkpoint: its metadata and state.
pub fn read(path: &Path) -> Result<(serde_json::Value, State)> {
    read_full(path).map(|(meta, state, _)| (meta, state))
}

/// Read a checkpoint: its metadata, state and damage map at the peak
/// (empty, or one value a contact of the state: checked).
pub fn read_full(path: &Path) -> Result<(serde_json::Value, State, Vec<f32>)> {
    let bytes = crate::io::read_bounded(path, crate::io::MAX_BINARY_BYTES)?;
    parse(&bytes).map_err(|m| {
        Error::Usage(format!(
            "{}: not a usable checkpoint ({m}); it is not used: rerun the scene, or restore the file",
            path.display()
        ))
    })
}

fn parse(bytes: &[u8]) -> std::result::Result<(serde_json::Value, State, Vec<f32>), String> {
    let (payload, with_fixtures) = match binary::unframe(bytes, MAGIC, CHECKPOINT_VERSION) {
        Ok(p) => (p, true),
        Err(binary::FrameError::Version(VERSION_WITHOUT_FIXTURES)) => (
            binary::unframe(bytes, MAGIC, VERSION_WITHOUT_FIXTURES).map_err(|e| e.to_string())?,
            false,
        ),
        Err(binary::FrameError::Version(v)) => {
            return Err(format!(
                "checkpoint version {v}, this build reads {VERSION_WITHOUT_FIXTURES} and {CHECKPOINT_VERSION}"
            ))
        }
        Err(e) => return Err(e.to_string()),
    };
    let mut r = R::new(payload);
    let meta: serde_json::Value =
        serde_json::from_slice(r.bytes()?).map_err(|e| format!("metadata: {e}"))?;
    let step = r.u64()?;
    let wall_work = r.f64()?;
    let n = r.count(72)?;
    let mut arrays = [vec![[0.0; 3]; n], vec![[0.0; 3]; n], vec![[0.0; 3]; n]];
    for arr in arrays.iter_mut() {
        for p in arr.iter_mut() {
            for c in p.iter_mut() {
                *c = r.f64()?;
            }
        }
    }
    let m = r.count(CONTACT_STATE_WORDS * 8)?;
    let mut contacts = Vec::with_capacity(m);
    for _ in 0..m {
        let mut words = [0.0; CONTACT_STATE_WORDS];
        for w in words.iter_mut() {
            *w = r.f64()?;
        }
        contacts.push(ContactState::from_words(&words));
    }
    let k = r.count(4)?;
    if k != 0 && k != m {
        return Err(format!(
            "a damage map at the peak of {k} contacts beside a state of {m}"
        ));
    }
    let peak_damage = (0..k)
        .map(|_| r.f32())
        .collect::<std::result::Result<Vec<_>, _>>()?;
    let fixtures = if with_fixtures {
        read_fixtures(&mut r, n)?
    } else {
        Default::default()
    };
    r.finish()?;
    let [x, v, w] = arrays;
    Ok((
        meta,
        State {
            step,
            x,
            v,
            w,
            contacts,
            wall_work,
            fixtures,
        },
        peak_damage,
    ))
}

fn write_fixtures(w: &mut W, f: &super::fixture::Fixtures) {
    w.u64(f.next_rebuild);
    for v in [f.work, f.slip, f.damped, f.stored] {
        w.f64(v);
    }
    w.u64(f.force_on_specimen.len() as u64);
    for r in &f.force_on_specimen {
        for &c in r {
            w.f64(c);
        }
    }
    w.u64(f.candidates.len() as u64);
    for c in &f.candidates {
        w.u32(c.particle);
        w.u32(c.fixture);
        for &s in &c.shear {
            w.f64(s);
        }
    }
}

/// The fixtures' section; a candidate's particle must be one of the `n`.
fn read_fixtures(r: &mut R, n: usize) -> std::result::Result<super::fixture::Fixtures, String> {
    let next_rebuild = r.u64()?;
    let [work, slip, damped, stored] = [r.f64()?, r.f64()?, r.f64()?, r.f64()?];
    let k = r.count(24)?;
    let mut force_on_specimen = Vec::with_capacity(k);
    for _ in 0..k {
        force_on_specimen.push([r.f64()?, r.f64()?, r.f64()?]);
    }
    let c = r.count(32)?;
    let mut candidates = Vec::with_capacity(c);
    for _ in 0..c {
        let (particle, fixture) = (r.u32()?, r.u32()?);
        if particle as usize >= n || fixture as usize >= k {
            return Err(format!(
                "a fixture candidate of particle {particle} and fixture {fixture} among {n} and {k}"
            ));
        }
        candidates.push(super::fixture::Candidate {
            particle,
            fixture,
            shear: [r.f64()?, r.f64()?, r.f64()?],
        });
    }
    Ok(super::fixture::Fixtures {
        candidates,
        next_rebuild,
        force_on_specimen,
        work,
        slip,
        damped,
        stored,
    })
}
