//! Any environment on N lanes, driven by random actions: the workload the throughput anchors
//! (Gymnasium's vector envs, envpool, gymnax) measure, for every [`Environment`].
//!
//! One car per seed, each with its own Xoshiro256++ stream (docs#random-streams): per step one draw for the
//! action `floor(n_actions * u)`, then the dynamics-noise draw when the environment has one on;
//! when an episode ends (terminated, or the time limit), docs#cartpole-and-acrobot's reset draws, in state order.
//! The step is the environment's lane step ([`LaneEnv::step_lanes`]), the reset its lane
//! reset ([`LaneEnv::reset_lanes`]), masked to the lanes that finished. The scalar oracle is
//! [`random_scalar`]; every lane equals it bit for bit with the polynomial trigonometry (tested
//! for every environment, both widths).
//!
//! ```
//! use ftql::env::{batch_env::BatchEnv, cartpole::CartPole, with_trig, CosKind};
//! use ftql::simd::Width;
//! let mut env = BatchEnv::new(with_trig(CartPole::default(), CosKind::Poly), &[1, 2, 3]);
//! assert_eq!(env.run_random(Width::X4, 100), 300); // padding lanes not counted
//! assert!(env.episodes() > 0); // random pushes drop the pole within ~20 steps
//! ```

use super::spec::{Environment, LaneEnv, Vector};
use crate::rng::{RawXoshiro, lanes as rng_lanes, unit_to_index};
use crate::simd::{Lanes, ULanes, Width};
use wide::{f64x4, f64x8};

/// Lane vectors the batch env may step side by side ([`BatchEnv::run_random_interleaved`]).
pub const INTERLEAVES: [usize; 3] = [1, 2, 4];

/// The default number of lane vectors stepped side by side, per register file. One step is a long
/// dependency chain, and K independent chains give the out-of-order core work to overlap, until
/// their state no longer fits the vector registers and spills. Measured per level
/// (results/zen3/interleave.md, interleave-portable.md): with AVX-512's 32 registers four f64x8
/// chains fit (Mountain Car's best on the Intel machine); with AVX2's 16 ymm, a f64x8 value is
/// two registers and two chains are best; in the portable build it is four xmm registers, every
/// chain spills anyway, and four are best again.
pub const INTERLEAVE: usize = if cfg!(target_feature = "avx2") && !cfg!(target_feature = "avx512f")
{
    2
} else {
    4
};

/// A batch of cars of environment `E`. See the module docs.
pub struct BatchEnv<E: LaneEnv> {
    env: E,
    cars: usize,
    /// `state[c][lane]`: one array per state component (struct of arrays), padded to 8 lanes.
    state: Vec<Vec<f64>>,
    steps: Vec<f64>,
    rng: [Vec<u64>; 4],
    episodes: u64,
}

impl<E: LaneEnv> BatchEnv<E> {
    /// One car per seed, each reset from its stream. The lanes compute the polynomial
    /// trigonometry whatever `env.settings().trig` says; the scalar oracle follows `env.settings().trig`.
    pub fn new(env: E, seeds: &[u64]) -> Self {
        let padded = seeds.len().div_ceil(8) * 8;
        let dim = E::SPEC.state_names.len();
        let mut b = BatchEnv {
            env,
            cars: seeds.len(),
            state: vec![vec![0.0; padded]; dim],
            steps: vec![0.0; padded],
            rng: std::array::from_fn(|_| vec![0; padded]),
            episodes: 0,
        };
        for i in 0..padded {
            // Padding lanes run a stream too (their cars are never counted or reported).
            let mut r =
                RawXoshiro::seed_from_u64(seeds.get(i).copied().unwrap_or(u64::MAX - i as u64));
            let s = env.reset(|| r.next_f64());
            for (c, v) in s.as_ref().iter().enumerate() {
                b.state[c][i] = *v;
            }
            for w in 0..4 {
                b.rng[w][i] = r.s[w];
            }
        }
        b
    }

    /// The state of car `i`.
    pub fn state(&self, i: usize) -> E::State {
        let mut s = E::State::splat(0.0);
        for (c, v) in s.as_mut().iter_mut().enumerate() {
            *v = self.state[c][i];
        }
        s
    }

    pub fn cars(&self) -> usize {
        self.cars
    }

    /// Episodes finished so far, over every lane including padding.
    pub fn episodes(&self) -> u64 {
        self.episodes
    }

    /// Step every car `ticks` times with random actions; returns the car-steps taken by real cars.
    pub fn run_random(&mut self, width: Width, ticks: usize) -> u64 {
        self.run_random_interleaved(width, ticks, INTERLEAVE)
    }

    /// [`run_random`](Self::run_random) with `interleave` lane vectors stepped side by side (one
    /// of [`INTERLEAVES`]); the states do not depend on it (tested), only the speed does.
    pub fn run_random_interleaved(&mut self, width: Width, ticks: usize, interleave: usize) -> u64 {
        match width {
            Width::X4 => self.run_lanes::<f64x4>(ticks, interleave),
            Width::X8 => self.run_lanes::<f64x8>(ticks, interleave),
        }
    }

    fn run_lanes<V: Lanes>(&mut self, ticks: usize, interleave: usize) -> u64 {
        // The dynamics-noise draw is compiled in only when it is on, so the plain kernel carries
        // no test for it (a runtime `Option` in the step cost ~7% of Mountain Car's steps/s).
        match (self.env.dynamics_noisy(), interleave) {
            (true, 1) => self.run_chunks::<V, 1, true>(ticks),
            (true, 2) => self.run_chunks::<V, 2, true>(ticks),
            (true, 4) => self.run_chunks::<V, 4, true>(ticks),
            (false, 1) => self.run_chunks::<V, 1, false>(ticks),
            (false, 2) => self.run_chunks::<V, 2, false>(ticks),
            (false, 4) => self.run_chunks::<V, 4, false>(ticks),
            (_, k) => panic!("interleave {k} is not one of {INTERLEAVES:?}"),
        }
    }

    fn run_chunks<V: Lanes, const K: usize, const NOISY: bool>(&mut self, ticks: usize) -> u64 {
        let n = V::N;
        let len = self.steps.len();
        let mut c = 0;
        while c + K * n <= len {
            self.run_group::<V, K, NOISY>(c, ticks);
            c += K * n;
        }
        while c < len {
            self.run_group::<V, 1, NOISY>(c, ticks);
            c += n;
        }
        (ticks * self.cars) as u64
    }

    #[inline(always)]
    fn run_group<V: Lanes, const K: usize, const NOISY: bool>(&mut self, c: usize, ticks: usize) {
        let p = self.env.lane_params::<V>();
        let n = V::N;
        let n_actions = V::splat(E::N_ACTIONS as f64);
        let max_steps = V::splat(self.env.settings().max_steps as f64);
        let mut st: [E::LaneState<V>; K] = std::array::from_fn(|k| {
            let mut s = E::LaneState::<V>::splat(V::splat(0.0));
            for (comp, v) in s.as_mut().iter_mut().enumerate() {
                *v = V::load(&self.state[comp][c + k * n..]);
            }
            s
        });
        let mut steps: [V; K] = std::array::from_fn(|k| V::load(&self.steps[c + k * n..]));
        let mut rng: [[V::U; 4]; K] =
            std::array::from_fn(|k| std::array::from_fn(|w| V::U::load(&self.rng[w][c + k * n..])));
        let mut episodes = 0u64;
        for _ in 0..ticks {
            for k in 0..K {
                let (x, next) = rng_lanes::next(rng[k]);
                rng[k] = next;
                let action = (n_actions * rng_lanes::to_unit::<V>(x)).floor();
                let dyn_u = NOISY.then(|| {
                    let (x, next) = rng_lanes::next(rng[k]);
                    rng[k] = next;
                    (
                        rng_lanes::to_unit::<V>(x),
                        V::from_bits(V::U::splat(u64::MAX)),
                    )
                });
                let term = E::step_lanes(&p, &mut st[k], action, dyn_u);
                steps[k] = steps[k] + V::splat(1.0);
                let done = term | steps[k].ge(max_steps);
                if done.any() {
                    episodes += done.bitmask().count_ones() as u64;
                    // The reset of every lane that finished, vectorised: each of its draws
                    // advances only those lanes' streams.
                    let fresh = self.env.reset_lanes(&mut || {
                        let (x, next) = rng_lanes::next(rng[k]);
                        for (s, nx) in rng[k].iter_mut().zip(next) {
                            *s = V::U::select_by(done, nx, *s);
                        }
                        rng_lanes::to_unit::<V>(x)
                    });
                    for (v, f) in st[k].as_mut().iter_mut().zip(fresh.as_ref()) {
                        *v = V::select(done, *f, *v);
                    }
                    steps[k] = V::select(done, V::splat(0.0), steps[k]);
                }
            }
        }
        for k in 0..K {
            let o = c + k * n;
            for (comp, v) in st[k].as_ref().iter().enumerate() {
                v.store(&mut self.state[comp][o..]);
            }
            steps[k].store(&mut self.steps[o..]);
            for (w, v) in rng[k].iter().enumerate() {
                v.store(&mut self.rng[w][o..]);
            }
        }
        self.episodes += episodes;
    }
}

/// The scalar oracle of [`BatchEnv`]: one car with `seed`, `ticks` random steps with the same
/// draws and resets; returns the final state and the episodes finished.
pub fn random_scalar<E: Environment>(env: &E, seed: u64, ticks: usize) -> (E::State, u64) {
    // As in the lanes, the dynamics-noise draw is compiled in only when it is on.
    if env.dynamics_noisy() {
        random_scalar_with::<E, true>(env, seed, ticks)
    } else {
        random_scalar_with::<E, false>(env, seed, ticks)
    }
}

// Out of line (it runs once per workload), so that callgrind can count the scalar env workload.
#[inline(never)]
fn random_scalar_with<E: Environment, const NOISY: bool>(
    env: &E,
    seed: u64,
    ticks: usize,
) -> (E::State, u64) {
    let mut r = RawXoshiro::seed_from_u64(seed);
    let mut s = env.reset(|| r.next_f64());
    let (mut steps, mut episodes) = (0u32, 0u64);
    let max_steps = env.settings().max_steps;
    for _ in 0..ticks {
        let a = unit_to_index(r.next_f64(), E::N_ACTIONS);
        let dyn_u = if NOISY { Some(r.next_f64()) } else { None };
        s = env.step(&s, a, dyn_u);
        steps += 1;
        if env.terminated(&s) || steps >= max_steps {
            episodes += 1;
            steps = 0;
            s = env.reset(|| r.next_f64());
        }
    }
    (s, episodes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{CosKind, EnvKind, Params};

    /// Every lane against the scalar oracle with the same stream: bit for bit, after many
    /// episodes, run in two calls (state round-trips through memory), at every interleave
    /// (`cars` must exceed four lane vectors for the widest to run at all).
    fn matches_scalar<E: LaneEnv>(env: E, width: Width, cars: usize, ticks: usize) {
        for k in INTERLEAVES {
            matches_scalar_interleaved(env, width, cars, ticks, k);
        }
    }

    fn matches_scalar_interleaved<E: LaneEnv>(
        env: E,
        width: Width,
        cars: usize,
        ticks: usize,
        interleave: usize,
    ) {
        assert!(
            cars > interleave * width.lanes(),
            "the interleaved groups must run"
        );
        let env = crate::env::with_trig(env, CosKind::Poly);
        let seeds: Vec<u64> = (0..cars as u64).map(|i| 7 * i + 3).collect();
        let mut batch = BatchEnv::new(env, &seeds);
        batch.run_random_interleaved(width, ticks / 2, interleave);
        batch.run_random_interleaved(width, ticks - ticks / 2, interleave);
        let mut bad = 0;
        let mut episodes = 0;
        for (i, &seed) in seeds.iter().enumerate() {
            let (s, e) = random_scalar(&env, seed, ticks);
            episodes += e;
            let got = batch.state(i);
            let same = s
                .as_ref()
                .iter()
                .zip(got.as_ref())
                .all(|(a, b)| a.to_bits() == b.to_bits());
            if !same {
                bad += 1;
                eprintln!("{} seed {seed}: scalar {s:?} lanes {got:?}", E::SPEC.name);
            }
        }
        assert_eq!(bad, 0, "{} {width:?} interleave {interleave}", E::SPEC.name);
        assert!(
            episodes > cars as u64,
            "{}: the test must cross resets",
            E::SPEC.name
        );
    }

    #[test]
    fn every_environment_lanes_equal_scalar() {
        for w in [Width::X4, Width::X8] {
            for &k in EnvKind::ALL {
                crate::with_env!(k, E => {
                    // CliffWalking has no time limit: a random walk rarely ends without one.
                    let mut e = E::default();
                    let mut s = e.settings();
                    s.max_steps = s.max_steps.min(500);
                    e.set_settings(s);
                    matches_scalar(e, w, 37, 1500)
                });
            }
        }
    }

    #[test]
    fn dynamics_noise_lanes_equal_scalar() {
        let mc = Params {
            velocity_noise: 0.001,
            ..Params::default()
        };
        let ac = crate::env::acrobot::Acrobot {
            torque_noise_max: 0.3,
            ..Default::default()
        };
        for w in [Width::X4, Width::X8] {
            matches_scalar(mc, w, 37, 900);
            matches_scalar(ac, w, 37, 1100);
        }
    }
}
