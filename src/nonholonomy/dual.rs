//! Forward-mode automatic differentiation: the [`Scalar`] trait and truncated multivariate Taylor
//! polynomials ([`Jet`]).
//!
//! A [`Jet`] is the many-direction, many-order generalisation of a dual number $a + b\varepsilon$,
//! $\varepsilon^2 = 0$: it holds the Taylor coefficients of a function of $n$ variables around a point,
//! up to a total degree $K$ (monomials of degree $> K$ are dropped, exactly as $\varepsilon^2$ is
//! dropped by a dual number). A jet of order 1 *is* a multi-direction dual number: its coefficients are
//! the value and the gradient. Order $K$ gives every partial derivative up to order $K$, exact to
//! rounding (no finite differences), which is what iterated Lie brackets need: a bracket of length $l$
//! involves derivatives of order $l - 1$ of the generators (MLS Section 7.4).
//!
//! User code is written once, generically over [`Scalar`], and is evaluated either with `f64`
//! (plain values) or with [`Jet`] (values and derivatives).
//!
//! Elementary functions are composed through their Taylor series: for $a = a_0 + h$ with $h$ the
//! non-constant part, $f(a) = \sum_{j \le K} f^{(j)}(a_0) h^j / j!$, which is exact in the truncated
//! algebra because $h^{K+1} = 0$.

use std::cell::RefCell;
use std::collections::HashMap;
use std::fmt::Debug;
use std::ops::{Add, Div, Mul, Neg, Sub};
use std::rc::Rc;

/// A real scalar that generic model code (vector fields, constraint matrices) is written over.
///
/// Implemented by `f64` (values only) and by [`Jet`] (values and exact derivatives). Arithmetic with
/// `f64` constants on the right is available for convenience (`x * 2.0`, `x + 1.0`).
pub trait Scalar:
    Clone
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// The constant `c` (derivatives zero).
    fn constant(c: f64) -> Self;
    /// The value (the constant Taylor coefficient).
    fn value(&self) -> f64;
    /// Sine.
    fn sin(&self) -> Self;
    /// Cosine.
    fn cos(&self) -> Self;
    /// Tangent, $\sin/\cos$.
    fn tan(&self) -> Self {
        self.sin() / self.cos()
    }
    /// Secant, $1/\cos$.
    fn sec(&self) -> Self {
        self.cos().recip()
    }
    /// Exponential.
    fn exp(&self) -> Self;
    /// Natural logarithm (argument must be positive).
    fn ln(&self) -> Self;
    /// Real power $x^p$ (argument must be positive unless `p` is a non-negative integer).
    fn powf(&self, p: f64) -> Self;
    /// Square root.
    fn sqrt(&self) -> Self {
        self.powf(0.5)
    }
    /// Reciprocal $1/x$.
    fn recip(&self) -> Self;
    /// Integer power by repeated multiplication (exact for any sign of the argument).
    fn powi(&self, k: u32) -> Self {
        let mut result = Self::constant(1.0);
        for _ in 0..k {
            result = result * self.clone();
        }
        result
    }
}

impl Scalar for f64 {
    fn constant(c: f64) -> Self {
        c
    }
    fn value(&self) -> f64 {
        *self
    }
    fn sin(&self) -> Self {
        f64::sin(*self)
    }
    fn cos(&self) -> Self {
        f64::cos(*self)
    }
    fn tan(&self) -> Self {
        f64::tan(*self)
    }
    fn exp(&self) -> Self {
        f64::exp(*self)
    }
    fn ln(&self) -> Self {
        f64::ln(*self)
    }
    fn powf(&self, p: f64) -> Self {
        f64::powf(*self, p)
    }
    fn sqrt(&self) -> Self {
        f64::sqrt(*self)
    }
    fn recip(&self) -> Self {
        1.0 / *self
    }
}

/// The monomials of $n$ variables up to total degree $K$, in graded order, with the tables that
/// multiply and differentiate truncated polynomials over them. Shared by all jets of one analysis.
#[derive(Debug)]
pub struct JetSpace {
    variables: usize,
    order: usize,
    /// `degree_end[d]` = number of monomials of degree ≤ d.
    degree_end: Vec<usize>,
    /// Index of the monomial $x_j$ (degree 1).
    linear: Vec<usize>,
    /// Degree of each monomial.
    degrees: Vec<usize>,
    /// Multiplication table by rows: monomial i times monomial j (j in graded order, degree ≤
    /// K − deg i) is monomial `products[row_start[i] + j]`.
    products: Vec<u32>,
    /// Start of row i in `products`.
    row_start: Vec<usize>,
    /// For each variable j: `(source, target, factor)`, ∂/∂x_j of monomial `source` is
    /// `factor` × monomial `target`; sorted by degree of the source.
    derivatives: Vec<Vec<(u32, u32, f64)>>,
    /// `derivative_end[j][d]` = number of entries of `derivatives[j]` whose source has degree ≤ d.
    derivative_end: Vec<Vec<usize>>,
}

thread_local! {
    static SPACES: RefCell<HashMap<(usize, usize), Rc<JetSpace>>> = RefCell::new(HashMap::new());
}

impl JetSpace {
    /// The space of jets in `variables` variables truncated at total degree `order` (cached per
    /// thread: building the multiplication table of a large space costs milliseconds).
    pub fn new(variables: usize, order: usize) -> Rc<JetSpace> {
        SPACES.with(|spaces| {
            spaces
                .borrow_mut()
                .entry((variables, order))
                .or_insert_with(|| Rc::new(JetSpace::build(variables, order)))
                .clone()
        })
    }

    fn build(variables: usize, order: usize) -> JetSpace {
        // Monomials by degree, each degree in lexicographic order of exponents.
        let mut monomials: Vec<Vec<u8>> = vec![vec![0; variables]];
        let mut degree_end = vec![1];
        let mut previous_start = 0;
        for _degree in 1..=order {
            let start = monomials.len();
            let mut next: Vec<Vec<u8>> = Vec::new();
            // Multiply each monomial of the previous degree by x_j with j ≥ its last variable.
            for monomial in &monomials[previous_start..start] {
                let last = monomial.iter().rposition(|&e| e > 0).unwrap_or(0);
                for j in last..variables {
                    let mut m = monomial.clone();
                    m[j] += 1;
                    next.push(m);
                }
            }
            monomials.extend(next);
            degree_end.push(monomials.len());
            previous_start = start;
        }
        let index: HashMap<Vec<u8>, usize> = monomials
            .iter()
            .enumerate()
            .map(|(i, m)| (m.clone(), i))
            .collect();
        let degree = |i: usize| degree_end.iter().position(|&end| i < end).unwrap_or(0);
        let degrees: Vec<usize> = (0..monomials.len()).map(degree).collect();
        let mut products = Vec::new();
        let mut row_start = Vec::with_capacity(monomials.len());
        let mut buffer = vec![0u8; variables];
        for (i, a) in monomials.iter().enumerate() {
            row_start.push(products.len());
            for (j, b) in monomials.iter().enumerate() {
                if degrees[i] + degrees[j] > order {
                    break; // graded order: all later b have higher degree
                }
                for v in 0..variables {
                    buffer[v] = a[v] + b[v];
                }
                products.push(index[&buffer] as u32);
            }
        }
        let mut derivatives = Vec::with_capacity(variables);
        let mut derivative_end = Vec::with_capacity(variables);
        for v in 0..variables {
            let mut entries = Vec::new();
            for (i, m) in monomials.iter().enumerate() {
                if m[v] > 0 {
                    let mut target = m.clone();
                    target[v] -= 1;
                    entries.push((i as u32, index[&target] as u32, f64::from(m[v])));
                }
            }
            let ends = (0..=order)
                .map(|d| entries.partition_point(|&(s, _, _)| (s as usize) < degree_end[d]))
                .collect();
            derivatives.push(entries);
            derivative_end.push(ends);
        }
        let mut zero = vec![0u8; variables];
        let linear = (0..variables)
            .map(|v| {
                zero[v] = 1;
                let i = index[&zero];
                zero[v] = 0;
                i
            })
            .collect();
        JetSpace {
            variables,
            order,
            degree_end,
            linear,
            degrees,
            products,
            row_start,
            derivatives,
            derivative_end,
        }
    }

    /// Number of entries of the multiplication table of the space of `variables` variables and
    /// degree `order`: the pairs of monomials of total degree ≤ `order`, $\binom{2n + K}{K}$.
    pub fn table_size(variables: usize, order: usize) -> f64 {
        (1..=order).fold(1.0, |acc, i| acc * (2 * variables + i) as f64 / i as f64)
    }

    /// Number of variables $n$.
    pub fn variables(&self) -> usize {
        self.variables
    }

    /// Truncation degree $K$.
    pub fn order(&self) -> usize {
        self.order
    }

    /// The seeds of an evaluation at the point `q`: variable $i$ is $q_i + x_i$.
    pub fn variables_at(self: &Rc<Self>, q: &[f64]) -> Vec<Jet> {
        q.iter()
            .enumerate()
            .map(|(i, &value)| {
                let mut coefficients = vec![0.0; self.degree_end[self.order]];
                coefficients[0] = value;
                if self.order > 0 {
                    coefficients[self.linear[i]] = 1.0;
                }
                Jet {
                    space: Some(self.clone()),
                    order: self.order,
                    coefficients,
                }
            })
            .collect()
    }
}

/// A truncated multivariate Taylor polynomial: value and all partial derivatives up to its order, at
/// one point (see the module documentation). A jet without a space is a constant, valid to every order.
#[derive(Clone, Debug)]
pub struct Jet {
    space: Option<Rc<JetSpace>>,
    /// Degree up to which the coefficients are exact (≤ the space's order). Meaningless for constants.
    order: usize,
    coefficients: Vec<f64>,
}

impl Jet {
    /// A constant jet (all derivatives zero).
    pub fn from_constant(c: f64) -> Jet {
        Jet {
            space: None,
            order: usize::MAX,
            coefficients: vec![c],
        }
    }

    /// True for a constant (including an exact zero produced by differentiation).
    pub fn is_constant(&self) -> bool {
        self.space.is_none()
    }

    /// Degree up to which the coefficients are exact (`usize::MAX` for a constant).
    pub fn order(&self) -> usize {
        self.order
    }

    /// The first-order coefficient along variable `variable`, i.e. $\partial f/\partial x_j$ at the point.
    pub fn gradient(&self, variable: usize) -> f64 {
        match &self.space {
            None => 0.0,
            Some(space) if self.order >= 1 => self.coefficients[space.linear[variable]],
            Some(_) => f64::NAN,
        }
    }

    /// The partial derivative $\partial/\partial x_j$ as a jet of one order less (exact, by the
    /// power rule on the monomials). The derivative of a constant is the constant zero.
    pub fn derivative(&self, variable: usize) -> Jet {
        let Some(space) = &self.space else {
            return Jet::from_constant(0.0);
        };
        if self.order == 0 {
            // Nothing known about the derivative: an order-0 jet cannot be differentiated.
            return Jet {
                space: Some(space.clone()),
                order: 0,
                coefficients: vec![f64::NAN],
            };
        }
        let order = self.order - 1;
        let mut coefficients = vec![0.0; space.degree_end[order]];
        let entries = &space.derivatives[variable][..space.derivative_end[variable][self.order]];
        let mut nonzero = false;
        for &(source, target, factor) in entries {
            let c = self.coefficients[source as usize];
            if c != 0.0 {
                coefficients[target as usize] += factor * c;
                nonzero = true;
            }
        }
        if !nonzero {
            return Jet::from_constant(0.0);
        }
        Jet {
            space: Some(space.clone()),
            order,
            coefficients,
        }
    }

    fn is_zero(&self) -> bool {
        self.space.is_none() && self.coefficients[0] == 0.0
    }

    fn truncated(&self, order: usize) -> &[f64] {
        match &self.space {
            None => &self.coefficients,
            Some(space) => &self.coefficients[..space.degree_end[order]],
        }
    }

    fn map_coefficients(&self, f: impl Fn(f64) -> f64) -> Jet {
        Jet {
            space: self.space.clone(),
            order: self.order,
            coefficients: self.coefficients.iter().map(|&c| f(c)).collect(),
        }
    }

    fn combine(self, other: Jet, sign: f64) -> Jet {
        match (&self.space, &other.space) {
            (None, None) => Jet::from_constant(self.coefficients[0] + sign * other.coefficients[0]),
            (Some(_), None) => {
                let mut result = self;
                result.coefficients[0] += sign * other.coefficients[0];
                result
            }
            (None, Some(_)) => {
                let mut result = other.map_coefficients(|c| sign * c);
                result.coefficients[0] += self.coefficients[0];
                result
            }
            (Some(space), Some(_)) => {
                let order = self.order.min(other.order);
                let length = space.degree_end[order];
                let coefficients = self.coefficients[..length]
                    .iter()
                    .zip(&other.coefficients[..length])
                    .map(|(a, b)| a + sign * b)
                    .collect();
                Jet {
                    space: Some(space.clone()),
                    order,
                    coefficients,
                }
            }
        }
    }

    fn product(&self, other: &Jet) -> Jet {
        if self.is_zero() || other.is_zero() {
            return Jet::from_constant(0.0);
        }
        match (&self.space, &other.space) {
            (None, None) => Jet::from_constant(self.coefficients[0] * other.coefficients[0]),
            (Some(_), None) => self.map_coefficients(|c| c * other.coefficients[0]),
            (None, Some(_)) => other.map_coefficients(|c| c * self.coefficients[0]),
            (Some(space), Some(_)) => {
                let order = self.order.min(other.order);
                let (mut a, mut b) = (self.truncated(order), other.truncated(order));
                let nonzero = |x: &[f64]| x.iter().filter(|&&c| c != 0.0).count();
                if nonzero(a) > nonzero(b) {
                    std::mem::swap(&mut a, &mut b);
                }
                let mut coefficients = vec![0.0; space.degree_end[order]];
                for (i, &ai) in a.iter().enumerate() {
                    if ai == 0.0 {
                        continue;
                    }
                    let width = space.degree_end[order - space.degrees[i]];
                    let row = &space.products[space.row_start[i]..space.row_start[i] + width];
                    for (&k, &bj) in row.iter().zip(&b[..width]) {
                        coefficients[k as usize] += ai * bj;
                    }
                }
                Jet {
                    space: Some(space.clone()),
                    order,
                    coefficients,
                }
            }
        }
    }

    /// $f(a) = \sum_j c_j (a - a_0)^j$ with `taylor[j]` $= f^{(j)}(a_0)/j!$, by Horner's rule.
    fn compose(&self, taylor: impl Fn(usize) -> f64) -> Jet {
        if self.space.is_none() {
            return Jet::from_constant(taylor(0));
        }
        let mut increment = self.clone();
        increment.coefficients[0] = 0.0;
        let mut result = Jet::from_constant(taylor(self.order));
        for j in (0..self.order).rev() {
            result = result.product(&increment);
            result.coefficients[0] += taylor(j);
        }
        result
    }
}

fn binomial(p: f64, j: usize) -> f64 {
    (0..j).fold(1.0, |acc, i| acc * (p - i as f64) / (i as f64 + 1.0))
}

fn factorial(j: usize) -> f64 {
    (1..=j).fold(1.0, |acc, i| acc * i as f64)
}

impl Add for Jet {
    type Output = Jet;
    fn add(self, other: Jet) -> Jet {
        self.combine(other, 1.0)
    }
}
impl Sub for Jet {
    type Output = Jet;
    fn sub(self, other: Jet) -> Jet {
        self.combine(other, -1.0)
    }
}
impl Mul for Jet {
    type Output = Jet;
    fn mul(self, other: Jet) -> Jet {
        self.product(&other)
    }
}
impl Div for Jet {
    type Output = Jet;
    fn div(self, other: Jet) -> Jet {
        self.product(&other.recip())
    }
}
impl Neg for Jet {
    type Output = Jet;
    fn neg(self) -> Jet {
        self.map_coefficients(|c| -c)
    }
}
impl Add<f64> for Jet {
    type Output = Jet;
    fn add(mut self, c: f64) -> Jet {
        self.coefficients[0] += c;
        self
    }
}
impl Sub<f64> for Jet {
    type Output = Jet;
    fn sub(mut self, c: f64) -> Jet {
        self.coefficients[0] -= c;
        self
    }
}
impl Mul<f64> for Jet {
    type Output = Jet;
    fn mul(self, c: f64) -> Jet {
        if c == 0.0 {
            return Jet::from_constant(0.0);
        }
        self.map_coefficients(|x| x * c)
    }
}
impl Div<f64> for Jet {
    type Output = Jet;
    fn div(self, c: f64) -> Jet {
        self.map_coefficients(|x| x / c)
    }
}

impl Scalar for Jet {
    fn constant(c: f64) -> Self {
        Jet::from_constant(c)
    }
    fn value(&self) -> f64 {
        self.coefficients[0]
    }
    fn sin(&self) -> Self {
        let (s, c) = self.coefficients[0].sin_cos();
        self.compose(|j| [s, c, -s, -c][j % 4] / factorial(j))
    }
    fn cos(&self) -> Self {
        let (s, c) = self.coefficients[0].sin_cos();
        self.compose(|j| [c, -s, -c, s][j % 4] / factorial(j))
    }
    fn exp(&self) -> Self {
        let e = self.coefficients[0].exp();
        self.compose(|j| e / factorial(j))
    }
    fn ln(&self) -> Self {
        let a = self.coefficients[0];
        self.compose(|j| {
            if j == 0 {
                a.ln()
            } else {
                let sign = if j % 2 == 1 { 1.0 } else { -1.0 };
                sign / (j as f64 * a.powi(j as i32))
            }
        })
    }
    fn powf(&self, p: f64) -> Self {
        let a = self.coefficients[0];
        self.compose(|j| binomial(p, j) * a.powf(p - j as f64))
    }
    fn recip(&self) -> Self {
        let a = self.coefficients[0];
        self.compose(|j| {
            let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
            sign / a.powi(j as i32 + 1)
        })
    }
}
