//! Four (or eight) samples at once: the number types of the planners' inner loops.
//!
//! The idea: a plan evaluates the same chain of formulas — the profile (70), sines and cosines, the
//! angular velocity (10), the jets of the integrands — at 1001 sample times that do not depend on
//! each other. [`Lanes`] holds one value for each of [`LANES`] consecutive samples and does every
//! operation lane by lane, so that the compiler emits one vector instruction for four samples
//! (AVX2 on x86-64, selected at run time by [`dispatch`]; two SSE2 instructions otherwise).
//!
//! The arithmetic of a lane is exactly the scalar arithmetic of its sample — the same operations in
//! the same order, no fused multiply-add — so a plan is bit for bit the same on every machine, with
//! or without AVX2; [`Real`] is what [`crate::jet::Jet`] and the planners need of a number, and
//! `f64`, [`Lanes`] and [`Lanes8`] have it.
//!
//! [`Lanes8`] holds eight samples, one AVX-512 register: [`dispatch_wide`] runs a loop written for
//! any [`LaneBlock`] on it where the processor has AVX-512F. The four sphere planners use it. The
//! bits are the same at any width.
//!
//! A block's values end as rows of a row-major table ([`write_rows`],
//! [`crate::plan::Table::push_lanes`]): a transposition. On four lanes the compiler's own code
//! for it is good (two shuffles per value in registers); on eight it loads every value by a gather
//! instruction, so there [`write_rows`] transposes eight columns at a time in AVX-512 registers
//! (`avx512::write_rows`, intrinsics) and `push_lanes` writes the rows straight into the table's
//! spare capacity, without zeros first: 9–11 % off the three sphere-on-a-plane plans (docs/spheres.md
//! §5). The three planes also take the quadrant of their sine and cosine on eight lanes in AVX-512
//! registers (`avx512::quadrant`, [`Real::sin_cos_in_registers`]): the compiler takes the bits of n
//! lane by lane through the integer registers. Besides the two calls of the functions compiled for
//! AVX2 and AVX-512, those two steps in registers, the length of the table after the transposition
//! and its prefetch hint ([`crate::plan::Table::prefetch`]) are the crate's only `unsafe`.

use std::fmt::Debug;
use std::mem::MaybeUninit;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};
use std::sync::atomic::{AtomicBool, Ordering};

/// The number of samples a [`Lanes`] holds.
pub const LANES: usize = 4;

/// The number of samples a [`Lanes8`] holds.
pub const WIDE_LANES: usize = 8;

/// What the planners' formulas need of a number: field arithmetic, products with `f64` constants,
/// square roots, and the sine and cosine of [`crate::trig::sin_cos`]. Implemented by `f64` (one
/// sample), [`Lanes`] (four) and [`Lanes8`] (eight).
pub trait Real:
    Copy
    + Debug
    + PartialEq
    + From<f64>
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// $(\sin x, \cos x)$ of every lane by [`crate::trig::sin_cos`] (within about 1 ulp).
    fn sin_cos(self) -> (Self, Self);
    /// [`Real::sin_cos`], the same bits, with its last step in vector registers where the number
    /// type and the processor allow it ([`crate::trig::sin_cos_lanes_in_registers`]; by default,
    /// and for `f64`, [`Real::sin_cos`] itself). Which of the two is faster depends on the loop
    /// around it: a planner measures and chooses.
    #[inline(always)]
    fn sin_cos_in_registers(self) -> (Self, Self) {
        self.sin_cos()
    }
    /// $\sqrt x$ of every lane (correctly rounded).
    fn sqrt(self) -> Self;
    /// $|x|$ of every lane.
    fn abs(self) -> Self;
    /// The lane-wise choice `if self > threshold { above } else { below }`.
    fn select_above(self, threshold: f64, above: Self, below: Self) -> Self;
    /// Whether every lane is above `threshold` (`Some(true)`), none is (`Some(false)`), or some
    /// are (`None`): a loop over blocks takes one branch for a whole block.
    fn all_above(self, threshold: f64) -> Option<bool>;
}

impl Real for f64 {
    #[inline(always)]
    fn sin_cos(self) -> (f64, f64) {
        crate::trig::sin_cos(self)
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn select_above(self, threshold: f64, above: f64, below: f64) -> f64 {
        if self > threshold {
            above
        } else {
            below
        }
    }
    #[inline(always)]
    fn all_above(self, threshold: f64) -> Option<bool> {
        Some(self > threshold)
    }
}

/// What a block of samples is, beyond its arithmetic ([`Real`]): a fixed number of `f64` lanes,
/// one per sample, a multiple of four, with `lanes().len() == WIDTH`. Implemented by [`Lanes`]
/// (four, the planners' block) and [`Lanes8`] (eight, for [`dispatch_wide`]) only (sealed).
pub trait LaneBlock: Real + sealed::Sealed {
    /// The number of lanes.
    const WIDTH: usize;
    /// The lanes of up to `WIDTH` values; lanes beyond `values.len()` repeat the last value (a
    /// block at the end of a grid), all lanes are NaN for no value.
    ///
    /// # Panics
    /// If there are more than `WIDTH` values.
    fn padded(values: &[f64]) -> Self;
    /// The lanes as a slice.
    fn lanes(&self) -> &[f64];
    /// The value of lane `i`.
    #[inline(always)]
    fn lane(&self, i: usize) -> f64 {
        self.lanes()[i]
    }
    /// Whether |x| < `limit` in every lane — one comparison for the block, no early exit.
    fn all_abs_below(&self, limit: f64) -> bool;
    /// The block whose lane i is `f(i)`.
    fn from_fn(f: impl Fn(usize) -> f64) -> Self;
    /// Two blocks from a function of the lane returning a pair: lane i of the first is `f(i).0`,
    /// of the second `f(i).1`.
    fn from_pairs(f: impl Fn(usize) -> (f64, f64)) -> (Self, Self);
    /// The last step of [`crate::trig::sin_cos_lanes_in_registers`] (the quadrant: n's low bits
    /// swap and negate) on every lane at once in vector registers, where the block type and the
    /// processor allow it — for [`Lanes8`] with AVX-512 — and `None` otherwise (the caller then
    /// takes the step lane by lane, as the compiler does it: through the integer registers).
    fn quadrant_in_registers(shifted: Self, r: Self, s: Self, c: Self) -> Option<(Self, Self)>;
    /// [`write_rows`]: the block's rows from its columns, four rows at a time (constant lane
    /// indices, so that nothing is checked per value), or, for [`Lanes8`] where the processor has
    /// AVX-512, eight columns at a time in registers.
    fn write_rows<S: Slot>(columns: &[Self], rows: &mut [S]);
}

/// Where [`write_rows`] puts a value: an `f64`, or room for one (`MaybeUninit<f64>`, a vector's
/// spare capacity, which then needs no zeros written first).
pub trait Slot: sealed::Sealed {
    /// Stores `value`.
    fn set(&mut self, value: f64);
}

impl Slot for f64 {
    #[inline(always)]
    fn set(&mut self, value: f64) {
        *self = value;
    }
}

impl Slot for MaybeUninit<f64> {
    #[inline(always)]
    fn set(&mut self, value: f64) {
        self.write(value);
    }
}

impl sealed::Sealed for f64 {}
impl sealed::Sealed for MaybeUninit<f64> {}

/// Keeps [`LaneBlock`] to the block types defined here (its `write_rows` relies on their
/// layout), and [`Slot`] to `f64` and `MaybeUninit<f64>` (`Table::push_lanes` relies on their
/// layout, and on `write_rows` writing every slot).
mod sealed {
    pub trait Sealed {}
}

/// Defines a block type of `$width` lanes (`$index` lists 0..width, `$quarter` 0..width/4): its
/// constructors,
/// [`Real`] and [`LaneBlock`] — every operation lane by lane, written out (not `array::map`,
/// which is not always inlined into a vector loop).
macro_rules! lane_block {
    (
        $(#[$attribute:meta])* $name:ident, $width:expr, $align:literal,
        [$($index:literal)*], [$($quarter:literal)*]
    ) => {
        $(#[$attribute])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        #[repr(C, align($align))]
        pub struct $name(pub [f64; $width]);

        impl $name {
            /// Every lane equal to `value`.
            #[inline(always)]
            pub fn splat(value: f64) -> Self {
                $name([value; $width])
            }

            /// Lane by lane `f`.
            #[inline(always)]
            pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
                let a = self.0;
                $name([$(f(a[$index])),*])
            }

            /// Lane by lane `f(a, b)`.
            #[inline(always)]
            pub fn zip(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
                let (a, b) = (self.0, other.0);
                $name([$(f(a[$index], b[$index])),*])
            }

            /// The lanes of up to as many values as lanes; lanes beyond `values.len()` repeat the
            /// last value (a block at the end of a grid), all lanes are NaN for no value.
            ///
            /// # Panics
            /// If there are more values than lanes.
            #[inline(always)]
            pub fn padded(values: &[f64]) -> Self {
                assert!(values.len() <= $width, "at most {} values in lanes", $width);
                let Some(last) = values.len().checked_sub(1) else {
                    return $name::splat(f64::NAN);
                };
                let value = |j: usize| values[j.min(last)];
                $name([$(value($index)),*])
            }

            /// The value of lane `i`.
            #[inline(always)]
            pub fn lane(&self, i: usize) -> f64 {
                self.0[i]
            }
        }

        impl sealed::Sealed for $name {}

        impl LaneBlock for $name {
            const WIDTH: usize = $width;
            #[inline(always)]
            fn padded(values: &[f64]) -> Self {
                $name::padded(values)
            }
            #[inline(always)]
            fn lanes(&self) -> &[f64] {
                &self.0
            }
            #[inline(always)]
            fn lane(&self, i: usize) -> f64 {
                self.0[i]
            }
            #[inline(always)]
            fn all_abs_below(&self, limit: f64) -> bool {
                // `&`, not `&&`: the lanes are compared together
                true $(& (self.0[$index].abs() < limit))*
            }
            #[inline(always)]
            fn from_fn(f: impl Fn(usize) -> f64) -> Self {
                $name([$(f($index)),*])
            }
            #[inline(always)]
            fn quadrant_in_registers(
                shifted: Self,
                r: Self,
                s: Self,
                c: Self,
            ) -> Option<(Self, Self)> {
                $name::quadrant_in_vector_registers(shifted, r, s, c)
            }
            #[inline(always)]
            fn from_pairs(f: impl Fn(usize) -> (f64, f64)) -> (Self, Self) {
                let pairs = [$(f($index)),*];
                ($name([$(pairs[$index].0),*]), $name([$(pairs[$index].1),*]))
            }
            #[inline(always)]
            fn write_rows<S: Slot>(columns: &[Self], rows: &mut [S]) {
                let width = columns.len();
                assert_eq!(rows.len(), $width * width, "a block of {} rows", $width);
                if width == 0 || $name::wrote_rows_in_registers(columns, rows) {
                    return;
                }
                $name::write_rows_by_quarters(columns, rows);
            }
        }

        impl $name {
            /// [`write_rows`] in the compiler's code: four lanes of every column, then the next
            /// four ([`write_four_rows`]).
            #[inline(always)]
            fn write_rows_by_quarters<S: Slot>(columns: &[Self], rows: &mut [S]) {
                let width = columns.len();
                let mut groups = rows.chunks_exact_mut(LANES * width);
                $(
                    let quarter = columns.iter().map(|column| {
                        let a = &column.0;
                        let first = LANES * $quarter;
                        [a[first], a[first + 1], a[first + 2], a[first + 3]]
                    });
                    write_four_rows(quarter, groups.next().expect("four rows"), width);
                )*
            }
        }

        impl Real for $name {
            #[inline(always)]
            fn sin_cos(self) -> ($name, $name) {
                crate::trig::sin_cos_lanes(self)
            }
            #[inline(always)]
            fn sin_cos_in_registers(self) -> ($name, $name) {
                crate::trig::sin_cos_lanes_in_registers(self)
            }
            #[inline(always)]
            fn sqrt(self) -> $name {
                self.map(f64::sqrt)
            }
            #[inline(always)]
            fn abs(self) -> $name {
                self.map(f64::abs)
            }
            #[inline(always)]
            fn select_above(self, threshold: f64, above: $name, below: $name) -> $name {
                let choose = |i: usize| {
                    if self.0[i] > threshold {
                        above.0[i]
                    } else {
                        below.0[i]
                    }
                };
                $name([$(choose($index)),*])
            }
            #[inline(always)]
            fn all_above(self, threshold: f64) -> Option<bool> {
                let above = self.0.iter().filter(|&&x| x > threshold).count();
                match above {
                    0 => Some(false),
                    n if n == $width => Some(true),
                    _ => None,
                }
            }
        }

        impl From<f64> for $name {
            #[inline(always)]
            fn from(value: f64) -> Self {
                $name::splat(value)
            }
        }

        impl From<[f64; $width]> for $name {
            #[inline(always)]
            fn from(values: [f64; $width]) -> Self {
                $name(values)
            }
        }

        lane_operator!($name, Add, add, AddAssign, add_assign, +);
        lane_operator!($name, Sub, sub, SubAssign, sub_assign, -);
        lane_operator!($name, Mul, mul, MulAssign, mul_assign, *);

        impl Div for $name {
            type Output = $name;
            #[inline(always)]
            fn div(self, other: $name) -> $name {
                self.zip(other, |a, b| a / b)
            }
        }

        impl Div<f64> for $name {
            type Output = $name;
            #[inline(always)]
            fn div(self, other: f64) -> $name {
                self.map(|a| a / other)
            }
        }

        impl Neg for $name {
            type Output = $name;
            #[inline(always)]
            fn neg(self) -> $name {
                self.map(|a| -a)
            }
        }
    };
}

macro_rules! lane_operator {
    ($name:ident, $trait:ident, $method:ident, $assign:ident, $assign_method:ident, $op:tt) => {
        impl $trait for $name {
            type Output = $name;
            #[inline(always)]
            fn $method(self, other: $name) -> $name {
                self.zip(other, |a, b| a $op b)
            }
        }
        impl $trait<f64> for $name {
            type Output = $name;
            #[inline(always)]
            fn $method(self, other: f64) -> $name {
                self.map(|a| a $op other)
            }
        }
        impl $trait<$name> for f64 {
            type Output = $name;
            #[inline(always)]
            fn $method(self, other: $name) -> $name {
                other.map(|b| self $op b)
            }
        }
        impl $assign for $name {
            #[inline(always)]
            fn $assign_method(&mut self, other: $name) {
                *self = *self $op other;
            }
        }
    };
}

lane_block!(
    /// One `f64` per sample of a block of [`LANES`] consecutive samples: the planners' number
    /// type (one AVX2 register).
    Lanes, LANES, 32, [0 1 2 3], [0]
);

lane_block!(
    /// One `f64` per sample of a block of [`WIDE_LANES`] consecutive samples (one AVX-512
    /// register), for the planners whose formulas are dense enough to gain from it
    /// ([`dispatch_wide`]).
    Lanes8, WIDE_LANES, 64, [0 1 2 3 4 5 6 7], [0 1]
);

/// The blocks of [`LANES`] consecutive times of a grid: each block's times and the same as
/// [`Lanes`], whose lanes beyond the block (in the last block) repeat its last time, so that every
/// lane holds a valid sample.
#[inline(always)]
pub fn blocks(times: &[f64]) -> impl Iterator<Item = (&[f64], Lanes)> {
    blocks_of::<Lanes>(times)
}

/// [`blocks`] of `L::WIDTH` times.
#[inline(always)]
pub fn blocks_of<L: LaneBlock>(times: &[f64]) -> impl Iterator<Item = (&[f64], L)> {
    times
        .chunks(L::WIDTH)
        .map(|block| (block, <L as LaneBlock>::padded(block)))
}

impl Lanes {
    /// Four lanes have no faster transposition than the compiler's ([`write_four_rows`]).
    #[inline(always)]
    fn wrote_rows_in_registers<S: Slot>(_columns: &[Lanes], _rows: &mut [S]) -> bool {
        false
    }

    /// Four lanes take the quadrant lane by lane ([`LaneBlock::quadrant_in_registers`]).
    #[inline(always)]
    fn quadrant_in_vector_registers(_: Self, _: Self, _: Self, _: Self) -> Option<(Self, Self)> {
        None
    }
}

impl Lanes8 {
    /// Where the processor has AVX-512F (and unless [`set_portable`]), the block's rows by
    /// [`avx512::write_rows`] and `true`; else `false`. The compiler's own code for eight lanes
    /// loads every value by a gather instruction (it reads a quarter of every column in turn).
    #[inline(always)]
    fn wrote_rows_in_registers<S: Slot>(columns: &[Lanes8], rows: &mut [S]) -> bool {
        #[cfg(target_arch = "x86_64")]
        if uses_avx512() {
            assert_eq!(rows.len(), WIDE_LANES * columns.len());
            // SAFETY: the processor has AVX-512F (just detected); `rows` holds eight rows of
            // `columns.len()` values, each an `f64` or a `MaybeUninit<f64>` (the only `Slot`s,
            // both with the layout of an `f64`), which is all that `avx512::write_rows` requires.
            unsafe { avx512::write_rows(columns, rows.as_mut_ptr().cast::<f64>()) };
            return true;
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = (columns, rows);
        false
    }

    /// Where the processor has AVX-512F (and unless [`set_portable`]), the quadrant by
    /// [`avx512::quadrant`]; else `None` ([`LaneBlock::quadrant_in_registers`]).
    #[inline(always)]
    fn quadrant_in_vector_registers(
        shifted: Self,
        r: Self,
        s: Self,
        c: Self,
    ) -> Option<(Self, Self)> {
        #[cfg(target_arch = "x86_64")]
        if uses_avx512() {
            // SAFETY: the processor has AVX-512F (just detected)
            return Some(unsafe { avx512::quadrant(shifted, r, s, c) });
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = (shifted, r, s, c);
        None
    }
}

/// Two steps on eight lanes in AVX-512 registers: the quadrant of the sine and cosine, and the
/// transposition of a block into rows.
#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::{Lanes8, WIDE_LANES};
    use std::arch::x86_64::{
        __m512d, _mm512_add_epi64, _mm512_and_si512, _mm512_castpd_si512, _mm512_castsi512_pd,
        _mm512_cmp_pd_mask, _mm512_load_pd, _mm512_mask_blend_pd, _mm512_set1_epi64,
        _mm512_setzero_pd, _mm512_shuffle_f64x2, _mm512_slli_epi64, _mm512_store_pd,
        _mm512_storeu_pd, _mm512_test_epi64_mask, _mm512_unpackhi_pd, _mm512_unpacklo_pd,
        _mm512_xor_si512, _CMP_EQ_OQ,
    };

    /// The quadrant step of `crate::trig`'s sine and cosine on eight lanes: with n the low bits
    /// of `shifted`, a zero r keeps its sign and value (its sine is r), odd n swaps the sine and
    /// cosine of r, bit 1 of n (of n + 1) negates the sine (the cosine) — the scalar step's bit
    /// operations, as masks and blends.
    ///
    /// # Safety
    /// The processor has AVX-512F.
    #[target_feature(enable = "avx512f")]
    #[inline]
    pub(super) unsafe fn quadrant(
        shifted: Lanes8,
        r: Lanes8,
        s: Lanes8,
        c: Lanes8,
    ) -> (Lanes8, Lanes8) {
        // SAFETY: a `Lanes8` is eight `f64` aligned to 64 bytes
        let load = |x: &Lanes8| unsafe { _mm512_load_pd(x.0.as_ptr()) };
        let n = _mm512_castpd_si512(load(&shifted));
        let (r, s, c) = (load(&r), load(&s), load(&c));
        let zero = _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(r, _mm512_setzero_pd());
        let s = _mm512_mask_blend_pd(zero, s, r);
        let odd = _mm512_test_epi64_mask(n, _mm512_set1_epi64(1));
        let (a, b) = (
            _mm512_mask_blend_pd(odd, s, c),
            _mm512_mask_blend_pd(odd, c, s),
        );
        let sign = |bits| _mm512_slli_epi64::<62>(_mm512_and_si512(bits, _mm512_set1_epi64(2)));
        let negate = |x, bits| _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(x), bits));
        let (sin, cos) = (
            negate(a, sign(n)),
            negate(b, sign(_mm512_add_epi64(n, _mm512_set1_epi64(1)))),
        );
        let (mut out_sin, mut out_cos) = (Lanes8([0.0; WIDE_LANES]), Lanes8([0.0; WIDE_LANES]));
        // SAFETY: as for the loads
        unsafe {
            _mm512_store_pd(out_sin.0.as_mut_ptr(), sin);
            _mm512_store_pd(out_cos.0.as_mut_ptr(), cos);
        }
        (out_sin, out_cos)
    }

    /// Writes row j, column c of the block at `rows + j * width + c` (width = `columns.len()`),
    /// `columns[c].0[j]`: eight columns at a time by an 8 × 8 transposition in registers
    /// (24 shuffles for 64 values, then one store per row), the remaining columns one by one.
    ///
    /// # Safety
    /// The processor has AVX-512F, and `rows` is valid for writes of `8 * columns.len()` values,
    /// aligned for `f64`, and does not overlap `columns`.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn write_rows(columns: &[Lanes8], rows: *mut f64) {
        let width = columns.len();
        let groups = columns.chunks_exact(WIDE_LANES);
        let rest = groups.remainder();
        for (g, group) in groups.enumerate() {
            // SAFETY: a `Lanes8` is eight `f64` aligned to 64 bytes
            let c: [__m512d; WIDE_LANES] =
                std::array::from_fn(|k| unsafe { _mm512_load_pd(group[k].0.as_ptr()) });
            // pairs of columns: t[2i] holds rows 0, 2, 4, 6 of columns 2i, 2i + 1 (one per
            // 128-bit lane), t[2i + 1] rows 1, 3, 5, 7
            let t: [__m512d; WIDE_LANES] = std::array::from_fn(|k| {
                let (a, b) = (c[k & !1], c[k | 1]);
                if k % 2 == 0 {
                    _mm512_unpacklo_pd(a, b)
                } else {
                    _mm512_unpackhi_pd(a, b)
                }
            });
            // 128-bit lanes: [a.L0, a.L2, b.L0, b.L2] and [a.L1, a.L3, b.L1, b.L3]
            let even = |a, b| _mm512_shuffle_f64x2::<0b10_00_10_00>(a, b);
            let odd = |a, b| _mm512_shuffle_f64x2::<0b11_01_11_01>(a, b);
            // even rows from t[0], t[2], …, odd rows from t[1], t[3], …
            for first in [0, 1] {
                let (t0, t2, t4, t6) = (t[first], t[2 + first], t[4 + first], t[6 + first]);
                // rows first + 4m (m = 0, 1) and first + 2 + 4m
                let (u0, u1) = (even(t0, t2), even(t4, t6));
                let (u2, u3) = (odd(t0, t2), odd(t4, t6));
                let out = [
                    (first, even(u0, u1)),
                    (first + 4, odd(u0, u1)),
                    (first + 2, even(u2, u3)),
                    (first + 6, odd(u2, u3)),
                ];
                for (row, value) in out {
                    // SAFETY: row < 8 and the eight columns from 8g fit in a row of `width`
                    unsafe { _mm512_storeu_pd(rows.add(row * width + WIDE_LANES * g), value) };
                }
            }
        }
        let done = width - rest.len();
        for (c, column) in rest.iter().enumerate() {
            for (j, &value) in column.0.iter().enumerate() {
                // SAFETY: j < 8 and done + c < width
                unsafe { rows.add(j * width + done + c).write(value) };
            }
        }
    }
}

/// Writes a full block given by columns as rows: `rows` holds `L::WIDTH` rows of
/// `columns.len()` values each, and row j receives `columns[c].lane(j)` at c — the transposition
/// of a planner's lanes into a row-major table ([`crate::plan::Table::push_lanes`]) —
/// [`LaneBlock::write_rows`]. Every element of `rows` is written.
///
/// # Panics
/// If `rows.len()` is not `L::WIDTH` times `columns.len()`.
#[inline(always)]
pub fn write_rows<L: LaneBlock, S: Slot>(columns: &[L], rows: &mut [S]) {
    L::write_rows(columns, rows)
}

/// Four rows from four lanes of each column (`quarters` yields them column by column): four rows
/// side by side, one store per value. With `width` columns every element of `rows` is written.
#[inline(always)]
fn write_four_rows<S: Slot>(
    quarters: impl Iterator<Item = [f64; LANES]>,
    rows: &mut [S],
    width: usize,
) {
    let (r0, rest) = rows.split_at_mut(width);
    let (r1, rest) = rest.split_at_mut(width);
    let (r2, r3) = rest.split_at_mut(width);
    let rows = r0.iter_mut().zip(r1).zip(r2).zip(r3);
    for ([a, b, c, d], (((x0, x1), x2), x3)) in quarters.zip(rows) {
        x0.set(a);
        x1.set(b);
        x2.set(c);
        x3.set(d);
    }
}

/// A loop over blocks of samples for [`dispatch`]: its `run` is `#[inline(always)]`, so that the
/// whole loop is compiled into [`dispatch`]'s AVX function (a closure would stay a separate function,
/// compiled for the baseline processor).
pub trait LaneWork {
    /// What the loop returns.
    type Output;
    /// The loop; implementations are `#[inline(always)]`.
    fn run(self) -> Self::Output;
}

/// Set by [`set_portable`]: [`dispatch`] and [`dispatch_wide`] run the portable code even where
/// AVX2 or AVX-512 is available.
static PORTABLE: AtomicBool = AtomicBool::new(false);

/// Makes [`dispatch`] and [`dispatch_wide`] run the portable code on four lanes (`true`) or detect
/// AVX2 and AVX-512 again (`false`, the default), for the whole process. The plans are the same
/// bit for bit either way; this is for comparing them (the tests do) and for timing.
pub fn set_portable(portable: bool) {
    PORTABLE.store(portable, Ordering::Relaxed);
}

/// Whether [`dispatch`] runs the AVX2 code: the processor has it and [`set_portable`] is off.
#[inline]
pub fn uses_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        !PORTABLE.load(Ordering::Relaxed) && std::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Runs `work` compiled for AVX2 when the processor has it (x86-64, detected at run time, unless
/// [`set_portable`]), and as portable code otherwise (SSE2 on x86-64: two lanes per instruction).
/// The results are the same either way: no instruction that changes the rounding is enabled (no
/// fused multiply-add).
#[inline(always)]
pub fn dispatch<W: LaneWork>(work: W) -> W::Output {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2")]
        fn with_avx<W: LaneWork>(work: W) -> W::Output {
            work.run()
        }
        if uses_avx2() {
            // SAFETY: the processor has AVX2 (detected just above), the only requirement of a
            // function compiled with `target_feature(enable = "avx2")`.
            return unsafe { with_avx(work) };
        }
    }
    work.run()
}

/// A [`LaneWork`] that can also run on blocks of [`WIDE_LANES`] samples ([`Lanes8`]), for
/// [`dispatch_wide`]: its loops are generic over the block type, and `run_wide` is the same loop
/// on [`Lanes8`] (also `#[inline(always)]`).
pub trait WideLaneWork: LaneWork {
    /// The loop on blocks of eight samples.
    fn run_wide(self) -> Self::Output;
}

/// Whether [`dispatch_wide`] runs the AVX-512 code on eight lanes: the processor has AVX-512F (and
/// the AVX2 and FMA that compiling for it also enables) and [`set_portable`] is off.
#[inline]
pub fn uses_avx512() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        uses_avx2()
            && std::is_x86_feature_detected!("fma")
            && std::is_x86_feature_detected!("avx512f")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// [`dispatch`] for a loop whose arithmetic is dense enough to gain from AVX-512: where the
/// processor has AVX-512F (and unless [`set_portable`]) `work.run_wide()` on eight lanes compiled
/// for it, else [`dispatch`]. The results are the same bit for bit: a lane does the scalar
/// arithmetic of its sample whatever the width, and no instruction that changes the rounding is
/// used (Rust never fuses a multiply and an add on its own).
#[inline(always)]
pub fn dispatch_wide<W: WideLaneWork>(work: W) -> W::Output {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f")]
        fn with_avx512<W: WideLaneWork>(work: W) -> W::Output {
            work.run_wide()
        }
        if uses_avx512() {
            // SAFETY: the processor has AVX-512F, and the AVX2 and FMA that the feature implies
            // (detected just above): the requirement of a function compiled with
            // `target_feature(enable = "avx512f")`.
            return unsafe { with_avx512(work) };
        }
    }
    dispatch(work)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_do_the_scalar_arithmetic_lane_by_lane() {
        let a = Lanes([1.0, -2.5, 3.25, 1e-300]);
        let b = Lanes([0.5, 4.0, -1.0, 3.0]);
        let expect = |f: fn(f64, f64) -> f64| Lanes(std::array::from_fn(|i| f(a.0[i], b.0[i])));
        assert_eq!(a + b, expect(|x, y| x + y));
        assert_eq!(a - b, expect(|x, y| x - y));
        assert_eq!(a * b, expect(|x, y| x * y));
        assert_eq!(a / b, expect(|x, y| x / y));
        assert_eq!(-a, a.map(|x| -x));
        assert_eq!(2.0 * a, a * 2.0);
        assert_eq!(1.0 - a, a.map(|x| 1.0 - x));
        assert_eq!(Real::sqrt(b * b), b.map(f64::abs));
        let chosen = a.select_above(1.0, Lanes::splat(7.0), Lanes::splat(-7.0));
        assert_eq!(chosen, Lanes([-7.0, -7.0, 7.0, -7.0]));
        let (s, c) = Real::sin_cos(a);
        for i in 0..LANES {
            assert_eq!((s.0[i], c.0[i]), crate::trig::sin_cos(a.0[i]));
        }
        struct Product(Lanes, Lanes);
        impl LaneWork for Product {
            type Output = Lanes;
            #[inline(always)]
            fn run(self) -> Lanes {
                self.0 * self.1
            }
        }
        assert_eq!(dispatch(Product(a, b)), a * b);
        let times = [0.0, 0.5, 1.0, 1.5, 2.0, 2.5];
        let blocks: Vec<_> = blocks(&times).collect();
        assert_eq!(blocks.len(), 2);
        assert_eq!(blocks[0], (&times[..4], Lanes([0.0, 0.5, 1.0, 1.5])));
        assert_eq!(blocks[1], (&times[4..], Lanes([2.0, 2.5, 2.5, 2.5])));
        assert!(Lanes::padded(&[]).0.iter().all(|x| x.is_nan()));
    }

    /// Eight lanes do the scalar arithmetic lane by lane too, and a block of eight is written as
    /// eight rows (two groups of four by `write_rows`).
    #[test]
    fn eight_lanes_do_the_scalar_arithmetic_and_make_eight_rows() {
        let a = Lanes8([1.0, -2.5, 3.25, 1e-300, 7.0, -0.0, 20.0, 0.3]);
        let b = Lanes8([0.5, 4.0, -1.0, 3.0, -7.0, 2.0, 1e-5, 0.7]);
        let expect = |f: fn(f64, f64) -> f64| Lanes8(std::array::from_fn(|i| f(a.0[i], b.0[i])));
        assert_eq!(a + b, expect(|x, y| x + y));
        assert_eq!(a - b, expect(|x, y| x - y));
        assert_eq!(a * b, expect(|x, y| x * y));
        assert_eq!(a / b, expect(|x, y| x / y));
        assert_eq!(Real::sqrt(b * b), b.map(f64::abs));
        // in range (the kernels in lanes), and with one lane beyond the reduction's range
        for x in [a, Lanes8([1.0, -2.5, 3.25, 1e-300, 7.0, -0.0, 2e10, 0.3])] {
            let (s, c) = Real::sin_cos(x);
            for i in 0..WIDE_LANES {
                assert_eq!((s.0[i], c.0[i]), crate::trig::sin_cos(x.0[i]));
            }
        }
        let chosen = a.select_above(1.0, Lanes8::splat(7.0), Lanes8::splat(-7.0));
        assert_eq!(chosen.0, [-7.0, -7.0, 7.0, -7.0, 7.0, -7.0, 7.0, -7.0]);
        assert_eq!(-a, a.map(|x| -x));
        assert!(Lanes8::padded(&[]).0.iter().all(|x| x.is_nan()));
        assert_eq!(a.all_above(-3.0), Some(true));
        assert_eq!(a.all_above(0.0), None);
        let times = [0.0, 0.5, 1.0];
        let blocks: Vec<(&[f64], Lanes8)> = blocks_of(&times).collect();
        assert_eq!(
            blocks[0].1,
            Lanes8([0.0, 0.5, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
        );
        for width in [0, 3, 4, 8, 9, 16, 21, 43] {
            let value = |c: usize, j: usize| (100 * c + j) as f64;
            let columns: Vec<Lanes8> = (0..width)
                .map(|c| Lanes8(std::array::from_fn(|j| value(c, j))))
                .collect();
            let mut rows = vec![f64::NAN; WIDE_LANES * width];
            write_rows(&columns, &mut rows);
            for j in 0..WIDE_LANES {
                for c in 0..width {
                    assert_eq!(rows[j * width + c], value(c, j), "width {width}, row {j}");
                }
            }
        }
    }

    /// The sine and cosine with the quadrant in registers ([`Real::sin_cos_in_registers`]) are
    /// [`crate::trig::sin_cos`] bit for bit, the sign of zero included, in every quadrant and at
    /// its edges, with AVX-512 where the processor has it and portable, on eight lanes, four and
    /// one.
    #[test]
    fn sin_cos_in_registers_is_sin_cos_bit_for_bit() {
        let mut values = vec![
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            f64::MIN_POSITIVE,
            0.3,
            -2.5,
            1e5,
        ];
        for k in -400i32..=400 {
            let x = f64::from(k) * std::f64::consts::FRAC_PI_4;
            for step in [-2i64, -1, 0, 1, 2] {
                values.push(f64::from_bits((x.to_bits() as i64 + step) as u64));
            }
        }
        values.push(f64::NAN); // (a block with a lane beyond the reduction's range)
        let bits = |(s, c): (f64, f64)| (s.to_bits(), c.to_bits());
        for portable in [false, true] {
            set_portable(portable);
            for chunk in values.chunks(WIDE_LANES) {
                let x = Lanes8::padded(chunk);
                let (s, c) = Real::sin_cos_in_registers(x);
                let four = [Lanes::padded(&x.0[..LANES]), Lanes::padded(&x.0[LANES..])];
                let four = four.map(Real::sin_cos_in_registers);
                for i in 0..WIDE_LANES {
                    let expected = bits(crate::trig::sin_cos(x.0[i]));
                    assert_eq!(bits((s.0[i], c.0[i])), expected, "{:e}", x.0[i]);
                    let (s4, c4) = four[i / LANES];
                    assert_eq!(bits((s4.0[i % LANES], c4.0[i % LANES])), expected);
                    assert_eq!(bits(Real::sin_cos_in_registers(x.0[i])), expected);
                }
            }
        }
        set_portable(false);
    }

    /// The AVX-512 quadrant itself against the scalar step, on arbitrary bits: random n (all of
    /// `shifted`'s bits), r zero of either sign, NaN, tiny or random, and random s and c — every
    /// lane's two results bit for bit (the test above reaches it only through the kernels, and
    /// only where the process-wide [`set_portable`] is off at the time).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx512_quadrant_is_the_scalar_quadrant() {
        if !std::arch::is_x86_feature_detected!("avx512f") {
            eprintln!("no AVX-512F here: the AVX-512 quadrant is not run");
            return;
        }
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            // xorshift64*
            state ^= state >> 12;
            state ^= state << 25;
            state ^= state >> 27;
            state.wrapping_mul(0x2545_f491_4f6c_dd1d)
        };
        let special = [0.0, -0.0, f64::NAN, 1e-300, -5e-324, 0.25];
        for block in 0..4000 {
            let lanes = |f: &mut dyn FnMut(usize) -> f64| Lanes8(std::array::from_fn(f));
            let shifted = lanes(&mut |_| f64::from_bits(next()));
            let r = lanes(&mut |j| match (block + j) % 3 {
                0 => special[(next() % 6) as usize],
                _ => f64::from_bits(next()),
            });
            let s = lanes(&mut |_| f64::from_bits(next()));
            let c = lanes(&mut |_| f64::from_bits(next()));
            // SAFETY: the processor has AVX-512F (detected above)
            let (sin, cos) = unsafe { avx512::quadrant(shifted, r, s, c) };
            for j in 0..WIDE_LANES {
                let (es, ec) = crate::trig::quadrant(shifted.0[j], r.0[j], s.0[j], c.0[j]);
                assert_eq!(
                    (sin.0[j].to_bits(), cos.0[j].to_bits()),
                    (es.to_bits(), ec.to_bits()),
                    "block {block}, lane {j}"
                );
            }
        }
    }

    /// The AVX-512 transposition of eight lanes writes what the compiler's code writes, into
    /// every element, at widths around its groups of eight columns.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn eight_lanes_in_registers_are_the_compilers_rows() {
        if !std::is_x86_feature_detected!("avx512f") {
            eprintln!("no AVX-512 on this processor: nothing to compare");
            return;
        }
        for width in 1..=45 {
            let columns: Vec<Lanes8> = (0..width)
                .map(|c| Lanes8(std::array::from_fn(|j| (100 * c + j) as f64 - 0.5)))
                .collect();
            let mut by_quarters = vec![f64::NAN; WIDE_LANES * width];
            Lanes8::write_rows_by_quarters(&columns, &mut by_quarters);
            let mut in_registers = vec![f64::NAN; WIDE_LANES * width];
            // SAFETY: AVX-512F is detected above; the rows hold 8 × width values
            unsafe { avx512::write_rows(&columns, in_registers.as_mut_ptr()) };
            assert_eq!(in_registers, by_quarters, "width {width}");
            assert!(in_registers.iter().all(|x| !x.is_nan()), "width {width}");
        }
    }

    /// `write_rows` puts column c, lane j at row j, column c, for every width up to 11.
    #[test]
    fn write_rows_transposes_lanes_into_rows() {
        for width in 0..=11 {
            let value = |c: usize, j: usize| (100 * c + j) as f64 + 0.25;
            let columns: Vec<Lanes> = (0..width)
                .map(|c| Lanes([value(c, 0), value(c, 1), value(c, 2), value(c, 3)]))
                .collect();
            let mut rows = vec![f64::NAN; LANES * width];
            write_rows(&columns, &mut rows);
            for j in 0..LANES {
                for c in 0..width {
                    assert_eq!(rows[j * width + c], value(c, j), "width {width}, row {j}");
                }
            }
        }
    }
}
