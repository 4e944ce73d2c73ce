//! The contact horizons of the candidate list (`granula_kernels::horizon`): each particle's
//! travel since the last build in a frame moving at its velocity then, and each listed
//! candidate's horizon, so that the force stage evaluates only the candidates that can touch.

use granula_kernels::horizon;
use granula_kernels::particles::Particles;
use granula_kernels::vec3::Vec3;

/// What the horizon test of a force evaluation needs besides the list: every particle's
/// travel `u_k` and frame velocity since the last build, and every listed candidate's frame
/// speed and horizon.
#[derive(Clone, Debug, Default)]
pub(crate) struct Horizons {
    /// Frame velocity of each slot, the one its travel is measured in: its velocity at the
    /// last build, m/s, in three columns.
    pub(crate) frames: [Vec<f64>; 3],
    /// Travel `u_k` of each slot since the last build, m.
    pub(crate) travel: Vec<f64>,
    /// Steps since the last build: the frames' time is `horizon::frame_time` of it.
    pub(crate) steps_since_build: u64,
    /// Frame speed `|f_i − f_j|` (rounded up, and up again to f32: `horizon::stored_speed`)
    /// of each listed candidate, m/s.
    pub(crate) frame_speeds: Vec<f32>,
    /// Horizon of each listed candidate, m, rounded down to f32 (`horizon::stored_horizon`).
    pub(crate) horizons: Vec<f32>,
}

/// The frame speeds of the list's candidates and the frames' time since the build.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Frames<'a> {
    /// Frame speed of every listed candidate (list indices).
    pub(crate) speeds: &'a [f32],
    /// Time since the build, s (`horizon::frame_time`).
    pub(crate) time: f64,
}

impl Horizons {
    /// Restarts the travels at a build, in frames moving at each particle's velocity now,
    /// and every candidate `(first[k], second[k])`'s horizon from its gap now. A pair apart
    /// now (a finite horizon) is skipped until it can touch, so its spring is set to what
    /// the law gives a pair apart: zero. It may still hold the spring of the last evaluation
    /// if it parted in the drift just before this build.
    pub(crate) fn restart(&mut self, p: &Particles, first: &[u32], second: &[u32], springs: &mut [Vec3]) {
        self.travel.clear();
        self.travel.resize(p.len(), 0.0);
        for (frame, v) in self.frames.iter_mut().zip([&p.vx, &p.vy, &p.vz]) {
            frame.clear();
            frame.extend_from_slice(v);
        }
        self.steps_since_build = 0;
        self.set_frame_speeds(first, second);
        self.horizons.clear();
        self.horizons.extend(first.iter().zip(second).map(|(&i, &j)| horizon::stored_horizon(pair_horizon(p, i, j, 0.0))));
        // A stored horizon is −∞ exactly where the horizon is `ALWAYS`.
        for (spring, &h) in springs.iter_mut().zip(&self.horizons) {
            if h != f32::NEG_INFINITY {
                *spring = [0.0; 3];
            }
        }
    }

    /// [`horizon::frame_speed`] of every candidate `(first[k], second[k])` with the frame
    /// velocities, into the frame speeds.
    pub(crate) fn set_frame_speeds(&mut self, first: &[u32], second: &[u32]) {
        let [fx, fy, fz] = &self.frames;
        let frame = |k: u32| [fx[k as usize], fy[k as usize], fz[k as usize]];
        self.frame_speeds.clear();
        // lemma set_frame_speeds: begin
        self.frame_speeds.extend(first.iter().zip(second).map(|(&i, &j)| horizon::stored_speed(horizon::frame_speed(frame(i), frame(j)))));
        // lemma set_frame_speeds: end
    }

    /// The frame speeds and the frames' time `steps_since_build` steps of `dt` after the build.
    pub(crate) fn frames(&self, dt: f64) -> Frames<'_> {
        Frames { speeds: &self.frame_speeds, time: horizon::frame_time(self.steps_since_build, dt) }
    }
}

/// Where a force evaluation writes the awake candidates' new horizons back: the list's
/// horizons from list index `list_start` on, with what [`write_back`] needs to find them.
#[derive(Debug)]
pub(crate) struct HorizonUpdate<'a> {
    /// The horizons of the list entries from `list_start` on.
    pub(crate) horizons: &'a mut [f32],
    /// The particles' travels since the build.
    pub(crate) travel: &'a [f64],
    /// The candidates' frame speeds and the frames' time.
    pub(crate) frames: Frames<'a>,
}

/// The horizons of the awake candidates `awake` (list indices; their entries, from `first`,
/// `second`, `in_contact`) written back into `update`'s horizons from list index
/// `list_start` on: a pair found apart gets its new horizon. A contact keeps the horizon it
/// woke by (or [`horizon::ALWAYS`]): reaches only grow until the next build, so it stays
/// awake.
pub(crate) fn write_back(awake: &[u32], list_start: usize, first: &[u32], second: &[u32], in_contact: &[bool], p: &Particles, update: HorizonUpdate<'_>) {
    let HorizonUpdate { horizons, travel, frames } = update;
    for (q, &k) in awake.iter().enumerate() {
        if !in_contact[q] {
            let (i, j) = (first[q], second[q]);
            let reach = horizon::reach(travel[i as usize], travel[j as usize], f64::from(frames.speeds[k as usize]), frames.time);
            // lemma write_back_horizon: begin
            horizons[k as usize - list_start] = horizon::stored_horizon(pair_horizon(p, i, j, reach));
            // lemma write_back_horizon: end
        }
    }
}

/// [`horizon::horizon`] of the pair of slots `(i, j)` at the current positions, with its
/// reach `reach`.
#[inline]
fn pair_horizon(p: &Particles, i: u32, j: u32, reach: f64) -> f64 {
    let (i, j) = (i as usize, j as usize);
    let (rx, ry, rz) = (p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]);
    horizon::horizon(rx * rx + ry * ry + rz * rz, p.radius[i] + p.radius[j], reach)
}
