//! Neighbour lists, rebuilt every step from the grid: for each fluid particle,
//! its fluid neighbours (itself excluded) and its boundary neighbours within the
//! support radius.
//!
//! Lists are kept per block of consecutive particles so that blocks are filled
//! in parallel without a shared allocator; the buffers only grow, so after the
//! first steps building them allocates nothing.

use glam::Vec3;
use rayon::prelude::*;

use crate::grid::Grid;
use crate::kernel::Kernel;

/// Particles per block of neighbour lists (and per parallel task of every pass).
pub const BLOCK: usize = 512;

#[derive(Debug, Default, Clone)]
struct Block {
    /// `fluid[fluid_start[k]..fluid_start[k+1]]` are the fluid neighbours of the k-th particle of the block.
    fluid_start: Vec<u32>,
    fluid: Vec<u32>,
    boundary_start: Vec<u32>,
    boundary: Vec<u32>,
}

/// Neighbour lists of all fluid particles.
#[derive(Debug, Default, Clone)]
pub struct NeighbourLists {
    blocks: Vec<Block>,
}

/// The density summation, done while the lists are built (the distances are at
/// hand): rho_i = sum_j m W_ij + sum_b psi_b W_ib (eq. 5 with Akinci 2012, eq. 4),
/// the particle itself included.
pub struct DensitySum<'a> {
    pub kernel: &'a Kernel,
    /// The fluid particles' mass m.
    pub mass: f32,
    /// The boundary samples' volumes times rest density, psi_b.
    pub psi: &'a [f32],
    /// Written: one density per fluid particle.
    pub rho: &'a mut [f32],
}

/// Where the lists are searched: the fluid, the static boundary and the bodies.
struct Sources<'a> {
    x: &'a [Vec3],
    fluid_grid: &'a Grid,
    xb: &'a [Vec3],
    boundary_grid: &'a Grid,
    moving: Option<(&'a Grid, u32)>,
    h2: f32,
}

impl NeighbourLists {
    /// Rebuilds the lists for sorted fluid positions `x` (grid `fluid_grid` sorted on them)
    /// and boundary positions `xb`: the static ones first (grid `boundary_grid` sorted on
    /// them), then, when `moving` = (grid, offset) is given, the bodies' samples from
    /// `offset` on (the grid sorted on `xb[offset..]`). With `density`, also sums
    /// the densities.
    #[allow(clippy::too_many_arguments)]
    pub fn build(
        &mut self,
        x: &[Vec3],
        fluid_grid: &Grid,
        xb: &[Vec3],
        boundary_grid: &Grid,
        moving: Option<(&Grid, u32)>,
        support_radius: f32,
        density: Option<DensitySum<'_>>,
    ) {
        let src = Sources {
            x,
            fluid_grid,
            xb,
            boundary_grid,
            moving,
            h2: support_radius * support_radius,
        };
        let nblocks = x.len().div_ceil(BLOCK);
        self.blocks.resize_with(nblocks, Block::default);
        self.blocks.truncate(nblocks);
        match density {
            Some(d) => {
                assert_eq!(d.rho.len(), x.len(), "one density per particle");
                let (kernel, mass, psi) = (d.kernel, d.mass, d.psi);
                self.blocks
                    .par_iter_mut()
                    .zip(d.rho.par_chunks_mut(BLOCK))
                    .enumerate()
                    .for_each(|(b, (block, rho))| {
                        fill_block::<true>(block, b * BLOCK, &src, Some((kernel, mass, psi, rho)))
                    });
            }
            None => self
                .blocks
                .par_iter_mut()
                .enumerate()
                .for_each(|(b, block)| fill_block::<false>(block, b * BLOCK, &src, None)),
        }
    }

    /// Fluid neighbours of particle `i`.
    #[inline(always)]
    pub fn fluid(&self, i: usize) -> &[u32] {
        let b = &self.blocks[i / BLOCK];
        let k = i % BLOCK;
        &b.fluid[b.fluid_start[k] as usize..b.fluid_start[k + 1] as usize]
    }

    /// Boundary neighbours of particle `i`.
    #[inline(always)]
    pub fn boundary(&self, i: usize) -> &[u32] {
        let b = &self.blocks[i / BLOCK];
        let k = i % BLOCK;
        &b.boundary[b.boundary_start[k] as usize..b.boundary_start[k + 1] as usize]
    }

    /// Total number of fluid-fluid and fluid-boundary pairs (for statistics).
    pub fn pair_counts(&self) -> (usize, usize) {
        self.blocks.iter().fold((0, 0), |(f, b), bl| {
            (f + bl.fluid.len(), b + bl.boundary.len())
        })
    }

    /// Bytes held by the lists.
    pub fn heap_bytes(&self) -> usize {
        self.blocks
            .iter()
            .map(|b| {
                4 * (b.fluid.capacity()
                    + b.boundary.capacity()
                    + b.fluid_start.capacity()
                    + b.boundary_start.capacity())
            })
            .sum()
    }
}

/// Fills the lists (and, with `DENSITY`, the densities) of the particles of one
/// block, from particle `lo` on.
fn fill_block<const DENSITY: bool>(
    block: &mut Block,
    lo: usize,
    src: &Sources<'_>,
    mut density: Option<(&Kernel, f32, &[f32], &mut [f32])>,
) {
    let (x, xb) = (src.x, src.xb);
    let hi = (lo + BLOCK).min(x.len());
    block.fluid.clear();
    block.boundary.clear();
    block.fluid_start.clear();
    block.boundary_start.clear();
    // Sorted particles come in runs of the same cell, which share their ranges.
    let mut cell = [i32::MIN; 3];
    let (mut fr, mut br) = ([(0u32, 0u32); 9], [(0u32, 0u32); 18]);
    let (mut nf, mut nbr) = (0, 0);
    let (mut candidates_f, mut candidates_b) = (0usize, 0usize);
    for i in lo..hi {
        let xi = x[i];
        block.fluid_start.push(block.fluid.len() as u32);
        block.boundary_start.push(block.boundary.len() as u32);
        let c = src.fluid_grid.coords(xi);
        if c != cell {
            cell = c;
            nf = src.fluid_grid.neighbour_ranges(c, &mut fr);
            nbr = 0;
            if !xb.is_empty() {
                let mut ranges = [(0u32, 0u32); 9];
                nbr = src.boundary_grid.neighbour_ranges(c, &mut ranges);
                br[..nbr].copy_from_slice(&ranges[..nbr]);
                if let Some((grid, offset)) = src.moving {
                    let nm = grid.neighbour_ranges(c, &mut ranges);
                    for (slot, &(s, e)) in br[nbr..].iter_mut().zip(&ranges[..nm]) {
                        *slot = (s + offset, e + offset);
                    }
                    nbr += nm;
                }
            }
            candidates_f = fr[..nf].iter().map(|&(s, e)| (e - s) as usize).sum();
            candidates_b = br[..nbr].iter().map(|&(s, e)| (e - s) as usize).sum();
        }
        // Grow by an eighth at a time, not by doubling: the lists are
        // the largest buffers, and doubling would leave a third slack.
        reserve_some(&mut block.fluid, candidates_f);
        reserve_some(&mut block.boundary, candidates_b);
        let me = i as u32;
        let mut sum_f = Sum::default();
        let mut sum_b = Sum::default();
        let kernel = density.as_ref().map(|d| d.0);
        for &(s, e) in &fr[..nf] {
            collect_within::<DENSITY>(
                xi,
                src.h2,
                x,
                s,
                e,
                me,
                &mut block.fluid,
                kernel,
                None,
                &mut sum_f,
            );
        }
        let psi = density.as_ref().map(|d| d.2);
        for &(s, e) in &br[..nbr] {
            collect_within::<DENSITY>(
                xi,
                src.h2,
                xb,
                s,
                e,
                u32::MAX,
                &mut block.boundary,
                kernel,
                psi,
                &mut sum_b,
            );
        }
        if DENSITY && let Some((_, mass, _, rho)) = density.as_mut() {
            rho[i - lo] = *mass * sum_f.total() + sum_b.total();
        }
    }
    block.fluid_start.push(block.fluid.len() as u32);
    block.boundary_start.push(block.boundary.len() as u32);
}

/// A sum kept in four lanes, added up at the end.
#[derive(Clone, Copy)]
struct Sum {
    #[cfg(target_arch = "x86_64")]
    lanes: std::arch::x86_64::__m128,
    scalar: f32,
}

impl Default for Sum {
    #[inline(always)]
    fn default() -> Self {
        Sum {
            // SAFETY: an SSE intrinsic on no memory.
            #[cfg(target_arch = "x86_64")]
            lanes: unsafe { std::arch::x86_64::_mm_setzero_ps() },
            scalar: 0.0,
        }
    }
}

impl Sum {
    #[inline(always)]
    fn total(&self) -> f32 {
        #[cfg(target_arch = "x86_64")]
        {
            let mut l = [0.0f32; 4];
            // SAFETY: stores four floats into a local array of four.
            unsafe { std::arch::x86_64::_mm_storeu_ps(l.as_mut_ptr(), self.lanes) };
            (l[0] + l[1]) + (l[2] + l[3]) + self.scalar
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.scalar
    }
}

/// Makes room for `more` elements, growing by at least an eighth of the length.
#[inline(always)]
fn reserve_some(v: &mut Vec<u32>, more: usize) {
    if v.capacity() - v.len() < more {
        v.reserve_exact(more.max(v.len() / 8));
    }
}

/// Appends to `out` the indices in `s..e` (except `skip`) of the points of `x`
/// closer than sqrt(h2) to `xi`. Candidates are tested four at a time into a bit
/// mask and hits are read off the mask: most candidates are rejected, and this
/// keeps the rejection free of unpredictable branches. With `DENSITY`, adds
/// W(|xi - x_j|) (times `weight[j]` when given) of every candidate to `sum`, four
/// at a time: W vanishes beyond the support, and `skip` (the particle itself) is
/// its own W(0).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn collect_within<const DENSITY: bool>(
    xi: Vec3,
    h2: f32,
    x: &[Vec3],
    s: u32,
    e: u32,
    skip: u32,
    out: &mut Vec<u32>,
    kernel: Option<&Kernel>,
    weight: Option<&[f32]>,
    sum: &mut Sum,
) {
    let run = &x[s as usize..e as usize];
    let mut base = s;
    let mut chunks = run.chunks_exact(4);
    for chunk in &mut chunks {
        let (mut mask, _d2) = within4(xi, h2, chunk);
        // Most groups of four hold no neighbour: W is evaluated only for the others.
        #[cfg(target_arch = "x86_64")]
        if DENSITY
            && mask != 0
            && let Some(kernel) = kernel
        {
            use std::arch::x86_64::*;
            let w = kernel.w_sq4(_d2);
            // SAFETY: SSE intrinsics; the four weights are loaded from a checked slice of four.
            unsafe {
                let w = match weight {
                    Some(wt) => {
                        let b = base as usize;
                        let g = &wt[b..b + 4];
                        _mm_mul_ps(w, _mm_loadu_ps(g.as_ptr()))
                    }
                    None => w,
                };
                sum.lanes = _mm_add_ps(sum.lanes, w);
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        if DENSITY && let Some(kernel) = kernel {
            add_scalar(xi, x, base, chunk.len(), kernel, weight, sum);
        }
        push_hits(&mut mask, base, skip, out);
        base += 4;
    }
    let rest = chunks.remainder();
    let mut mask = 0u32;
    for (t, xj) in rest.iter().enumerate() {
        mask |= (((xi - *xj).length_squared() < h2) as u32) << t;
    }
    if DENSITY
        && mask != 0
        && let Some(kernel) = kernel
    {
        add_scalar(xi, x, base, rest.len(), kernel, weight, sum);
    }
    push_hits(&mut mask, base, skip, out);
}

/// Adds W(|xi - x_j|) (times `weight[j]`) for j in `base..base + len`, one at a time.
#[inline(always)]
fn add_scalar(
    xi: Vec3,
    x: &[Vec3],
    base: u32,
    len: usize,
    kernel: &Kernel,
    weight: Option<&[f32]>,
    sum: &mut Sum,
) {
    for j in base as usize..base as usize + len {
        let w = kernel.w((xi - x[j]).length());
        sum.scalar += weight.map_or(w, |wt| wt[j] * w);
    }
}

/// Bit t set when `c[t]` is closer than sqrt(h2) to `xi`, and the four squared
/// distances: four candidates in one SSE register per coordinate (SSE2 is part
/// of every x86_64 target).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn within4(xi: Vec3, h2: f32, c: &[Vec3]) -> (u32, std::arch::x86_64::__m128) {
    use std::arch::x86_64::*;
    // SAFETY: these intrinsics need only SSE and SSE2, which every x86_64 target
    // has; they take no pointers (the values come from a checked slice).
    unsafe {
        let (x, y, z) = load4(c);
        let dx = _mm_sub_ps(x, _mm_set1_ps(xi.x));
        let dy = _mm_sub_ps(y, _mm_set1_ps(xi.y));
        let dz = _mm_sub_ps(z, _mm_set1_ps(xi.z));
        let d2 = _mm_add_ps(
            _mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)),
            _mm_mul_ps(dz, dz),
        );
        (
            _mm_movemask_ps(_mm_cmplt_ps(d2, _mm_set1_ps(h2))) as u32,
            d2,
        )
    }
}

/// Four consecutive points as their x, y and z lanes: three unaligned loads of
/// the 12 floats and a 3x4 transpose by shuffles.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn load4(
    c: &[Vec3],
) -> (
    std::arch::x86_64::__m128,
    std::arch::x86_64::__m128,
    std::arch::x86_64::__m128,
) {
    use std::arch::x86_64::*;
    assert!(c.len() >= 4);
    // SAFETY: `Vec3` is three packed f32 (`repr(C)`), so four points are 12
    // consecutive floats, which the three 4-float loads cover exactly.
    unsafe {
        let p = c.as_ptr() as *const f32;
        let a = _mm_loadu_ps(p); // x0 y0 z0 x1
        let b = _mm_loadu_ps(p.add(4)); // y1 z1 x2 y2
        let d = _mm_loadu_ps(p.add(8)); // z2 x3 y3 z3
        // _mm_shuffle_ps(m, n, imm): lanes (m[i0], m[i1], n[i2], n[i3]).
        let x = _mm_shuffle_ps::<0b10_00_11_00>(a, _mm_shuffle_ps::<0b00_01_00_10>(b, d));
        let y = _mm_shuffle_ps::<0b10_00_10_00>(
            _mm_shuffle_ps::<0b00_00_00_01>(a, b),
            _mm_shuffle_ps::<0b00_10_00_11>(b, d),
        );
        let z = _mm_shuffle_ps::<0b10_00_10_00>(
            _mm_shuffle_ps::<0b00_01_00_10>(a, b),
            _mm_shuffle_ps::<0b00_11_00_00>(d, d),
        );
        (x, y, z)
    }
}

#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
fn within4(xi: Vec3, h2: f32, c: &[Vec3]) -> (u32, ()) {
    let mut mask = 0u32;
    for (t, xj) in c.iter().enumerate() {
        mask |= (((xi - *xj).length_squared() < h2) as u32) << t;
    }
    (mask, ())
}

/// Appends `base + t` for every bit t of `mask`, except `skip`.
#[inline(always)]
fn push_hits(mask: &mut u32, base: u32, skip: u32, out: &mut Vec<u32>) {
    if skip.wrapping_sub(base) < 4 {
        *mask &= !(1 << (skip - base));
    }
    while *mask != 0 {
        out.push(base + mask.trailing_zeros());
        *mask &= *mask - 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::permute;
    use common::scene::KernelKind;

    /// A small deterministic generator (xorshift), so the test needs no crate.
    fn random_points(n: usize, seed: u64, lo: f32, hi: f32) -> Vec<Vec3> {
        let mut s = seed;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 40) as f32 / (1u64 << 24) as f32
        };
        (0..n)
            .map(|_| Vec3::new(next(), next(), next()) * (hi - lo) + Vec3::splat(lo))
            .collect()
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn four_points_load_as_their_coordinates() {
        let c: Vec<Vec3> = (0..4)
            .map(|k| Vec3::new(k as f32, 10.0 + k as f32, 20.0 + k as f32))
            .collect();
        let (x, y, z) = load4(&c);
        let lanes = |v| {
            let mut l = [0.0f32; 4];
            // SAFETY: stores four floats into an array of four.
            unsafe { std::arch::x86_64::_mm_storeu_ps(l.as_mut_ptr(), v) };
            l
        };
        assert_eq!(lanes(x), [0.0, 1.0, 2.0, 3.0]);
        assert_eq!(lanes(y), [10.0, 11.0, 12.0, 13.0]);
        assert_eq!(lanes(z), [20.0, 21.0, 22.0, 23.0]);
    }

    #[test]
    fn grid_search_agrees_with_brute_force() {
        for (seed, n, h) in [(1u64, 2000usize, 0.08f32), (7, 3000, 0.05), (42, 500, 0.3)] {
            let (lo, hi) = (Vec3::splat(-0.5), Vec3::splat(0.5));
            let mut grid = Grid::new(lo, hi, h);
            let mut x = random_points(n, seed, -0.5, 0.5);
            // Clustered points too: half of them in a small ball.
            for p in x.iter_mut().take(n / 2) {
                *p *= 0.2;
            }
            let mut cell = vec![0; n];
            let mut perm = vec![0; n];
            grid.sort(&x, &mut cell, &mut perm);
            let mut scratch = vec![Vec3::ZERO; n];
            permute(&mut x, &mut scratch, &perm);
            let mut bgrid = Grid::new(lo, hi, h);
            let mut xb = random_points(n / 2, seed + 1, -0.5, 0.5);
            let mut bcell = vec![0; xb.len()];
            let mut bperm = vec![0; xb.len()];
            bgrid.sort(&xb, &mut bcell, &mut bperm);
            let mut bscratch = vec![Vec3::ZERO; xb.len()];
            permute(&mut xb, &mut bscratch, &bperm);

            let mut lists = NeighbourLists::default();
            lists.build(&x, &grid, &xb, &bgrid, None, h, None);
            // The densities summed along, against a sum over every pair (eq. 5).
            for kind in [KernelKind::CubicSpline, KernelKind::WendlandC2] {
                let kernel = Kernel::new(kind, h);
                let psi: Vec<f32> = (0..xb.len()).map(|k| 0.5 + (k % 7) as f32 * 0.1).collect();
                let mut rho = vec![0.0f32; n];
                let mut with = NeighbourLists::default();
                with.build(
                    &x,
                    &grid,
                    &xb,
                    &bgrid,
                    None,
                    h,
                    Some(DensitySum {
                        kernel: &kernel,
                        mass: 0.3,
                        psi: &psi,
                        rho: &mut rho,
                    }),
                );
                for i in 0..n {
                    let want: f64 = x
                        .iter()
                        .map(|xj| 0.3 * kernel.w((x[i] - *xj).length()) as f64)
                        .chain(
                            xb.iter()
                                .zip(&psi)
                                .map(|(xk, p)| (*p * kernel.w((x[i] - *xk).length())) as f64),
                        )
                        .sum();
                    assert!(
                        (rho[i] as f64 - want).abs() <= 1e-5 * want,
                        "{kind:?} density of {i}: {} against {want} (seed {seed})",
                        rho[i]
                    );
                }
            }
            for i in 0..n {
                let mut got: Vec<u32> = lists.fluid(i).to_vec();
                got.sort_unstable();
                let want: Vec<u32> = (0..n as u32)
                    .filter(|&j| j as usize != i && (x[i] - x[j as usize]).length_squared() < h * h)
                    .collect();
                assert_eq!(got, want, "fluid neighbours of {i} (seed {seed})");
                let mut got_b: Vec<u32> = lists.boundary(i).to_vec();
                got_b.sort_unstable();
                let want_b: Vec<u32> = (0..xb.len() as u32)
                    .filter(|&k| (x[i] - xb[k as usize]).length_squared() < h * h)
                    .collect();
                assert_eq!(got_b, want_b, "boundary neighbours of {i} (seed {seed})");
            }
        }
    }
}
