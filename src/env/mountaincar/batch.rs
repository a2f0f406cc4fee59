//! Mountain Car on N lanes at once: the same dynamics as [`step_state`](super::step_state), written
//! over a [`Lanes`] type, with the branches of the scalar step turned into masks and selects, and
//! per-lane auto-reset written once (gymnax style).
//!
//! The batch uses [`poly_cos_lanes`]: with [`CosKind::Poly`](super::CosKind::Poly) in the scalar
//! environment, every lane follows the scalar trajectory bit for bit (tested).
//!
//! ```
//! use ftql::env::{batch::BatchEnv, Params};
//! use ftql::simd::Width;
//! let mut env = BatchEnv::new(Params::default(), &[1, 2, 3]);
//! let steps = env.run_random(Width::X4, 500);
//! assert_eq!(steps, 1500); // 3 cars x 500 steps, padding lanes not counted
//! assert!(env.positions().iter().all(|p| (-1.2..=0.6).contains(p)));
//! ```

use super::Params;
use crate::env::cos::poly_cos_lanes;
use crate::rng::{RawXoshiro, lanes as rng_lanes};
use crate::simd::{Lanes, ULanes, Width};
use wide::{f64x4, f64x8};

/// Defines [`LaneParams`] from one list of `field = value of p`, so the struct, its constructor
/// and its per-lane setter cannot disagree on a field.
macro_rules! lane_params {
    (|$p:ident| $($(#[$doc:meta])* $field:ident = $value:expr),* $(,)?) => {
        /// [`Params`] splatted once into lanes, outside the hot loop.
        #[derive(Clone, Copy)]
        pub struct LaneParams<V> {
            $($(#[$doc])* pub $field: V,)*
        }

        impl<V: Lanes> LaneParams<V> {
            pub fn new($p: &Params) -> Self {
                LaneParams { $($field: V::splat($value),)* }
            }

            /// Set lane `i` to `p`, the other lanes keep theirs (a shift reaches lanes one by
            /// one).
            pub fn set_lane(&mut self, i: usize, $p: &Params) {
                $(self.$field.lanes_mut()[i] = $value;)*
            }
        }
    };
}

lane_params! { |p|
    force = p.force,
    neg_gravity = -p.gravity,
    min_position = p.min_position,
    max_position = p.max_position,
    max_speed = p.max_speed,
    neg_max_speed = -p.max_speed,
    goal_position = p.goal_position,
    goal_velocity = p.goal_velocity,
    max_steps = p.max_steps as f64,
    step_reward = p.step_reward,
    goal_reward = p.goal_reward,
    /// SPEC §8 noise levels, per lane (a shift during training may change them lane by lane).
    action_noise = p.noise.action,
    velocity_noise = p.noise.velocity,
    obs_noise_position = p.noise.obs_position,
    obs_noise_velocity = p.noise.obs_velocity,
}

/// One physics step on N lanes; `push` is `action - 1` per lane. Same operations, same order as the
/// scalar `step_state` (whose `clamp` is `if x < lo {lo}; if x > hi {hi}`).
#[inline(always)]
pub fn step_lanes<V: Lanes>(p: &LaneParams<V>, pos: V, vel: V, push: V) -> (V, V) {
    step_lanes_disturbed(p, pos, vel, push, None)
}

/// [`step_lanes`] with SPEC §8's dynamics noise: `Some((dv, on))` adds `dv` to the velocity of the
/// lanes in mask `on`, after its update and before its clamp (as
/// [`step_disturbed`](super::step_disturbed)).
#[inline(always)]
pub fn step_lanes_disturbed<V: Lanes>(
    p: &LaneParams<V>,
    pos: V,
    vel: V,
    push: V,
    dv: Option<(V, V)>,
) -> (V, V) {
    let mut v = vel + (push * p.force + poly_cos_lanes(V::splat(3.0) * pos) * p.neg_gravity);
    if let Some((d, on)) = dv {
        v = V::select(on, v + d, v);
    }
    v = V::select(v.lt(p.neg_max_speed), p.neg_max_speed, v);
    v = V::select(v.gt(p.max_speed), p.max_speed, v);
    let mut x = pos + v;
    x = V::select(x.lt(p.min_position), p.min_position, x);
    x = V::select(x.gt(p.max_position), p.max_position, x);
    let at_wall = x.eq(p.min_position) & v.lt(V::splat(0.0));
    v = V::select(at_wall, V::splat(0.0), v);
    (x, v)
}

/// `(terminated, truncated)` masks after a step; `steps` counts the steps of the episode so far.
#[inline(always)]
pub fn episode_end<V: Lanes>(p: &LaneParams<V>, pos: V, vel: V, steps: V) -> (V, V) {
    let terminated = pos.ge(p.goal_position) & vel.ge(p.goal_velocity);
    let truncated = !terminated & steps.ge(p.max_steps);
    (terminated, truncated)
}

/// Start positions from one uniform draw per lane, as [`Params::start_position`].
#[inline(always)]
pub fn start_positions<V: Lanes>(p: &Params, u: V) -> V {
    V::splat(p.start_low) + V::splat(p.start_high - p.start_low) * u
}

/// A batch of independent cars driven by random actions, each with its own Xoshiro256++ stream
/// (seeded as SPEC §5), auto-resetting when its episode ends. This is the workload the throughput
/// anchors (Gymnasium, envpool, gymnax, numpy) measure.
pub struct BatchEnv {
    params: Params,
    /// Real cars; the arrays are padded to a multiple of 8 lanes.
    cars: usize,
    pos: Vec<f64>,
    vel: Vec<f64>,
    steps: Vec<f64>,
    rng: [Vec<u64>; 4],
    episodes: u64,
}

impl BatchEnv {
    /// One car per seed; each draws its start position from its stream.
    pub fn new(params: Params, seeds: &[u64]) -> Self {
        let padded = seeds.len().div_ceil(8) * 8;
        let mut env = BatchEnv {
            params,
            cars: seeds.len(),
            pos: vec![-0.5; padded],
            vel: vec![0.0; padded],
            steps: vec![0.0; padded],
            rng: std::array::from_fn(|_| vec![0; padded]),
            episodes: 0,
        };
        for i in 0..padded {
            // Padding lanes run a stream too (their cars are never counted or reported).
            let mut r =
                RawXoshiro::seed_from_u64(seeds.get(i).copied().unwrap_or(u64::MAX - i as u64));
            env.pos[i] = params.start_position(r.next_f64());
            for w in 0..4 {
                env.rng[w][i] = r.s[w];
            }
        }
        env
    }

    pub fn positions(&self) -> &[f64] {
        &self.pos[..self.cars]
    }

    pub fn velocities(&self) -> &[f64] {
        &self.vel[..self.cars]
    }

    /// Episodes finished so far, over every lane including padding.
    pub fn episodes(&self) -> u64 {
        self.episodes
    }

    /// Step every car `ticks` times with random actions; returns the car-steps taken by real cars.
    pub fn run_random(&mut self, width: Width, ticks: usize) -> u64 {
        match width {
            Width::X4 => self.run_random_lanes::<f64x4>(ticks),
            Width::X8 => self.run_random_lanes::<f64x8>(ticks),
        }
    }

    fn run_random_lanes<V: Lanes>(&mut self, ticks: usize) -> u64 {
        // Each tick is one long dependent chain (position -> cos -> velocity -> position), so a
        // single vector of cars is latency-bound. K independent vectors stepped side by side give
        // the out-of-order core K chains to overlap (K = INTERLEAVE, chosen by measurement).
        let mut c = 0;
        let n = V::N;
        while c + INTERLEAVE * n <= self.pos.len() {
            self.run_group::<V, INTERLEAVE>(c, ticks);
            c += INTERLEAVE * n;
        }
        while c < self.pos.len() {
            self.run_group::<V, 1>(c, ticks);
            c += n;
        }
        (ticks * self.cars) as u64
    }

    #[inline(always)]
    fn run_group<V: Lanes, const K: usize>(&mut self, c: usize, ticks: usize) {
        let p = LaneParams::<V>::new(&self.params);
        let n = V::N;
        let mut pos: [V; K] = std::array::from_fn(|k| V::load(&self.pos[c + k * n..]));
        let mut vel: [V; K] = std::array::from_fn(|k| V::load(&self.vel[c + k * n..]));
        let mut steps: [V; K] = std::array::from_fn(|k| V::load(&self.steps[c + k * n..]));
        let mut st: [[V::U; 4]; K] =
            std::array::from_fn(|k| std::array::from_fn(|w| V::U::load(&self.rng[w][c + k * n..])));
        let mut episodes = 0u64;
        for _ in 0..ticks {
            for k in 0..K {
                let (x, next) = rng_lanes::next(st[k]);
                st[k] = next;
                let action = (V::splat(3.0) * rng_lanes::to_unit::<V>(x)).floor();
                let (x2, v2) = step_lanes(&p, pos[k], vel[k], action - V::splat(1.0));
                steps[k] = steps[k] + V::splat(1.0);
                let (term, trunc) = episode_end(&p, x2, v2, steps[k]);
                let done = term | trunc;
                pos[k] = x2;
                vel[k] = v2;
                if done.any() {
                    episodes += done.bitmask().count_ones() as u64;
                    let (x, next) = rng_lanes::next(st[k]);
                    for (s, nx) in st[k].iter_mut().zip(next) {
                        *s = V::U::select_by(done, nx, *s);
                    }
                    pos[k] = V::select(
                        done,
                        start_positions(&self.params, rng_lanes::to_unit::<V>(x)),
                        pos[k],
                    );
                    vel[k] = V::select(done, V::splat(0.0), vel[k]);
                    steps[k] = V::select(done, V::splat(0.0), steps[k]);
                }
            }
        }
        for k in 0..K {
            let o = c + k * n;
            pos[k].store(&mut self.pos[o..]);
            vel[k].store(&mut self.vel[o..]);
            steps[k].store(&mut self.steps[o..]);
            for (w, v) in st[k].iter().enumerate() {
                v.store(&mut self.rng[w][o..]);
            }
        }
        self.episodes += episodes;
    }
}

/// Independent lane vectors stepped side by side in the batch environment.
pub const INTERLEAVE: usize = 4;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{Action, CosKind, MountainCar};
    use crate::rng::Stream;

    /// Every lane against the scalar environment with the same stream, random actions and resets.
    fn matches_scalar(width: Width, cars: usize, ticks: usize) {
        let params = Params {
            cos: CosKind::Poly,
            ..Params::default()
        };
        let seeds: Vec<u64> = (0..cars as u64).map(|i| 7 * i + 3).collect();
        let mut batch = BatchEnv::new(params, &seeds);
        // Run in two calls to check that state round-trips through memory.
        batch.run_random(width, ticks / 2);
        batch.run_random(width, ticks - ticks / 2);
        let mut bad = 0;
        for (i, &seed) in seeds.iter().enumerate() {
            let mut s = Stream::new(seed);
            let mut env = MountainCar::new(params);
            env.reset(s.next_f64());
            for _ in 0..ticks {
                let out = env.step(Action::from_index(s.action()).unwrap());
                if out.terminated || out.truncated {
                    env.reset(s.next_f64());
                }
            }
            let st = env.state();
            if st.position.to_bits() != batch.positions()[i].to_bits()
                || st.velocity.to_bits() != batch.velocities()[i].to_bits()
            {
                bad += 1;
            }
        }
        assert_eq!(bad, 0);
    }

    #[test]
    fn batch_env_equals_scalar_lane_by_lane() {
        matches_scalar(Width::X4, 13, 1500);
        matches_scalar(Width::X8, 13, 1500);
        matches_scalar(Width::X8, 3, 700);
    }
}
