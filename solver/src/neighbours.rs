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

impl NeighbourLists {
    /// Rebuilds the lists for sorted fluid positions `x` (grid `fluid_grid` sorted on them)
    /// and boundary positions `xb`: the static ones first (grid `boundary_grid` sorted on
    /// them), then, when `moving` = (grid, offset) is given, the bodies' samples from
    /// `offset` on (the grid sorted on `xb[offset..]`).
    pub fn build(
        &mut self,
        x: &[Vec3],
        fluid_grid: &Grid,
        xb: &[Vec3],
        boundary_grid: &Grid,
        moving: Option<(&Grid, u32)>,
        support_radius: f32,
    ) {
        let h2 = support_radius * support_radius;
        let nblocks = x.len().div_ceil(BLOCK);
        self.blocks.resize_with(nblocks, Block::default);
        self.blocks.truncate(nblocks);
        self.blocks
            .par_iter_mut()
            .enumerate()
            .for_each(|(b, block)| {
                let lo = b * BLOCK;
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
                    let c = fluid_grid.coords(xi);
                    if c != cell {
                        cell = c;
                        nf = fluid_grid.neighbour_ranges(c, &mut fr);
                        nbr = 0;
                        if !xb.is_empty() {
                            let mut ranges = [(0u32, 0u32); 9];
                            nbr = boundary_grid.neighbour_ranges(c, &mut ranges);
                            br[..nbr].copy_from_slice(&ranges[..nbr]);
                            if let Some((grid, offset)) = moving {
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
                    for &(s, e) in &fr[..nf] {
                        collect_within(xi, h2, x, s, e, me, &mut block.fluid);
                    }
                    for &(s, e) in &br[..nbr] {
                        collect_within(xi, h2, xb, s, e, u32::MAX, &mut block.boundary);
                    }
                }
                block.fluid_start.push(block.fluid.len() as u32);
                block.boundary_start.push(block.boundary.len() as u32);
            });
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
/// keeps the rejection free of unpredictable branches.
#[inline(always)]
fn collect_within(xi: Vec3, h2: f32, x: &[Vec3], s: u32, e: u32, skip: u32, out: &mut Vec<u32>) {
    let run = &x[s as usize..e as usize];
    let mut base = s;
    let mut chunks = run.chunks_exact(4);
    for chunk in &mut chunks {
        let mut mask = within4(xi, h2, chunk);
        push_hits(&mut mask, base, skip, out);
        base += 4;
    }
    let mut mask = 0u32;
    for (t, xj) in chunks.remainder().iter().enumerate() {
        mask |= (((xi - *xj).length_squared() < h2) as u32) << t;
    }
    push_hits(&mut mask, base, skip, out);
}

/// Bit t set when `c[t]` is closer than sqrt(h2) to `xi`: four candidates in one
/// SSE register per coordinate (SSE2 is part of every x86_64 target).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn within4(xi: Vec3, h2: f32, c: &[Vec3]) -> u32 {
    use std::arch::x86_64::*;
    // SAFETY: these intrinsics need only SSE and SSE2, which every x86_64 target
    // has; they take no pointers (the values come from a checked slice).
    unsafe {
        let dx = _mm_sub_ps(
            _mm_set_ps(c[3].x, c[2].x, c[1].x, c[0].x),
            _mm_set1_ps(xi.x),
        );
        let dy = _mm_sub_ps(
            _mm_set_ps(c[3].y, c[2].y, c[1].y, c[0].y),
            _mm_set1_ps(xi.y),
        );
        let dz = _mm_sub_ps(
            _mm_set_ps(c[3].z, c[2].z, c[1].z, c[0].z),
            _mm_set1_ps(xi.z),
        );
        let d2 = _mm_add_ps(
            _mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)),
            _mm_mul_ps(dz, dz),
        );
        _mm_movemask_ps(_mm_cmplt_ps(d2, _mm_set1_ps(h2))) as u32
    }
}

#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
fn within4(xi: Vec3, h2: f32, c: &[Vec3]) -> u32 {
    let mut mask = 0u32;
    for (t, xj) in c.iter().enumerate() {
        mask |= (((xi - *xj).length_squared() < h2) as u32) << t;
    }
    mask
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
            lists.build(&x, &grid, &xb, &bgrid, None, h);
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
