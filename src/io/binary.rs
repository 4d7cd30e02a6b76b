//! The one binary format of the files gkdem reads back (the specimen file,
//! the checkpoint, `damage_at_peak.bin`): a frame
//!
//! ```text
//! magic (8 bytes) | version (u32) | payload length (u64) | payload | SHA-256 of all before (32 bytes)
//! ```
//!
//! little-endian throughout, and [`W`]/[`R`] to write and read the payload.
//! A flipped bit, a truncation or trailing bytes fail the frame check
//! before a single value is used.

use sha2::{Digest, Sha256};

const HEADER: usize = 8 + 4 + 8;
const DIGEST: usize = 32;

/// A little-endian byte writer.
#[derive(Debug, Default)]
pub struct W(pub Vec<u8>);
impl W {
    /// One byte.
    pub fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    /// A u32.
    pub fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    /// A u64.
    pub fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    /// An f64.
    pub fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    /// An f32.
    pub fn f32(&mut self, v: f32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    /// Length-prefixed bytes.
    pub fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.0.extend_from_slice(b);
    }
}

/// A little-endian byte reader with bounds checks.
#[derive(Debug)]
pub struct R<'a> {
    /// The bytes.
    pub b: &'a [u8],
    /// Read position.
    pub at: usize,
}
impl<'a> R<'a> {
    /// A reader at the start of `b`.
    pub fn new(b: &'a [u8]) -> Self {
        Self { b, at: 0 }
    }
    /// The next `n` bytes.
    pub fn take(&mut self, n: usize) -> std::result::Result<&'a [u8], String> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.b.len())
            .ok_or("truncated")?;
        let s = &self.b[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn array<const N: usize>(&mut self) -> std::result::Result<[u8; N], String> {
        let s = self.take(N)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }
    /// One byte.
    pub fn u8(&mut self) -> std::result::Result<u8, String> {
        Ok(self.take(1)?[0])
    }
    /// A u32.
    pub fn u32(&mut self) -> std::result::Result<u32, String> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    /// A u64.
    pub fn u64(&mut self) -> std::result::Result<u64, String> {
        Ok(u64::from_le_bytes(self.array()?))
    }
    /// An f64.
    pub fn f64(&mut self) -> std::result::Result<f64, String> {
        Ok(f64::from_le_bytes(self.array()?))
    }
    /// An f32.
    pub fn f32(&mut self) -> std::result::Result<f32, String> {
        Ok(f32::from_le_bytes(self.array()?))
    }
    /// Length-prefixed bytes.
    pub fn bytes(&mut self) -> std::result::Result<&'a [u8], String> {
        let n = usize::try_from(self.u64()?).map_err(|_| "length out of range")?;
        self.take(n)
    }
    /// A count of items of `item_bytes` each that must fit in what is left.
    pub fn count(&mut self, item_bytes: usize) -> std::result::Result<usize, String> {
        let n = self.u64()?;
        let left = (self.b.len() - self.at) as u64;
        if n.saturating_mul(item_bytes as u64) > left {
            return Err(format!("a count of {n} does not fit in the file"));
        }
        Ok(n as usize)
    }
    /// Fail unless every byte was read.
    pub fn finish(&self) -> std::result::Result<(), String> {
        if self.at == self.b.len() {
            Ok(())
        } else {
            Err(format!("{} unread bytes", self.b.len() - self.at))
        }
    }
}

/// Frame `payload` under `magic` and `version`.
pub fn frame(magic: &[u8; 8], version: u32, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER + payload.len() + DIGEST);
    out.extend_from_slice(magic);
    out.extend_from_slice(&version.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    let digest = Sha256::digest(&out);
    out.extend_from_slice(&digest);
    out
}

/// Why a frame was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FrameError {
    /// Not this kind of file.
    Magic,
    /// Another version of the format.
    Version(u32),
    /// Truncated, extended, or its checksum does not match.
    Damaged(String),
}

impl std::fmt::Display for FrameError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FrameError::Magic => write!(f, "not this kind of gkdem file (wrong magic bytes)"),
            FrameError::Version(v) => {
                write!(f, "format version {v}, which this build does not read")
            }
            FrameError::Damaged(m) => write!(f, "damaged: {m}"),
        }
    }
}

/// Check the frame of `bytes` and return its payload.
pub fn unframe<'a>(
    bytes: &'a [u8],
    magic: &[u8; 8],
    version: u32,
) -> std::result::Result<&'a [u8], FrameError> {
    if bytes.len() < 8 || &bytes[..8] != magic {
        return Err(FrameError::Magic);
    }
    if bytes.len() < HEADER + DIGEST {
        return Err(FrameError::Damaged(format!(
            "{} bytes, shorter than a frame",
            bytes.len()
        )));
    }
    let v = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
    let mut len = [0u8; 8];
    len.copy_from_slice(&bytes[12..20]);
    let len = u64::from_le_bytes(len);
    let expected = (HEADER + DIGEST) as u64 + len;
    if expected != bytes.len() as u64 {
        // The checksum decides first whether the header itself is damaged.
        return Err(FrameError::Damaged(format!(
            "{} bytes where the header announces {expected} (truncated, extended or damaged)",
            bytes.len()
        )));
    }
    let body = bytes.len() - DIGEST;
    if Sha256::digest(&bytes[..body]).as_slice() != &bytes[body..] {
        return Err(FrameError::Damaged("checksum mismatch".into()));
    }
    if v != version {
        return Err(FrameError::Version(v));
    }
    Ok(&bytes[HEADER..body])
}

#[cfg(test)]
mod tests {
    use super::*;

    const M: &[u8; 8] = b"GKTEST\0\0";

    #[test]
    fn every_single_bit_flip_truncation_and_extension_is_caught() {
        let payload: Vec<u8> = (0..100u8).collect();
        let f = frame(M, 3, &payload);
        assert_eq!(unframe(&f, M, 3).unwrap(), &payload[..]);
        for bit in 0..f.len() * 8 {
            let mut g = f.clone();
            g[bit / 8] ^= 1 << (bit % 8);
            assert!(unframe(&g, M, 3).is_err(), "bit {bit} not caught");
        }
        for cut in 0..f.len() {
            assert!(unframe(&f[..cut], M, 3).is_err(), "truncation at {cut}");
        }
        let mut longer = f.clone();
        longer.push(0);
        assert!(unframe(&longer, M, 3).is_err());
        assert_eq!(unframe(&f, M, 4), Err(FrameError::Version(3)));
    }
}
