//! Uniform grid for the neighbour search: cells of the support radius, particles
//! sorted by cell with a counting sort. Cells are ranked row by row: rows of
//! cells along x are ordered along a Morton (Z-order) curve over (y, z), and the
//! cells of a row are consecutive. Particles close in space are thus close in
//! memory, and the 27 cells around a particle are 9 contiguous runs of 3 cells.
//!
//! The grid covers the domain plus one padding cell on every side, so the 27
//! cells around any particle inside the domain always exist. All buffers are
//! sized once; `sort` allocates nothing.

use glam::Vec3;
use rayon::prelude::*;

/// Grid geometry and the per-cell start offsets of the last sort.
#[derive(Debug, Clone)]
pub struct Grid {
    origin: Vec3,
    /// 1 / cell edge per axis (x cells are `SPLIT_X` times narrower).
    inv_cell: Vec3,
    dims: [i32; 3],
    /// Linear cell index (x fastest) -> rank: (Morton code of (y, z), x).
    /// Shared by clones (the boundary grid has the fluid grid's geometry).
    rank: std::sync::Arc<[u32]>,
    /// For rank c, the sorted particles of the cell are `cell_start[c]..cell_start[c+1]`.
    cell_start: Vec<u32>,
}

/// Interleaves the bits of y and z into a Morton code.
fn morton2(y: u32, z: u32) -> u64 {
    fn spread(v: u32) -> u64 {
        let mut v = v as u64;
        v = (v | (v << 16)) & 0x0000_ffff_0000_ffff;
        v = (v | (v << 8)) & 0x00ff_00ff_00ff_00ff;
        v = (v | (v << 4)) & 0x0f0f_0f0f_0f0f_0f0f;
        v = (v | (v << 2)) & 0x3333_3333_3333_3333;
        v = (v | (v << 1)) & 0x5555_5555_5555_5555;
        v
    }
    spread(y) | (spread(z) << 1)
}

/// Cells are this many times narrower along x than the support radius. With 2, a
/// run of `2 SPLIT_X + 1` cells spans 2.5 support radii instead of 3 (a sixth
/// fewer candidates), but it doubles the grid's memory and saved only 1.4 % of
/// the instructions (callgrind), so the cells are cubes.
const SPLIT_X: i32 = 1;

impl Grid {
    /// A grid over `[min, max]` (plus padding) for neighbours within `cell`: cells
    /// of edge `cell` in y and z and `cell / SPLIT_X` in x.
    pub fn new(min: Vec3, max: Vec3, cell: f32) -> Self {
        let edge = Vec3::new(cell / SPLIT_X as f32, cell, cell);
        let pad = [SPLIT_X, 1, 1];
        let origin = min - edge * Vec3::new(pad[0] as f32, 1.0, 1.0);
        let extent = max - min;
        let dims = [0, 1, 2].map(|a| (extent[a] / edge[a]).ceil().max(1.0) as i32 + 2 * pad[a]);
        let n = dims.iter().map(|&d| d as usize).product::<usize>();
        let mut order: Vec<(u64, u32, u32)> = (0..n as u32)
            .map(|lin| {
                let x = lin % dims[0] as u32;
                let y = (lin / dims[0] as u32) % dims[1] as u32;
                let z = lin / (dims[0] * dims[1]) as u32;
                (morton2(y, z), x, lin)
            })
            .collect();
        order.sort_unstable();
        let mut rank = vec![0u32; n];
        for (r, &(_, _, lin)) in order.iter().enumerate() {
            rank[lin as usize] = r as u32;
        }
        Self {
            origin,
            inv_cell: Vec3::ONE / edge,
            dims,
            rank: rank.into(),
            cell_start: vec![0; n + 1],
        }
    }

    pub fn cell_count(&self) -> usize {
        self.rank.len()
    }

    /// Integer cell coordinates of `x`, clamped into the unpadded interior.
    #[inline(always)]
    pub fn coords(&self, x: Vec3) -> [i32; 3] {
        let c = (x - self.origin) * self.inv_cell;
        [
            (c.x as i32).clamp(SPLIT_X, self.dims[0] - 1 - SPLIT_X),
            (c.y as i32).clamp(1, self.dims[1] - 2),
            (c.z as i32).clamp(1, self.dims[2] - 2),
        ]
    }

    /// Whether `x` lies in the grid's cells (including the padding).
    pub fn contains(&self, x: Vec3) -> bool {
        let c = (x - self.origin) * self.inv_cell;
        (0..3).all(|a| c[a] >= 0.0 && c[a] < self.dims[a] as f32)
    }

    #[inline(always)]
    fn linear(&self, c: [i32; 3]) -> usize {
        (c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])) as usize
    }

    /// Morton rank of the cell holding `x`.
    #[inline(always)]
    pub fn cell_of(&self, x: Vec3) -> u32 {
        self.rank[self.linear(self.coords(x))]
    }

    /// Counting sort of particles by cell rank (stable, so deterministic).
    /// Fills `cell` with each particle's cell, `perm` with the sorted order
    /// (`perm[k]` is the old index of the k-th sorted particle), and the cell starts.
    pub fn sort(&mut self, x: &[Vec3], cell: &mut [u32], perm: &mut [u32]) {
        let n = x.len();
        debug_assert!(cell.len() == n && perm.len() == n);
        {
            let this = &*self;
            cell.par_iter_mut()
                .zip(x.par_iter())
                .with_min_len(1024)
                .for_each(|(c, &xi)| *c = this.cell_of(xi));
        }
        self.cell_start.fill(0);
        for &c in cell.iter() {
            self.cell_start[c as usize + 1] += 1;
        }
        for k in 1..self.cell_start.len() {
            self.cell_start[k] += self.cell_start[k - 1];
        }
        // cell_start[c + 1] is now the end of cell c. Filling each cell from its end,
        // in reverse particle order, keeps the sort stable and needs no cursor array;
        // it leaves cell_start[c + 1] at the start of cell c, hence the shift.
        for (i, &c) in cell.iter().enumerate().rev() {
            let slot = &mut self.cell_start[c as usize + 1];
            *slot -= 1;
            perm[*slot as usize] = i as u32;
        }
        let cells = self.rank.len();
        self.cell_start.copy_within(1.., 0);
        self.cell_start[cells] = n as u32;
    }

    /// The index ranges of the particles in the cells around cell `c` (which must
    /// come from [`Grid::coords`]) that may hold neighbours: 9 runs (3 x 3 in y, z)
    /// of `2 SPLIT_X + 1` consecutive cells along x; empty runs are dropped.
    /// Returns how many of `out` were filled.
    #[inline(always)]
    pub fn neighbour_ranges(&self, c: [i32; 3], out: &mut [(u32, u32); 9]) -> usize {
        let mut n = 0;
        for dz in -1..=1 {
            for dy in -1..=1 {
                let r = self.rank[self.linear([c[0] - SPLIT_X, c[1] + dy, c[2] + dz])] as usize;
                let (s, e) = (
                    self.cell_start[r],
                    self.cell_start[r + 2 * SPLIT_X as usize + 1],
                );
                if s < e {
                    out[n] = (s, e);
                    n += 1;
                }
            }
        }
        n
    }

    /// Like [`Grid::neighbour_ranges`], with the empty runs kept: run
    /// `3 (dz + 1) + (dy + 1)` is the one at offset (dy, dz) in y and z.
    #[inline(always)]
    pub fn neighbour_runs(&self, c: [i32; 3], out: &mut [(u32, u32); 9]) {
        for dz in -1..=1 {
            for dy in -1..=1 {
                let r = self.rank[self.linear([c[0] - SPLIT_X, c[1] + dy, c[2] + dz])] as usize;
                out[(3 * (dz + 1) + dy + 1) as usize] = (
                    self.cell_start[r],
                    self.cell_start[r + 2 * SPLIT_X as usize + 1],
                );
            }
        }
    }

    /// The lower corner of cell `c`.
    #[inline(always)]
    pub fn cell_min(&self, c: [i32; 3]) -> Vec3 {
        self.origin + Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32) / self.inv_cell
    }

    /// Calls `f` with each index range of [`Grid::neighbour_ranges`].
    #[inline(always)]
    pub fn for_each_neighbour_range(&self, c: [i32; 3], mut f: impl FnMut(std::ops::Range<usize>)) {
        let mut ranges = [(0, 0); 9];
        let n = self.neighbour_ranges(c, &mut ranges);
        for &(s, e) in &ranges[..n] {
            f(s as usize..e as usize);
        }
    }
}

/// Applies the permutation `perm` to `values` through `scratch` (which ends up
/// holding the old order): `values[k] = old[perm[k]]`.
pub fn permute<T: Copy + Send + Sync>(values: &mut Vec<T>, scratch: &mut Vec<T>, perm: &[u32]) {
    scratch
        .par_iter_mut()
        .zip(perm.par_iter())
        .with_min_len(1024)
        .for_each(|(s, &p)| *s = values[p as usize]);
    std::mem::swap(values, scratch);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn morton_interleaves_bits() {
        assert_eq!(morton2(1, 0), 1);
        assert_eq!(morton2(0, 1), 2);
        assert_eq!(morton2(3, 3), 15);
        assert_eq!(morton2(4, 0), 16);
    }

    #[test]
    fn cells_of_a_row_have_consecutive_ranks() {
        let g = Grid::new(Vec3::ZERO, Vec3::new(1.0, 0.5, 0.3), 0.1);
        for z in 0..g.dims[2] {
            for y in 0..g.dims[1] {
                for x in 1..g.dims[0] {
                    assert_eq!(
                        g.rank[g.linear([x, y, z])],
                        g.rank[g.linear([x - 1, y, z])] + 1
                    );
                }
            }
        }
    }

    #[test]
    fn sort_groups_particles_by_cell_and_is_a_permutation() {
        let mut g = Grid::new(Vec3::ZERO, Vec3::splat(1.0), 0.1);
        let x: Vec<Vec3> = (0..1000)
            .map(|i| {
                let f = i as f32;
                Vec3::new(
                    (f * 0.618).fract(),
                    (f * 0.414).fract(),
                    (f * 0.732).fract(),
                )
            })
            .collect();
        let mut cell = vec![0; x.len()];
        let mut perm = vec![0; x.len()];
        g.sort(&x, &mut cell, &mut perm);
        let mut seen = perm.clone();
        seen.sort_unstable();
        assert!(seen.iter().enumerate().all(|(i, &p)| p as usize == i));
        let sorted_cells: Vec<u32> = perm.iter().map(|&p| cell[p as usize]).collect();
        assert!(sorted_cells.windows(2).all(|w| w[0] <= w[1]));
        for (k, &c) in sorted_cells.iter().enumerate() {
            let c = c as usize;
            assert!((g.cell_start[c] as usize..g.cell_start[c + 1] as usize).contains(&k));
        }
    }
}
