//! Dynamic time warping (Sakoe and Chiba, "Dynamic programming algorithm optimization for
//! spoken word recognition", IEEE TASSP 1978; symmetric step pattern without slope
//! constraint or window) between an agent's state sequence and a demonstration's, over
//! caller storage: the alignment of DQAAS's adaptive action supervision (Fujii et al.,
//! `reference/pitch-irl.md` §10), which supervises agent step `t` with the expert action of
//! demonstration step `t′ = argmin_j W_{t,j}`.
//!
//! # Definitions
//!
//! Sequences are row-major: `a` is `T × dim` (the agent's states), `b` is `T′ × dim` (the
//! demonstration's). The local cost is `c(i, j) = ‖a_i − b_j‖₂` ([`Cost::Euclidean`]: the
//! squares summed in index order in `f32`, then [`math::sqrt`]), or its square
//! ([`Cost::SquaredEuclidean`], what `dtaidistance.dtw_ndim`, used by Fujii's code, sums
//! before its final square root; its argmins are those of its returned `paths` matrix).
//!
//! `W` is the **accumulated-cost matrix**, `T × T′` row-major (`W[i·T′ + j]`):
//!
//! ```text
//! W[0][0] = c(0, 0)
//! W[0][j] = c(0, j) + W[0][j−1]                    j ≥ 1
//! W[i][0] = c(i, 0) + W[i−1][0]                    i ≥ 1
//! W[i][j] = c(i, j) + min(W[i−1][j−1], W[i−1][j], W[i][j−1])
//! ```
//!
//! (each a single `f32` addition of the cost and the minimum; a minimum is exact, so the
//! order of the three does not matter). `W[T−1][T′−1]` is the DTW distance (for
//! `SquaredEuclidean`, dtaidistance returns its square root).
//!
//! **Alignment**: for each agent step `t`, `t′ = argmin_j W[t][j]`, the **smallest** `j`
//! on ties. Note that `W[t][·]` is the cost of the best warping from the start to `(t, j)`,
//! so `t′` is the demonstration step that the agent's first `t + 1` states reach most
//! cheaply — Fujii et al.'s definition.
//!
//! Cost: `O(T·T′·dim)` time. [`accumulated`] fills a caller `T × T′` matrix;
//! [`align`] needs only two rows of `T′` values of scratch (a row of `W` depends only on
//! the one before it) and gives the same bits.

use crate::math;
use core::fmt;

/// The local cost between two states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cost {
    /// `‖x − y‖₂`.
    Euclidean,
    /// `‖x − y‖₂²`.
    SquaredEuclidean,
}

/// Which slice was wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Buffer {
    /// The agent's sequence.
    Agent,
    /// The demonstration.
    Demo,
    /// The output (matrix or alignment).
    Out,
    /// The scratch.
    Scratch,
}

/// Why a call was refused (nothing was written).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// `dim` is 0.
    Dim,
    /// A sequence is empty or not a whole number of `dim` rows.
    Sequence {
        /// Which.
        buffer: Buffer,
        /// Its length.
        len: u64,
    },
    /// An output or scratch slice has the wrong length.
    Length {
        /// The slice.
        buffer: Buffer,
        /// Values needed.
        needed: u64,
        /// Values given.
        got: u64,
    },
    /// A value is NaN or infinite.
    NonFinite {
        /// Which sequence.
        buffer: Buffer,
        /// The first bad position.
        index: u64,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::Dim => write!(f, "DTW needs at least one value per state"),
            Error::Sequence { buffer, len } => write!(
                f,
                "{buffer:?} sequence of {len} values is empty or not whole states"
            ),
            Error::Length {
                buffer,
                needed,
                got,
            } => write!(f, "{buffer:?} slice holds {got} values, {needed} needed"),
            Error::NonFinite { buffer, index } => {
                write!(f, "{buffer:?}[{index}] is NaN or infinite")
            }
        }
    }
}

/// The local cost of two states of one length (module docs).
pub fn cost(x: &[f32], y: &[f32], kind: Cost) -> f32 {
    let mut sq = 0.0f32;
    for (&p, &q) in x.iter().zip(y) {
        let d = p - q;
        sq += d * d;
    }
    match kind {
        Cost::Euclidean => math::sqrt(sq),
        Cost::SquaredEuclidean => sq,
    }
}

/// Checks both sequences; returns `(T, T′)`.
fn check(a: &[f32], b: &[f32], dim: usize) -> Result<(usize, usize), Error> {
    if dim == 0 {
        return Err(Error::Dim);
    }
    for (buffer, s) in [(Buffer::Agent, a), (Buffer::Demo, b)] {
        if s.is_empty() || !s.len().is_multiple_of(dim) {
            return Err(Error::Sequence {
                buffer,
                len: s.len() as u64,
            });
        }
        if let Some(i) = s.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                buffer,
                index: i as u64,
            });
        }
    }
    Ok((a.len() / dim, b.len() / dim))
}

fn length(buffer: Buffer, needed: usize, got: usize) -> Result<(), Error> {
    if needed == got {
        Ok(())
    } else {
        Err(Error::Length {
            buffer,
            needed: needed as u64,
            got: got as u64,
        })
    }
}

/// The local costs `c(i, j)` into `out` (`T × T′`, row-major).
pub fn cost_matrix(
    a: &[f32],
    b: &[f32],
    dim: usize,
    kind: Cost,
    out: &mut [f32],
) -> Result<(), Error> {
    let (t, t2) = check(a, b, dim)?;
    length(Buffer::Out, t * t2, out.len())?;
    for (row, x) in out.chunks_exact_mut(t2).zip(a.chunks_exact(dim)) {
        for (o, y) in row.iter_mut().zip(b.chunks_exact(dim)) {
            *o = cost(x, y, kind);
        }
    }
    Ok(())
}

/// Row `i` of `W` from row `i − 1` (`prev`, ignored for `i = 0`) into `row`.
fn fill_row(x: &[f32], b: &[f32], dim: usize, kind: Cost, prev: Option<&[f32]>, row: &mut [f32]) {
    let mut left = 0.0f32;
    for (j, (w, y)) in row.iter_mut().zip(b.chunks_exact(dim)).enumerate() {
        let c = cost(x, y, kind);
        let v = match prev {
            None if j == 0 => c,
            None => c + left,
            Some(p) if j == 0 => c + p[0],
            Some(p) => {
                let (diag, up) = (p[j - 1], p[j]);
                let m = if diag <= up { diag } else { up };
                c + if m <= left { m } else { left }
            }
        };
        *w = v;
        left = v;
    }
}

/// The accumulated-cost matrix `W` into `w` (`T × T′`, row-major; module docs); returns the
/// DTW distance `W[T−1][T′−1]`.
///
/// ```
/// use soccerlab_core::learn::dtw::{accumulated, Cost};
/// let mut w = [0.0; 6];
/// let d = accumulated(&[0.0, 1.0], &[0.0, 1.0, 1.0], 1, Cost::Euclidean, &mut w).unwrap();
/// assert_eq!(w, [0.0, 1.0, 2.0, 1.0, 0.0, 0.0]);
/// assert_eq!(d, 0.0);
/// ```
pub fn accumulated(
    a: &[f32],
    b: &[f32],
    dim: usize,
    kind: Cost,
    w: &mut [f32],
) -> Result<f32, Error> {
    let (t, t2) = check(a, b, dim)?;
    length(Buffer::Out, t * t2, w.len())?;
    for (i, x) in a.chunks_exact(dim).enumerate() {
        let (done, rest) = w.split_at_mut(i * t2);
        let prev = if i == 0 {
            None
        } else {
            Some(&done[(i - 1) * t2..])
        };
        fill_row(x, b, dim, kind, prev, &mut rest[..t2]);
    }
    Ok(w[t * t2 - 1])
}

/// The smallest `j` with the least `row[j]`.
fn argmin(row: &[f32]) -> u32 {
    let mut best = 0usize;
    for (j, &v) in row.iter().enumerate().skip(1) {
        if v < row[best] {
            best = j;
        }
    }
    best as u32
}

/// For each row `t` of an accumulated matrix `w` (`T × T′`, as [`accumulated`] fills it),
/// `argmin_j W[t][j]` (smallest `j` on ties) into `out` (`T` values).
pub fn align_matrix(w: &[f32], demo_len: usize, out: &mut [u32]) -> Result<(), Error> {
    if demo_len == 0 || !w.len().is_multiple_of(demo_len) {
        return Err(Error::Sequence {
            buffer: Buffer::Demo,
            len: demo_len as u64,
        });
    }
    length(Buffer::Out, w.len() / demo_len, out.len())?;
    for (o, row) in out.iter_mut().zip(w.chunks_exact(demo_len)) {
        *o = argmin(row);
    }
    Ok(())
}

/// DQAAS's alignment (module docs): `out[t] = argmin_j W[t][j]` for every agent step `t`
/// (`T` values), with `scratch` of `2 × T′` values (two rows of `W`). Returns the DTW
/// distance. The same bits as [`accumulated`] then [`align_matrix`].
///
/// ```
/// use soccerlab_core::learn::dtw::{align, Cost};
/// // The agent dawdles at 0 and then jumps to 2; the demonstration walks 0, 1, 2.
/// let (mut scratch, mut out) = ([0.0; 6], [0u32; 3]);
/// align(&[0.0, 0.0, 2.0], &[0.0, 1.0, 2.0], 1, Cost::Euclidean, &mut scratch, &mut out).unwrap();
/// // W's rows: [0, 1, 3], [0, 1, 3], [2, 1, 1]; the last row's tie goes to the smaller j.
/// assert_eq!(out, [0, 0, 1]);
/// ```
pub fn align(
    a: &[f32],
    b: &[f32],
    dim: usize,
    kind: Cost,
    scratch: &mut [f32],
    out: &mut [u32],
) -> Result<f32, Error> {
    let (t, t2) = check(a, b, dim)?;
    length(Buffer::Scratch, 2 * t2, scratch.len())?;
    length(Buffer::Out, t, out.len())?;
    let (mut even, mut odd) = scratch.split_at_mut(t2);
    for (i, (x, o)) in a.chunks_exact(dim).zip(out.iter_mut()).enumerate() {
        if i == 0 {
            fill_row(x, b, dim, kind, None, even);
        } else {
            fill_row(x, b, dim, kind, Some(odd), even);
        }
        *o = argmin(even);
        core::mem::swap(&mut even, &mut odd);
    }
    // The last row written is now `odd`.
    Ok(odd[t2 - 1])
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use std::vec;
    use std::vec::Vec;

    #[test]
    fn hand_computed_matrix_and_alignment() {
        // a = 1, 2, 3, 3 ; b = 1, 3, 4 (1-D).
        let a = [1.0, 2.0, 3.0, 3.0];
        let b = [1.0, 3.0, 4.0];
        let mut c = [0.0; 12];
        cost_matrix(&a, &b, 1, Cost::Euclidean, &mut c).unwrap();
        assert_eq!(c, [0., 2., 3., 1., 1., 2., 2., 0., 1., 2., 0., 1.]);
        let mut w = [0.0; 12];
        let d = accumulated(&a, &b, 1, Cost::Euclidean, &mut w).unwrap();
        // Row 0: 0, 2, 5. Row 1: 1, 0+1=1, min(2,5,1)+2=3. Row 2: 1+2=3, min(1,1,3)+0=1,
        // min(1,3,1)+1=2. Row 3: 3+2=5, min(3,1,5)+0=1, min(1,2,1)+1=2.
        assert_eq!(w, [0., 2., 5., 1., 1., 3., 3., 1., 2., 5., 1., 2.]);
        assert_eq!(d, 2.0);
        let mut out = [9u32; 4];
        align_matrix(&w, 3, &mut out).unwrap();
        // Row 1 ties 1 and 1 at j = 0, 1: the smaller j.
        assert_eq!(out, [0, 0, 1, 1]);
        let mut scratch = [0.0; 6];
        let mut out2 = [9u32; 4];
        let d2 = align(&a, &b, 1, Cost::Euclidean, &mut scratch, &mut out2).unwrap();
        assert_eq!((out2, d2), (out, d));
        // Squared costs: the 2-apart pair costs 4.
        let d_sq = accumulated(&a, &b, 1, Cost::SquaredEuclidean, &mut w).unwrap();
        assert_eq!(w[..3], [0., 4., 13.]);
        assert_eq!(d_sq, 2.0);
    }

    #[test]
    fn multi_dimensional_states_and_identical_sequences() {
        // 2-D: a 3-4-5 triangle gives cost 5.
        assert_eq!(cost(&[0.0, 0.0], &[3.0, 4.0], Cost::Euclidean), 5.0);
        assert_eq!(cost(&[0.0, 0.0], &[3.0, 4.0], Cost::SquaredEuclidean), 25.0);
        // A sequence aligned with itself: the diagonal, distance 0.
        let mut r = crate::rng::Rng::from_seed(3);
        let s: Vec<f32> = (0..7 * 3).map(|_| r.unit_f32()).collect();
        let (mut scratch, mut out) = (vec![0.0; 14], vec![0u32; 7]);
        let d = align(&s, &s, 3, Cost::Euclidean, &mut scratch, &mut out).unwrap();
        assert_eq!(d, 0.0);
        assert_eq!(out, (0..7).collect::<Vec<u32>>());
        // Different lengths: the two-row version equals the full matrix, bit for bit.
        let b: Vec<f32> = (0..11 * 3).map(|_| r.unit_f32()).collect();
        let mut w = vec![0.0; 7 * 11];
        let d_full = accumulated(&s, &b, 3, Cost::Euclidean, &mut w).unwrap();
        let mut full = vec![0u32; 7];
        align_matrix(&w, 11, &mut full).unwrap();
        let mut scratch = vec![0.0; 22];
        let d_two = align(&s, &b, 3, Cost::Euclidean, &mut scratch, &mut out).unwrap();
        assert_eq!((d_full.to_bits(), &full), (d_two.to_bits(), &out));
        // One-state sequences.
        let mut one = [0u32; 1];
        let d = align(&[1.0], &[4.0], 1, Cost::Euclidean, &mut [0.0; 2], &mut one).unwrap();
        assert_eq!((d, one), (3.0, [0]));
    }

    #[test]
    fn bad_inputs_are_refused() {
        let mut w = [0.0; 4];
        assert_eq!(
            accumulated(&[1.0, 2.0], &[1.0, 2.0], 0, Cost::Euclidean, &mut w),
            Err(Error::Dim)
        );
        assert_eq!(
            accumulated(&[], &[1.0, 2.0], 1, Cost::Euclidean, &mut w),
            Err(Error::Sequence {
                buffer: Buffer::Agent,
                len: 0
            })
        );
        assert_eq!(
            accumulated(&[1.0, f32::NAN], &[1.0, 2.0], 1, Cost::Euclidean, &mut w),
            Err(Error::NonFinite {
                buffer: Buffer::Agent,
                index: 1
            })
        );
        assert!(matches!(
            accumulated(&[1.0, 2.0], &[1.0, 2.0], 1, Cost::Euclidean, &mut w[..3]),
            Err(Error::Length {
                buffer: Buffer::Out,
                ..
            })
        ));
        assert!(matches!(
            align(
                &[1.0],
                &[1.0, 2.0],
                1,
                Cost::Euclidean,
                &mut [0.0; 3],
                &mut [0; 1]
            ),
            Err(Error::Length {
                buffer: Buffer::Scratch,
                ..
            })
        ));
    }
}
