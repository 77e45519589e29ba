//! The row kernel of the Mie pass in AVX2 intrinsics, four pairs per block.
//!
//! It is [`super::row_sums`] operation for operation (with `PERIODIC`,
//! the nearest image along x too): the same IEEE operations in the same
//! order up to each pair's rounding to the fixed-point quantum, then exact
//! integer sums, so both give the same bits;
//! `tests/thread_count_determinism.rs` and `tests/mie_half_list.rs` check it.

use super::{Acc, Columns, LawConsts, RowSums, LANES, MAGIC};
use crate::engine::mie_7_6::{pair_potential, OVERLAP_STIFFNESS_FACTOR};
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
    law: LawConsts,
) -> RowSums {
    let LawConsts {
        gamma,
        cutoff,
        inv_quantum,
        gamma42_q,
    } = law;
    let last = c.pad.min(c.xyr.len() - 1);
    let round_magic = _mm256_set1_pd(MAGIC);
    let round_magic_bits = _mm256_castpd_si256(round_magic);
    let mut poison = 0.0;
    let (xi, yi, ri) = (
        _mm256_set1_pd(c.xyr[m].x()),
        _mm256_set1_pd(c.xyr[m].y()),
        _mm256_set1_pd(c.xyr[m].r()),
    );
    let (period, inv_period) = (_mm256_set1_pd(c.period), _mm256_set1_pd(c.inv_period));
    // F/r in quanta per metre (see `LawConsts::gamma42_q`).
    let gamma42 = _mm256_set1_pd(gamma42_q);
    let cutoff = _mm256_set1_pd(cutoff);
    let (half, one, three_halves) = (
        _mm256_set1_pd(0.5),
        _mm256_set1_pd(1.0),
        _mm256_set1_pd(1.5),
    );
    let magic = _mm256_set1_epi64x(0x5FE6_EB50_C7B5_37A9);
    let last_idx = _mm_set1_epi32(last as i32);
    let (mut fx, mut fy) = (_mm256_setzero_si256(), _mm256_setzero_si256());
    let (mut ax, mut ay) = (_mm256_setzero_si256(), _mm256_setzero_si256());
    let mut en = _mm256_setzero_pd();
    let (six, seven) = (_mm256_set1_pd(6.0), _mm256_set1_pd(7.0));
    let minus_gamma = _mm256_set1_pd(-gamma);
    // The overlap spring 4·42γ/σ, evaluated as `pair_force` does.
    let spring = _mm256_set1_pd(OVERLAP_STIFFNESS_FACTOR * 42.0 * gamma);
    let inv_q = _mm256_set1_pd(inv_quantum);
    let abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
    let infinity = _mm256_set1_pd(f64::INFINITY);
    for block in row.chunks_exact(LANES) {
        // Indices clamped to the padding disk, as the portable kernel does.
        let idx = _mm_min_epu32(_mm_loadu_si128(block.as_ptr().cast()), last_idx);
        let live = _mm256_castsi256_pd(_mm256_cvtepi32_epi64(_mm_xor_si128(
            _mm_cmpeq_epi32(idx, last_idx),
            _mm_set1_epi32(-1),
        )));
        // Four partners' (x, y, r, 0), one aligned load each, transposed
        // to x, y and r lanes.
        let slot = |l: usize| {
            let j = (block[l] as usize).min(last);
            // SAFETY: j ≤ last < len; a `Slot` is 32 bytes, 32-aligned.
            unsafe { _mm256_load_pd(c.xyr.as_ptr().add(j).cast()) }
        };
        let (a, b, cc, d) = (slot(0), slot(1), slot(2), slot(3));
        let (ab_xr, ab_y) = (_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b));
        let (cd_xr, cd_y) = (_mm256_unpacklo_pd(cc, d), _mm256_unpackhi_pd(cc, d));
        let xj = _mm256_permute2f128_pd::<0x20>(ab_xr, cd_xr);
        let rj = _mm256_permute2f128_pd::<0x31>(ab_xr, cd_xr);
        let yj = _mm256_permute2f128_pd::<0x20>(ab_y, cd_y);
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
            // The spring branch in lanes, the IEEE operations of
            // `overlap_force_over_r` in its order (square root and divisions
            // are correctly rounded in both), so the bits are the portable
            // kernel's. Compressed hydrate overlaps often enough that the
            // scalar loop this replaces cost ≈ 8 % of a loaded sample's step.
            let r = _mm256_sqrt_pd(r2);
            let f = _mm256_div_pd(
                _mm256_mul_pd(_mm256_div_pd(spring, sigma), _mm256_sub_pd(sigma, r)),
                r,
            );
            let finite = _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_and_pd(f, abs_mask), infinity);
            if _mm256_movemask_pd(_mm256_andnot_pd(finite, overlap)) != 0 {
                poison = f64::NAN;
            }
            f_over_r = _mm256_blendv_pd(f_over_r, _mm256_mul_pd(f, inv_q), overlap);
        }
        // Rounded to the quantum as `to_fixed`: + 1.5·2⁵², then the bits
        // minus those of 1.5·2⁵².
        let fixed = |v: __m256d| {
            _mm256_sub_epi64(
                _mm256_castpd_si256(_mm256_add_pd(v, round_magic)),
                round_magic_bits,
            )
        };
        let cx = fixed(_mm256_mul_pd(f_over_r, dx));
        let cy = fixed(_mm256_mul_pd(f_over_r, dy));
        fx = _mm256_sub_epi64(fx, cx);
        fy = _mm256_sub_epi64(fy, cy);
        add_pairs(cx, cy, block, acc.base, acc.force);
        if RECORD {
            // Attraction and energy of the separated pairs inside the
            // cutoff, as `mie_potential_from_inv_r`; overlapping pairs'
            // spring energy scalar, as `pair_potential`.
            let separated = _mm256_andnot_pd(overlap, inside);
            let keep = _mm256_castpd_si256(separated);
            let (sx, sy) = (_mm256_and_si256(cx, keep), _mm256_and_si256(cy, keep));
            ax = _mm256_sub_epi64(ax, sx);
            ay = _mm256_sub_epi64(ay, sy);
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
    let int_lanes = |v: __m256i| {
        let mut a = [0i64; LANES];
        // SAFETY: four i64, unaligned store.
        unsafe { _mm256_storeu_si256(a.as_mut_ptr().cast(), v) };
        a.iter().fold(0i64, |s, &x| s.wrapping_add(x))
    };
    RowSums {
        force: [int_lanes(fx), int_lanes(fy)],
        attraction: [int_lanes(ax), int_lanes(ay)],
        energy: lanes(en),
        poison,
    }
}

/// Add lane l of (x, y) to the entry of member `block[l]` (lanes in order,
/// as the portable kernel does; the padding disk's to the spare last).
#[target_feature(enable = "avx2")]
#[inline]
fn add_pairs(x: __m256i, y: __m256i, block: &[u32], base: usize, buf: &mut [[i64; 2]]) {
    // Interleave to (x, y) pairs: lo = lanes 0 and 2, hi = 1 and 3.
    let lo = _mm256_unpacklo_epi64(x, y);
    let hi = _mm256_unpackhi_epi64(x, y);
    let pairs = [
        _mm256_castsi256_si128(lo),
        _mm256_castsi256_si128(hi),
        _mm256_extracti128_si256::<1>(lo),
        _mm256_extracti128_si256::<1>(hi),
    ];
    let last = buf.len() - 1;
    for (l, p) in pairs.into_iter().enumerate() {
        let e = &mut buf[(block[l] as usize - base).min(last)];
        // SAFETY: `e` is two i64, unaligned load and store.
        unsafe {
            let sum = _mm_add_epi64(_mm_loadu_si128(e.as_ptr().cast()), p);
            _mm_storeu_si128(e.as_mut_ptr().cast(), sum);
        }
    }
}
