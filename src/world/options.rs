//! The options of a world beyond its scene, and the constants of its rebuild rules.

use granula_kernels::simd::{Variant, Width};
use granula_kernels::stage::LawTable;

/// How contacts are found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NeighbourMode {
    /// Verlet skin list, rebuilt when the accumulated `Σ v_max Δt` would pass `s/2`, with
    /// Morton re-sorting of the particles (the default).
    Verlet,
    /// A cell search of the contacts redone every step (the reference the list is tested
    /// against); no re-sorting.
    Reference,
}

/// When particles are sorted into Morton order: at set-up and then by the rule, except with
/// `Never`. The rule depends on the motion only, not on the list, so the skin list and the
/// every-step reference search sort at the same steps and keep the same storage order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Resort {
    /// Never: the particles keep the scene's order (for measuring what sorting buys).
    Never,
    /// Once `Σ v_max Δt` since the last sort exceeds this many cell widths `2 R_max + s`:
    /// particles may then have changed cells, and the order decays.
    AfterCells(f64),
}

/// The list is rebuilt once the accumulated `Σ max_k |v_k − V| Δt` in the list's frame `V`
/// (a velocity fixed at each build, [`ListStats::frame`](super::ListStats::frame)) exceeds this fraction of the skin:
/// each particle has then moved at most `½ s` relative to `V t`, so two particles have
/// approached by at most `2 · ½ s = s` (their common `V t` cancels), and a pair that was not
/// listed (`d ≥ R_i + R_j + s`) cannot touch (the skin-safety lemma of `proofs/`). With
/// `V = 0` this is the usual `N_verlet = s / (2 v_max Δt)` rule; a packing thrown as a whole
/// moves at `V` without using up its skin.
pub const REBUILD_FRACTION: f64 = 0.5;

/// The walls are fixed, so a sphere's distance to a wall changes by at most the sphere's own
/// displacement (the distance to a set is 1-Lipschitz): a sphere not listed against a wall
/// (distance `≥ R + s` at the build) cannot touch it before its accumulated `Σ v_max Δt`
/// exceeds this fraction of the skin (`proofs/skin_wall.smt2`). Checked only in scenes with
/// walls.
pub const WALL_REBUILD_FRACTION: f64 = 1.0;

/// Default re-sort rule: once particles may have moved one cell width since the last sort.
pub const RESORT_CELLS: f64 = 1.0;

/// Which implementation computes the pair forces (they give the same forces; see
/// `tests/simd.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// `granula_kernels::simd`: lanes of `wide` vectors (the default).
    Simd,
    /// `granula_kernels::reference`: the scalar oracle.
    Reference,
}

/// Options of a world beyond its scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldOptions {
    /// Contact detection.
    pub neighbours: NeighbourMode,
    /// Morton re-sorting rule.
    pub resort: Resort,
    /// Pair-force implementation.
    pub kernel: Kernel,
    /// Test switch: never rebuild the list after the first build (violates the skin
    /// criterion on purpose, to show that the criterion is what keeps contacts found).
    pub skip_skin_check: bool,
    /// Skip the candidates whose contact horizon has not been reached
    /// (`granula_kernels::horizon`; changes no bit, only the work done). Off: every
    /// candidate is evaluated at every step.
    pub horizons: bool,
    /// Keep the energy ledger (the dissipation columns of [`Energy`](super::Energy)): a pass over the
    /// contacts after every step. Off: [`World::energy`](super::World::energy) reports the dissipation as NaN.
    pub energy_ledger: bool,
    /// Worker threads; 0: as many as the machine has cores. Results do not depend on it
    /// (every parallel sum has a fixed order: see [`World::step`](super::World::step)).
    pub threads: usize,
    /// Lanes of the SIMD kernel (results do not depend on it).
    pub lanes: Width,
    /// Kernel variant; `None`: the narrowest that is exact for the scene
    /// ([`Variant::for_laws`]). A variant that leaves out a term the scene needs is replaced
    /// by the narrowest exact one (see [`World::variant`](super::World::variant)).
    pub variant: Option<Variant>,
}

impl Default for WorldOptions {
    fn default() -> Self {
        WorldOptions {
            neighbours: NeighbourMode::Verlet,
            resort: Resort::AfterCells(RESORT_CELLS),
            kernel: Kernel::Simd,
            skip_skin_check: false,
            horizons: true,
            energy_ledger: true,
            threads: 1,
            lanes: Width::X4,
            variant: None,
        }
    }
}


/// The thread count that [`WorldOptions::threads`] asks for: 0 means one per core.
pub fn resolved_threads(threads: usize) -> usize {
    if threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        threads
    }
}

/// The SIMD kernel variant that `options` give for `laws`: the one asked for if it is exact
/// for them, otherwise the narrowest exact one ([`Variant::for_laws`]).
pub(crate) fn kernel_variant(options: &WorldOptions, laws: &LawTable) -> Variant {
    match options.variant {
        Some(v) if v.is_exact_for(laws) => v,
        _ => Variant::for_laws(laws),
    }
}
