//! The filtration $\Delta_1 \subset \Delta_2 \subset \dots$ of a distribution at a point: ranks,
//! growth vector, relative growth vector, degree of nonholonomy, the accessibility (Chow) rank
//! condition, and a regularity check (MLS Section 7.4.1, Definitions 7.2 and 7.3).
//!
//! $\Delta_1 = \operatorname{span}\{g_1, \dots, g_m\}$, $\Delta_i = \Delta_{i-1} + [\Delta_1,
//! \Delta_{i-1}]$; at a point, $\Delta_i(q)$ is spanned by the Philip Hall basis elements of length
//! $\le i$ ([`super::hall`]), evaluated exactly by jets of the generators.
//!
//! **Rank tolerance.** The rank of a set of vectors is computed by SVD after scaling every vector to
//! unit length; a vector whose norm is at most `tolerance` × (largest norm in the set) counts as zero,
//! and a singular value counts if it exceeds `tolerance` × (largest singular value). The default
//! [`DEFAULT_TOLERANCE`] $= 10^{-8}$ sits far above the rounding of AD-computed brackets (≈ $10^{-15}$
//! relative) and far below the genuine singular values of the catalogue (≥ 0.1 × the largest at the
//! CLI's default points).

use nalgebra::DMatrix;

use super::dual::Jet;
use super::fields::{bracket_jets, check_point, generator_jets, values, DynVectorFields};
use super::hall::{HallBasis, LieProduct};
use crate::{Error, Result};

/// Default relative rank tolerance (see the module documentation).
pub const DEFAULT_TOLERANCE: f64 = 1e-8;

/// Rank of the vectors `columns` (each of the same length) with the relative `tolerance` described in
/// the module documentation.
pub fn rank(columns: &[Vec<f64>], tolerance: f64) -> usize {
    if columns.is_empty() {
        return 0;
    }
    let norms: Vec<f64> = columns
        .iter()
        .map(|c| c.iter().map(|x| x * x).sum::<f64>().sqrt())
        .collect();
    let largest = norms.iter().cloned().fold(0.0, f64::max);
    if largest == 0.0 || !largest.is_finite() {
        return 0;
    }
    let kept: Vec<usize> = (0..columns.len())
        .filter(|&i| norms[i] > tolerance * largest)
        .collect();
    if kept.is_empty() {
        return 0;
    }
    let n = columns[0].len();
    let matrix = DMatrix::from_fn(n, kept.len(), |r, c| columns[kept[c]][r] / norms[kept[c]]);
    let singular = matrix.svd(false, false).singular_values;
    let top = singular.iter().cloned().fold(0.0, f64::max);
    singular.iter().filter(|&&s| s > tolerance * top).count()
}

/// Options of the filtration computation.
#[derive(Clone, Debug)]
pub struct FiltrationOptions {
    /// Relative rank tolerance ([`DEFAULT_TOLERANCE`]).
    pub tolerance: f64,
    /// Highest level $i$ of $\Delta_i$ computed. `None`: $n - m + 1$, which suffices at a regular
    /// point (each level adds a dimension until the filtration stops growing), extended by
    /// [`Self::extra_levels`] when the rank is still below $n$ there (irregular points).
    pub max_level: Option<usize>,
    /// Levels added beyond $n - m + 1$ when the rank condition is not yet met (default 2).
    pub extra_levels: usize,
}

impl Default for FiltrationOptions {
    fn default() -> Self {
        FiltrationOptions {
            tolerance: DEFAULT_TOLERANCE,
            max_level: None,
            extra_levels: 2,
        }
    }
}

/// One Philip Hall bracket evaluated at the point.
#[derive(Clone, Debug)]
pub struct BracketValue {
    /// The bracket written out, e.g. `[g1, [g1, g2]]`.
    pub name: String,
    /// Its length (number of generators).
    pub length: usize,
    /// Its value at the point.
    pub value: Vec<f64>,
    /// Whether it raised the rank of the brackets before it (in Hall order).
    pub independent: bool,
}

/// The filtration at a point.
#[derive(Clone, Debug)]
pub struct Filtration {
    /// The point.
    pub point: Vec<f64>,
    /// Dimension $n$.
    pub dimension: usize,
    /// `ranks[i - 1]` $= \operatorname{rank} \Delta_i(q)$ for every computed level $i$.
    pub ranks: Vec<usize>,
    /// Every Philip Hall element up to the last computed level, in order, with its value.
    pub brackets: Vec<BracketValue>,
}

impl Filtration {
    /// The degree of nonholonomy $\kappa$: the first level at which the rank reaches its final value
    /// over the computed levels (MLS Definition 7.3: the smallest $\kappa$ with
    /// $\operatorname{rank}\Delta_\kappa = \operatorname{rank}\Delta_{\kappa+1} = \dots$). Meaningful
    /// as MLS's degree only at a regular point (see [`regularity`]).
    pub fn degree_of_nonholonomy(&self) -> usize {
        let last = *self.ranks.last().unwrap_or(&0);
        self.ranks
            .iter()
            .position(|&r| r == last)
            .map_or(0, |i| i + 1)
    }

    /// The growth vector $r \in \mathbb Z^\kappa$, $r_i = \operatorname{rank}\Delta_i$ (MLS Definition 7.3).
    pub fn growth_vector(&self) -> Vec<usize> {
        self.ranks[..self.degree_of_nonholonomy()].to_vec()
    }

    /// The relative growth vector $\sigma_i = r_i - r_{i-1}$, $r_0 = 0$ (MLS Definition 7.3).
    pub fn relative_growth_vector(&self) -> Vec<usize> {
        let r = self.growth_vector();
        (0..r.len())
            .map(|i| r[i] - if i == 0 { 0 } else { r[i - 1] })
            .collect()
    }

    /// The accessibility rank condition (Chow's theorem, MLS Theorem 7.2): the involutive closure
    /// has rank $n$ at the point.
    pub fn rank_condition(&self) -> bool {
        self.ranks.last() == Some(&self.dimension)
    }
}

/// Computes the filtration of `system` at `q` (MLS Definition 7.2) up to the levels of `options`.
pub fn filtration(
    system: &dyn DynVectorFields,
    q: &[f64],
    options: &FiltrationOptions,
) -> Result<Filtration> {
    check_point(q, system.dim(), "q")?;
    let n = system.dim();
    let m = system.count();
    if m == 0 {
        return Err(Error::field("system", "has no vector field"));
    }
    let regular_bound = (n + 1).saturating_sub(m).max(1);
    let levels = options.max_level.unwrap_or(regular_bound).max(1);
    let result = filtration_to_level(system, q, levels, options.tolerance)?;
    if options.max_level.is_none() && !result.rank_condition() && options.extra_levels > 0 {
        return filtration_to_level(system, q, levels + options.extra_levels, options.tolerance);
    }
    Ok(result)
}

fn filtration_to_level(
    system: &dyn DynVectorFields,
    q: &[f64],
    levels: usize,
    tolerance: f64,
) -> Result<Filtration> {
    let n = system.dim();
    let m = system.count();
    let generators = generator_jets(system, q, levels - 1)?;
    let basis = HallBasis::new(m, levels);
    let mut jets: Vec<Vec<Jet>> = Vec::with_capacity(basis.len());
    let mut brackets = Vec::with_capacity(basis.len());
    let mut ranks = Vec::new();
    let mut columns: Vec<Vec<f64>> = Vec::new();
    let mut current_rank = 0;
    for (index, element) in basis.elements().iter().enumerate() {
        let length = basis.lengths()[index];
        if length > ranks.len() + 1 {
            // All elements of the previous length are in: record rank Δ_{length-1}.
            ranks.push(current_rank);
            if current_rank == n {
                break;
            }
        }
        let jet = match *element {
            LieProduct::Generator(i) => generators[i].clone(),
            LieProduct::Bracket(a, b) => bracket_jets(&jets[a], &jets[b]),
        };
        let value = values(&jet);
        if value.iter().any(|x| !x.is_finite()) {
            return Err(Error::field(
                "q",
                format!("bracket {} is not finite at this point", basis.name(index)),
            ));
        }
        columns.push(value.clone());
        let new_rank = rank(&columns, tolerance);
        brackets.push(BracketValue {
            name: basis.name(index),
            length,
            value,
            independent: new_rank > current_rank,
        });
        current_rank = new_rank;
        jets.push(jet);
    }
    if ranks.len() < levels && (ranks.last() != Some(&n)) {
        ranks.push(current_rank);
    }
    Ok(Filtration {
        point: q.to_vec(),
        dimension: n,
        ranks,
        brackets,
    })
}

/// Outcome of the regularity check of the filtration near a point.
#[derive(Clone, Debug)]
pub struct Regularity {
    /// Ranks of $\Delta_i$ at the point.
    pub ranks_at_point: Vec<usize>,
    /// Each sampled point with its ranks.
    pub samples: Vec<(Vec<f64>, Vec<usize>)>,
    /// True if every sample has the ranks of the point (MLS: regular in a neighbourhood if
    /// $\operatorname{rank}\Delta_i(q) = \operatorname{rank}\Delta_i(q_0)$ for all $q$ near $q_0$).
    pub regular: bool,
}

/// Checks regularity of the filtration near `q` by sampling `samples` points $q + \rho\, d$, with
/// $d$ deterministic pseudo-random in $[-1, 1]^n$ and $\rho$ = `radius`, and comparing their ranks
/// of $\Delta_i$ with those at `q` (levels fixed to those computed at `q`). A sampled check: it can
/// miss a singular set that the samples do not come close to, but it detects the point itself lying
/// on a lower-rank set, which is what MLS Example 7.8 needs.
pub fn regularity(
    system: &dyn DynVectorFields,
    q: &[f64],
    options: &FiltrationOptions,
    samples: usize,
    radius: f64,
) -> Result<Regularity> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(Error::field("radius", "must be finite and positive"));
    }
    let at_point = filtration(system, q, options)?;
    let levels = at_point.ranks.len();
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        // xorshift64*: deterministic, good enough to spread directions.
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        let bits = state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        (bits as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let mut result = Vec::with_capacity(samples);
    let mut regular = true;
    for _ in 0..samples {
        let point: Vec<f64> = q.iter().map(|&x| x + radius * next()).collect();
        let sample = filtration_to_level(system, &point, levels, options.tolerance)?;
        let mut ranks = sample.ranks.clone();
        ranks.resize(levels, *sample.ranks.last().unwrap_or(&0));
        if ranks != at_point.ranks {
            regular = false;
        }
        result.push((point, ranks));
    }
    Ok(Regularity {
        ranks_at_point: at_point.ranks,
        samples: result,
        regular,
    })
}
