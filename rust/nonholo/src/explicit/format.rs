//! The compact binary format of an explicit MPC law (spec `mpc-apf.md` §10.5, packed variant)
//! and its zero-copy, allocation-free reader [`ExplicitLaw`].
//!
//! All integers are `u32` and all reals IEEE-754 `f64`, **little-endian**. The reader decodes
//! every value with `from_le_bytes` from a byte slice, so the buffer needs no alignment (f64
//! sections still start at multiples of 8 from the start, which is convenient for `mmap`).
//!
//! | offset | size | field |
//! | --- | --- | --- |
//! | 0 | 8 | magic `b"NHEXMPC\0"` |
//! | 8 | 4 | version (`1`) |
//! | 12 | 4 | `nx` (parameter dimension, 3 for the unicycle) |
//! | 16 | 4 | `nu` (inputs, 2) |
//! | 20 | 4 | `nr`: number of regions (≥ 1) |
//! | 24 | 4 | `m`: total number of half-space rows |
//! | 28 | 4 | `q`: total number of neighbour entries |
//! | 32 | 4 | horizon `N` |
//! | 36 | 4 | flags: bit 0 = exact ZOH discretisation (else Euler); other bits 0 |
//! | 40 | 32 | SHA-256 of the problem data (computed by the builder; carried, not checked here) |
//! | 72 | 8 | `v_r` |
//! | 80 | 8 | `ω_r` |
//! | 88 | 8 | sampling period `T` |
//! | 96 | `16·nx` | box `lo[nx]`, then `hi[nx]` |
//! | … | `16·nx·nr` | per region: bounding box `lo[nx]`, `hi[nx]` of `{H_i x ≤ k_i + 2·10⁻⁹}` |
//! | … | `8·nx·m` | `H_all`: unit rows, row-major, regions concatenated |
//! | … | `8·m` | `k_all` |
//! | … | `8·nu·nx·nr` | `F_all`: per region `F_i` row-major (`nu × nx`) |
//! | … | `8·nu·nr` | `g_all` |
//! | … | `4·(nr+1)` | `row_offsets`: rows of region `i` are `row_offsets[i]..row_offsets[i+1]` |
//! | … | `4·(nr+1)` | `nbr_offsets` |
//! | … | `4·q` | `neighbours` (region indices) |
//! | end − 8 | 8 | FNV-1a 64 checksum of every preceding byte (`u64`) |
//!
//! [`ExplicitLaw::from_bytes`] checks the magic, version, dimensions, exact length, checksum,
//! monotone offsets, neighbour indices, finite reals and `lo < hi`; any failure is a typed
//! [`DecodeError`], never a panic. After that check, evaluation only indexes inside the
//! validated sections.

use super::{dot, locate, Evaluation, Fallback, OperatingPoint, PiecewiseAffineLaw, REGION_TOL};

/// File magic.
pub const MAGIC: [u8; 8] = *b"NHEXMPC\0";
/// Format version written and read by this crate.
pub const VERSION: u32 = 1;
/// Length of the fixed header.
pub const HEADER_LEN: usize = 96;
/// Flag bit: the model was discretised by an exact zero-order hold.
pub const FLAG_ZOH: u32 = 1;
/// Relaxation of the stored bounding boxes (`2 × REGION_TOL`), so the box pre-check never
/// rejects a point that the row test accepts.
pub const BBOX_SLACK: f64 = 2.0 * REGION_TOL;

/// Why a byte buffer is not a valid law.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DecodeError {
    /// Shorter than the header and checksum.
    TooShort {
        /// Bytes given.
        len: usize,
    },
    /// The magic bytes differ.
    BadMagic,
    /// A version this reader does not know.
    UnsupportedVersion(u32),
    /// `nx` / `nu` in the file differ from the reader's.
    DimensionMismatch {
        /// `nx` stored.
        nx: u32,
        /// `nu` stored.
        nu: u32,
    },
    /// Unknown flag bits.
    BadFlags(u32),
    /// The length implied by the counts differs from the buffer length (truncation).
    Length {
        /// Length implied by the header (`usize::MAX` on overflow).
        expected: usize,
        /// Bytes given.
        actual: usize,
    },
    /// The trailing checksum does not match (corruption).
    Checksum,
    /// No regions.
    Empty,
    /// Row or neighbour offsets are not monotone or do not end at the totals.
    BadOffsets,
    /// A neighbour index is out of range.
    BadNeighbour,
    /// A stored real is NaN or infinite.
    NonFinite,
    /// A box or bounding box has `lo ≥ hi` (or a bounding box `lo > hi`).
    BadBox,
}

impl core::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::TooShort { len } => write!(f, "explicit law: {len} bytes is shorter than the header"),
            Self::BadMagic => write!(f, "explicit law: bad magic"),
            Self::UnsupportedVersion(v) => write!(f, "explicit law: unsupported version {v}"),
            Self::DimensionMismatch { nx, nu } => {
                write!(f, "explicit law: stored dims nx={nx}, nu={nu} differ")
            }
            Self::BadFlags(b) => write!(f, "explicit law: unknown flags {b:#x}"),
            Self::Length { expected, actual } => {
                write!(f, "explicit law: length {actual}, header implies {expected}")
            }
            Self::Checksum => write!(f, "explicit law: checksum mismatch"),
            Self::Empty => write!(f, "explicit law: no regions"),
            Self::BadOffsets => write!(f, "explicit law: bad offsets"),
            Self::BadNeighbour => write!(f, "explicit law: neighbour index out of range"),
            Self::NonFinite => write!(f, "explicit law: non-finite value"),
            Self::BadBox => write!(f, "explicit law: box with lo >= hi"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for DecodeError {}

impl From<DecodeError> for crate::error::Error {
    fn from(_: DecodeError) -> Self {
        crate::error::Error::InvalidParameter {
            field: "explicit_law",
            reason: "not a valid explicit-law buffer",
        }
    }
}

/// FNV-1a, 64 bit: the format's checksum (detects corruption; not a cryptographic hash).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

#[inline(always)]
fn u32_at(b: &[u8], off: usize) -> u32 {
    let s = &b[off..off + 4];
    u32::from_le_bytes([s[0], s[1], s[2], s[3]])
}

#[inline(always)]
fn f64_at(b: &[u8], off: usize) -> f64 {
    let s = &b[off..off + 8];
    f64::from_le_bytes([s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7]])
}

#[inline(always)]
fn vec_at<const N: usize>(b: &[u8], off: usize) -> [f64; N] {
    core::array::from_fn(|c| f64_at(b, off + 8 * c))
}

/// Decodes the first `N` reals of `s` (`s.len() ≥ 8N` after validation) by fixed-size chunks,
/// which compiles without per-value bounds checks.
#[inline(always)]
fn chunk_vec<const N: usize>(s: &[u8]) -> [f64; N] {
    let mut out = [0.0; N];
    for (o, c) in out.iter_mut().zip(s.chunks_exact(8)) {
        *o = f64::from_le_bytes(c.try_into().unwrap_or([0; 8]));
    }
    out
}

/// Byte offsets of the sections of a validated buffer.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Layout<const NX: usize> {
    n_regions: usize,
    n_rows: usize,
    horizon: u32,
    flags: u32,
    hash: [u8; 32],
    v_r: f64,
    omega_r: f64,
    period: f64,
    lo: [f64; NX],
    hi: [f64; NX],
    bbox: usize,
    h: usize,
    k: usize,
    f: usize,
    g: usize,
    rows: usize,
    nbr_off: usize,
    nbrs: usize,
}

/// A validated, borrowed view of an explicit law in the [binary format](self).
///
/// ```
/// use nonholo::explicit::{ExplicitLaw, DecodeError};
/// assert_eq!(ExplicitLaw::<3, 2>::from_bytes(&[0u8; 4]).err(), Some(DecodeError::TooShort { len: 4 }));
/// ```
#[derive(Debug, Clone, Copy)]
pub struct ExplicitLaw<'a, const NX: usize = 3, const NU: usize = 2> {
    bytes: &'a [u8],
    layout: Layout<NX>,
}

fn checked_layout<const NX: usize, const NU: usize>(b: &[u8]) -> Result<Layout<NX>, DecodeError> {
    if b.len() < HEADER_LEN + 8 {
        return Err(DecodeError::TooShort { len: b.len() });
    }
    if b[0..8] != MAGIC {
        return Err(DecodeError::BadMagic);
    }
    let version = u32_at(b, 8);
    if version != VERSION {
        return Err(DecodeError::UnsupportedVersion(version));
    }
    let (nx, nu) = (u32_at(b, 12), u32_at(b, 16));
    if nx as usize != NX || nu as usize != NU {
        return Err(DecodeError::DimensionMismatch { nx, nu });
    }
    let nr = u32_at(b, 20) as usize;
    let m = u32_at(b, 24) as usize;
    let q = u32_at(b, 28) as usize;
    let horizon = u32_at(b, 32);
    let flags = u32_at(b, 36);
    if flags & !FLAG_ZOH != 0 {
        return Err(DecodeError::BadFlags(flags));
    }
    // Section offsets, in checked arithmetic (a corrupt count must not overflow).
    let sizes = [
        Some(16 * NX),
        (16 * NX).checked_mul(nr),
        (8 * NX).checked_mul(m),
        8usize.checked_mul(m),
        (8 * NU * NX).checked_mul(nr),
        (8 * NU).checked_mul(nr),
        nr.checked_add(1).and_then(|v| v.checked_mul(4)),
        nr.checked_add(1).and_then(|v| v.checked_mul(4)),
        4usize.checked_mul(q),
        Some(8),
    ];
    let mut offs = [0usize; 10];
    let mut at = Some(HEADER_LEN);
    for (i, s) in sizes.iter().enumerate() {
        offs[i] = at.unwrap_or(usize::MAX);
        at = at.and_then(|a| s.and_then(|s| a.checked_add(s)));
    }
    let expected = at.unwrap_or(usize::MAX);
    if expected != b.len() {
        return Err(DecodeError::Length { expected, actual: b.len() });
    }
    let body = b.len() - 8;
    let stored = u64::from_le_bytes([
        b[body],
        b[body + 1],
        b[body + 2],
        b[body + 3],
        b[body + 4],
        b[body + 5],
        b[body + 6],
        b[body + 7],
    ]);
    if fnv1a64(&b[..body]) != stored {
        return Err(DecodeError::Checksum);
    }
    if nr == 0 {
        return Err(DecodeError::Empty);
    }
    // Every real is finite.
    if (HEADER_LEN - 24..offs[6]).step_by(8).any(|o| !f64_at(b, o).is_finite()) {
        return Err(DecodeError::NonFinite);
    }
    let mut hash = [0u8; 32];
    hash.copy_from_slice(&b[40..72]);
    let layout = Layout {
        n_regions: nr,
        n_rows: m,
        horizon,
        flags,
        hash,
        v_r: f64_at(b, 72),
        omega_r: f64_at(b, 80),
        period: f64_at(b, 88),
        lo: vec_at(b, offs[0]),
        hi: vec_at(b, offs[0] + 8 * NX),
        bbox: offs[1],
        h: offs[2],
        k: offs[3],
        f: offs[4],
        g: offs[5],
        rows: offs[6],
        nbr_off: offs[7],
        nbrs: offs[8],
    };
    if (0..NX).any(|c| layout.lo[c] >= layout.hi[c]) {
        return Err(DecodeError::BadBox);
    }
    for i in 0..nr {
        let lo: [f64; NX] = vec_at(b, layout.bbox + 16 * NX * i);
        let hi: [f64; NX] = vec_at(b, layout.bbox + 16 * NX * i + 8 * NX);
        if (0..NX).any(|c| lo[c] > hi[c]) {
            return Err(DecodeError::BadBox);
        }
    }
    let monotone = |base: usize, total: usize| {
        u32_at(b, base) == 0
            && u32_at(b, base + 4 * nr) as usize == total
            && (0..nr).all(|i| u32_at(b, base + 4 * i) <= u32_at(b, base + 4 * (i + 1)))
    };
    if !monotone(layout.rows, m) || !monotone(layout.nbr_off, q) {
        return Err(DecodeError::BadOffsets);
    }
    if (0..q).any(|j| u32_at(b, layout.nbrs + 4 * j) as usize >= nr) {
        return Err(DecodeError::BadNeighbour);
    }
    Ok(layout)
}

impl<'a, const NX: usize, const NU: usize> ExplicitLaw<'a, NX, NU> {
    /// Validates `bytes` and returns a view of them (no copy, no allocation).
    ///
    /// # Errors
    /// [`DecodeError`] for any malformed, truncated or corrupted buffer.
    pub fn from_bytes(bytes: &'a [u8]) -> Result<Self, DecodeError> {
        Ok(Self { bytes, layout: checked_layout::<NX, NU>(bytes)? })
    }

    /// The underlying buffer.
    pub fn as_bytes(&self) -> &'a [u8] {
        self.bytes
    }

    /// Total number of half-space rows.
    pub fn n_rows(&self) -> usize {
        self.layout.n_rows
    }

    /// Horizon `N` of the MPC problem.
    pub fn horizon(&self) -> u32 {
        self.layout.horizon
    }

    /// Sampling period `T`.
    pub fn period(&self) -> f64 {
        self.layout.period
    }

    /// True if the model was discretised by an exact zero-order hold (else Euler).
    pub fn is_zoh(&self) -> bool {
        self.layout.flags & FLAG_ZOH != 0
    }

    /// SHA-256 of the problem data, as written by the builder.
    pub fn problem_hash(&self) -> [u8; 32] {
        self.layout.hash
    }

    /// Rows `(start, end)` of region `i` in `H_all`.
    #[inline(always)]
    fn row_range(&self, i: usize) -> (usize, usize) {
        let o = self.layout.rows + 4 * i;
        (u32_at(self.bytes, o) as usize, u32_at(self.bytes, o + 4) as usize)
    }

    /// Half-space row `j` of `H_all` and its offset `k_j`.
    pub fn row(&self, j: usize) -> Option<([f64; NX], f64)> {
        (j < self.layout.n_rows).then(|| {
            (vec_at(self.bytes, self.layout.h + 8 * NX * j), f64_at(self.bytes, self.layout.k + 8 * j))
        })
    }

    /// Rows `start..end` of region `i` (`None` if `i` is out of range).
    pub fn region_rows(&self, i: usize) -> Option<core::ops::Range<usize>> {
        (i < self.layout.n_regions).then(|| {
            let (a, b) = self.row_range(i);
            a..b
        })
    }

    /// `(F_i, g_i)` of region `i`.
    pub fn region_law(&self, i: usize) -> Option<([[f64; NX]; NU], [f64; NU])> {
        (i < self.layout.n_regions).then(|| {
            let f = core::array::from_fn(|r| vec_at(self.bytes, self.layout.f + 8 * NX * (NU * i + r)));
            (f, vec_at(self.bytes, self.layout.g + 8 * NU * i))
        })
    }

    /// Evaluates the law by a plain table scan (regions in storage order, first match).
    ///
    /// # Errors
    /// [`Fallback`] when the caller must solve the online QP instead.
    pub fn evaluate(&self, x: &[f64; NX]) -> Result<Evaluation<NU>, Fallback> {
        locate(self, x, None)
    }

    /// Evaluates starting from region `hint` (typically the previous sample's region), then its
    /// neighbours, then the table.
    ///
    /// # Errors
    /// [`Fallback`] when the caller must solve the online QP instead.
    pub fn evaluate_from(&self, x: &[f64; NX], hint: Option<usize>) -> Result<Evaluation<NU>, Fallback> {
        locate(self, x, hint)
    }
}

impl<const NX: usize, const NU: usize> PiecewiseAffineLaw<NX, NU> for ExplicitLaw<'_, NX, NU> {
    fn n_regions(&self) -> usize {
        self.layout.n_regions
    }

    fn parameter_box(&self) -> ([f64; NX], [f64; NX]) {
        (self.layout.lo, self.layout.hi)
    }

    #[inline]
    fn contains(&self, region: usize, x: &[f64; NX]) -> bool {
        // Slices of known length first, so the per-value decoding needs no bounds checks.
        let b = self.bytes;
        let bb = self.layout.bbox + 16 * NX * region;
        let bbox = &b[bb..bb + 16 * NX];
        let (lo, hi) = bbox.split_at(8 * NX);
        let (lo, hi): ([f64; NX], [f64; NX]) = (chunk_vec(lo), chunk_vec(hi));
        if (0..NX).any(|c| x[c] < lo[c] || x[c] > hi[c]) {
            return false;
        }
        let (r0, r1) = self.row_range(region);
        let h = &b[self.layout.h + 8 * NX * r0..self.layout.h + 8 * NX * r1];
        let k = &b[self.layout.k + 8 * r0..self.layout.k + 8 * r1];
        for (hj, kj) in h.chunks_exact(8 * NX).zip(k.chunks_exact(8)) {
            let a: [f64; NX] = chunk_vec(hj);
            let [kj]: [f64; 1] = chunk_vec(kj);
            if dot(&a, x) - kj > REGION_TOL {
                return false;
            }
        }
        true
    }

    #[inline]
    fn affine(&self, region: usize, x: &[f64; NX]) -> [f64; NU] {
        let (f, g) = (self.layout.f, self.layout.g);
        core::array::from_fn(|r| {
            let row: [f64; NX] = vec_at(self.bytes, f + 8 * NX * (NU * region + r));
            dot(&row, x) + f64_at(self.bytes, g + 8 * (NU * region + r))
        })
    }

    fn n_neighbours(&self, region: usize) -> usize {
        let o = self.layout.nbr_off + 4 * region;
        (u32_at(self.bytes, o + 4) - u32_at(self.bytes, o)) as usize
    }

    fn neighbour(&self, region: usize, k: usize) -> usize {
        let start = u32_at(self.bytes, self.layout.nbr_off + 4 * region) as usize;
        u32_at(self.bytes, self.layout.nbrs + 4 * (start + k)) as usize
    }
}

impl<const NX: usize, const NU: usize> OperatingPoint for ExplicitLaw<'_, NX, NU> {
    fn operating_point(&self) -> (f64, f64) {
        (self.layout.v_r, self.layout.omega_r)
    }
}

#[cfg(feature = "alloc")]
pub use owned::{encode, EncodeHeader, EncodeRegion, ExplicitLawBuf};

#[cfg(feature = "alloc")]
mod owned {
    use super::*;
    use alloc::vec::Vec;

    /// The scalar header of a law to [`encode`].
    #[derive(Debug, Clone, PartialEq)]
    pub struct EncodeHeader<const NX: usize> {
        /// Reference linear velocity `v_r` of the model.
        pub v_r: f64,
        /// Reference angular velocity `ω_r`.
        pub omega_r: f64,
        /// Sampling period `T`.
        pub period: f64,
        /// Horizon `N`.
        pub horizon: u32,
        /// Exact ZOH discretisation (else Euler).
        pub zoh: bool,
        /// SHA-256 of the problem data.
        pub problem_hash: [u8; 32],
        /// Parameter box, lower corner.
        pub box_lo: [f64; NX],
        /// Parameter box, upper corner.
        pub box_hi: [f64; NX],
    }

    /// One region to [`encode`].
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct EncodeRegion<'r, const NX: usize, const NU: usize> {
        /// Unit rows `H_i`.
        pub h: &'r [[f64; NX]],
        /// Offsets `k_i` (same length as `h`).
        pub k: &'r [f64],
        /// Gain `F_i`.
        pub f: &'r [[f64; NX]; NU],
        /// Offset `g_i`.
        pub g: &'r [f64; NU],
        /// Bounding box of `{H_i x ≤ k_i + BBOX_SLACK}`: lower corner.
        pub bbox_lo: [f64; NX],
        /// Upper corner.
        pub bbox_hi: [f64; NX],
        /// Neighbour region indices.
        pub neighbours: &'r [usize],
    }

    /// Writes a law in the [binary format](super) (the only writer; the builder calls it).
    /// Row counts must fit in `u32`; `h.len() == k.len()` is the caller's invariant.
    pub fn encode<const NX: usize, const NU: usize>(
        header: &EncodeHeader<NX>,
        regions: &[EncodeRegion<'_, NX, NU>],
    ) -> Vec<u8> {
        let m: usize = regions.iter().map(|r| r.h.len()).sum();
        let q: usize = regions.iter().map(|r| r.neighbours.len()).sum();
        let mut out = Vec::new();
        let u32s = |out: &mut Vec<u8>, v: usize| out.extend_from_slice(&(v as u32).to_le_bytes());
        let f64s =
            |out: &mut Vec<u8>, v: &[f64]| v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes()));
        out.extend_from_slice(&MAGIC);
        u32s(&mut out, VERSION as usize);
        u32s(&mut out, NX);
        u32s(&mut out, NU);
        u32s(&mut out, regions.len());
        u32s(&mut out, m);
        u32s(&mut out, q);
        u32s(&mut out, header.horizon as usize);
        u32s(&mut out, if header.zoh { FLAG_ZOH as usize } else { 0 });
        out.extend_from_slice(&header.problem_hash);
        f64s(&mut out, &[header.v_r, header.omega_r, header.period]);
        f64s(&mut out, &header.box_lo);
        f64s(&mut out, &header.box_hi);
        for r in regions {
            f64s(&mut out, &r.bbox_lo);
            f64s(&mut out, &r.bbox_hi);
        }
        for r in regions {
            r.h.iter().for_each(|row| f64s(&mut out, row));
        }
        for r in regions {
            f64s(&mut out, r.k);
        }
        for r in regions {
            r.f.iter().for_each(|row| f64s(&mut out, row));
        }
        for r in regions {
            f64s(&mut out, r.g);
        }
        let mut acc = 0;
        u32s(&mut out, 0);
        for r in regions {
            acc += r.h.len();
            u32s(&mut out, acc);
        }
        acc = 0;
        u32s(&mut out, 0);
        for r in regions {
            acc += r.neighbours.len();
            u32s(&mut out, acc);
        }
        for r in regions {
            r.neighbours.iter().for_each(|&n| u32s(&mut out, n));
        }
        let sum = fnv1a64(&out);
        out.extend_from_slice(&sum.to_le_bytes());
        out
    }

    /// An owned, validated law buffer; [`ExplicitLawBuf::view`] is `O(1)` (no re-validation).
    #[derive(Debug, Clone)]
    pub struct ExplicitLawBuf<const NX: usize = 3, const NU: usize = 2> {
        bytes: Vec<u8>,
        layout: Layout<NX>,
    }

    impl<const NX: usize, const NU: usize> ExplicitLawBuf<NX, NU> {
        /// Validates and takes ownership of `bytes`.
        ///
        /// # Errors
        /// [`DecodeError`] for any malformed buffer.
        pub fn from_vec(bytes: Vec<u8>) -> Result<Self, DecodeError> {
            let layout = checked_layout::<NX, NU>(&bytes)?;
            Ok(Self { bytes, layout })
        }

        /// The borrowed view.
        pub fn view(&self) -> ExplicitLaw<'_, NX, NU> {
            ExplicitLaw { bytes: &self.bytes, layout: self.layout }
        }

        /// The raw bytes.
        pub fn into_bytes(self) -> Vec<u8> {
            self.bytes
        }
    }
}
