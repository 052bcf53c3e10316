//! The modal basis on disk: built once per track model and modal limit, then loaded bit for bit.
//!
//! The key is a 64-bit FNV-1a hash of everything the basis depends on: the track model (its
//! `Debug` text, which prints every f64 so that it round-trips), the modal limit, the
//! masters' spacing, the augmentation switch, the crate version and the source of the code
//! that builds the basis (so a changed algorithm never reads an old file). A file whose
//! header, key or lengths do not match is not used; the basis is built and the file
//! rewritten. Files are written to a temporary name and renamed, so a reader never sees half
//! a file.
//!
//! Where: `$RAILVIB_CACHE_DIR` (the value `off` disables the cache), else
//! `$XDG_CACHE_HOME/railvib`, else `$HOME/.cache/railvib`; the files are
//! `modal-<key>.bin`, about 30 MB each on the default track.

use super::{CondensedRows, ModalBasis, Segment};
use crate::track::beam::BeamTrack;
use faer::c64;
use std::path::PathBuf;

const MAGIC: &[u8; 8] = b"RVMODAL2";

/// The sources whose change must invalidate every stored basis.
const SOURCES: [&str; 4] = [
    include_str!("modal.rs"),
    include_str!("modal_cache.rs"),
    include_str!("../../integrate/modal.rs"),
    include_str!("mesh.rs"),
];

fn fnv(h: &mut u64, bytes: &[u8]) {
    for &b in bytes {
        *h ^= u64::from(b);
        *h = h.wrapping_mul(0x0100_0000_01b3);
    }
}

/// The cache key of the basis of `track` with the modes up to `f_max`, masters at most
/// `max_len` elements apart and the pads' augmentation or not.
pub(super) fn key(track: &BeamTrack, f_max: f64, max_len: usize, augment: bool) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    fnv(&mut h, env!("CARGO_PKG_VERSION").as_bytes());
    for s in SOURCES {
        fnv(&mut h, s.as_bytes());
    }
    fnv(&mut h, format!("{track:?}").as_bytes());
    fnv(&mut h, &f_max.to_bits().to_le_bytes());
    fnv(&mut h, &(max_len as u64).to_le_bytes());
    fnv(&mut h, &[u8::from(augment)]);
    h
}

/// The cache directory, or None when the cache is off or no directory is known.
pub(super) fn dir() -> Option<PathBuf> {
    match std::env::var_os("RAILVIB_CACHE_DIR") {
        Some(v) if v == "off" => None,
        Some(v) if !v.is_empty() => Some(PathBuf::from(v)),
        _ => std::env::var_os("XDG_CACHE_HOME")
            .filter(|v| !v.is_empty())
            .map(|v| PathBuf::from(v).join("railvib"))
            .or_else(|| {
                std::env::var_os("HOME")
                    .filter(|v| !v.is_empty())
                    .map(|v| PathBuf::from(v).join(".cache").join("railvib"))
            }),
    }
}

/// The file of `key` in `dir`.
pub(super) fn path(dir: &std::path::Path, key: u64) -> PathBuf {
    dir.join(format!("modal-{key:016x}.bin"))
}

struct Writer(Vec<u8>);

impl Writer {
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    fn usizes(&mut self, v: &[usize]) {
        self.u64(v.len() as u64);
        for &x in v {
            self.u64(x as u64);
        }
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        for &x in v {
            self.f64(x);
        }
    }
}

/// A decoder over any byte stream whose length is known (a file, streamed straight into
/// the basis's vectors without a copy of the whole file; or a slice, in the tests).
struct Reader<R: std::io::Read> {
    r: R,
    /// Bytes not read yet.
    left: u64,
}

impl<R: std::io::Read> Reader<R> {
    fn new(r: R, len: u64) -> Self {
        Self { r, left: len }
    }
    fn exact(&mut self, buf: &mut [u8]) -> Option<()> {
        let n = buf.len() as u64;
        if n > self.left {
            return None;
        }
        self.r.read_exact(buf).ok()?;
        self.left -= n;
        Some(())
    }
    /// Whether every byte was read and the stream holds no more.
    fn finished(&mut self) -> bool {
        let mut one = [0u8; 1];
        self.left == 0 && matches!(self.r.read(&mut one), Ok(0))
    }
    fn u64(&mut self) -> Option<u64> {
        let mut b = [0u8; 8];
        self.exact(&mut b)?;
        Some(u64::from_le_bytes(b))
    }
    fn f64(&mut self) -> Option<f64> {
        self.u64().map(f64::from_bits)
    }
    /// A length that the rest of the stream can hold at `width` bytes per item.
    fn len(&mut self, width: usize) -> Option<usize> {
        let n = usize::try_from(self.u64()?).ok()?;
        (n.checked_mul(width)? as u64 <= self.left).then_some(n)
    }
    fn usize(&mut self) -> Option<usize> {
        usize::try_from(self.u64()?).ok()
    }
    fn usizes(&mut self) -> Option<Vec<usize>> {
        let n = self.len(8)?;
        (0..n).map(|_| self.usize()).collect()
    }
    /// Fills `out` with the next `out.len()` numbers, read straight into its bytes (the file
    /// is little-endian, as the numbers are in memory on every target railvib builds for but a
    /// big-endian one, which swaps them after the read).
    fn fill(&mut self, out: &mut [f64]) -> Option<()> {
        use zerocopy::IntoBytes;
        self.exact(out.as_mut_bytes())?;
        if cfg!(target_endian = "big") {
            for x in out.iter_mut() {
                *x = f64::from_bits(u64::from_le(x.to_bits()));
            }
        }
        Some(())
    }
    fn f64s(&mut self) -> Option<Vec<f64>> {
        let n = self.len(8)?;
        let mut v = vec![0.0; n];
        self.fill(&mut v)?;
        Some(v)
    }
}

/// The bytes of `basis` under `key`.
pub(super) fn encode(basis: &ModalBasis, key: u64) -> Vec<u8> {
    let mut w = Writer(Vec::with_capacity(1 << 20));
    w.0.extend_from_slice(MAGIC);
    w.u64(key);
    w.usizes(&basis.masters);
    w.usizes(&basis.seg_kind);
    w.u64(basis.kinds.len() as u64);
    for s in &basis.kinds {
        w.u64(s.len as u64);
        for row in s.k4.iter().chain(&s.m4) {
            for &x in row {
                w.f64(x);
            }
        }
        w.u64(s.tw.len() as u64);
        for t in &s.tw {
            for &x in t {
                w.f64(x);
            }
        }
        w.f64s(&s.fw);
    }
    w.u64(basis.n_r as u64);
    w.f64s(&basis.omega2);
    // The residual factor is stored once, row-major in the condensed rows.
    w.u64(basis.nt as u64);
    w.u64(basis.n_kept as u64);
    w.u64(basis.n_dyn as u64);
    w.u64(basis.lambda.len() as u64);
    for l in &basis.lambda {
        w.f64(l.re);
        w.f64(l.im);
    }
    w.f64(basis.f_top);
    let r = &basis.rows;
    for v in [&r.cz.0, &r.cz.1, &r.b.0, &r.b.1, &r.tr] {
        w.f64s(v);
    }
    w.0
}

/// The basis in `bytes` if they hold one under `key` and are whole and consistent.
#[cfg(test)]
pub(super) fn decode(bytes: &[u8], key: u64) -> Option<ModalBasis> {
    decode_from(Reader::new(bytes, bytes.len() as u64), key)
}

/// The basis in the file at `path` if it holds one under `key` and is whole and consistent.
fn decode_file(path: &std::path::Path, key: u64) -> Option<ModalBasis> {
    let file = std::fs::File::open(path).ok()?;
    let len = file.metadata().ok()?.len();
    decode_from(
        Reader::new(std::io::BufReader::with_capacity(1 << 16, file), len),
        key,
    )
}

fn decode_from<R: std::io::Read>(mut r: Reader<R>, key: u64) -> Option<ModalBasis> {
    let mut magic = [0u8; MAGIC.len()];
    r.exact(&mut magic)?;
    if &magic != MAGIC || r.u64()? != key {
        return None;
    }
    let masters = r.usizes()?;
    let seg_kind = r.usizes()?;
    let n_kinds = r.len(8)?;
    let mut kinds = Vec::with_capacity(n_kinds);
    for _ in 0..n_kinds {
        let len = r.usize()?;
        let mut k4 = [[0.0; 4]; 4];
        let mut m4 = [[0.0; 4]; 4];
        for row in k4.iter_mut().chain(m4.iter_mut()) {
            for x in row.iter_mut() {
                *x = r.f64()?;
            }
        }
        let n_tw = r.len(32)?;
        let mut tw = Vec::with_capacity(n_tw);
        for _ in 0..n_tw {
            tw.push([r.f64()?, r.f64()?, r.f64()?, r.f64()?]);
        }
        let fw = r.f64s()?;
        kinds.push(Segment {
            len,
            k4,
            m4,
            tw,
            fw,
        });
    }
    let n_r = r.usize()?;
    let omega2 = r.f64s()?;
    let nt = r.usize()?;
    let n_kept = r.usize()?;
    let n_dyn = r.usize()?;
    let nl = r.len(16)?;
    let mut lambda = Vec::with_capacity(nl);
    for _ in 0..nl {
        lambda.push(c64::new(r.f64()?, r.f64()?));
    }
    let f_top = r.f64()?;
    let mut v = || r.f64s();
    let rows = CondensedRows {
        cz: (v()?, v()?),
        b: (v()?, v()?),
        tr: v()?,
    };
    // Whole and consistent: nothing left over, and every dimension agrees.
    let nc = lambda.len();
    let consistent = r.finished()
        && masters.len() >= 2
        && seg_kind.len() + 1 == masters.len()
        && seg_kind.iter().all(|&k| k < kinds.len())
        && kinds
            .iter()
            .all(|s| s.len >= 1 && s.tw.len() + 1 == s.len && s.fw.len() == (s.len - 1).pow(2))
        && n_r >= 2 * masters.len()
        && n_kept >= 1
        && n_kept <= n_dyn
        && omega2.len() == n_dyn
        && nc >= 1
        && nc <= 2 * n_dyn
        && [&rows.cz.0, &rows.cz.1, &rows.b.0, &rows.b.1]
            .iter()
            .all(|t| Some(t.len()) == n_r.checked_mul(nc))
        && Some(rows.tr.len()) == n_r.checked_mul(nt);
    if !consistent {
        return None;
    }
    Some(ModalBasis {
        masters,
        seg_kind,
        kinds,
        n_r,
        omega2,
        nt,
        n_kept,
        n_dyn,
        lambda,
        f_top,
        rows,
    })
}

/// How the basis of a run was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin {
    /// Built here (no cache, or no usable file).
    Built,
    /// Built here and stored for the next run.
    BuiltAndStored,
    /// Loaded from the cache.
    Loaded,
}

/// The basis of `key` from the cache, or `build()`'s, stored for the next run. A cache that
/// cannot be read or written only costs the build.
pub(super) fn load_or_build<E>(
    key: u64,
    build: impl FnOnce() -> Result<ModalBasis, E>,
) -> Result<(ModalBasis, Origin), E> {
    let Some(dir) = dir() else {
        return build().map(|b| (b, Origin::Built));
    };
    let file = path(&dir, key);
    if let Some(basis) = decode_file(&file, key) {
        return Ok((basis, Origin::Loaded));
    }
    let basis = build()?;
    let bytes = encode(&basis, key);
    let tmp = dir.join(format!(
        "modal-{key:016x}.{}.{:?}.tmp",
        std::process::id(),
        std::thread::current().id()
    ));
    let stored = std::fs::create_dir_all(&dir).is_ok()
        && std::fs::write(&tmp, &bytes).is_ok()
        && std::fs::rename(&tmp, &file).is_ok();
    if !stored {
        let _ = std::fs::remove_file(&tmp);
    }
    Ok((
        basis,
        if stored {
            Origin::BuiltAndStored
        } else {
            Origin::Built
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::TrackConfig;

    /// A stored basis decodes to the same bytes; another key, a cut file or a wrong length
    /// is refused, never half-read.
    #[test]
    fn a_stored_basis_round_trips_bit_for_bit_and_a_damaged_file_is_refused() {
        let mut cfg = TrackConfig::default();
        cfg.support.bays = 4;
        let t = BeamTrack::new(&cfg).unwrap();
        let basis = ModalBasis::build(&t, 5000.0).unwrap();
        let k = key(&t, 5000.0, ModalBasis::master_spacing(&t, 5000.0), true);
        let bytes = encode(&basis, k);
        let back = decode(&bytes, k).expect("decodes");
        assert_eq!(encode(&back, k), bytes);
        assert!(decode(&bytes, k ^ 1).is_none(), "another key");
        for cut in [8, 17, bytes.len() / 2, bytes.len() - 1] {
            assert!(decode(&bytes[..cut], k).is_none(), "cut at {cut}");
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(decode(&longer, k).is_none(), "trailing byte");
        // The masters' count says one more than there is.
        let mut wrong = bytes.clone();
        let n = u64::from_le_bytes(wrong[16..24].try_into().unwrap());
        wrong[16..24].copy_from_slice(&(n + 1).to_le_bytes());
        assert!(decode(&wrong, k).is_none(), "wrong length");
        // Another modal limit or track is another key.
        assert_ne!(
            k,
            key(&t, 6000.0, ModalBasis::master_spacing(&t, 5000.0), true)
        );
        cfg.support.pad_stiffness *= 1.0 + 1e-15;
        let t2 = BeamTrack::new(&cfg).unwrap();
        assert_ne!(
            k,
            key(&t2, 5000.0, ModalBasis::master_spacing(&t, 5000.0), true)
        );
    }
}
