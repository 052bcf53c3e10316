//! The hot loop of the beam track: one central-difference update of a contiguous range of rail
//! nodes in one vectorisable sweep. Point loads (contact, pads) are applied afterwards by
//! [`super::explicit`] as velocity corrections, so the sweep streams only the state.
//!
//! The kernel reads the displacements of step n from one buffer and writes step n+1 into the
//! other, so ranges owned by different threads never race, and every node's arithmetic is the
//! same whatever the range boundaries are: results are bit-identical for any thread count.
//! No fused multiply-add is used (Rust does not contract), so the AVX variants give the same
//! bits as the portable one.

use super::RailCoefficients;

/// Scalar constants of the rail update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RailStep {
    /// Stencil coefficients.
    pub c: RailCoefficients,
    /// Decay 1 − αΔt of mass-proportional damping (1 without damping).
    pub decay: f64,
    /// Δt²/m and Δt²/J of interior nodes.
    pub dt2m_interior: (f64, f64),
    /// Δt²/m and Δt²/J of the two end nodes (half an element's mass).
    pub dt2m_end: (f64, f64),
    /// Displacement increment of gravity per step, −g·Δt² [m].
    pub gravity_dd: f64,
}

/// Buffers of one rail range `[a, a + len)` for [`rail_pass`].
///
/// The scheme is written in displacement form, `u_{n+1} = u_n + (1 − αΔt)(u_n − u_{n−1}) +
/// Δt² M⁻¹ f_n`, which is the velocity form with `v_{n−½} = (u_n − u_{n−1})/Δt` and streams
/// two arrays less. `u_{n+1}` overwrites `u_{n−1}` in place.
pub(crate) struct RailRange<'a> {
    /// Deflections at step n, whole rail [m].
    pub w_cur: &'a [f64],
    /// Rotations at step n, whole rail [rad].
    pub t_cur: &'a [f64],
    /// First node of the range.
    pub a: usize,
    /// Deflections of the range: step n − 1 in, step n + 1 out.
    pub w_prev: &'a mut [f64],
    /// Rotations of the range: step n − 1 in, step n + 1 out.
    pub t_prev: &'a mut [f64],
}

/// Internal forces of one node from its left and right elements, as `(f_w, f_θ)` of
/// `−f_int`. A missing element has zero shear and moment.
#[inline(always)]
fn node_force(ql: f64, ml: f64, qr: f64, mr: f64, half_h: f64) -> (f64, f64) {
    // f_int,w = Q_left − Q_right; f_int,θ = M_left − M_right − h/2·(Q_left + Q_right).
    (qr - ql, half_h * (ql + qr) - (ml - mr))
}

#[inline(always)]
fn element(c: &RailCoefficients, w0: f64, w1: f64, t0: f64, t1: f64) -> (f64, f64) {
    (
        c.kga_over_h * (w1 - w0) - c.kga_half * (t0 + t1),
        c.ei_over_h * (t1 - t0),
    )
}

/// Scalar update of an end node (one element only).
#[inline(always)]
fn end_node(s: &RailStep, r: &mut RailRange<'_>, i: usize, left: bool) {
    let (w, t) = (r.w_cur, r.t_cur);
    let (fw, ft) = if left {
        let (qr, mr) = element(&s.c, w[i], w[i + 1], t[i], t[i + 1]);
        node_force(0.0, 0.0, qr, mr, s.c.half_h)
    } else {
        let (ql, ml) = element(&s.c, w[i - 1], w[i], t[i - 1], t[i]);
        node_force(ql, ml, 0.0, 0.0, s.c.half_h)
    };
    let k = i - r.a;
    let dw = (w[i] - r.w_prev[k]) * s.decay + s.dt2m_end.0 * fw + s.gravity_dd;
    let dt = (t[i] - r.t_prev[k]) * s.decay + s.dt2m_end.1 * ft;
    r.w_prev[k] = w[i] + dw;
    r.t_prev[k] = t[i] + dt;
}

/// Interior nodes `[from, to)` (global indices, `1 ≤ from`, `to ≤ n_nodes − 1`), written in a
/// form the compiler vectorises: each node recomputes the shear force and moment of its two
/// elements from the step-n buffers, so only the state is streamed.
#[inline(always)]
fn interior(s: &RailStep, r: &mut RailRange<'_>, from: usize, to: usize) {
    if from >= to {
        return;
    }
    let a = r.a;
    let c = &s.c;
    let wl = &r.w_cur[from - 1..to - 1];
    let wc = &r.w_cur[from..to];
    let wr = &r.w_cur[from + 1..to + 1];
    let tl = &r.t_cur[from - 1..to - 1];
    let tc = &r.t_cur[from..to];
    let tr = &r.t_cur[from + 1..to + 1];
    let wp = &mut r.w_prev[from - a..to - a];
    let tp = &mut r.t_prev[from - a..to - a];
    let (mw, mt) = s.dt2m_interior;
    let (decay, gdd, hh) = (s.decay, s.gravity_dd, c.half_h);
    for k in 0..to - from {
        let ql = c.kga_over_h * (wc[k] - wl[k]) - c.kga_half * (tl[k] + tc[k]);
        let ml = c.ei_over_h * (tc[k] - tl[k]);
        let qr = c.kga_over_h * (wr[k] - wc[k]) - c.kga_half * (tc[k] + tr[k]);
        let mr = c.ei_over_h * (tr[k] - tc[k]);
        let fw = qr - ql;
        let ft = hh * (ql + qr) - (ml - mr);
        let dw = (wc[k] - wp[k]) * decay + mw * fw + gdd;
        let dt = (tc[k] - tp[k]) * decay + mt * ft;
        wp[k] = wc[k] + dw;
        tp[k] = tc[k] + dt;
    }
}

/// Interior nodes `[lo, hi)` of a rail range (the end nodes of the rail excluded).
#[inline(always)]
fn interior_bounds(r: &RailRange<'_>, n_nodes: usize) -> (usize, usize) {
    let b = r.a + r.w_prev.len();
    (r.a.max(1), b.min(n_nodes - 1))
}

/// The end nodes of the rail that fall in the range.
#[inline(always)]
fn ends(s: &RailStep, r: &mut RailRange<'_>, n_nodes: usize) {
    let b = r.a + r.w_prev.len();
    if r.a == 0 {
        end_node(s, r, 0, true);
    }
    if b == n_nodes {
        end_node(s, r, n_nodes - 1, false);
    }
}

/// Portable body, inlined into each target-feature variant.
#[inline(always)]
fn rail_pass_body(s: &RailStep, mut r: RailRange<'_>, n_nodes: usize) {
    let (lo, hi) = interior_bounds(&r, n_nodes);
    interior(s, &mut r, lo, hi);
    ends(s, &mut r, n_nodes);
}

/// AVX-512 body: blocks of eight nodes whose neighbours come from register rotation
/// (`valignq`) instead of unaligned loads, and each element's shear force and moment computed
/// once and shifted to the next node. The arithmetic per node is the portable one, operation
/// for operation, so the bits are the same.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn rail_pass_avx512(s: &RailStep, mut r: RailRange<'_>, n_nodes: usize) {
    use std::arch::x86_64::*;
    let (lo, hi) = interior_bounds(&r, n_nodes);
    // First block: the first multiple of 8 at or after `lo` (the buffers are 64-byte aligned).
    let mut i0 = lo.div_ceil(8) * 8;
    if i0 + 16 > hi.min(n_nodes) {
        rail_pass_body(s, r, n_nodes);
        return;
    }
    interior(s, &mut r, lo, i0);
    let c = &s.c;
    let (mw, mt) = s.dt2m_interior;
    let a = r.a;
    let c1 = _mm512_set1_pd(c.kga_over_h);
    let c2 = _mm512_set1_pd(c.kga_half);
    let c3 = _mm512_set1_pd(c.ei_over_h);
    let hh = _mm512_set1_pd(c.half_h);
    let decay = _mm512_set1_pd(s.decay);
    let vmw = _mm512_set1_pd(mw);
    let vmt = _mm512_set1_pd(mt);
    let gdd = _mm512_set1_pd(s.gravity_dd);
    // Element (i0 − 1, i0), the left element of the block's first node, in every lane.
    let (q0, m0) = element(
        c,
        r.w_cur[i0 - 1],
        r.w_cur[i0],
        r.t_cur[i0 - 1],
        r.t_cur[i0],
    );
    let mut q_prev = _mm512_set1_pd(q0);
    let mut m_prev = _mm512_set1_pd(m0);
    let w = r.w_cur.as_ptr();
    let t = r.t_cur.as_ptr();
    let wp = r.w_prev.as_mut_ptr();
    let tp = r.t_prev.as_mut_ptr();
    // SAFETY (all pointer accesses below): a block reads nodes i0 .. i0 + 16 ≤ n_nodes of the
    // step-n buffers and writes nodes i0 .. i0 + 8 ≤ hi of this range.
    let mut wc = _mm512_loadu_pd(w.add(i0));
    let mut tc = _mm512_loadu_pd(t.add(i0));
    while i0 + 8 <= hi && i0 + 16 <= n_nodes {
        let wn = _mm512_loadu_pd(w.add(i0 + 8));
        let tn = _mm512_loadu_pd(t.add(i0 + 8));
        let wr = _mm512_castsi512_pd(_mm512_alignr_epi64::<1>(
            _mm512_castpd_si512(wn),
            _mm512_castpd_si512(wc),
        ));
        let tr = _mm512_castsi512_pd(_mm512_alignr_epi64::<1>(
            _mm512_castpd_si512(tn),
            _mm512_castpd_si512(tc),
        ));
        // Right elements of the eight nodes.
        let qr = _mm512_sub_pd(
            _mm512_mul_pd(c1, _mm512_sub_pd(wr, wc)),
            _mm512_mul_pd(c2, _mm512_add_pd(tc, tr)),
        );
        let mr = _mm512_mul_pd(c3, _mm512_sub_pd(tr, tc));
        // Left elements: the right elements shifted by one node.
        let ql = _mm512_castsi512_pd(_mm512_alignr_epi64::<7>(
            _mm512_castpd_si512(qr),
            _mm512_castpd_si512(q_prev),
        ));
        let ml = _mm512_castsi512_pd(_mm512_alignr_epi64::<7>(
            _mm512_castpd_si512(mr),
            _mm512_castpd_si512(m_prev),
        ));
        let fw = _mm512_sub_pd(qr, ql);
        let ft = _mm512_sub_pd(
            _mm512_mul_pd(hh, _mm512_add_pd(ql, qr)),
            _mm512_sub_pd(ml, mr),
        );
        let k = i0 - a;
        let wpk = _mm512_loadu_pd(wp.add(k));
        let tpk = _mm512_loadu_pd(tp.add(k));
        let dw = _mm512_add_pd(
            _mm512_add_pd(
                _mm512_mul_pd(_mm512_sub_pd(wc, wpk), decay),
                _mm512_mul_pd(vmw, fw),
            ),
            gdd,
        );
        let dt = _mm512_add_pd(
            _mm512_mul_pd(_mm512_sub_pd(tc, tpk), decay),
            _mm512_mul_pd(vmt, ft),
        );
        _mm512_storeu_pd(wp.add(k), _mm512_add_pd(wc, dw));
        _mm512_storeu_pd(tp.add(k), _mm512_add_pd(tc, dt));
        q_prev = qr;
        m_prev = mr;
        wc = wn;
        tc = tn;
        i0 += 8;
    }
    interior(s, &mut r, i0, hi);
    ends(s, &mut r, n_nodes);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn rail_pass_avx2(s: &RailStep, r: RailRange<'_>, n: usize) {
    rail_pass_body(s, r, n)
}

/// Instruction sets the kernel can use, best first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Isa {
    Avx512,
    Avx2,
    Portable,
}

/// The instruction set in use: the best one the CPU has, or the one named by the environment
/// variable `RAILVIB_KERNEL` (`avx512f`, `avx2`, `portable`) if the CPU has it. Results are the
/// same bits for every choice; only the speed differs.
fn isa() -> Isa {
    static ISA: std::sync::OnceLock<Isa> = std::sync::OnceLock::new();
    *ISA.get_or_init(|| {
        #[cfg(target_arch = "x86_64")]
        {
            let has512 = std::arch::is_x86_feature_detected!("avx512f");
            let has2 = std::arch::is_x86_feature_detected!("avx2");
            match std::env::var("RAILVIB_KERNEL").as_deref() {
                Ok("portable") => Isa::Portable,
                Ok("avx2") if has2 => Isa::Avx2,
                Ok("avx512f") if has512 => Isa::Avx512,
                _ if has512 => Isa::Avx512,
                _ if has2 => Isa::Avx2,
                _ => Isa::Portable,
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            Isa::Portable
        }
    })
}

/// Which instruction set the kernel uses on this machine.
pub(crate) fn kernel_isa() -> &'static str {
    match isa() {
        Isa::Avx512 => "avx512f",
        Isa::Avx2 => "avx2",
        Isa::Portable => "portable",
    }
}

/// Advances the rail nodes of one range by one central-difference step.
#[inline]
pub(crate) fn rail_pass(s: &RailStep, r: RailRange<'_>, n_nodes: usize) {
    match isa() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the feature was detected at run time.
        Isa::Avx512 => unsafe { rail_pass_avx512(s, r, n_nodes) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the feature was detected at run time.
        Isa::Avx2 => unsafe { rail_pass_avx2(s, r, n_nodes) },
        _ => rail_pass_body(s, r, n_nodes),
    }
}
