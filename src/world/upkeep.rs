//! List upkeep, the stage of a step between the drift and the forces: when the skin is used
//! up (or a Morton re-sort is due), the particles are re-sorted, the pair and wall
//! candidates found again, their springs carried over by key and the horizons restarted.

use granula_kernels::morton;
use granula_kernels::particles::{Particles, PermuteScratch};
use granula_kernels::reference::WallBody;
use granula_kernels::vec3::Vec3;

use super::options::{NeighbourMode, Resort, WorldOptions, REBUILD_FRACTION, WALL_REBUILD_FRACTION};
use super::Contacts;
use crate::neighbour::{find_wall_candidates, CellSearch, Spheres};
use crate::team::Team;

/// Counters of the neighbour list.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ListStats {
    /// List builds (the first one included).
    pub builds: u64,
    /// Morton re-sorts (the first one included).
    pub resorts: u64,
    /// Accumulated `Σ v_max Δt` since the last build, m (the walls' criterion,
    /// [`WALL_REBUILD_FRACTION`]).
    pub displacement: f64,
    /// The list's frame velocity `V`: the centre of the box that holds the particles'
    /// velocities at the last build, m/s.
    pub frame: Vec3,
    /// Accumulated `Σ max_k |v_k − V| Δt` since the last build, m (the pairs' criterion,
    /// [`REBUILD_FRACTION`]).
    pub frame_displacement: f64,
    /// Accumulated `Σ v_max Δt` since the last Morton sort, m.
    pub displacement_since_sort: f64,
    /// Candidate pairs listed, summed over the force evaluations.
    pub listed: u64,
    /// Candidate pairs whose horizon was reached (evaluated by the contact law), summed over
    /// the force evaluations.
    pub evaluated: u64,
}

impl ListStats {
    /// Books a drift in which the fastest particle moved `moved` and the fastest in the
    /// list's frame `moved_in_frame`, m.
    pub(crate) fn record_drift(&mut self, moved: f64, moved_in_frame: f64) {
        self.displacement += moved;
        self.frame_displacement += moved_in_frame;
        self.displacement_since_sort += moved;
    }
}

/// The list-upkeep stage: the rebuild rule, the cell search and the Morton sort's scratch.
#[derive(Clone, Debug)]
pub(crate) struct ListUpkeep {
    /// The list's counters.
    pub(crate) stats: ListStats,
    /// Skin `s`, m.
    skin: f64,
    /// Width of the Morton cells, `2 R_max + s` (the list's cell width), m.
    cell_width: f64,
    neighbours: NeighbourMode,
    resort: Resort,
    skip_skin_check: bool,
    search: CellSearch,
    morton_codes: Vec<u64>,
    morton_order: Vec<u32>,
    morton_keys: Vec<(u64, u32)>,
    new_slot: Vec<u32>,
    permute_scratch: PermuteScratch,
    wall_order: Vec<(u64, u32, u32)>,
}

impl ListUpkeep {
    /// The stage for a skin `skin` and particles of largest radius `max_radius`.
    pub(crate) fn new(options: &WorldOptions, skin: f64, max_radius: f64) -> ListUpkeep {
        ListUpkeep {
            stats: ListStats::default(),
            skin,
            cell_width: 2.0 * max_radius + skin,
            neighbours: options.neighbours,
            resort: options.resort,
            skip_skin_check: options.skip_skin_check,
            search: CellSearch::default(),
            morton_codes: Vec::new(),
            morton_order: Vec::new(),
            morton_keys: Vec::new(),
            new_slot: Vec::new(),
            permute_scratch: PermuteScratch::default(),
            wall_order: Vec::new(),
        }
    }

    /// Whether the candidates must be found again now: every step in reference mode; in
    /// Verlet mode when `Σ v_max Δt` since the last build exceeds `s/2` (each particle has
    /// then possibly moved half the skin, so an unlisted pair could touch), or when a Morton
    /// re-sort is due; always at set-up (`initial`).
    pub(crate) fn due(&self, initial: bool, has_walls: bool) -> bool {
        let due = match self.neighbours {
            NeighbourMode::Reference => true,
            NeighbourMode::Verlet => {
                let s = &self.stats;
                let walls = has_walls && s.displacement > WALL_REBUILD_FRACTION * self.skin;
                (s.frame_displacement > REBUILD_FRACTION * self.skin || walls) && !self.skip_skin_check
            }
        };
        initial || due || self.resort_due(false)
    }

    /// Finds the candidates again (Morton re-sorting first if the rule says so): the pairs
    /// closer than `R_i + R_j + s` and the particles closer than `R + s` to a wall, springs
    /// carried over by key, horizons restarted.
    pub(crate) fn rebuild(&mut self, initial: bool, p: &mut Particles, contacts: &mut Contacts, walls: &[WallBody], team: Option<&Team>) {
        if self.resort_due(initial) {
            self.resort(p, contacts);
        }
        let margin = match self.neighbours {
            NeighbourMode::Reference => 0.0,
            NeighbourMode::Verlet => self.skin,
        };
        let pairs = &mut contacts.pairs;
        self.search.find_with(team, Spheres::of(p), margin, &mut pairs.next_first, &mut pairs.next_second, &mut pairs.next_keys);
        pairs.commit();
        contacts.horizons.restart(p, &pairs.first, &pairs.second, &mut pairs.springs);
        find_wall_candidates(p, walls, margin, &mut self.wall_order, &mut contacts.walls);
        self.stats.builds += 1;
        self.stats.displacement = 0.0;
        self.stats.frame_displacement = 0.0;
        self.stats.frame = list_frame(p);
    }

    fn resort_due(&self, initial: bool) -> bool {
        match self.resort {
            Resort::Never => false,
            Resort::AfterCells(cells) => initial || self.stats.displacement_since_sort > cells * self.cell_width,
        }
    }

    /// Permutes the particles into Morton order of their cells (cells of the list's width,
    /// `2 R_max + s`) and rewrites the pair list and its springs in the new slots.
    fn resort(&mut self, p: &mut Particles, contacts: &mut Contacts) {
        let h = self.cell_width;
        let n = p.len();
        let lo = [p.x.iter(), p.y.iter(), p.z.iter()].map(|c| c.fold(f64::INFINITY, |a, &b| a.min(b)));
        self.morton_codes.clear();
        for k in 0..n {
            self.morton_codes.push(morton::encode(
                morton::cell_coordinate(p.x[k], lo[0], h),
                morton::cell_coordinate(p.y[k], lo[1], h),
                morton::cell_coordinate(p.z[k], lo[2], h),
            ));
        }
        self.morton_order.resize(n, 0);
        self.morton_keys.resize(n, (0, 0));
        morton::sort_order(&self.morton_codes, &mut self.morton_order, &mut self.morton_keys);
        self.new_slot.resize(n, 0);
        for (new, &old) in self.morton_order.iter().enumerate() {
            self.new_slot[old as usize] = new as u32;
        }
        p.permute(&self.morton_order, &mut self.permute_scratch);
        contacts.pairs.remap_pairs(&self.new_slot);
        self.stats.resorts += 1;
        self.stats.displacement_since_sort = 0.0;
    }
}

/// The list's frame velocity for the particles' velocities now: the centre of the box that
/// holds them, so the largest `|v_k − V|` is at most half the box's diagonal. Any `V` is
/// safe: it only sets how soon the skin is used up. NaN components are passed over (`min`,
/// `max`); a component is zero without particles or where a velocity is infinite (the
/// stability watch reports those).
fn list_frame(p: &Particles) -> Vec3 {
    let centre = |c: &[f64]| {
        let (lo, hi) = c.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        let mid = 0.5 * lo + 0.5 * hi;
        if mid.is_finite() { mid } else { 0.0 }
    };
    [centre(&p.vx), centre(&p.vy), centre(&p.vz)]
}
