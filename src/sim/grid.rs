//! Neighbour search: which particles lie within a kernel's support of each particle.
//!
//! [`UniformGrid`] is a counting sort into cubic cells whose edge is at least the kernel
//! support, so every neighbour of a particle lies in its own or one of the 26 adjacent cells.
//! In a periodic [`Domain`] the cell lookup wraps with modular arithmetic, so a particle on one
//! face is supported by those on the opposite face (the paper's proposed fix, §3.2.2, for
//! particles sticking to the box). [`all_pairs`] is the paper's own O(n²) loop, kept as the
//! baseline that tests and benchmarks compare the grid against.

use glam::{IVec3, UVec3, Vec3};

/// The axis-aligned box a volume simulates, centred on the origin of the volume's local space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain {
    /// Full extents of the box.
    pub size: Vec3,
}

impl Domain {
    /// A periodic box of the given full extents, centred on the origin.
    pub fn periodic(size: Vec3) -> Self {
        Self { size }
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
    /// their periodic images.
    pub fn offset(&self, a: Vec3, b: Vec3) -> Vec3 {
        let d = a - b;
        d - self.size * (d / self.size).round()
    }
}

/// One neighbour `j` of a particle `i`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbor {
    /// Index of particle `j`.
    pub index: u32,
    /// Minimum-image offset `x_i − x_j`.
    pub offset: Vec3,
    /// `|x_i − x_j|`.
    pub distance: f32,
}

/// Neighbours of every particle in compressed rows: the neighbours of `i` are
/// `entries[starts[i]..starts[i + 1]]`. Each particle is its own neighbour (at distance 0), as
/// the density sum of eq. (8) needs.
#[derive(Clone, Debug, Default)]
pub struct NeighborList {
    starts: Vec<u32>,
    entries: Vec<Neighbor>,
}

impl NeighborList {
    /// Neighbours of particle `i`.
    pub fn of(&self, i: usize) -> &[Neighbor] {
        &self.entries[self.starts[i] as usize..self.starts[i + 1] as usize]
    }

    /// Number of particles the list covers.
    pub fn len(&self) -> usize {
        self.starts.len().saturating_sub(1)
    }

    /// Whether the list covers no particles.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Total number of neighbour entries (self-pairs included).
    pub fn total(&self) -> usize {
        self.entries.len()
    }

    fn clear(&mut self) {
        self.starts.clear();
        self.entries.clear();
        self.starts.push(0);
    }

    fn end_row(&mut self) {
        self.starts.push(self.entries.len() as u32);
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
    cell_of_particle: Vec<u32>,
}

impl UniformGrid {
    /// A grid over `domain` whose cells are at least `support` wide on every axis.
    pub fn new(domain: Domain, support: f32) -> Self {
        let cells = (domain.size / support)
            .floor()
            .max(Vec3::ONE)
            .as_uvec3();
        Self {
            domain,
            cells,
            cell_size: domain.size / cells.as_vec3(),
            cell_start: Vec::new(),
            sorted: Vec::new(),
            cell_of_particle: Vec::new(),
        }
    }

    /// Number of cells on each axis.
    pub fn cells(&self) -> UVec3 {
        self.cells
    }

    fn cell_coord(&self, p: Vec3) -> IVec3 {
        let c = ((p + self.domain.size * 0.5) / self.cell_size).floor().as_ivec3();
        c.clamp(IVec3::ZERO, self.cells.as_ivec3() - IVec3::ONE)
    }

    fn cell_index(&self, c: IVec3) -> u32 {
        let n = self.cells.as_ivec3();
        let w = c.rem_euclid(n);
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
    }

    /// Particle indices in cell `index`, after [`UniformGrid::build`].
    pub fn cell_particles(&self, index: u32) -> &[u32] {
        let i = index as usize;
        &self.sorted[self.cell_start[i] as usize..self.cell_start[i + 1] as usize]
    }

    /// Fills `out` with every pair closer than `support`, scanning the 27 cells around each
    /// particle (fewer on an axis with under three cells, so no cell is visited twice).
    /// Call [`UniformGrid::build`] with the same positions first.
    pub fn neighbors(&self, positions: &[Vec3], support: f32, out: &mut NeighborList) {
        out.clear();
        let n = self.cells.as_ivec3();
        let span = |cells: i32| if cells >= 3 { -1..=1 } else { 0..=cells - 1 };
        let mut visit: Vec<u32> = Vec::with_capacity(27);
        for &p in positions {
            let base = self.cell_coord(p);
            visit.clear();
            for dz in span(n.z) {
                for dy in span(n.y) {
                    for dx in span(n.x) {
                        let offset = IVec3::new(dx, dy, dz);
                        // Under three cells an axis is scanned whole, from cell 0.
                        let c = IVec3::select(n.cmpge(IVec3::splat(3)), base + offset, offset);
                        visit.push(self.cell_index(c));
                    }
                }
            }
            for &cell in &visit {
                for &j in self.cell_particles(cell) {
                    push_if_near(&self.domain, p, j, positions, support, out);
                }
            }
            out.end_row();
        }
    }
}

fn push_if_near(
    domain: &Domain,
    p: Vec3,
    j: u32,
    positions: &[Vec3],
    support: f32,
    out: &mut NeighborList,
) {
    let offset = domain.offset(p, positions[j as usize]);
    let distance = offset.length();
    if distance < support {
        out.entries.push(Neighbor {
            index: j,
            offset,
            distance,
        });
    }
}

/// The paper's all-pairs neighbour loop (Algorithm 1): O(n²), exact, the baseline for tests
/// and benchmarks. Fills `out` in the same layout as [`UniformGrid::neighbors`].
pub fn all_pairs(domain: &Domain, positions: &[Vec3], support: f32, out: &mut NeighborList) {
    out.clear();
    for &p in positions {
        for j in 0..positions.len() as u32 {
            push_if_near(domain, p, j, positions, support, out);
        }
        out.end_row();
    }
}
