//! The batch learner: one independent learner (seed) per SIMD lane, Algorithm 1 or 2 with every
//! option, bit-identical lane by lane to [`scalar::run`](super::scalar::run) with the same cos.
//!
//! Layout: struct of arrays. Each lane has a car (position, velocity, step counter), a return, an
//! epsilon threshold, a Xoshiro256++ state (four u64 arrays), a current state index and its own Q
//! table in one flat `Vec<f64>`. One *tick* steps every lane once:
//!
//! 1. draw `u` for all lanes (vectorised streams); explorers draw again, masked;
//! 2. gather `Q[s, .]` per lane, argmax and the epsilon-greedy action by selects;
//! 3. step the cars ([`step_lanes`]), end-of-episode masks;
//! 4. discretise, gather `Q[s', .]`, the Bellman target by selects; store `Q[s, a]` per lane;
//! 5. lanes whose episode ended run the per-episode logic (finite-time check and correction, the
//!    epsilon schedule, metrics, reset) in scalar code shared with the reference engine.
//!
//! Lanes never interact, so a *group* of `K x N` lanes is run to completion before the next group
//! starts: its state stays in L1/L2, and the K chunks of N lanes stepped one after the other in a
//! tick give the out-of-order core independent dependency chains to overlap. Results therefore do not
//! depend on group size, lane width or thread count (tested).
//!
//! ```
//! use ftql::engine::{batch, scalar};
//! use ftql::env::CosKind;
//! use ftql::learn::LearnerConfig;
//! use ftql::simd::Width;
//! let cfg = LearnerConfig { episodes: 100, cos: CosKind::Poly, ..LearnerConfig::default() };
//! let lanes = batch::run(&cfg, &[5, 6, 7], Width::X4);
//! for out in &lanes {
//!     assert_eq!(out.returns(), scalar::run(&cfg, out.seed).returns());
//! }
//! ```

use super::{EpisodeRecord, RunOutput};
use crate::env::batch::{LaneParams, episode_end, step_lanes};
use crate::env::{CosKind, Params};
use crate::learn::{self, LearnerConfig, N_ACTIONS, QTable, Target, ftql::FtState};
use crate::metrics::{WindowMetrics, is_success};
use crate::rng::{RawXoshiro, lanes as rng_lanes};
use crate::simd::{Lanes, ULanes, Width};
use std::time::Instant;
use wide::{f64x4, f64x8};

/// Chunks of N lanes per group (see the module docs), chosen by measurement.
pub const GROUP_CHUNKS: usize = 4;

/// Train one learner per seed on the batch engine. The config must use [`CosKind::Poly`] (lanes
/// cannot call libm) and must have been validated. Results are in seed order.
pub fn run(cfg: &LearnerConfig, seeds: &[u64], width: Width) -> Vec<RunOutput> {
    assert_eq!(
        cfg.cos,
        CosKind::Poly,
        "the batch engine computes cos with the shared polynomial"
    );
    match width {
        Width::X4 => run_lanes::<f64x4>(cfg, seeds),
        Width::X8 => run_lanes::<f64x8>(cfg, seeds),
    }
}

/// Lanes per group for a width.
pub fn group_lanes(width: Width) -> usize {
    GROUP_CHUNKS * width.lanes()
}

fn run_lanes<V: Lanes>(cfg: &LearnerConfig, seeds: &[u64]) -> Vec<RunOutput> {
    let g = GROUP_CHUNKS * V::N;
    let mut out = Vec::with_capacity(seeds.len());
    for group in seeds.chunks(g) {
        out.extend(Group::<V>::new(cfg, group).run());
    }
    out
}

/// Per-lane bookkeeping that only changes at episode ends.
struct Lane {
    seed: u64,
    records: Vec<EpisodeRecord>,
    ft: FtState,
    epsilon: f64,
    total_steps: u64,
    first: Option<(u64, u64)>,
    /// The episode's (state, action) pairs: all of them for `target = episode`, else the last.
    visited: Vec<(u32, u8)>,
}

struct Group<'a, V: Lanes> {
    cfg: &'a LearnerConfig,
    params: LaneParams<V>,
    env: Params,
    stride: usize,
    pos: Vec<f64>,
    vel: Vec<f64>,
    steps: Vec<f64>,
    ret: Vec<f64>,
    /// `1 - epsilon`: a lane is greedy when `u < thr`.
    thr: Vec<f64>,
    state: Vec<u32>,
    rng: [Vec<u64>; 4],
    q: Vec<f64>,
    /// Bit i of chunk c: lane `c N + i` is still learning.
    active: Vec<u32>,
    lanes: Vec<Lane>,
    keep_all_visits: bool,
}

impl<'a, V: Lanes> Group<'a, V> {
    fn new(cfg: &'a LearnerConfig, seeds: &[u64]) -> Self {
        let n = V::N;
        let padded = seeds.len().div_ceil(n) * n;
        let stride = cfg.grid.states() * N_ACTIONS;
        let env = cfg.env_params();
        let mut g = Group {
            cfg,
            params: LaneParams::new(&env),
            env,
            stride,
            pos: vec![-0.5; padded],
            vel: vec![0.0; padded],
            steps: vec![0.0; padded],
            ret: vec![0.0; padded],
            thr: vec![1.0 - cfg.epsilon; padded],
            state: vec![0; padded],
            rng: std::array::from_fn(|_| vec![0; padded]),
            q: vec![0.0; padded * stride],
            active: vec![0; padded / n],
            lanes: Vec::with_capacity(seeds.len()),
            keep_all_visits: cfg.finite_time.is_some_and(|f| f.target == Target::Episode),
        };
        for (j, &seed) in seeds.iter().enumerate() {
            // SPEC §5 draw order: Q initialisation, then the first start position.
            let mut r = RawXoshiro::seed_from_u64(seed);
            let init = learn::initial_values(cfg.grid.states(), cfg.q_init, || r.next_f64());
            g.q[j * stride..(j + 1) * stride].copy_from_slice(&init);
            g.pos[j] = env.start_position(r.next_f64());
            g.state[j] = cfg.grid.state_index([g.pos[j] as f32, 0.0]) as u32;
            for w in 0..4 {
                g.rng[w][j] = r.s[w];
            }
            g.active[j / n] |= 1 << (j % n);
            g.lanes.push(Lane {
                seed,
                records: Vec::with_capacity(cfg.episodes as usize),
                ft: FtState::default(),
                epsilon: cfg.epsilon,
                total_steps: 0,
                first: None,
                visited: Vec::with_capacity(env.max_steps as usize),
            });
        }
        g
    }

    fn run(mut self) -> Vec<RunOutput> {
        let start = Instant::now();
        let chunks = self.active.len();
        while self.active.iter().any(|&a| a != 0) {
            for c in 0..chunks {
                if self.active[c] != 0 {
                    self.tick(c, &start);
                }
            }
        }
        let wall_ns = start.elapsed().as_nanos() as u64;
        let stride = self.stride;
        let window = self.cfg.window;
        let q = std::mem::take(&mut self.q);
        self.lanes
            .into_iter()
            .enumerate()
            .map(|(j, lane)| {
                let returns: Vec<f64> = lane.records.iter().map(|r| r.ret).collect();
                RunOutput {
                    seed: lane.seed,
                    metrics: WindowMetrics::from_returns(&returns, window),
                    episodes: lane.records,
                    steps_to_first_success: lane.first.map(|f| f.0),
                    wall_ns_to_first_success: lane.first.map(|f| f.1),
                    total_steps: lane.total_steps,
                    wall_ns,
                    q: QTable::from_values(q[j * stride..(j + 1) * stride].to_vec()),
                }
            })
            .collect()
    }

    /// One step of the N lanes of chunk `c`.
    #[inline(always)]
    fn tick(&mut self, c: usize, start: &Instant) {
        let n = V::N;
        let o = c * n;
        let cfg = self.cfg;
        let p = &self.params;
        let s = V::splat;
        let active = self.active[c];

        // 1. epsilon test, and a second draw for the explorers only.
        let st: [V::U; 4] = std::array::from_fn(|w| V::U::load(&self.rng[w][o..]));
        let (x, mut st) = rng_lanes::next(st);
        let greedy = rng_lanes::to_unit::<V>(x).lt(V::load(&self.thr[o..]));
        let explore = !greedy;
        let a_rand = if explore.bitmask() & active != 0 {
            let (x2, st2) = rng_lanes::next(st);
            for (w, w2) in st.iter_mut().zip(st2) {
                *w = V::U::select_by(explore, w2, *w);
            }
            (s(3.0) * rng_lanes::to_unit::<V>(x2)).floor()
        } else {
            s(0.0)
        };
        for (w, v) in st.iter().enumerate() {
            v.store(&mut self.rng[w][o..]);
        }

        // 2. greedy action from Q[s, .] (argmax, ties to the lowest action).
        let mut base = [0usize; 16];
        let (mut g0, mut g1, mut g2) = ([0.0; 16], [0.0; 16], [0.0; 16]);
        for i in 0..n {
            let b = (o + i) * self.stride + self.state[o + i] as usize * N_ACTIONS;
            base[i] = b;
            g0[i] = self.q[b];
            g1[i] = self.q[b + 1];
            g2[i] = self.q[b + 2];
        }
        let (q0, q1, q2) = (V::load(&g0), V::load(&g1), V::load(&g2));
        let m01 = q1.gt(q0);
        let best01 = V::select(m01, q1, q0);
        let m2 = q2.gt(best01);
        let a_greedy = V::select(m2, s(2.0), V::select(m01, s(1.0), s(0.0)));
        let a = V::select(greedy, a_greedy, a_rand);
        let q_sa = V::select(a.eq(s(0.0)), q0, V::select(a.eq(s(1.0)), q1, q2));

        // 3. the cars.
        let (pos, vel) = step_lanes(
            p,
            V::load(&self.pos[o..]),
            V::load(&self.vel[o..]),
            a - s(1.0),
        );
        let steps = V::load(&self.steps[o..]) + s(1.0);
        let (term, trunc) = episode_end(p, pos, vel, steps);
        let reward = V::select(term, p.goal_reward, p.step_reward);
        pos.store(&mut self.pos[o..]);
        vel.store(&mut self.vel[o..]);
        steps.store(&mut self.steps[o..]);
        let ret = V::load(&self.ret[o..]) + reward;
        ret.store(&mut self.ret[o..]);

        // 4. Bellman target from Q[s', .].
        let mut s2 = [0u32; 16];
        let (mut n0, mut n1, mut n2) = ([0.0; 16], [0.0; 16], [0.0; 16]);
        for i in 0..n {
            let obs = [self.pos[o + i] as f32, self.vel[o + i] as f32];
            let sn = cfg.grid.state_index(obs);
            s2[i] = sn as u32;
            let b = (o + i) * self.stride + sn * N_ACTIONS;
            n0[i] = self.q[b];
            n1[i] = self.q[b + 1];
            n2[i] = self.q[b + 2];
        }
        let (r0, r1, r2) = (V::load(&n0), V::load(&n1), V::load(&n2));
        let m = V::select(r1.gt(r0), r1, r0);
        let max_next = V::select(r2.gt(m), r2, m);
        let td = q_sa + s(cfg.alpha) * ((reward + s(cfg.gamma) * max_next) - q_sa);
        let new_q = V::select(term, reward, td);

        let mut new_arr = [0.0; 16];
        let mut a_arr = [0.0; 16];
        new_q.store(&mut new_arr);
        a.store(&mut a_arr);
        let mut bits = active;
        while bits != 0 {
            let i = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let ai = a_arr[i] as usize;
            self.q[base[i] + ai] = new_arr[i];
            let pair = (self.state[o + i], ai as u8);
            let lane = &mut self.lanes[o + i];
            if self.keep_all_visits {
                lane.visited.push(pair);
            } else {
                lane.visited.clear();
                lane.visited.push(pair);
            }
            self.state[o + i] = s2[i];
        }

        // 5. episode ends.
        let mut ended = (term | trunc).bitmask() & active;
        while ended != 0 {
            let i = ended.trailing_zeros() as usize;
            ended &= ended - 1;
            self.end_episode(o + i, start);
        }
    }

    /// The per-episode logic of one lane: the same calls, in the same order, as the scalar runner.
    #[cold]
    fn end_episode(&mut self, j: usize, start: &Instant) {
        let cfg = self.cfg;
        let n = V::N;
        let steps = self.steps[j] as u32;
        let ret = self.ret[j];
        let stride = self.stride;
        let lane = &mut self.lanes[j];
        lane.total_steps += steps as u64;
        let mut ft_fired = false;
        if let Some(ft) = &cfg.finite_time {
            if let Some(c) = lane.ft.end_episode(ft, ret, steps) {
                learn::ftql::apply(&mut self.q[j * stride..(j + 1) * stride], &c, &lane.visited);
                ft_fired = true;
            }
        }
        if lane.first.is_none() && is_success(ret) {
            lane.first = Some((lane.total_steps, start.elapsed().as_nanos() as u64));
        }
        lane.records.push(EpisodeRecord {
            episode: lane.records.len() as u32 + 1,
            ret,
            steps,
            epsilon: lane.epsilon,
            ft_fired,
            r_ref: lane.ft.r_ref,
        });
        lane.epsilon = learn::next_epsilon(lane.epsilon, cfg);
        lane.visited.clear();
        if lane.records.len() as u32 == cfg.episodes {
            self.active[j / n] &= !(1 << (j % n));
            return;
        }
        // Reset: one draw from the lane's stream for the start position.
        let mut r = RawXoshiro {
            s: std::array::from_fn(|w| self.rng[w][j]),
        };
        self.pos[j] = self.env.start_position(r.next_f64());
        for w in 0..4 {
            self.rng[w][j] = r.s[w];
        }
        self.vel[j] = 0.0;
        self.steps[j] = 0.0;
        self.ret[j] = 0.0;
        self.thr[j] = 1.0 - lane.epsilon;
        self.state[j] = cfg.grid.state_index([self.pos[j] as f32, 0.0]) as u32;
    }
}
