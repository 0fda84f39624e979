//! Neighbour search: which particles lie within a kernel's support of each particle.
//!
//! [`UniformGrid`] is a counting sort into cubic cells whose edge is at least the kernel
//! support, so every neighbour of a particle lies in its own or one of the 26 adjacent cells.
//! In a periodic [`Domain`] the cell lookup wraps with modular arithmetic, so a particle on one
//! face is supported by those on the opposite face (the paper's proposed fix, §3.2.2, for
//! particles sticking to the box). [`all_pairs`] is the paper's own O(n²) loop, kept as the
//! baseline that tests and benchmarks compare the grid against.

use glam::{BVec3, IVec3, UVec3, Vec3, Vec3A};

/// The axis-aligned box a volume simulates, centred on the origin of the volume's local space.
/// Every face pair wraps around (positions and neighbour support alike); on an `open` axis a
/// particle that wraps is recycled as fresh ambient air (see
/// [`FireSolver::step`](super::FireSolver::step)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain {
    /// Full extents of the box.
    pub size: Vec3,
    /// The axes whose faces are open: air that leaves through one comes back in through the
    /// opposite one as ambient air.
    pub open: BVec3,
}

impl Domain {
    /// A periodic box of the given full extents, centred on the origin.
    pub fn periodic(size: Vec3) -> Self {
        Self {
            size,
            open: BVec3::FALSE,
        }
    }

    /// The box with the faces of the `open` axes open.
    pub fn with_open_faces(mut self, open: BVec3) -> Self {
        self.open = open;
        self
    }

    /// The image of `p` nearest `anchor`: across the periodic faces, but never across an open
    /// one (air beyond it is the room's, not the box's own other side).
    pub fn image_near(&self, p: Vec3, anchor: Vec3) -> Vec3 {
        anchor + Vec3::select(self.open, p - anchor, self.offset(p, anchor))
    }

    /// Whether a particle that moved from inside the box to `unwrapped` (before
    /// [`wrap_position`](Self::wrap_position)) left through an open face.
    pub fn leaves_through_open_face(&self, unwrapped: Vec3) -> bool {
        let half = self.size * 0.5;
        let outside = unwrapped.cmplt(-half) | unwrapped.cmpge(half);
        (outside & self.open).any()
    }

    /// How much of the air's drag acts at `p`: everywhere in full in a box with no open face
    /// (closed benches, periodic tiles); in a box with open faces only in a sponge layer
    /// `depth` deep inside them, in full at an open face and falling as the square of the
    /// distance from it to nothing at `depth`. Air in an open box comes to rest by leaving,
    /// and the sponge takes up what reaches the faces.
    pub fn sponge_weight(&self, p: Vec3, depth: f32) -> f32 {
        if !self.open.any() {
            return 1.0;
        }
        let inside = self.size * 0.5 - p.abs();
        let r = (Vec3::ONE - inside / depth).clamp(Vec3::ZERO, Vec3::ONE);
        Vec3::select(self.open, r * r, Vec3::ZERO).max_element()
    }

    /// Brings a position back into `[-size/2, size/2)` on every axis.
    pub fn wrap_position(&self, p: Vec3) -> Vec3 {
        let half = self.size * 0.5;
        let mut w = p + half;
        w -= self.size * (w / self.size).floor();
        // `floor` can leave `w == size` after rounding; fold that onto the lower face.
        w = Vec3::select(w.cmpge(self.size), Vec3::ZERO, w);
        w - half
    }

    /// The minimum-image offset `a − b`: the shortest vector between the two points or any of
    /// their periodic images. Both points must lie inside the box (as wrapped positions do).
    pub fn offset(&self, a: Vec3, b: Vec3) -> Vec3 {
        // One conditional fold per axis: `round` is a slow library call on baseline x86-64.
        let d = a - b;
        let half = self.size * 0.5;
        let d = Vec3::select(d.cmpgt(half), d - self.size, d);
        Vec3::select(d.cmplt(-half), d + self.size, d)
    }
}

/// One neighbour `j` of a particle `i`, in 16 bytes: the lists are written once and read
/// three times a step, so their size is most of the solver's memory traffic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbor {
    /// Minimum-image offset `x_i − x_j`.
    pub offset: Vec3,
    /// The index of `j`, and in the top bit whether it lies across an open face.
    index_and_face: u32,
}

impl Neighbor {
    const ACROSS_OPEN_FACE: u32 = 1 << 31;

    /// Particle `index` (below 2³¹) at minimum-image offset `x_i − x_j`, reached across an
    /// open face of the domain or not.
    pub fn new(index: u32, offset: Vec3, across_open_face: bool) -> Self {
        debug_assert!(
            index < Self::ACROSS_OPEN_FACE,
            "particle index {index} too large"
        );
        Self {
            offset,
            index_and_face: index
                | if across_open_face {
                    Self::ACROSS_OPEN_FACE
                } else {
                    0
                },
        }
    }

    /// Index of particle `j`.
    #[inline]
    pub fn index(&self) -> usize {
        (self.index_and_face & !Self::ACROSS_OPEN_FACE) as usize
    }

    /// `|x_i − x_j|`.
    #[inline]
    pub fn distance(&self) -> f32 {
        self.offset.length()
    }

    /// Whether the minimum image reaches `j` across an open face of the domain: beyond an
    /// open face is the room's air, so `j` stands in for it only as far as density goes.
    #[inline]
    pub fn across_open_face(&self) -> bool {
        self.index_and_face & Self::ACROSS_OPEN_FACE != 0
    }
}

/// Neighbours of every particle in compressed rows, found in a query order (the grid's cell
/// order, so that consecutive queries scan the same cells) and cut into one part per thread
/// that found them: the neighbours of particle `i` are row `rank(i) % chunk` of part
/// `rank(i) / chunk`, where `rank(i)` is `i`'s place in the order. Each particle is its own
/// neighbour (at distance 0), as the density sum of eq. (8) needs. The parts keep their
/// buffers from step to step.
#[derive(Clone, Debug)]
pub struct NeighborList {
    parts: Vec<NeighborRows>,
    /// Rows per part (every part but the last is full).
    chunk: usize,
    /// The particles in the order their rows were found.
    order: Vec<u32>,
    /// Each particle's place in `order`.
    rank: Vec<u32>,
}

impl Default for NeighborList {
    fn default() -> Self {
        Self {
            parts: Vec::new(),
            chunk: usize::MAX,
            order: Vec::new(),
            rank: Vec::new(),
        }
    }
}

/// Consecutive rows of a [`NeighborList`]: row `k` is `entries[starts[k]..starts[k + 1]]`.
#[derive(Clone, Debug, Default)]
struct NeighborRows {
    starts: Vec<u32>,
    entries: Vec<Neighbor>,
}

impl NeighborRows {
    fn clear(&mut self) {
        self.starts.clear();
        self.entries.clear();
        self.starts.push(0);
    }

    fn end_row(&mut self) {
        self.starts.push(self.entries.len() as u32);
    }
}

impl NeighborList {
    /// Neighbours of particle `i`.
    pub fn of(&self, i: usize) -> &[Neighbor] {
        let rank = self.rank[i] as usize;
        let part = &self.parts[rank / self.chunk];
        let k = rank % self.chunk;
        &part.entries[part.starts[k] as usize..part.starts[k + 1] as usize]
    }

    /// Number of particles the list covers.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// Whether the list covers no particles.
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// The particles in the order their rows were found: a list of the same particles
    /// against another grid (a solid's boundary particles) is best found in it too.
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// Total number of neighbour entries (self-pairs included).
    pub fn total(&self) -> usize {
        self.parts.iter().map(|p| p.entries.len()).sum()
    }

    /// Makes room for the rows of the particles in `order` (a permutation of `0..n`), in
    /// parts of `chunk` rows, each part emptied.
    fn reset(&mut self, order: &[u32], chunk: usize) -> &mut [NeighborRows] {
        let chunk = chunk.max(1);
        let parts = order.len().div_ceil(chunk).max(1);
        self.parts.resize_with(parts, NeighborRows::default);
        for part in &mut self.parts {
            part.clear();
        }
        self.chunk = chunk;
        self.order.clear();
        self.order.extend_from_slice(order);
        self.rank.clear();
        self.rank.resize(order.len(), 0);
        for (k, &i) in order.iter().enumerate() {
            self.rank[i as usize] = k as u32;
        }
        &mut self.parts
    }
}

/// A uniform grid over a periodic [`Domain`], rebuilt by counting sort every step.
#[derive(Clone, Debug)]
pub struct UniformGrid {
    domain: Domain,
    cells: UVec3,
    cell_size: Vec3,
    /// `cell_start[c]..cell_start[c + 1]` indexes `sorted` for cell `c` (an exclusive prefix
    /// sum of the cell counts).
    cell_start: Vec<u32>,
    sorted: Vec<u32>,
    /// Positions in cell order, so a cell's candidates are read contiguously.
    sorted_positions: Vec<Vec3A>,
    /// The box round each cell's particles (low and high corners; empty cells invert it), so
    /// a search skips a cell none of whose particles can be in reach.
    cell_bounds: Vec<[Vec3A; 2]>,
    cell_of_particle: Vec<u32>,
    /// Whether a search finds the images of this grid's points across an open face.
    across_open_faces: bool,
}

impl UniformGrid {
    /// A grid over `domain` whose cells are at least `support` wide on every axis.
    pub fn new(domain: Domain, support: f32) -> Self {
        let cells = (domain.size / support).floor().max(Vec3::ONE).as_uvec3();
        Self {
            domain,
            cells,
            cell_size: domain.size / cells.as_vec3(),
            cell_start: Vec::new(),
            sorted: Vec::new(),
            sorted_positions: Vec::new(),
            cell_bounds: Vec::new(),
            cell_of_particle: Vec::new(),
            across_open_faces: true,
        }
    }

    /// This grid, whose searches find none of its points across an open face of the domain:
    /// for what is not air, such as a solid's boundary particles, which beyond an open face
    /// are the solid at the box's other side, not anything in the room there.
    pub fn without_images_across_open_faces(mut self) -> Self {
        self.across_open_faces = false;
        self
    }

    /// Number of cells on each axis.
    pub fn cells(&self) -> UVec3 {
        self.cells
    }

    /// The index of the cell holding a position inside the domain (x fastest, then y, z).
    pub fn cell_of(&self, p: Vec3) -> u32 {
        self.cell_index(self.cell_coord(p))
    }

    fn cell_coord(&self, p: Vec3) -> IVec3 {
        let c = ((p + self.domain.size * 0.5) / self.cell_size)
            .floor()
            .as_ivec3();
        c.clamp(IVec3::ZERO, self.cells.as_ivec3() - IVec3::ONE)
    }

    /// The index of cell `c`, wrapped round the periodic domain: `c` is at most one cell
    /// outside it on any axis, so a compare wraps it where a remainder would divide 27 times
    /// per particle.
    #[inline]
    fn cell_index(&self, c: IVec3) -> u32 {
        let n = self.cells.as_ivec3();
        let below = IVec3::select(c.cmplt(IVec3::ZERO), c + n, c);
        let w = IVec3::select(below.cmpge(n), below - n, below);
        (w.x + n.x * (w.y + n.y * w.z)) as u32
    }

    /// Sorts the particles into cells: count, exclusive prefix sum, scatter.
    pub fn build(&mut self, positions: &[Vec3]) {
        let cell_count = self.cells.element_product() as usize;
        self.cell_start.clear();
        self.cell_start.resize(cell_count + 1, 0);
        self.cell_of_particle.clear();
        for &p in positions {
            let cell = self.cell_index(self.cell_coord(p));
            self.cell_of_particle.push(cell);
            self.cell_start[cell as usize + 1] += 1;
        }
        for c in 0..cell_count {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        let mut cursor = self.cell_start.clone();
        self.sorted.clear();
        self.sorted.resize(positions.len(), 0);
        for (i, &cell) in self.cell_of_particle.iter().enumerate() {
            let slot = &mut cursor[cell as usize];
            self.sorted[*slot as usize] = i as u32;
            *slot += 1;
        }
        self.sorted_positions.clear();
        self.sorted_positions.extend(
            self.sorted
                .iter()
                .map(|&i| Vec3A::from(positions[i as usize])),
        );
        self.cell_bounds.clear();
        self.cell_bounds
            .extend(self.cell_start.windows(2).map(|range| {
                self.sorted_positions[range[0] as usize..range[1] as usize]
                    .iter()
                    .fold([Vec3A::INFINITY, Vec3A::NEG_INFINITY], |[lo, hi], &q| {
                        [lo.min(q), hi.max(q)]
                    })
            }));
    }

    /// Every particle index in cell order, after [`UniformGrid::build`].
    pub fn sorted_indices(&self) -> &[u32] {
        &self.sorted
    }

    /// `cell_start[c]..cell_start[c + 1]` indexes [`sorted_indices`](Self::sorted_indices)
    /// for cell `c`: one entry per cell and one past the end.
    pub fn cell_starts(&self) -> &[u32] {
        &self.cell_start
    }

    /// Particle indices in cell `index`, after [`UniformGrid::build`].
    pub fn cell_particles(&self, index: u32) -> &[u32] {
        let i = index as usize;
        &self.sorted[self.cell_start[i] as usize..self.cell_start[i + 1] as usize]
    }

    /// Fills `out` with every pair of the grid's own particles closer than `support`,
    /// scanning the 27 cells around each particle (fewer on an axis with under three cells,
    /// so no cell is visited twice), in cell order. Call [`UniformGrid::build`] with the same
    /// positions first.
    pub fn neighbors(&self, positions: &[Vec3], support: f32, out: &mut NeighborList) {
        self.neighbors_parallel(positions, &self.sorted, support, 1, out);
    }

    /// The neighbours in this grid of every point of `positions`, found in `order` (a
    /// permutation of their indices) on `threads` threads, which share out the contiguous runs
    /// of `order`, each run's rows found into its own part of `out`: the same rows, entry for
    /// entry, as one thread finds.
    pub fn neighbors_parallel(
        &self,
        positions: &[Vec3],
        order: &[u32],
        support: f32,
        threads: usize,
        out: &mut NeighborList,
    ) {
        debug_assert_eq!(order.len(), positions.len(), "order is a permutation");
        let chunk = super::chunk_size(threads, order.len());
        let parts = out.reset(order, chunk);
        if parts.len() == 1 {
            return self.rows_of(positions, order, support, &mut parts[0]);
        }
        super::share_out(
            threads,
            parts.iter_mut().zip(order.chunks(chunk)),
            |(part, queries)| self.rows_of(positions, queries, support, part),
        );
    }

    /// The rows of the points `positions[i]` for `i` in `queries`, in order, into `out`
    /// (emptied). Queries in one cell in a row share its list of cells to visit.
    ///
    /// On an axis of three cells or more, a cell visited past the domain's face is the
    /// periodic image of the one opposite, so its candidates are shifted by the domain's size
    /// once per cell, and its pairs are across that face or not as a whole; only an axis of
    /// under three cells, scanned whole, needs each candidate's minimum image.
    fn rows_of(&self, positions: &[Vec3], queries: &[u32], support: f32, out: &mut NeighborRows) {
        let n = self.cells.as_ivec3();
        let scanned_whole = n.cmplt(IVec3::splat(3));
        // Then each candidate takes its own minimum image, and no cell is out of reach.
        let any_scanned_whole = scanned_whole.any();
        let span = |cells: i32| if cells >= 3 { -1..=1 } else { 0..=cells - 1 };
        let size = Vec3A::from(self.domain.size);
        let mut visit: Vec<(u32, Vec3A, bool)> = Vec::with_capacity(27);
        let mut visiting = None;
        for &i in queries {
            let p = positions[i as usize];
            let base = self.cell_coord(p);
            if visiting != Some(base) {
                visiting = Some(base);
                visit.clear();
                for dz in span(n.z) {
                    for dy in span(n.y) {
                        for dx in span(n.x) {
                            let offset = IVec3::new(dx, dy, dz);
                            // Under three cells an axis is scanned whole, from cell 0.
                            let c = IVec3::select(scanned_whole, offset, base + offset);
                            // −1 past the low face, +1 past the high one: the cell's image
                            // sits a domain's size that way.
                            let past = IVec3::select(
                                c.cmplt(IVec3::ZERO),
                                IVec3::NEG_ONE,
                                IVec3::select(c.cmpge(n), IVec3::ONE, IVec3::ZERO),
                            );
                            let image = Vec3A::from(past.as_vec3()) * size;
                            let across = (past.cmpne(IVec3::ZERO) & self.domain.open).any();
                            if across && !self.across_open_faces {
                                continue;
                            }
                            visit.push((self.cell_index(c), image, across));
                        }
                    }
                }
            }
            let p = Vec3A::from(p);
            for &(cell, image, across) in &visit {
                // About a quarter of the 27 cells, the corners and edges away from `p`, hold
                // nothing in reach; the margin keeps a candidate that rounding puts on the
                // edge of reach, so the rows are the same as without the skip.
                if !any_scanned_whole {
                    let [lo, hi] = self.cell_bounds[cell as usize];
                    let gap = (lo + image - p).max(p - hi - image).max(Vec3A::ZERO);
                    if gap.length_squared() > support * support * (1.0 + 1e-4) {
                        continue;
                    }
                }
                let range = self.cell_start[cell as usize] as usize
                    ..self.cell_start[cell as usize + 1] as usize;
                let candidates = self.sorted[range.clone()]
                    .iter()
                    .zip(&self.sorted_positions[range.clone()]);
                if any_scanned_whole {
                    for (&j, &q) in candidates {
                        push_if_near(&self.domain, p, j, q, support, self.across_open_faces, out);
                    }
                    continue;
                }
                // Every candidate is written to the next free slot, which only one in reach
                // keeps: whether one is in reach is a coin toss the branch predictor loses,
                // and a branch on it cost more than the search's arithmetic.
                let mut kept = out.entries.len();
                out.entries
                    .resize(kept + range.len(), Neighbor::new(0, Vec3::ZERO, false));
                for (&j, &q) in candidates {
                    let offset = p - (q + image);
                    out.entries[kept] = Neighbor::new(j, offset.into(), across);
                    kept += usize::from(offset.length_squared() < support * support);
                }
                out.entries.truncate(kept);
            }
            out.end_row();
        }
    }
}

/// Records `j` (at position `q`) as a neighbour of the particle at `p` if its minimum image
/// is within `support`.
#[inline]
fn push_if_near(
    domain: &Domain,
    p: Vec3A,
    j: u32,
    q: Vec3A,
    support: f32,
    across_open_faces: bool,
    out: &mut NeighborRows,
) {
    let size = Vec3A::from(domain.size);
    let half = size * 0.5;
    let raw = p - q;
    let d = Vec3A::select(raw.cmpgt(half), raw - size, raw);
    let offset = Vec3A::select(d.cmplt(-half), d + size, d);
    let across = (offset.cmpne(raw) & glam::BVec3A::from(<[bool; 3]>::from(domain.open))).any();
    if offset.length_squared() < support * support && (across_open_faces || !across) {
        out.entries.push(Neighbor::new(j, offset.into(), across));
    }
}

/// The paper's all-pairs neighbour loop (Algorithm 1): O(n²), exact, the baseline for tests
/// and benchmarks. Fills `out` in the same layout as [`UniformGrid::neighbors`].
pub fn all_pairs(domain: &Domain, positions: &[Vec3], support: f32, out: &mut NeighborList) {
    let order: Vec<u32> = (0..positions.len() as u32).collect();
    let rows = &mut out.reset(&order, positions.len())[0];
    for &p in positions {
        for (j, &q) in positions.iter().enumerate() {
            push_if_near(domain, p.into(), j as u32, q.into(), support, true, rows);
        }
        rows.end_row();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_drag_acts_everywhere_in_a_closed_box_and_only_in_the_sponge_of_an_open_one() {
        let size = Vec3::new(2.0, 4.0, 2.0);
        let depth = 0.5;
        let periodic = Domain::periodic(size);
        let open_top = periodic.with_open_faces(BVec3::new(false, true, false));
        for p in [Vec3::ZERO, Vec3::new(0.99, 1.99, 0.0)] {
            assert_eq!(periodic.sponge_weight(p, depth), 1.0);
        }
        // Nothing deeper than the sponge, nor beside a periodic face.
        assert_eq!(
            open_top.sponge_weight(Vec3::new(0.99, 1.4, 0.99), depth),
            0.0
        );
        // Half way through it a quarter; all of it at the face, top or bottom.
        let half_way = open_top.sponge_weight(Vec3::new(0.0, 1.75, 0.0), depth);
        assert!((half_way - 0.25).abs() < 1e-6, "{half_way}");
        assert_eq!(
            open_top.sponge_weight(Vec3::new(0.0, -2.0, 0.0), depth),
            1.0
        );
    }

    use std::collections::BTreeSet;

    fn pseudo_random_positions(domain: &Domain, n: usize, seed: u32) -> Vec<Vec3> {
        let mut state = seed.wrapping_mul(747_796_405).wrapping_add(1);
        let mut next = || {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 8) as f32 / (1u32 << 24) as f32
        };
        (0..n)
            .map(|_| (Vec3::new(next(), next(), next()) - 0.5) * domain.size)
            .map(|p| domain.wrap_position(p))
            .collect()
    }

    /// Every pair of `list` with whether it is across an open face.
    fn pairs_with_faces(list: &NeighborList) -> BTreeSet<(usize, u32, bool)> {
        (0..list.len())
            .flat_map(|i| {
                list.of(i)
                    .iter()
                    .map(move |n| (i, n.index() as u32, n.across_open_face()))
            })
            .collect()
    }

    #[test]
    fn grid_finds_exactly_the_all_pairs_neighbours() {
        for (size, support, open) in [
            (Vec3::new(3.0, 5.0, 2.0), 0.45, BVec3::FALSE),
            (Vec3::splat(2.0), 0.7, BVec3::FALSE), // two cells per axis: scanned whole
            (Vec3::new(1.0, 4.0, 1.0), 0.5, BVec3::FALSE), // two cells on x and z
            (
                Vec3::new(3.0, 5.0, 2.0),
                0.45,
                BVec3::new(true, true, false),
            ),
            // Three cells on x and z, open on y.
            (
                Vec3::new(1.6, 2.2, 1.9),
                0.5,
                BVec3::new(false, true, false),
            ),
        ] {
            let domain = Domain::periodic(size).with_open_faces(open);
            let positions = pseudo_random_positions(&domain, 600, 7);
            let mut grid = UniformGrid::new(domain, support);
            grid.build(&positions);
            let (mut by_grid, mut by_pairs) = (NeighborList::default(), NeighborList::default());
            grid.neighbors(&positions, support, &mut by_grid);
            all_pairs(&domain, &positions, support, &mut by_pairs);
            let pairs = pairs_with_faces(&by_pairs);
            assert_eq!(
                pairs_with_faces(&by_grid),
                pairs,
                "size {size}, support {support}, open {open}"
            );
            assert_eq!(by_grid.total(), by_pairs.total(), "no pair found twice");
            // Without images across open faces: the same pairs less those across one.
            let mut grid = grid.without_images_across_open_faces();
            grid.build(&positions);
            grid.neighbors(&positions, support, &mut by_grid);
            let inside: BTreeSet<_> = pairs.into_iter().filter(|p| !p.2).collect();
            assert_eq!(
                pairs_with_faces(&by_grid),
                inside,
                "size {size}, open {open}"
            );
        }
    }

    #[test]
    fn periodic_lookup_wraps_around_faces_and_corners() {
        let domain = Domain::periodic(Vec3::splat(4.0));
        let positions = vec![
            Vec3::new(-1.95, 0.0, 0.0),  // near the −x face
            Vec3::new(1.95, 0.0, 0.0),   // near the +x face: 0.1 away through the face
            Vec3::new(-1.9, -1.9, -1.9), // corner
            Vec3::new(1.9, 1.9, 1.9),    // opposite corner: √3·0.2 away
            Vec3::new(0.0, 0.0, 0.0),    // far from everything
        ];
        let mut grid = UniformGrid::new(domain, 0.5);
        grid.build(&positions);
        let mut list = NeighborList::default();
        grid.neighbors(&positions, 0.5, &mut list);
        let of = |i: usize| {
            list.of(i)
                .iter()
                .map(|n| n.index() as u32)
                .collect::<BTreeSet<_>>()
        };
        assert_eq!(of(0), BTreeSet::from([0, 1]));
        assert_eq!(of(2), BTreeSet::from([2, 3]));
        assert_eq!(of(4), BTreeSet::from([4]));
        let across = list.of(0).iter().find(|n| n.index() == 1).unwrap();
        // x_0 − x_1 through the −x face: particle 0 sits just past particle 1.
        assert!((across.offset - Vec3::new(0.1, 0.0, 0.0)).length() < 1e-5);
        assert!((across.distance() - 0.1).abs() < 1e-5);
    }

    #[test]
    fn wrap_position_keeps_points_in_the_box() {
        let domain = Domain::periodic(Vec3::new(2.0, 3.0, 4.0));
        assert_eq!(
            domain.wrap_position(Vec3::new(1.5, 0.0, 0.0)),
            Vec3::new(-0.5, 0.0, 0.0)
        );
        assert_eq!(
            domain.wrap_position(Vec3::new(0.0, -1.75, 0.0)),
            Vec3::new(0.0, 1.25, 0.0)
        );
        let p = domain.wrap_position(Vec3::new(1.0, 1.5, 2.0));
        assert_eq!(
            p,
            Vec3::new(-1.0, -1.5, -2.0),
            "upper faces fold onto lower ones"
        );
    }
}
