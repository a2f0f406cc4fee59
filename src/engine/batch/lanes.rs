//! A group of lanes run to completion (the module docs of [`super`]): the per-lane bookkeeping
//! ([`Lane`]) and the group's ticks and episode ends ([`Group`]).

use super::Plan;
use super::tick::{
    Chunk, Flight, INTERLEAVES, LaneTask, Probe, stage_act, stage_read, stage_step, stage_update,
};
use crate::engine::{EpisodeRecord, RunOutput};
use crate::env::{Environment, Vector, observe_noisy};
use crate::grid::Discretiser;
use crate::learn::tabular::exact;
use crate::learn::{self, LearnerConfig, QTable, TabularEnv, Target, ftql::FtState};
use crate::metrics::{AfterChange, WindowMetrics};
use crate::rng::RawXoshiro;
use crate::simd::{Lanes, ULanes};
use std::time::Instant;

/// A lane's reset from its stream (docs#random-streams, docs#perturbations): the reset draws, then the start observation's
/// noise draws. Returns the state and the observed state index (as f64).
pub(super) fn episode_start<E: Environment>(
    grid: &Discretiser,
    env: &E,
    r: &mut RawXoshiro,
) -> (E::State, f64) {
    let state = env.reset(&mut || r.next_f64());
    let obs = observe_noisy(env, &state, || r.next_f64());
    (state, grid.index(obs.as_ref()) as f64)
}

/// Per-lane bookkeeping that only changes at episode ends.
pub(super) struct Lane {
    pub(super) seed: u64,
    pub(super) records: Vec<EpisodeRecord>,
    pub(super) ft: FtState,
    pub(super) epsilon: f64,
    pub(super) total_steps: u64,
    pub(super) first: Option<(u64, u64)>,
    /// The episode's (state, action) pairs for `target = episode`; for the tracker alone, the
    /// pairs whose update moved their state's greedy action, and a corrected last pair.
    pub(super) visited: Vec<(u32, u8)>,
    /// docs#exact-values, on the toy-text tasks.
    pub(super) tracker: exact::Tracker,
}

pub(super) struct Group<'a, V: Lanes, E: TabularEnv> {
    pub(super) cfg: &'a LearnerConfig,
    pub(super) grid: Discretiser,
    /// The environment every lane starts with.
    pub(super) lanes_env: LaneTask<V, E>,
    /// With a shift during training, per chunk (the shift reaches each lane at its own tick);
    /// empty without one, so the default tick reads `lanes_env` as before (measured: indexing
    /// this in every tick cost ~3% of the batch learner's instructions).
    pub(super) shifting: Vec<LaneTask<V, E>>,
    pub(super) env: E,
    /// The environment after a shift (`env` again without one).
    pub(super) shifted: E,
    pub(super) stride: usize,
    pub(super) chunks: Vec<Chunk<V, E>>,
    pub(super) q: Vec<f64>,
    pub(super) lanes: Vec<Lane>,
    pub(super) keep_all_visits: bool,
    /// Whether a tick records the visited pairs: for `target = episode`, and for the tracker
    /// against Q* (docs#exact-values).
    pub(super) push_visits: bool,
    /// Q* of the unshifted task (docs#exact-values); `None` off the toy-text tasks.
    pub(super) exact: Option<std::sync::Arc<exact::Solution>>,
}

impl<'a, V: Lanes, E: TabularEnv> Group<'a, V, E> {
    /// Actions of the environment, as the lanes count them.
    const A: usize = {
        assert!(
            E::N_ACTIONS <= size_of::<E::Row<V>>() / size_of::<V>(),
            "the environment's Row holds fewer values than its actions"
        );
        E::N_ACTIONS
    };

    pub(super) fn new(cfg: &'a LearnerConfig, seeds: &[u64]) -> Self {
        let n = V::N;
        let n_chunks = seeds.len().div_ceil(n);
        let stride = cfg.grid.states() * Self::A;
        let env: E = cfg.env_for(false);
        let grid = cfg.discretiser::<E>();
        let blank = Chunk {
            car: E::LaneState::<V>::splat(V::splat(0.0)),
            steps: V::splat(0.0),
            ret: V::splat(0.0),
            thr: V::splat(1.0 - cfg.epsilon),
            state: V::splat(0.0),
            qbase: V::splat(0.0),
            last: V::splat(0.0),
            row: E::Row::<V>::splat(V::splat(0.0)),
            rng: [V::U::splat(0); 4],
            active: 0,
        };
        let lanes_env = LaneTask::new(&env);
        let mut g = Group {
            cfg,
            grid,
            lanes_env,
            shifting: if cfg.shift.is_some() {
                vec![lanes_env; n_chunks]
            } else {
                Vec::new()
            },
            env,
            shifted: cfg.env_for(true),
            stride,
            chunks: vec![blank; n_chunks],
            q: vec![0.0; n_chunks * n * stride],
            lanes: Vec::with_capacity(seeds.len()),
            keep_all_visits: cfg.finite_time.is_some_and(|f| f.target == Target::Episode),
            push_visits: false,
            exact: exact::run_solution(cfg, &env),
        };
        g.push_visits = g.keep_all_visits || g.exact.is_some();
        for j in 0..n_chunks * n {
            let (c, i) = (j / n, j % n);
            g.chunks[c].qbase.lanes_mut()[i] = (j * stride) as f64;
            // Padding lanes keep a valid (all-zero) table so their gathers stay in bounds.
            g.chunks[c].last.lanes_mut()[i] = (j * stride) as f64;
        }
        for (j, &seed) in seeds.iter().enumerate() {
            let (c, i) = (j / n, j % n);
            // docs#random-streams draw order: Q initialisation, then the first reset (and its observation
            // noise, docs#perturbations).
            let mut r = RawXoshiro::seed_from_u64(seed);
            let init = cfg.initial_q(|| r.next_f64());
            g.q[j * stride..(j + 1) * stride].copy_from_slice(&init);
            let (car, state) = episode_start(&g.grid, &env, &mut r);
            let ch = &mut g.chunks[c];
            for (v, x) in ch.car.as_mut().iter_mut().zip(car.as_ref()) {
                v.lanes_mut()[i] = *x;
            }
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
                visited: Vec::with_capacity(env.settings().max_steps as usize),
                tracker: exact::Tracker::every(cfg.episodes),
            });
        }
        g
    }

    pub(super) fn run(mut self, plan: Plan) -> Vec<RunOutput> {
        let start = Instant::now();
        // The noise draws are compiled in only when some noise is on, so the default path stays
        // exactly the code it was.
        // Only the plain tick is interleaved: every copy of the tick costs compile time (with
        // every K on every path the library took 3.4 times as long to build), and noise and
        // shifts run one chunk at a time, with the same results (tested).
        let k = plan.interleave;
        match (self.cfg.noisy(), self.cfg.shift.is_some(), plan.probe) {
            (false, false, Probe::None) => self.ticks::<false, false, 0>(k, &start),
            (false, true, Probe::None) => self.ticks_k::<1, false, true, 0>(&start),
            (true, false, Probe::None) => self.ticks_k::<1, true, false, 0>(&start),
            (true, true, Probe::None) => self.ticks_k::<1, true, true, 0>(&start),
            (false, false, p) => self.probe_ticks(p, k, &start),
            (_, _, p) => panic!("the probe {p:?} runs without noise and shifts only"),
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
                let successes: Vec<bool> = lane.records.iter().map(|r| r.success).collect();
                let table = &q[j * stride..(j + 1) * stride];
                let exact = self
                    .exact
                    .as_ref()
                    .zip(self.env.as_discrete())
                    .map(|(sol, task)| lane.tracker.finish(sol, task, table));
                RunOutput {
                    exact_curve: lane.tracker.into_points(),
                    exact,
                    seed: lane.seed,
                    metrics: WindowMetrics::from_successes(&successes, window),
                    after_change: self
                        .cfg
                        .change_at()
                        .map(|at| AfterChange::from_successes(&successes, window, at)),
                    episodes: lane.records,
                    steps_to_first_success: lane.first.map(|f| f.0),
                    wall_ns_to_first_success: lane.first.map(|f| f.1),
                    total_steps: lane.total_steps,
                    wall_ns,
                    group_lanes,
                    q: QTable::with_actions(q[j * stride..(j + 1) * stride].to_vec(), Self::A),
                }
            })
            .collect()
    }

    /// The ticks with a stand-in ([`Probe`]); compiled with the `stage-probes` feature only.
    fn probe_ticks(&mut self, probe: Probe, k: usize, start: &Instant) {
        #[cfg(feature = "stage-probes")]
        match probe {
            Probe::None => self.ticks::<false, false, 0>(k, start),
            Probe::NoDraw => self.ticks::<false, false, 1>(k, start),
            Probe::L1Table => self.ticks::<false, false, 2>(k, start),
            Probe::FixedRow => self.ticks::<false, false, 3>(k, start),
            Probe::NoStep => self.ticks::<false, false, 4>(k, start),
            Probe::NoIndex => self.ticks::<false, false, 5>(k, start),
        }
        #[cfg(not(feature = "stage-probes"))]
        {
            let _ = (k, start);
            panic!("the probe {probe:?} needs a build with the stage-probes feature");
        }
    }

    /// Every chunk, tick after tick, until every lane has finished: the active chunks in blocks
    /// of `interleave`, each block's ticks advanced stage by stage ([`Self::tick_block`]),
    /// and the chunks left over one at a time. Chunks never interact, so the order is free.
    fn ticks<const NOISY: bool, const SHIFT: bool, const P: u8>(
        &mut self,
        interleave: usize,
        start: &Instant,
    ) {
        match interleave {
            1 => self.ticks_k::<1, NOISY, SHIFT, P>(start),
            2 => self.ticks_k::<2, NOISY, SHIFT, P>(start),
            4 => self.ticks_k::<4, NOISY, SHIFT, P>(start),
            k => panic!("interleave {k} is not one of {INTERLEAVES:?}"),
        }
    }

    fn ticks_k<const K: usize, const NOISY: bool, const SHIFT: bool, const P: u8>(
        &mut self,
        start: &Instant,
    ) {
        if K == 1 {
            // One chunk at a time needs no list of the live ones (with it, 3% more instructions
            // a step and 0.63 mispredicts a tick against 0.38; callgrind, Zen 3, 2026-12-24).
            while self.chunks.iter().any(|c| c.active != 0) {
                for c in 0..self.chunks.len() {
                    if self.chunks[c].active != 0 {
                        self.tick_block::<1, NOISY, SHIFT, P>([c], start);
                    }
                }
            }
            return;
        }
        let mut live: Vec<usize> = Vec::with_capacity(self.chunks.len());
        loop {
            live.clear();
            live.extend((0..self.chunks.len()).filter(|&c| self.chunks[c].active != 0));
            if live.is_empty() {
                return;
            }
            let mut blocks = live.chunks_exact(K);
            for b in &mut blocks {
                let cs: [usize; K] = b.try_into().expect("a block of K chunks");
                self.tick_block::<K, NOISY, SHIFT, P>(cs, start);
            }
            for &c in blocks.remainder() {
                self.tick_one::<NOISY, SHIFT, P>(c, start);
            }
        }
    }

    /// A block's left-over chunk: one copy of the single-chunk tick for every K, called rather
    /// than inlined, as it runs at most K - 1 times a round.
    #[inline(never)]
    fn tick_one<const NOISY: bool, const SHIFT: bool, const P: u8>(
        &mut self,
        c: usize,
        start: &Instant,
    ) {
        self.tick_block::<1, NOISY, SHIFT, P>([c], start);
    }

    /// One step of the N lanes of each chunk in `cs`, stage by stage across the chunks: every
    /// chunk's draws and action, then every chunk's cars and next state, then every chunk's row
    /// reads, then every chunk's update, so that K independent dependency chains lie side by side
    /// in the instruction stream (results/zen3/learner.md measures what that buys: on AVX2,
    /// nothing at K = 2, a loss at K = 4).
    /// `NOISY` adds docs#perturbations's per-step draws, `SHIFT` reads the per-chunk environment
    /// of a shift during training, `P` is a diagnosis stand-in ([`Probe`], 0 for the real tick).
    #[inline(always)]
    fn tick_block<const K: usize, const NOISY: bool, const SHIFT: bool, const P: u8>(
        &mut self,
        cs: [usize; K],
        start: &Instant,
    ) {
        let mut fl = [Flight::<V, E>::blank(); K];
        {
            // Fields are read and written in place: copying a whole chunk by value would go
            // through memcpy's narrower moves and stall store forwarding on the loads after it.
            let Group {
                lanes_env,
                shifting,
                chunks,
                q,
                push_visits,
                keep_all_visits,
                grid,
                cfg,
                ..
            } = self;
            let track = *push_visits && !*keep_all_visits;
            let ks = chunks
                .get_disjoint_mut(cs)
                .expect("a block's chunks are distinct");
            let le = |c: usize| if SHIFT { &shifting[c] } else { &*lanes_env };
            unrolled!(K, j => stage_act::<V, E, NOISY, P>(ks[j], le(cs[j]), &mut fl[j]));
            unrolled!(K, j => stage_step::<V, E, NOISY, P>(ks[j], le(cs[j]), grid, &mut fl[j]));
            unrolled!(K, j => stage_read::<V, E, P>(q, &mut fl[j]));
            unrolled!(K, j => stage_update::<V, E, P>(q, ks[j], cfg, track, &mut fl[j]));
        }
        for (j, &c) in cs.iter().enumerate() {
            self.finish_tick(c, &fl[j], start);
        }
    }

    /// A tick's scalar tail for chunk `c`: the visited pairs, then the episode ends.
    #[inline(always)]
    fn finish_tick(&mut self, c: usize, f: &Flight<V, E>, start: &Instant) {
        if self.keep_all_visits {
            self.push_visits(c, f.state, f.a, f.active);
        } else if f.moved != 0 {
            self.push_visits(c, f.state, f.a, f.moved);
        }
        let term_bits = f.term.bitmask();
        let mut ended = (f.term | f.trunc).bitmask() & f.active;
        while ended != 0 {
            let i = ended.trailing_zeros() as usize;
            ended &= ended - 1;
            self.end_episode(c * V::N + i, term_bits >> i & 1 == 1, start);
        }
    }

    /// Record the lanes' (state, action) pairs, for the lanes in `lanes`.
    fn push_visits(&mut self, c: usize, state: V, a: V, lanes: u32) {
        let mut bits = lanes;
        while bits != 0 {
            let i = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            self.lanes[c * V::N + i]
                .visited
                .push((state.lane(i) as u32, a.lane(i) as u8));
        }
    }

    /// The per-episode logic of lane `j`: the same calls, in the same order, as the scalar runner.
    // One piece, longer than a screen, so that it can be read against the scalar runner's episode
    // end line by line (the two must make the same calls in the same order).
    #[cold]
    fn end_episode(&mut self, j: usize, terminated: bool, start: &Instant) {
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
                learn::ftql::apply(table, Self::A, &corr, &lane.visited);
            } else {
                let flat = last - j * stride;
                let pair = ((flat / Self::A) as u32, (flat % Self::A) as u8);
                learn::ftql::apply(table, Self::A, &corr, &[pair]);
                // The corrected state's greedy action may move too: the tracker checks it.
                lane.visited.push(pair);
            }
            ft_fired = true;
        }
        let episode = lane.records.len() as u32 + 1;
        if let (Some(sol), Some(task)) = (&self.exact, self.env.as_discrete()) {
            let table = &self.q[j * stride..(j + 1) * stride];
            let states = lane.visited.iter().map(|&(s, _)| s as usize);
            lane.tracker.end_episode(sol, task, table, episode, states);
        }
        let was_shifted = cfg.shift.is_some_and(|sh| episode > sh.at);
        let env_now = if was_shifted {
            &self.shifted
        } else {
            &self.env
        };
        let success = env_now.success(ret, terminated, steps);
        if lane.first.is_none() && success {
            lane.first = Some((lane.total_steps, start.elapsed().as_nanos() as u64));
        }
        lane.records.push(EpisodeRecord {
            episode,
            ret,
            steps,
            epsilon: lane.epsilon,
            ft_fired,
            r_ref: lane.ft.r_ref,
            success,
        });
        lane.epsilon = learn::next_epsilon(lane.epsilon, cfg);
        lane.visited.clear();
        let ch = &mut self.chunks[c];
        if episode == cfg.episodes {
            ch.active &= !(1 << i);
            return;
        }
        // docs#perturbations: from episode E + 1 on, the shifted environment (this lane only).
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
            lane.tracker.invalidate();
        }
        let (car, state) = episode_start(&self.grid, env, &mut r);
        for w in 0..4 {
            ch.rng[w].lanes_mut()[i] = r.s[w];
        }
        for (v, x) in ch.car.as_mut().iter_mut().zip(car.as_ref()) {
            v.lanes_mut()[i] = *x;
        }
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
        let b = j * self.stride + ch.state.lanes_mut()[i] as usize * Self::A;
        for k in 0..Self::A {
            ch.row.as_mut()[k].lanes_mut()[i] = self.q[b + k];
        }
    }
}
