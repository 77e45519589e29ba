//! The row kernel of the Mie pass in AVX2 intrinsics, four pairs per block.
//!
//! It is [`super::row_sums`] operation for operation (with `PERIODIC`,
//! the nearest image along x too) (same IEEE
//! operations, same order, same lane sums), so both give the same bits;
//! `tests/thread_count_determinism.rs` and `tests/mie_half_list.rs` check it.

use super::{Acc, Columns, RowSums, LANES};
use crate::engine::mie_7_6::{pair_force, pair_potential};
use nalgebra::Vector2;
use std::arch::x86_64::*;

const _: () = assert!(LANES == 4, "the AVX2 kernel holds four f64 lanes");

/// Sum the Mie forces on member `m` over its half row and write each pair's
/// reaction into its slot (see [`super::row_sums`]); with `RECORD` also
/// each disk's attractive force and the pair energies.
///
/// # Safety
/// The CPU must have AVX2; the length of `row` is a multiple of
/// [`LANES`] and its entries are members above the task's base.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn row_sums<const RECORD: bool, const PERIODIC: bool>(
    c: Columns,
    m: usize,
    row: &[u32],
    acc: &mut Acc,
    gamma: f64,
    cutoff: f64,
) -> RowSums {
    let last = c.x.len().min(c.y.len()).min(c.r.len()) - 1;
    let (xi, yi, ri) = (
        _mm256_set1_pd(c.x[m]),
        _mm256_set1_pd(c.y[m]),
        _mm256_set1_pd(c.r[m]),
    );
    let (period, inv_period) = (_mm256_set1_pd(c.period), _mm256_set1_pd(c.inv_period));
    let gamma42 = _mm256_set1_pd(42.0 * gamma);
    let cutoff = _mm256_set1_pd(cutoff);
    let (half, one, three_halves) = (
        _mm256_set1_pd(0.5),
        _mm256_set1_pd(1.0),
        _mm256_set1_pd(1.5),
    );
    let magic = _mm256_set1_epi64x(0x5FE6_EB50_C7B5_37A9);
    let last_idx = _mm_set1_epi32(last as i32);
    let (mut fx, mut fy) = (_mm256_setzero_pd(), _mm256_setzero_pd());
    let (mut ax, mut ay, mut en) = (
        _mm256_setzero_pd(),
        _mm256_setzero_pd(),
        _mm256_setzero_pd(),
    );
    let (six, seven) = (_mm256_set1_pd(6.0), _mm256_set1_pd(7.0));
    let minus_gamma = _mm256_set1_pd(-gamma);
    for block in row.chunks_exact(LANES) {
        // Indices clamped to the padding disk, as the portable kernel does.
        let idx = _mm_min_epu32(_mm_loadu_si128(block.as_ptr().cast()), last_idx);
        let live = _mm256_castsi256_pd(_mm256_cvtepi32_epi64(_mm_xor_si128(
            _mm_cmpeq_epi32(idx, last_idx),
            _mm_set1_epi32(-1),
        )));
        // SAFETY: every index is ≤ last, within all three columns.
        let (xj, yj, rj) = unsafe {
            (
                _mm256_i32gather_pd::<8>(c.x.as_ptr(), idx),
                _mm256_i32gather_pd::<8>(c.y.as_ptr(), idx),
                _mm256_i32gather_pd::<8>(c.r.as_ptr(), idx),
            )
        };
        let mut dx = _mm256_sub_pd(xj, xi);
        if PERIODIC {
            // The nearest image: dx − L · round(dx / L), ties to even.
            let k = _mm256_round_pd::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(
                _mm256_mul_pd(dx, inv_period),
            );
            dx = _mm256_sub_pd(dx, _mm256_mul_pd(period, k));
        }
        let dy = _mm256_sub_pd(yj, yi);
        let sigma = _mm256_add_pd(ri, rj);
        let r2 = _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy));
        // u = 1/r as in `inv_sqrt_lanes`.
        let mut u = _mm256_castsi256_pd(_mm256_sub_epi64(
            magic,
            _mm256_srli_epi64::<1>(_mm256_castpd_si256(r2)),
        ));
        let h = _mm256_mul_pd(half, r2);
        for _ in 0..3 {
            let t = _mm256_mul_pd(_mm256_mul_pd(h, u), u);
            u = _mm256_mul_pd(u, _mm256_sub_pd(three_halves, t));
        }
        let t = _mm256_mul_pd(_mm256_mul_pd(h, u), u);
        u = _mm256_add_pd(u, _mm256_mul_pd(u, _mm256_sub_pd(half, t)));
        // F/r = 42γ s⁷ (s − 1) u as in `mie_force_over_r`.
        let s = _mm256_mul_pd(sigma, u);
        let s2 = _mm256_mul_pd(s, s);
        let s7 = _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(s2, s2), s2), s);
        let f = _mm256_mul_pd(
            _mm256_mul_pd(_mm256_mul_pd(gamma42, s7), _mm256_sub_pd(s, one)),
            u,
        );
        let reach = _mm256_mul_pd(cutoff, sigma);
        let inside = _mm256_and_pd(
            live,
            _mm256_cmp_pd::<_CMP_LT_OQ>(r2, _mm256_mul_pd(reach, reach)),
        );
        let mut f_over_r = _mm256_and_pd(f, inside);
        let overlap = _mm256_cmp_pd::<_CMP_LT_OQ>(r2, _mm256_mul_pd(sigma, sigma));
        let overlapping = _mm256_movemask_pd(overlap) != 0;
        if overlapping {
            // The rare spring branch, scalar, exactly as the portable kernel.
            let (mut fo, mut sg, mut rr) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
            // SAFETY: four f64 each, unaligned stores.
            unsafe {
                _mm256_storeu_pd(fo.as_mut_ptr(), f_over_r);
                _mm256_storeu_pd(sg.as_mut_ptr(), sigma);
                _mm256_storeu_pd(rr.as_mut_ptr(), r2);
            }
            for l in 0..LANES {
                if rr[l] < sg[l] * sg[l] {
                    let r = rr[l].sqrt();
                    fo[l] = pair_force(gamma, sg[l], r).0 / r;
                }
            }
            // SAFETY: as above.
            f_over_r = unsafe { _mm256_loadu_pd(fo.as_ptr()) };
        }
        let cx = _mm256_mul_pd(f_over_r, dx);
        let cy = _mm256_mul_pd(f_over_r, dy);
        fx = _mm256_sub_pd(fx, cx);
        fy = _mm256_sub_pd(fy, cy);
        add_pairs(cx, cy, block, acc.base, acc.force);
        if RECORD {
            // Attraction and energy of the separated pairs inside the
            // cutoff, as `mie_potential_from_inv_r`; overlapping pairs'
            // spring energy scalar, as `pair_potential`.
            let separated = _mm256_andnot_pd(overlap, inside);
            let (sx, sy) = (_mm256_and_pd(cx, separated), _mm256_and_pd(cy, separated));
            ax = _mm256_sub_pd(ax, sx);
            ay = _mm256_sub_pd(ay, sy);
            let s6 = _mm256_mul_pd(_mm256_mul_pd(s2, s2), s2);
            let w = _mm256_mul_pd(
                _mm256_mul_pd(minus_gamma, sigma),
                _mm256_sub_pd(
                    _mm256_mul_pd(seven, s6),
                    _mm256_mul_pd(_mm256_mul_pd(six, s6), s),
                ),
            );
            let mut w = _mm256_and_pd(w, separated);
            if overlapping {
                let (mut wo, mut sg, mut rr, mut ins) =
                    ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
                // SAFETY: four f64 each, unaligned stores.
                unsafe {
                    _mm256_storeu_pd(wo.as_mut_ptr(), w);
                    _mm256_storeu_pd(sg.as_mut_ptr(), sigma);
                    _mm256_storeu_pd(rr.as_mut_ptr(), r2);
                    _mm256_storeu_pd(ins.as_mut_ptr(), inside);
                }
                for l in 0..LANES {
                    if ins[l].to_bits() != 0 && rr[l] < sg[l] * sg[l] {
                        wo[l] = pair_potential(gamma, sg[l], rr[l].sqrt());
                    }
                }
                // SAFETY: as above.
                w = unsafe { _mm256_loadu_pd(wo.as_ptr()) };
            }
            en = _mm256_add_pd(en, w);
            add_pairs(sx, sy, block, acc.base, acc.attraction);
        }
    }
    let lanes = |v: __m256d| {
        let mut a = [0.0; LANES];
        // SAFETY: four f64, unaligned store.
        unsafe { _mm256_storeu_pd(a.as_mut_ptr(), v) };
        a.iter().fold(0.0, |s, x| s + x)
    };
    RowSums {
        force: Vector2::new(lanes(fx), lanes(fy)),
        attraction: Vector2::new(lanes(ax), lanes(ay)),
        energy: lanes(en),
    }
}

/// Add lane l of (x, y) to the entry of member `block[l]` (lanes in order,
/// as the portable kernel does; the padding disk's to the spare last).
#[target_feature(enable = "avx2")]
#[inline]
fn add_pairs(x: __m256d, y: __m256d, block: &[u32], base: usize, buf: &mut [[f64; 2]]) {
    // Interleave to (x, y) pairs: lo = lanes 0 and 2, hi = 1 and 3.
    let lo = _mm256_unpacklo_pd(x, y);
    let hi = _mm256_unpackhi_pd(x, y);
    let pairs = [
        _mm256_castpd256_pd128(lo),
        _mm256_castpd256_pd128(hi),
        _mm256_extractf128_pd::<1>(lo),
        _mm256_extractf128_pd::<1>(hi),
    ];
    let last = buf.len() - 1;
    for (l, p) in pairs.into_iter().enumerate() {
        let e = &mut buf[(block[l] as usize - base).min(last)];
        // SAFETY: `e` is two f64, unaligned load and store.
        unsafe {
            let sum = _mm_add_pd(_mm_loadu_pd(e.as_ptr()), p);
            _mm_storeu_pd(e.as_mut_ptr(), sum);
        }
    }
}
