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
use crate::env::batch::{LaneParams, episode_end, step_lanes_disturbed};
use crate::env::{CosKind, Params, State};
use crate::learn::{self, LearnerConfig, N_ACTIONS, QTable, Target, ftql::FtState};
use crate::metrics::{AfterChange, WindowMetrics, is_success};
use crate::rng::{RawXoshiro, lanes as rng_lanes};
use crate::simd::{Lanes, ULanes, Width};
use std::time::Instant;
use wide::{f64x4, f64x8};

/// Default chunks of N lanes per group (see the module docs), chosen by measurement.
pub const GROUP_CHUNKS: usize = 4;

/// Train one learner per seed on the batch engine. The config must use [`CosKind::Poly`] (lanes
/// cannot call libm) and must have been validated. Results are in seed order.
pub fn run(cfg: &LearnerConfig, seeds: &[u64], width: Width) -> Vec<RunOutput> {
    run_grouped(cfg, seeds, width, GROUP_CHUNKS)
}

/// [`run`] with `group_chunks` chunks of lanes stepped together (results do not depend on it).
pub fn run_grouped(
    cfg: &LearnerConfig,
    seeds: &[u64],
    width: Width,
    group_chunks: usize,
) -> Vec<RunOutput> {
    assert_eq!(
        cfg.cos,
        CosKind::Poly,
        "the batch engine computes cos with the shared polynomial"
    );
    assert!(group_chunks > 0);
    match width {
        Width::X4 => run_lanes::<f64x4>(cfg, seeds, group_chunks),
        Width::X8 => run_lanes::<f64x8>(cfg, seeds, group_chunks),
    }
}

/// Lanes per group for a width.
pub fn group_lanes(width: Width) -> usize {
    GROUP_CHUNKS * width.lanes()
}

fn run_lanes<V: Lanes>(cfg: &LearnerConfig, seeds: &[u64], group_chunks: usize) -> Vec<RunOutput> {
    let g = group_chunks * V::N;
    let mut out = Vec::with_capacity(seeds.len());
    for group in seeds.chunks(g) {
        out.extend(Group::<V>::new(cfg, group).run());
    }
    out
}

/// A lane's reset from its stream (SPEC §5, §8): one draw for the start position, then the start
/// observation's noise draws. Returns the position and the observed state index (as f64).
fn episode_start(cfg: &LearnerConfig, env: &Params, r: &mut RawXoshiro) -> (f64, f64) {
    let position = env.start_position(r.next_f64());
    let obs = env.noise.observe(
        State {
            position,
            velocity: 0.0,
        },
        || r.next_f64(),
    );
    (position, cfg.grid.state_index(obs) as f64)
}

/// One masked draw: the lanes in `on` advance their streams and get `u` in [0, 1); the others keep
/// their state (their value is unused).
#[inline(always)]
fn draw<V: Lanes>(st: &mut [V::U; 4], on: V) -> V {
    let (x, next) = rng_lanes::next(*st);
    for (w, nx) in st.iter_mut().zip(next) {
        *w = V::U::select_by(on, nx, *w);
    }
    rng_lanes::to_unit::<V>(x)
}

/// Per-lane bookkeeping that only changes at episode ends.
struct Lane {
    seed: u64,
    records: Vec<EpisodeRecord>,
    ft: FtState,
    epsilon: f64,
    total_steps: u64,
    first: Option<(u64, u64)>,
    /// The episode's (state, action) pairs, for `target = episode` only.
    visited: Vec<(u32, u8)>,
}

/// The state of N lanes, one vector per quantity (an array-of-structs-of-arrays layout): a tick
/// copies one `Chunk` into registers and writes it back once, so the hot loop neither reloads
/// vector pointers nor bounds-checks a dozen slices.
#[derive(Clone, Copy)]
struct Chunk<V: Lanes> {
    pos: V,
    vel: V,
    /// Steps taken in the current episode.
    steps: V,
    ret: V,
    /// `1 - epsilon`: a lane is greedy when `u < thr`.
    thr: V,
    /// Current discrete state (an integer, kept as f64 so index arithmetic stays in lanes).
    state: V,
    /// Offset of each lane's Q table in the group's flat `q`, `lane * stride`, as f64.
    qbase: V,
    /// Flat index in `q` of the lane's last (state, action) pair.
    last: V,
    /// `Q[state, 0..3]`, carried from tick to tick: the row gathered for `s'` becomes the next
    /// tick's row (patched when `s' == s`), so a tick never gathers what it has just written.
    row: [V; 3],
    rng: [V::U; 4],
    /// Bit i: lane i is still learning.
    active: u32,
}

struct Group<'a, V: Lanes> {
    cfg: &'a LearnerConfig,
    /// The parameters every lane starts with.
    params: LaneParams<V>,
    /// With a shift during training, per chunk (the shift reaches each lane at its own tick);
    /// empty without one, so the default tick reads `params` as before (measured: indexing this
    /// in every tick cost ~3% of the batch learner's instructions).
    shifting: Vec<LaneParams<V>>,
    env: Params,
    /// The parameters after a shift (`env` again without one).
    shifted: Params,
    stride: usize,
    chunks: Vec<Chunk<V>>,
    q: Vec<f64>,
    lanes: Vec<Lane>,
    keep_all_visits: bool,
}

impl<'a, V: Lanes> Group<'a, V> {
    fn new(cfg: &'a LearnerConfig, seeds: &[u64]) -> Self {
        let n = V::N;
        let n_chunks = seeds.len().div_ceil(n);
        let stride = cfg.grid.states() * N_ACTIONS;
        let env = cfg.env_params();
        let blank = Chunk {
            pos: V::splat(-0.5),
            vel: V::splat(0.0),
            steps: V::splat(0.0),
            ret: V::splat(0.0),
            thr: V::splat(1.0 - cfg.epsilon),
            state: V::splat(0.0),
            qbase: V::splat(0.0),
            last: V::splat(0.0),
            row: [V::splat(0.0); 3],
            rng: [V::U::splat(0); 4],
            active: 0,
        };
        let mut g = Group {
            cfg,
            params: LaneParams::new(&env),
            shifting: if cfg.shift.is_some() {
                vec![LaneParams::new(&env); n_chunks]
            } else {
                Vec::new()
            },
            env,
            shifted: cfg.shifted_env_params(),
            stride,
            chunks: vec![blank; n_chunks],
            q: vec![0.0; n_chunks * n * stride],
            lanes: Vec::with_capacity(seeds.len()),
            keep_all_visits: cfg.finite_time.is_some_and(|f| f.target == Target::Episode),
        };
        for j in 0..n_chunks * n {
            let (c, i) = (j / n, j % n);
            g.chunks[c].qbase.lanes_mut()[i] = (j * stride) as f64;
            // Padding lanes keep a valid (all-zero) table so their gathers stay in bounds.
            g.chunks[c].last.lanes_mut()[i] = (j * stride) as f64;
        }
        for (j, &seed) in seeds.iter().enumerate() {
            let (c, i) = (j / n, j % n);
            // SPEC §5 draw order: Q initialisation, then the first start position (and its
            // observation noise, SPEC §8).
            let mut r = RawXoshiro::seed_from_u64(seed);
            let init = cfg.initial_q(|| r.next_f64());
            g.q[j * stride..(j + 1) * stride].copy_from_slice(&init);
            let (pos, state) = episode_start(cfg, &env, &mut r);
            let ch = &mut g.chunks[c];
            ch.pos.lanes_mut()[i] = pos;
            ch.state.lanes_mut()[i] = state;
            for w in 0..4 {
                ch.rng[w].lanes_mut()[i] = r.s[w];
            }
            ch.active |= 1 << i;
            g.load_row(j);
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
        // The noise draws are compiled in only when some noise is on, so the default path stays
        // exactly the code it was.
        match (self.cfg.noisy(), self.cfg.shift.is_some()) {
            (false, false) => self.ticks::<false, false>(&start),
            (false, true) => self.ticks::<false, true>(&start),
            (true, false) => self.ticks::<true, false>(&start),
            (true, true) => self.ticks::<true, true>(&start),
        }
        let wall_ns = start.elapsed().as_nanos() as u64;
        let stride = self.stride;
        let window = self.cfg.window;
        let q = std::mem::take(&mut self.q);
        let group_lanes = self.lanes.len() as u32;
        self.lanes
            .into_iter()
            .enumerate()
            .map(|(j, lane)| {
                let returns: Vec<f64> = lane.records.iter().map(|r| r.ret).collect();
                RunOutput {
                    seed: lane.seed,
                    metrics: WindowMetrics::from_returns(&returns, window),
                    after_change: self
                        .cfg
                        .change_at()
                        .map(|at| AfterChange::from_returns(&returns, window, at)),
                    episodes: lane.records,
                    steps_to_first_success: lane.first.map(|f| f.0),
                    wall_ns_to_first_success: lane.first.map(|f| f.1),
                    total_steps: lane.total_steps,
                    wall_ns,
                    group_lanes,
                    q: QTable::from_values(q[j * stride..(j + 1) * stride].to_vec()),
                }
            })
            .collect()
    }

    /// Every chunk, tick after tick, until every lane has finished.
    fn ticks<const NOISY: bool, const SHIFT: bool>(&mut self, start: &Instant) {
        while self.chunks.iter().any(|c| c.active != 0) {
            for c in 0..self.chunks.len() {
                if self.chunks[c].active != 0 {
                    self.tick::<NOISY, SHIFT>(c, start);
                }
            }
        }
    }

    /// One step of the N lanes of chunk `c`; `NOISY` adds SPEC §8's per-step draws, `SHIFT` reads
    /// the per-chunk parameters of a shift during training.
    #[inline(always)]
    fn tick<const NOISY: bool, const SHIFT: bool>(&mut self, c: usize, start: &Instant) {
        let cfg = self.cfg;
        let s = V::splat;
        // Fields are read and written in place: copying the whole chunk by value would go through
        // memcpy's narrower moves and stall store forwarding on every vector load after it.
        let Group {
            params,
            shifting,
            chunks,
            q,
            keep_all_visits,
            ..
        } = self;
        let p = if SHIFT { &shifting[c] } else { &*params };
        let k = &mut chunks[c];
        let active = k.active;

        // 1. epsilon test, and a second draw for the explorers only.
        let (x, mut st) = rng_lanes::next(k.rng);
        let greedy = rng_lanes::to_unit::<V>(x).lt(k.thr);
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

        // 2. epsilon-greedy action from the carried row Q[s, .] (argmax, ties to the lowest).
        let [q0, q1, q2] = k.row;
        let m01 = q1.gt(q0);
        let best01 = V::select(m01, q1, q0);
        let m2 = q2.gt(best01);
        let a_greedy = V::select(m2, s(2.0), V::select(m01, s(1.0), s(0.0)));
        let a = V::select(greedy, a_greedy, a_rand);
        let q_sa = V::select(a.eq(s(0.0)), q0, V::select(a.eq(s(1.0)), q1, q2));
        let state = k.state;
        let qbase = k.qbase;
        let sa = qbase + state * s(3.0) + a;

        // SPEC §8, in its order: the action-noise test, its pick where it fired, the velocity
        // disturbance; each lane draws only for the options that are on for it.
        let (push, dv) = if NOISY {
            let on = p.action_noise.gt(s(0.0));
            let fire = on & draw(&mut st, on).lt(p.action_noise);
            let pick = (s(3.0) * draw(&mut st, fire)).floor();
            let executed = V::select(fire, pick, a);
            let von = p.velocity_noise.gt(s(0.0));
            let d = p.velocity_noise * (s(2.0) * draw(&mut st, von) - s(1.0));
            (executed - s(1.0), Some((d, von)))
        } else {
            (a - s(1.0), None)
        };

        // 3. the cars.
        let (pos, vel) = step_lanes_disturbed(p, k.pos, k.vel, push, dv);
        let steps = k.steps + s(1.0);
        let (term, trunc) = episode_end(p, pos, vel, steps);
        let reward = V::select(term, p.goal_reward, p.step_reward);
        k.pos = pos;
        k.vel = vel;
        k.steps = steps;
        k.ret = k.ret + reward;

        // 4. Bellman target from Q[s', .] of the observed s', then Q[s, a] for the lanes still
        // learning. The observation noise draws come last (position, then velocity).
        let (obs_pos, obs_vel) = if NOISY {
            let pon = p.obs_noise_position.gt(s(0.0));
            let op = pos + p.obs_noise_position * (s(2.0) * draw(&mut st, pon) - s(1.0));
            let von = p.obs_noise_velocity.gt(s(0.0));
            let ov = vel + p.obs_noise_velocity * (s(2.0) * draw(&mut st, von) - s(1.0));
            (V::select(pon, op, pos), V::select(von, ov, vel))
        } else {
            (pos, vel)
        };
        k.rng = st;
        let state2 = cfg.grid.state_index_lanes(obs_pos, obs_vel);
        let j0 = (qbase + state2 * s(3.0)).to_index();
        let one = V::U::splat(1);
        let r0 = V::gather(q, j0);
        let r1 = V::gather(q, j0 + one);
        let r2 = V::gather(q, j0 + one + one);
        let m = V::select(r1.gt(r0), r1, r0);
        let max_next = V::select(r2.gt(m), r2, m);
        let td = q_sa + s(cfg.alpha) * ((reward + s(cfg.gamma) * max_next) - q_sa);
        let new_q = V::select(term, reward, td);
        V::scatter(q, sa.to_index(), new_q, active);
        let same = state2.eq(state);
        let patch = |kk: f64, r: V| V::select(same & a.eq(s(kk)), new_q, r);
        k.row = [patch(0.0, r0), patch(1.0, r1), patch(2.0, r2)];
        k.last = sa;
        k.state = state2;
        if *keep_all_visits {
            self.push_visits(c, state, a, active);
        }

        // 5. episode ends.
        let mut ended = (term | trunc).bitmask() & active;
        while ended != 0 {
            let i = ended.trailing_zeros() as usize;
            ended &= ended - 1;
            self.end_episode(c * V::N + i, start);
        }
    }

    /// Record every visited pair (only `target = episode` needs them).
    fn push_visits(&mut self, c: usize, state: V, a: V, active: u32) {
        let mut bits = active;
        while bits != 0 {
            let i = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            self.lanes[c * V::N + i]
                .visited
                .push((state.lane(i) as u32, a.lane(i) as u8));
        }
    }

    /// The per-episode logic of lane `j`: the same calls, in the same order, as the scalar runner.
    #[cold]
    fn end_episode(&mut self, j: usize, start: &Instant) {
        let cfg = self.cfg;
        let (c, i) = (j / V::N, j % V::N);
        let stride = self.stride;
        let ch = &mut self.chunks[c];
        let steps = ch.steps.lanes_mut()[i] as u32;
        let ret = ch.ret.lanes_mut()[i];
        let last = ch.last.lanes_mut()[i] as usize;
        let lane = &mut self.lanes[j];
        lane.total_steps += steps as u64;
        let mut ft_fired = false;
        if let Some(ft) = &cfg.finite_time
            && let Some(corr) = lane.ft.end_episode(ft, ret, steps)
        {
            let table = &mut self.q[j * stride..(j + 1) * stride];
            if self.keep_all_visits {
                learn::ftql::apply(table, &corr, &lane.visited);
            } else {
                let flat = last - j * stride;
                let pair = ((flat / N_ACTIONS) as u32, (flat % N_ACTIONS) as u8);
                learn::ftql::apply(table, &corr, &[pair]);
            }
            ft_fired = true;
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
        let ch = &mut self.chunks[c];
        let episode = lane.records.len() as u32;
        if episode == cfg.episodes {
            ch.active &= !(1 << i);
            return;
        }
        // SPEC §8: from episode E + 1 on, the shifted environment (this lane only).
        let shifted = cfg.shift.is_some_and(|sh| episode >= sh.at);
        if cfg.shift.is_some_and(|sh| episode == sh.at) {
            self.shifting[c].set_lane(i, &self.shifted);
        }
        let env = if shifted { &self.shifted } else { &self.env };
        let mut r = RawXoshiro {
            s: std::array::from_fn(|w| ch.rng[w].lanes_mut()[i]),
        };
        // A damaged policy, drawn after the episode's end logic and before the start draw.
        if let Some(p) = cfg.perturb.filter(|p| p.at == episode) {
            p.apply(&mut self.q[j * stride..(j + 1) * stride], || r.next_f64());
        }
        let (pos, state) = episode_start(cfg, env, &mut r);
        for w in 0..4 {
            ch.rng[w].lanes_mut()[i] = r.s[w];
        }
        ch.pos.lanes_mut()[i] = pos;
        ch.vel.lanes_mut()[i] = 0.0;
        ch.steps.lanes_mut()[i] = 0.0;
        ch.ret.lanes_mut()[i] = 0.0;
        ch.thr.lanes_mut()[i] = 1.0 - lane.epsilon;
        ch.state.lanes_mut()[i] = state;
        self.load_row(j);
    }

    /// Reload lane `j`'s carried row from its table (after a reset or a correction).
    fn load_row(&mut self, j: usize) {
        let (c, i) = (j / V::N, j % V::N);
        let ch = &mut self.chunks[c];
        let b = j * self.stride + ch.state.lanes_mut()[i] as usize * N_ACTIONS;
        for k in 0..N_ACTIONS {
            ch.row[k].lanes_mut()[i] = self.q[b + k];
        }
    }
}
