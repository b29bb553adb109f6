//! PC2 point caches: a 32-byte header — the signature `POINTCACHE2\0`, then little-endian
//! version (i32, 1), vertex count (i32), start frame (f32), sampling rate (f32, frames a sample:
//! 1), sample count (i32) — and then x y z as f32 per vertex per sample, sample after sample.

use std::io::Write;

use glam::DVec3;

/// The signature the format starts with.
pub const SIGNATURE: &[u8; 12] = b"POINTCACHE2\0";

/// Bytes of the header.
pub const HEADER: usize = 32;

/// A PC2 file being written, one sample (frame) after another.
pub struct Pc2Writer<W: Write> {
    out: W,
    vertices: usize,
    left: u32,
}

impl<W: Write> Pc2Writer<W> {
    /// Writes the header for `samples` samples of `vertices` vertices, the first at frame
    /// `start_frame`, one a frame.
    pub fn new(mut out: W, vertices: usize, start_frame: f64, samples: u32) -> std::io::Result<Self> {
        let too_many = |what: &str| {
            std::io::Error::new(std::io::ErrorKind::InvalidInput, format!("PC2 holds at most 2^31 − 1 {what}"))
        };
        let count = i32::try_from(vertices).map_err(|_| too_many("vertices"))?;
        let samples_i = i32::try_from(samples).map_err(|_| too_many("samples"))?;
        out.write_all(SIGNATURE)?;
        out.write_all(&1i32.to_le_bytes())?;
        out.write_all(&count.to_le_bytes())?;
        out.write_all(&(start_frame as f32).to_le_bytes())?;
        out.write_all(&1f32.to_le_bytes())?;
        out.write_all(&samples_i.to_le_bytes())?;
        Ok(Self { out, vertices, left: samples })
    }

    /// Writes the next sample's positions.
    pub fn sample(&mut self, positions: &[DVec3]) -> std::io::Result<()> {
        if positions.len() != self.vertices || self.left == 0 {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!(
                    "a PC2 sample of {} vertices for a cache of {} with {} samples left",
                    positions.len(),
                    self.vertices,
                    self.left
                ),
            ));
        }
        let mut bytes = Vec::with_capacity(12 * positions.len());
        for p in super::f32_triples(positions) {
            for c in p {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
        self.left -= 1;
        self.out.write_all(&bytes)
    }

    /// Ends the file: every sample the header announced must have been written.
    pub fn finish(self) -> std::io::Result<W> {
        if self.left != 0 {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("{} PC2 samples never written", self.left),
            ));
        }
        Ok(self.out)
    }
}

/// A PC2 file as read back.
#[derive(Clone, Debug, PartialEq)]
pub struct Pc2 {
    /// Vertices a sample.
    pub vertices: usize,
    /// The first sample's frame.
    pub start_frame: f32,
    /// Frames a sample.
    pub sample_rate: f32,
    /// Every sample's positions.
    pub samples: Vec<Vec<[f32; 3]>>,
}

/// A PC2 file read back by the published layout.
pub fn read(bytes: &[u8]) -> Result<Pc2, String> {
    if bytes.len() < HEADER || &bytes[..12] != SIGNATURE {
        return Err("not a PC2 file (no POINTCACHE2 signature)".into());
    }
    let i32_at = |at: usize| i32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes"));
    let f32_at = |at: usize| f32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes"));
    if i32_at(12) != 1 {
        return Err(format!("PC2 version {} (only 1 exists)", i32_at(12)));
    }
    let (n, samples) = (i32_at(16), i32_at(28));
    if n < 0 || samples < 0 {
        return Err("negative counts".into());
    }
    let (n, samples) = (n as usize, samples as usize);
    let want = HEADER as u64 + 12 * n as u64 * samples as u64;
    if bytes.len() as u64 != want {
        return Err(format!("{} bytes where the header says {want}", bytes.len()));
    }
    let mut out = Vec::with_capacity(samples);
    for s in 0..samples {
        let base = HEADER + 12 * n * s;
        out.push((0..n).map(|i| [0, 1, 2].map(|c| f32_at(base + 12 * i + 4 * c))).collect());
    }
    Ok(Pc2 { vertices: n, start_frame: f32_at(20), sample_rate: f32_at(24), samples: out })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_is_32_bytes_and_samples_follow_as_f32_triples() {
        let mut w = Pc2Writer::new(Vec::new(), 2, 5.0, 2).unwrap();
        w.sample(&[DVec3::new(1.0, 2.0, 3.0), DVec3::new(-1.0, 0.5, 0.25)]).unwrap();
        w.sample(&[DVec3::ZERO, DVec3::ONE]).unwrap();
        let bytes = w.finish().unwrap();
        assert_eq!(bytes.len(), 32 + 2 * 2 * 12);
        assert_eq!(&bytes[..12], b"POINTCACHE2\0");
        let Pc2 { vertices: n, start_frame: start, sample_rate: rate, samples } = read(&bytes).unwrap();
        assert_eq!((n, start, rate), (2, 5.0, 1.0));
        assert_eq!(samples[0], vec![[1.0, 2.0, 3.0], [-1.0, 0.5, 0.25]]);
        assert_eq!(samples[1], vec![[0.0; 3], [1.0; 3]]);
    }

    #[test]
    fn a_short_or_wrong_sample_is_an_error() {
        let mut w = Pc2Writer::new(Vec::new(), 2, 0.0, 1).unwrap();
        assert!(w.sample(&[DVec3::ZERO]).is_err());
        assert!(w.finish().is_err());
        assert!(read(b"POINTCACHE1\0....").is_err());
    }
}
