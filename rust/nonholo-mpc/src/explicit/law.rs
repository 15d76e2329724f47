//! The built explicit law and its storage (spec `mpc-apf.md` §10.5): serde JSON of the full law
//! (meta with the problem data and its SHA-256, regions with `H, k, F, g`, Chebyshev ball,
//! active set, full-horizon affine law, neighbours and facets), and the compact binary format of
//! `nonholo::explicit::format` that the no_std core evaluates.

use super::region::{bounding_box, HalfSpace, ParamBox, RowTag, NP};
use super::{BuildSettings, Built, ExplicitProblem};
use crate::condensed::{MpcWeights, NU, NX};
use crate::error_model::Discretization;
use nonholo::explicit::format::{encode, EncodeHeader, EncodeRegion, BBOX_SLACK};
use nonholo::explicit::{dot, locate, Evaluation, Fallback, OperatingPoint, PiecewiseAffineLaw, REGION_TOL};
use serde::{Deserialize, Serialize};

/// A stored facet: the row of the region it lies on, its Chebyshev centre/radius within the
/// hyperplane, and the region found just outside it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Facet {
    /// Index into the region's rows.
    pub row: usize,
    /// Chebyshev centre of the facet.
    pub center: [f64; NX],
    /// Chebyshev radius of the facet (in the hyperplane).
    pub radius: f64,
    /// The region containing `center + ε_step · a_row` (`None` if that point is outside `X`).
    pub neighbor: Option<usize>,
}

/// One critical region and its affine law (§10.1, §10.5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Region {
    /// Index in the law.
    pub id: usize,
    /// Active constraint rows of `G` (sorted; `i < 2N` upper bound of `U_i`, `2N + i` lower).
    pub active: Vec<usize>,
    /// Unit outward normals `H_i` (`m_i × 3`), non-redundant rows only.
    #[serde(rename = "H")]
    pub h: Vec<[f64; NX]>,
    /// Offsets `k_i`: the region is `{x : H_i x ≤ k_i}` (inside the box `X`).
    pub k: Vec<f64>,
    /// Origin of each row.
    pub tags: Vec<RowTag>,
    /// Gain of the first input, `u₀ = F x + g`.
    #[serde(rename = "F")]
    pub f: [[f64; NX]; NU],
    /// Offset of the first input.
    pub g: [f64; NU],
    /// Chebyshev centre.
    pub cheb_center: [f64; NX],
    /// Chebyshev radius.
    pub cheb_radius: f64,
    /// Full optimiser gain `K` (`2N × 3`): `U*(x) = K x + k_full`.
    #[serde(rename = "K_full")]
    pub gain_full: Vec<[f64; NX]>,
    /// Full optimiser offset (`2N`).
    #[serde(rename = "k_full")]
    pub offset_full: Vec<f64>,
    /// Regions adjacent across a facet (sorted, unique).
    pub neighbors: Vec<usize>,
    /// Non-box facets.
    pub facets: Vec<Facet>,
    /// Bounding box of `{H x ≤ k + 2·10⁻⁹}` (the evaluator's quick reject), lower corner.
    pub bbox_lo: [f64; NX],
    /// Upper corner.
    pub bbox_hi: [f64; NX],
}

impl Region {
    /// `max_j (H x − k)_j` (positive outside).
    pub fn violation(&self, x: &[f64; NX]) -> f64 {
        self.h.iter().zip(&self.k).map(|(a, b)| dot(a, x) - b).fold(f64::NEG_INFINITY, f64::max)
    }

    /// The full optimal sequence `U*(x) = K x + k_full`.
    pub fn sequence(&self, x: &[f64; NX]) -> Vec<f64> {
        self.gain_full.iter().zip(&self.offset_full).map(|(a, b)| dot(a, x) + b).collect()
    }

    /// The rows as half-spaces.
    pub fn halfspaces(&self) -> Vec<HalfSpace> {
        self.h
            .iter()
            .zip(&self.k)
            .zip(&self.tags)
            .map(|((a, b), t)| HalfSpace { a: *a, b: *b, tag: *t })
            .collect()
    }
}

/// Meta data of a law (§10.5): the problem, the tolerances, the count and the hash.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LawMeta {
    /// Format name, `"nonholo-explicit-mpc"`.
    pub format: String,
    /// Format version (1).
    pub version: u32,
    /// `v_r`.
    pub v_r: f64,
    /// `ω_r` (`"w_r"` in the file).
    #[serde(rename = "w_r")]
    pub omega_r: f64,
    /// Sampling period `T`.
    #[serde(rename = "T")]
    pub period: f64,
    /// Horizon `N`.
    #[serde(rename = "N")]
    pub horizon: usize,
    /// `"euler"` or `"zoh"`.
    pub disc: String,
    /// `A` (row-major).
    #[serde(rename = "A")]
    pub a: [[f64; NX]; NX],
    /// `B` (row-major).
    #[serde(rename = "B")]
    pub b: [[f64; NU]; NX],
    /// `diag Q`.
    #[serde(rename = "Q")]
    pub q: [f64; NX],
    /// `diag R`.
    #[serde(rename = "R")]
    pub r: [f64; NU],
    /// `diag P`.
    #[serde(rename = "P")]
    pub p: [f64; NX],
    /// `u̲`.
    pub u_lb: [f64; NU],
    /// `ū`.
    pub u_ub: [f64; NU],
    /// Box lower corner.
    pub box_lo: [f64; NX],
    /// Box upper corner.
    pub box_hi: [f64; NX],
    /// The build settings.
    pub tolerances: BuildSettings,
    /// Number of regions.
    pub n_regions: usize,
    /// SHA-256 of the problem data (hex), see [`ExplicitProblem::hash`].
    pub sha256: String,
}

impl LawMeta {
    /// The problem these meta data describe.
    ///
    /// # Errors
    /// [`LawIoError::Invalid`] for an unknown discretisation tag.
    pub fn problem(&self) -> Result<ExplicitProblem, LawIoError> {
        let discretization = match self.disc.as_str() {
            "euler" => Discretization::Euler,
            "zoh" => Discretization::ZeroOrderHold,
            _ => return Err(LawIoError::Invalid("meta.disc: expected \"euler\" or \"zoh\"")),
        };
        Ok(ExplicitProblem {
            v_r: self.v_r,
            omega_r: self.omega_r,
            period: self.period,
            discretization,
            weights: MpcWeights {
                horizon: self.horizon,
                q: self.q,
                r: self.r,
                p: self.p,
                u_min: self.u_lb,
                u_max: self.u_ub,
            },
            box_lo: self.box_lo,
            box_hi: self.box_hi,
        })
    }
}

/// Counters of a build.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BuildStats {
    /// Points taken from the queue.
    pub visited: usize,
    /// QP oracle solves.
    pub oracle_calls: usize,
    /// LPs solved.
    pub lps: usize,
    /// Active sets whose region had `r < r_min` (dual-degenerate, not stored).
    pub degenerate: usize,
    /// Regions found before the coverage repair.
    pub regions_before_repair: usize,
    /// Coverage-repair rounds that found holes.
    pub repair_rounds: usize,
    /// Uncovered points fed back by the repair.
    pub repair_points: usize,
    /// Uncovered points in a final, fresh sample (0 for a complete law).
    pub uncovered_after_repair: usize,
    /// Wall time (s).
    pub elapsed_s: f64,
}

/// The result of [`super::build`].
#[derive(Debug, Clone)]
pub struct BuildOutput {
    /// The law.
    pub law: ExplicitMpcLaw,
    /// Build counters.
    pub stats: BuildStats,
}

/// Why a law could not be stored or loaded.
#[derive(Debug)]
pub enum LawIoError {
    /// JSON syntax or shape error.
    Json(serde_json::Error),
    /// File I/O.
    Io(std::io::Error),
    /// The stored hash differs from the hash of the stored problem data.
    HashMismatch,
    /// Inconsistent content.
    Invalid(&'static str),
}

impl core::fmt::Display for LawIoError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Json(e) => write!(f, "explicit law JSON: {e}"),
            Self::Io(e) => write!(f, "explicit law I/O: {e}"),
            Self::HashMismatch => write!(f, "explicit law: sha256 does not match the problem data"),
            Self::Invalid(what) => write!(f, "explicit law: {what}"),
        }
    }
}

impl std::error::Error for LawIoError {}

/// A complete explicit MPC law: meta data and regions (§10.5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExplicitMpcLaw {
    /// Problem data, tolerances, hash.
    pub meta: LawMeta,
    /// The critical regions, in exploration order (the table order of point location).
    pub regions: Vec<Region>,
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(s: &str) -> Option<[u8; 32]> {
    if s.len() != 64 || !s.is_ascii() {
        return None;
    }
    let mut out = [0u8; 32];
    for (i, o) in out.iter_mut().enumerate() {
        *o = u8::from_str_radix(&s[2 * i..2 * i + 2], 16).ok()?;
    }
    Some(out)
}

impl ExplicitMpcLaw {
    /// Assembles the stored law from the build's regions: neighbours across facets, bounding
    /// boxes, meta data.
    pub(crate) fn assemble(
        problem: &ExplicitProblem,
        settings: &BuildSettings,
        built: &[Built],
        x_box: &ParamBox,
    ) -> Self {
        let n = problem.weights.horizon * NU;
        let (a, b) = problem.model();
        let mut regions: Vec<Region> = built
            .iter()
            .enumerate()
            .map(|(id, r)| {
                let (bbox_lo, bbox_hi) = bounding_box(&r.rows, x_box, BBOX_SLACK)
                    .map(|(lo, hi)| {
                        let widen = |v: f64| 1e-12 * (1.0 + v.abs());
                        (lo.map(|v| v - widen(v)), hi.map(|v| v + widen(v)))
                    })
                    .unwrap_or((x_box.lo, x_box.hi));
                Region {
                    id,
                    active: r.active.clone(),
                    h: r.rows.iter().map(|h| h.a).collect(),
                    k: r.rows.iter().map(|h| h.b).collect(),
                    tags: r.rows.iter().map(|h| h.tag).collect(),
                    f: core::array::from_fn(|i| core::array::from_fn(|j| r.gain[(i, j)])),
                    g: core::array::from_fn(|i| r.offset[i]),
                    cheb_center: r.center,
                    cheb_radius: r.radius,
                    gain_full: (0..n).map(|i| core::array::from_fn(|j| r.gain[(i, j)])).collect(),
                    offset_full: (0..n).map(|i| r.offset[i]).collect(),
                    neighbors: Vec::new(),
                    facets: Vec::new(),
                    bbox_lo,
                    bbox_hi,
                }
            })
            .collect();
        // Neighbours: the region containing each facet's step-out point.
        for (i, r) in built.iter().enumerate() {
            let mut facets = Vec::new();
            let mut nbrs = Vec::new();
            for &(row, center, radius) in &r.facets {
                let out: [f64; NP] =
                    core::array::from_fn(|c| center[c] + settings.eps_step * r.rows[row].a[c]);
                let neighbor = if x_box.contains(&out) {
                    built.iter().position(|o| o.contains(&out, settings.tol_in))
                } else {
                    None
                };
                if let Some(j) = neighbor.filter(|&j| j != i) {
                    nbrs.push(j);
                }
                facets.push(Facet { row, center, radius, neighbor });
            }
            nbrs.sort_unstable();
            nbrs.dedup();
            regions[i].neighbors = nbrs;
            regions[i].facets = facets;
        }
        let w = &problem.weights;
        let meta = LawMeta {
            format: "nonholo-explicit-mpc".into(),
            version: 1,
            v_r: problem.v_r,
            omega_r: problem.omega_r,
            period: problem.period,
            horizon: w.horizon,
            disc: match problem.discretization {
                Discretization::Euler => "euler",
                Discretization::ZeroOrderHold => "zoh",
            }
            .into(),
            a: core::array::from_fn(|i| core::array::from_fn(|j| a[(i, j)])),
            b: core::array::from_fn(|i| core::array::from_fn(|j| b[(i, j)])),
            q: w.q,
            r: w.r,
            p: w.p,
            u_lb: w.u_min,
            u_ub: w.u_max,
            box_lo: problem.box_lo,
            box_hi: problem.box_hi,
            tolerances: settings.clone(),
            n_regions: regions.len(),
            sha256: hex(&problem.hash()),
        };
        Self { meta, regions }
    }

    /// Evaluates the law by table scan (§11.1): the same rule and arithmetic as the core's
    /// [`nonholo::explicit::ExplicitLaw::evaluate`].
    ///
    /// # Errors
    /// [`Fallback`] outside the box or in no region.
    pub fn evaluate(&self, x: &[f64; NX]) -> Result<Evaluation<NU>, Fallback> {
        locate(self, x, None)
    }

    /// The stored problem-data hash.
    ///
    /// # Errors
    /// [`LawIoError::Invalid`] if the hex string is malformed.
    pub fn problem_hash(&self) -> Result<[u8; 32], LawIoError> {
        unhex(&self.meta.sha256).ok_or(LawIoError::Invalid("meta.sha256: expected 64 hex digits"))
    }

    /// Checks dimensions, finiteness and the hash against the stored problem data.
    ///
    /// # Errors
    /// [`LawIoError`] naming what is inconsistent.
    pub fn validate(&self) -> Result<(), LawIoError> {
        let problem = self.meta.problem()?;
        if problem.validate().is_err() {
            return Err(LawIoError::Invalid("meta: invalid problem data"));
        }
        if self.problem_hash()? != problem.hash() {
            return Err(LawIoError::HashMismatch);
        }
        if self.regions.is_empty() || self.meta.n_regions != self.regions.len() {
            return Err(LawIoError::Invalid("regions: count differs from meta.n_regions"));
        }
        let n = self.meta.horizon * NU;
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        for (i, r) in self.regions.iter().enumerate() {
            if r.id != i || r.h.len() != r.k.len() || r.tags.len() != r.h.len() {
                return Err(LawIoError::Invalid("region: id or row counts inconsistent"));
            }
            if r.gain_full.len() != n || r.offset_full.len() != n {
                return Err(LawIoError::Invalid("region: K_full/k_full length differs from 2N"));
            }
            if r.neighbors.iter().any(|&j| j >= self.regions.len())
                || r.facets
                    .iter()
                    .any(|f| f.row >= r.h.len() || f.neighbor.is_some_and(|j| j >= self.regions.len()))
            {
                return Err(LawIoError::Invalid("region: neighbour or facet index out of range"));
            }
            let ok = r.h.iter().all(|a| finite(a))
                && finite(&r.k)
                && r.f.iter().all(|a| finite(a))
                && finite(&r.g)
                && finite(&r.bbox_lo)
                && finite(&r.bbox_hi);
            if !ok {
                return Err(LawIoError::Invalid("region: non-finite value"));
            }
        }
        Ok(())
    }

    /// Serialises to JSON (floats in shortest round-trip form).
    ///
    /// # Errors
    /// [`LawIoError::Json`] (does not happen for a finite law).
    pub fn to_json(&self) -> Result<String, LawIoError> {
        serde_json::to_string(self).map_err(LawIoError::Json)
    }

    /// Parses and validates a JSON law (hash included).
    ///
    /// # Errors
    /// [`LawIoError`] for bad JSON, inconsistent content or a hash mismatch.
    pub fn from_json(s: &str) -> Result<Self, LawIoError> {
        let law: Self = serde_json::from_str(s).map_err(LawIoError::Json)?;
        law.validate()?;
        Ok(law)
    }

    /// Writes the JSON to `path`.
    ///
    /// # Errors
    /// [`LawIoError`].
    pub fn save_json(&self, path: impl AsRef<std::path::Path>) -> Result<(), LawIoError> {
        std::fs::write(path, self.to_json()?).map_err(LawIoError::Io)
    }

    /// Reads and validates a JSON law from `path`.
    ///
    /// # Errors
    /// [`LawIoError`].
    pub fn load_json(path: impl AsRef<std::path::Path>) -> Result<Self, LawIoError> {
        Self::from_json(&std::fs::read_to_string(path).map_err(LawIoError::Io)?)
    }

    /// The compact binary form (`nonholo::explicit::format`), loadable by the no_std core.
    ///
    /// # Errors
    /// [`LawIoError::Invalid`] if the stored hash is malformed.
    pub fn to_binary(&self) -> Result<Vec<u8>, LawIoError> {
        let header = EncodeHeader {
            v_r: self.meta.v_r,
            omega_r: self.meta.omega_r,
            period: self.meta.period,
            horizon: self.meta.horizon as u32,
            zoh: self.meta.disc == "zoh",
            problem_hash: self.problem_hash()?,
            box_lo: self.meta.box_lo,
            box_hi: self.meta.box_hi,
        };
        let regions: Vec<EncodeRegion<'_, NX, NU>> = self
            .regions
            .iter()
            .map(|r| EncodeRegion {
                h: &r.h,
                k: &r.k,
                f: &r.f,
                g: &r.g,
                bbox_lo: r.bbox_lo,
                bbox_hi: r.bbox_hi,
                neighbours: &r.neighbors,
            })
            .collect();
        Ok(encode(&header, &regions))
    }
}

impl PiecewiseAffineLaw<NX, NU> for ExplicitMpcLaw {
    fn n_regions(&self) -> usize {
        self.regions.len()
    }

    fn parameter_box(&self) -> ([f64; NX], [f64; NX]) {
        (self.meta.box_lo, self.meta.box_hi)
    }

    fn contains(&self, region: usize, x: &[f64; NX]) -> bool {
        let r = &self.regions[region];
        r.h.iter().zip(&r.k).all(|(a, b)| dot(a, x) - b <= REGION_TOL)
    }

    fn affine(&self, region: usize, x: &[f64; NX]) -> [f64; NU] {
        let r = &self.regions[region];
        core::array::from_fn(|i| dot(&r.f[i], x) + r.g[i])
    }

    fn n_neighbours(&self, region: usize) -> usize {
        self.regions[region].neighbors.len()
    }

    fn neighbour(&self, region: usize, k: usize) -> usize {
        self.regions[region].neighbors[k]
    }
}

impl OperatingPoint for ExplicitMpcLaw {
    fn operating_point(&self) -> (f64, f64) {
        (self.meta.v_r, self.meta.omega_r)
    }
}
