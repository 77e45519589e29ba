//! The row kernel of the Mie pass in AVX2 intrinsics, four pairs per block.
//!
//! It is [`super::row_sums`] operation for operation (same IEEE
//! operations, same order, same lane sums), so both give the same bits;
//! `tests/thread_count_determinism.rs` and `tests/mie_half_list.rs` check it.

use super::{Columns, Reactions, RowSums, LANES};
use crate::engine::mie_7_6::{pair_force, pair_potential};
use nalgebra::Vector2;
use std::arch::x86_64::*;

const _: () = assert!(LANES == 4, "the AVX2 kernel holds four f64 lanes");

/// Sum the Mie forces on member `m` over its half row and write each pair's
/// reaction into its slot (see [`super::row_sums`]).
///
/// # Safety
/// The CPU must have AVX2; `row` and `slots` have the same length, a
/// multiple of [`LANES`]; `out` is valid for `out.len` elements and the
/// slots of this row are written by no one else.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn row_sums(
    c: Columns,
    m: usize,
    row: &[u32],
    slots: &[u32],
    out: Reactions,
    gamma: f64,
    cutoff: f64,
) -> RowSums {
    // SAFETY: passed on from the caller.
    unsafe { kernel::<false>(c, m, row, slots, out, gamma, cutoff) }
}

/// [`row_sums`] that also records each disk's attractive force and the
/// pair energies (see [`super::row_sums`]).
///
/// # Safety
/// As [`row_sums`].
#[target_feature(enable = "avx2")]
pub(super) unsafe fn row_sums_recording(
    c: Columns,
    m: usize,
    row: &[u32],
    slots: &[u32],
    out: Reactions,
    gamma: f64,
    cutoff: f64,
) -> RowSums {
    // SAFETY: passed on from the caller.
    unsafe { kernel::<true>(c, m, row, slots, out, gamma, cutoff) }
}

#[target_feature(enable = "avx2")]
#[inline]
unsafe fn kernel<const RECORD: bool>(
    c: Columns,
    m: usize,
    row: &[u32],
    slots: &[u32],
    out: Reactions,
    gamma: f64,
    cutoff: f64,
) -> RowSums {
    let last = c.x.len().min(c.y.len()).min(c.r.len()) - 1;
    let (xi, yi, ri) = (
        _mm256_set1_pd(c.x[m]),
        _mm256_set1_pd(c.y[m]),
        _mm256_set1_pd(c.r[m]),
    );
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
    for (block, slot) in row.chunks_exact(LANES).zip(slots.chunks_exact(LANES)) {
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
        let dx = _mm256_sub_pd(xj, xi);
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
        // SAFETY: the slots of this row are its own.
        unsafe { store_pairs(cx, cy, slot, out.force, out.len) };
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
            // SAFETY: as above.
            unsafe { store_pairs(sx, sy, slot, out.attraction, out.len) };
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

/// Write lane l of (x, y) as the pair `[x, y]` to `buf[slot[l]]` (clamped
/// to `len − 1`).
///
/// # Safety
/// `buf` is valid for `len` elements and no one else writes these slots.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn store_pairs(x: __m256d, y: __m256d, slot: &[u32], buf: *mut [f64; 2], len: usize) {
    // Interleave to (x, y) pairs: lo = lanes 0 and 2, hi = 1 and 3.
    let lo = _mm256_unpacklo_pd(x, y);
    let hi = _mm256_unpackhi_pd(x, y);
    let pairs = [
        _mm256_castpd256_pd128(lo),
        _mm256_castpd256_pd128(hi),
        _mm256_extractf128_pd::<1>(lo),
        _mm256_extractf128_pd::<1>(hi),
    ];
    for (l, p) in pairs.into_iter().enumerate() {
        let k = (slot[l] as usize).min(len - 1);
        // SAFETY: k < len; the caller owns the slot.
        unsafe { _mm_storeu_pd(buf.add(k).cast(), p) };
    }
}
