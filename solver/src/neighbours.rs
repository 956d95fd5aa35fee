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
    /// and boundary positions `xb` (grid `boundary_grid` sorted on them).
    pub fn build(&mut self, x: &[Vec3], fluid_grid: &Grid, xb: &[Vec3], boundary_grid: &Grid, support_radius: f32) {
        let h2 = support_radius * support_radius;
        let nblocks = x.len().div_ceil(BLOCK);
        self.blocks.resize_with(nblocks, Block::default);
        self.blocks.truncate(nblocks);
        self.blocks.par_iter_mut().enumerate().for_each(|(b, block)| {
            let lo = b * BLOCK;
            let hi = (lo + BLOCK).min(x.len());
            block.fluid.clear();
            block.boundary.clear();
            block.fluid_start.clear();
            block.boundary_start.clear();
            // Sorted particles come in runs of the same cell, which share their ranges.
            let mut cell = [i32::MIN; 3];
            let (mut fr, mut br) = ([(0u32, 0u32); 9], [(0u32, 0u32); 9]);
            let (mut nf, mut nbr) = (0, 0);
            for i in lo..hi {
                let xi = x[i];
                block.fluid_start.push(block.fluid.len() as u32);
                block.boundary_start.push(block.boundary.len() as u32);
                let c = fluid_grid.coords(xi);
                if c != cell {
                    cell = c;
                    nf = fluid_grid.neighbour_ranges(c, &mut fr);
                    nbr = if xb.is_empty() { 0 } else { boundary_grid.neighbour_ranges(c, &mut br) };
                }
                for &(s, e) in &fr[..nf] {
                    for (j, xj) in x[s as usize..e as usize].iter().enumerate() {
                        if (xi - *xj).length_squared() < h2 {
                            block.fluid.push(s + j as u32);
                        }
                    }
                }
                // The particle found itself (distance 0); the lists exclude it.
                if let Some(pos) = block.fluid[*block.fluid_start.last().unwrap() as usize..].iter().position(|&j| j as usize == i) {
                    let at = *block.fluid_start.last().unwrap() as usize + pos;
                    block.fluid.remove(at);
                }
                for &(s, e) in &br[..nbr] {
                    for (k, xk) in xb[s as usize..e as usize].iter().enumerate() {
                        if (xi - *xk).length_squared() < h2 {
                            block.boundary.push(s + k as u32);
                        }
                    }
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
        self.blocks.iter().fold((0, 0), |(f, b), bl| (f + bl.fluid.len(), b + bl.boundary.len()))
    }

    /// Bytes held by the lists.
    pub fn heap_bytes(&self) -> usize {
        self.blocks
            .iter()
            .map(|b| 4 * (b.fluid.capacity() + b.boundary.capacity() + b.fluid_start.capacity() + b.boundary_start.capacity()))
            .sum()
    }
}
