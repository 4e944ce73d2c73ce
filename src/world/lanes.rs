//! The lane width of the SIMD stage, chosen by timing both on the user's scene.

use std::ops::ControlFlow;

use granula_kernels::simd::Width;

use super::{World, WorldOptions};
use crate::scene::Scene;

/// What [`fastest_lanes`] measured: the lane width it picked and the best time per step of
/// the contact stage (pair forces) it measured with 4 and with 8 lanes, s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneChoice {
    /// The faster width.
    pub lanes: Width,
    /// Contact-stage seconds per step with 4 lanes and with 8.
    pub seconds_per_step: [f64; 2],
}

/// The lane width whose contact stage runs `scene` faster on this machine with `options`
/// (whose `lanes` is ignored): two worlds, one per width, each take three rounds of
/// [`LANE_TRIAL_STEPS`] steps from the scene's start in turn, and the width with the lower
/// best round wins. Both widths give the same bits (`tests/threads.rs`), so the choice changes
/// only the speed; which one is faster depends on the CPU (eight lanes are one AVX-512
/// register where the CPU has AVX-512, two AVX2 registers otherwise: docs/design.md, "Instruction
/// set"). Costs two world set-ups and `6 × LANE_TRIAL_STEPS` steps.
pub fn fastest_lanes(scene: &Scene, options: WorldOptions) -> LaneChoice {
    let mut worlds = [Width::X4, Width::X8].map(|lanes| World::with_options(scene, WorldOptions { lanes, ..options }));
    let mut best = [f64::INFINITY; 2];
    for _ in 0..3 {
        for (world, best) in worlds.iter_mut().zip(&mut best) {
            let before = world.phase_seconds().pair_forces;
            world.steps_while(LANE_TRIAL_STEPS, |_| ControlFlow::Continue(()));
            *best = best.min((world.phase_seconds().pair_forces - before) / LANE_TRIAL_STEPS as f64);
        }
    }
    LaneChoice { lanes: if best[1] < best[0] { Width::X8 } else { Width::X4 }, seconds_per_step: best }
}

/// Steps per round of [`fastest_lanes`].
pub const LANE_TRIAL_STEPS: u64 = 20;
