//! The batch learner: one independent learner (seed) per SIMD lane, Algorithm 1 or 2 with every
//! option, on any environment, bit-identical lane by lane to [`scalar::run`](super::scalar::run)
//! with the same trigonometry.
//!
//! Layout: struct of arrays. Each lane has a car (the environment's state, a step counter), a
//! return, an epsilon threshold, a Xoshiro256++ state (four u64 arrays), a current state index and
//! its own Q table in one flat `Vec<f64>`. One *tick* steps every lane once:
//!
//! 1. draw `u` for all lanes (vectorised streams); explorers draw again, masked;
//! 2. the carried row `Q[s, .]` per lane, argmax and the epsilon-greedy action by selects;
//! 3. step the cars ([`LaneEnv::step_lanes`]), end-of-episode masks;
//! 4. discretise, gather `Q[s', .]`, the Bellman target by selects; store `Q[s, a]` per lane;
//! 5. lanes whose episode ended run the per-episode logic (finite-time check and correction, the
//!    epsilon schedule, metrics, reset) in scalar code shared with the reference engine.
//!
//! The environment is a type parameter, so each task compiles to its own kernel: Mountain Car's is
//! the arithmetic this engine always ran (its committed results come out bit for bit, tested).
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
use crate::env::{CosKind, Environment, LaneEnv, Vector, observe_noisy};
use crate::grid::Discretiser;
use crate::learn::tabular::exact;
use crate::learn::{self, LearnerConfig, QTable, TabularEnv, Target, ftql::FtState};
use crate::metrics::{AfterChange, WindowMetrics};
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
    run_interleaved(cfg, seeds, width, group_chunks, INTERLEAVE)
}

/// [`run_grouped`] with `interleave` chunks advanced side by side in a tick (one of
/// [`INTERLEAVES`]; results do not depend on it, tested). Runs with noise or a shift advance one
/// chunk at a time whatever `interleave` is.
pub fn run_interleaved(
    cfg: &LearnerConfig,
    seeds: &[u64],
    width: Width,
    group_chunks: usize,
    interleave: usize,
) -> Vec<RunOutput> {
    run_probe(cfg, seeds, width, group_chunks, interleave, Probe::None)
}

/// [`run_interleaved`] with one stage of the tick swapped for a stand-in ([`Probe`]): a
/// diagnosis, whose results differ from the reference but for [`Probe::None`]. Probes other
/// than `None` are compiled in with the `stage-probes` feature only (they multiply the tick's
/// copies); without it they panic.
pub fn run_probe(
    cfg: &LearnerConfig,
    seeds: &[u64],
    width: Width,
    group_chunks: usize,
    interleave: usize,
    probe: Probe,
) -> Vec<RunOutput> {
    assert_eq!(
        cfg.cos,
        CosKind::Poly,
        "the batch engine computes trigonometry with the shared polynomial"
    );
    assert!(group_chunks > 0);
    assert!(
        INTERLEAVES.contains(&interleave),
        "interleave {interleave} is not one of {INTERLEAVES:?}"
    );
    let p = Plan {
        group_chunks,
        interleave,
        probe,
    };
    crate::with_env!(cfg.task.kind(), E => match width {
        Width::X4 => run_lanes::<f64x4, E>(cfg, seeds, p),
        Width::X8 => run_lanes::<f64x8, E>(cfg, seeds, p),
    })
}

/// How a run's groups are stepped (none of it changes the results, but the probe).
#[derive(Clone, Copy)]
struct Plan {
    group_chunks: usize,
    interleave: usize,
    probe: Probe,
}

/// Lanes per group for a width.
pub fn group_lanes(width: Width) -> usize {
    GROUP_CHUNKS * width.lanes()
}

fn run_lanes<V: Lanes, E: TabularEnv>(
    cfg: &LearnerConfig,
    seeds: &[u64],
    p: Plan,
) -> Vec<RunOutput> {
    let g = p.group_chunks * V::N;
    let mut out = Vec::with_capacity(seeds.len());
    for group in seeds.chunks(g) {
        out.extend(Group::<V, E>::new(cfg, group).run(p));
    }
    out
}

/// A lane's reset from its stream (docs#random-streams, docs#perturbations): the reset draws, then the start observation's
/// noise draws. Returns the state and the observed state index (as f64).
fn episode_start<E: Environment>(
    grid: &Discretiser,
    env: &E,
    r: &mut RawXoshiro,
) -> (E::State, f64) {
    let state = env.reset(&mut || r.next_f64());
    let obs = observe_noisy(env, &state, || r.next_f64());
    (state, grid.index(obs.as_ref()) as f64)
}

/// The greedy action of each lane's row (`row[k]`: the lanes' values of action `k`), by the
/// comparisons of the learners' `argmax`: ties to the lowest action.
#[inline(always)]
fn greedy_lanes<V: Lanes>(row: &[V]) -> V {
    let mut best = row[0];
    let mut a = V::splat(0.0);
    for (k, &r) in row.iter().enumerate().skip(1) {
        let m = r.gt(best);
        best = V::select(m, r, best);
        a = V::select(m, V::splat(k as f64), a);
    }
    a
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

/// Chunks the batch learner may advance side by side ([`run_interleaved`]): the same choices
/// of K as the batch env's lane vectors.
pub use crate::env::batch_env::INTERLEAVES;

/// The default chunks a tick advances side by side, chosen by measurement on AVX2 (AMD Zen 3,
/// results/zen3/learner.md): two chunks side by side ran no faster than one (no difference
/// detected over 7 interleaved rounds) and four 0.6 times as fast, as the extra live values
/// spill. Not measured with AVX-512 or in the portable build, which keep one as well.
pub const INTERLEAVE: usize = 1;

/// Diagnosis stand-ins for one stage of the tick (results/zen3/learner.md's stage table): the
/// tick with that stage swapped for one of known cost. Results then differ from the reference;
/// only `ftql bench --probe` (built with the `stage-probes` feature) runs them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "stage-probes", derive(clap::ValueEnum, serde::Serialize))]
#[cfg_attr(feature = "stage-probes", serde(rename_all = "kebab-case"))]
#[repr(u8)]
pub enum Probe {
    /// The real tick.
    None = 0,
    /// No random draw: `u = 0`, so every lane is greedy and no stream advances.
    NoDraw = 1,
    /// Every lane reads and writes lane 0's Q table, which fits L1.
    L1Table = 2,
    /// No row read: the row of `s'` is the carried row of `s`.
    FixedRow = 3,
    /// No car step: the cars stand still (episodes end at the time limit).
    NoStep = 4,
    /// No discretisation: `s' = s`.
    NoIndex = 5,
}

/// `$body` for `$j` = 0, ..., `$k - 1` (at most 4, [`INTERLEAVES`]), spelled out in place: LLVM
/// does not unroll a loop over a stage this long, nor inline a closure called K times, and
/// either way the K chunks' values go through the stack indexed at run time (callgrind, Zen 3,
/// 2026-12-24: at K = 2 the rolled loop took 16% more instructions a step than this).
macro_rules! unrolled {
    ($k:expr, $j:ident => $body:expr) => {{
        const { assert!($k <= 4) };
        {
            let $j = 0;
            $body;
        }
        if 1 < $k {
            let $j = 1;
            $body;
        }
        if 2 < $k {
            let $j = 2;
            $body;
        }
        if 3 < $k {
            let $j = 3;
            $body;
        }
    }};
}

/// What one chunk's tick carries from one stage to the next (see [`Group::tick_block`]).
#[derive(Clone, Copy)]
struct Flight<V: Lanes, E: LaneEnv> {
    /// The chunk's `active` at the start of the tick.
    active: u32,
    /// The streams after this tick's draws.
    st: [V::U; 4],
    state: V,
    a: V,
    a_greedy: V,
    /// The executed action (`a`, or the action noise's pick).
    act: V,
    dyn_u: V,
    /// The lanes' table offsets (lane 0's for every lane under [`Probe::L1Table`]).
    qbase: V,
    q_sa: V,
    sa: V,
    term: V,
    trunc: V,
    reward: V,
    state2: V,
    row: E::Row<V>,
    /// Lanes whose update moved their row's greedy action (the tracker's visits).
    moved: u32,
}

impl<V: Lanes, E: LaneEnv> Flight<V, E> {
    #[inline(always)]
    fn blank() -> Self {
        let z = V::splat(0.0);
        Flight {
            active: 0,
            st: [V::U::splat(0); 4],
            state: z,
            a: z,
            a_greedy: z,
            act: z,
            dyn_u: z,
            qbase: z,
            q_sa: z,
            sa: z,
            term: z,
            trunc: z,
            reward: z,
            state2: z,
            row: E::Row::<V>::splat(z),
            moved: 0,
        }
    }
}

/// Stage 1: the epsilon test, a second draw for the explorers, the epsilon-greedy action from the
/// carried row Q[s, .] (argmax, ties to the lowest), Q[s, a] and its index; with `NOISY`, the
/// action-noise draws (docs#perturbations, in its order).
#[inline(always)]
fn stage_act<V: Lanes, E: LaneEnv, const NOISY: bool, const P: u8>(
    k: &mut Chunk<V, E>,
    le: &LaneTask<V, E>,
    f: &mut Flight<V, E>,
) {
    let s = V::splat;
    let na = E::N_ACTIONS;
    f.active = k.active;
    let (greedy, a_rand) = if P == Probe::NoDraw as u8 {
        f.st = k.rng;
        (s(0.0).lt(k.thr), s(0.0))
    } else {
        let (x, mut st) = rng_lanes::next(k.rng);
        let greedy = rng_lanes::to_unit::<V>(x).lt(k.thr);
        let explore = !greedy;
        // A branch, not a select: the draw for every lane on every tick measured no faster
        // (results/zen3/learner/interleave.csv's k1 ran with the select).
        let a_rand = if explore.bitmask() & k.active != 0 {
            let (x2, st2) = rng_lanes::next(st);
            for (w, w2) in st.iter_mut().zip(st2) {
                *w = V::U::select_by(explore, w2, *w);
            }
            (s(na as f64) * rng_lanes::to_unit::<V>(x2)).floor()
        } else {
            s(0.0)
        };
        f.st = st;
        (greedy, a_rand)
    };
    let row = k.row.as_ref();
    f.a_greedy = greedy_lanes(&row[..na]);
    let a = V::select(greedy, f.a_greedy, a_rand);
    let mut q_sa = row[na - 1];
    for kk in (0..na - 1).rev() {
        q_sa = V::select(a.eq(s(kk as f64)), row[kk], q_sa);
    }
    f.state = k.state;
    f.a = a;
    f.q_sa = q_sa;
    f.qbase = if P == Probe::L1Table as u8 {
        s(0.0)
    } else {
        k.qbase
    };
    f.sa = f.qbase + k.state * s(na as f64) + a;
    f.act = a;
    if NOISY {
        let on = le.action_noise.gt(s(0.0));
        let fire = on & draw(&mut f.st, on).lt(le.action_noise);
        let pick = (s(na as f64) * draw(&mut f.st, fire)).floor();
        f.act = V::select(fire, pick, a);
        f.dyn_u = draw(&mut f.st, le.dyn_on);
    }
}

/// Stage 2: the cars, the episode-end masks and the reward, then the observed next state `s'`
/// (the observation noise draws come last, in observation order).
#[inline(always)]
fn stage_step<V: Lanes, E: LaneEnv, const NOISY: bool, const P: u8>(
    k: &mut Chunk<V, E>,
    le: &LaneTask<V, E>,
    grid: &Discretiser,
    f: &mut Flight<V, E>,
) {
    let s = V::splat;
    let dyn_u = NOISY.then_some((f.dyn_u, le.dyn_on));
    f.term = if P == Probe::NoStep as u8 {
        s(0.0).lt(s(0.0))
    } else {
        E::step_lanes(&le.p, &mut k.car, f.act, dyn_u)
    };
    let steps = k.steps + s(1.0);
    f.trunc = !f.term & steps.ge(le.max_steps);
    f.reward = E::reward_lanes(&k.car, f.term, le.goal_reward, le.step_reward);
    k.steps = steps;
    k.ret = k.ret + f.reward;
    let mut obs = E::observe_lanes(&le.p, &k.car);
    if NOISY {
        for (o, &sd) in obs.as_mut().iter_mut().zip(le.obs_noise.as_ref()) {
            let on = sd.gt(s(0.0));
            let noisy = *o + sd * (s(2.0) * draw(&mut f.st, on) - s(1.0));
            *o = V::select(on, noisy, *o);
        }
    }
    k.rng = f.st;
    f.state2 = if P == Probe::NoIndex as u8 {
        f.state
    } else {
        grid.index_lanes(obs.as_ref())
    };
}

/// Stage 3: Q[s', .] per lane.
#[inline(always)]
fn stage_read<V: Lanes, E: LaneEnv, const P: u8>(q: &[f64], f: &mut Flight<V, E>) {
    let na = E::N_ACTIONS;
    if P == Probe::FixedRow as u8 {
        return;
    }
    let r = f.row.as_mut();
    V::gather_rows(q, f.qbase + f.state2 * V::splat(na as f64), &mut r[..na]);
}

/// Stage 4: the Bellman target from Q[s', .], Q[s, a] stored for the lanes still learning, the
/// row carried to the next tick (patched when `s' == s`); for the tracker, the lanes whose
/// update moved the greedy action.
#[inline(always)]
fn stage_update<V: Lanes, E: LaneEnv, const P: u8>(
    q: &mut [f64],
    k: &mut Chunk<V, E>,
    cfg: &LearnerConfig,
    track: bool,
    f: &mut Flight<V, E>,
) {
    let s = V::splat;
    let na = E::N_ACTIONS;
    if P == Probe::FixedRow as u8 {
        f.row = k.row;
    }
    let r = f.row.as_mut();
    let mut max_next = r[0];
    for &rk in r.iter().take(na).skip(1) {
        max_next = V::select(rk.gt(max_next), rk, max_next);
    }
    let q_sa = f.q_sa;
    let td = q_sa + s(cfg.alpha) * ((f.reward + s(cfg.gamma) * max_next) - q_sa);
    let new_q = V::select(f.term, f.reward, td);
    V::scatter_at(q, f.sa, new_q, f.active);
    let same = f.state2.eq(f.state);
    for (kk, rk) in r.iter_mut().enumerate().take(na) {
        *rk = V::select(same & f.a.eq(s(kk as f64)), new_q, *rk);
    }
    // The tracker alone (docs#exact-values) needs only the states whose greedy action may have
    // changed in the episode: those where an update moved the row's argmax (same comparisons as
    // `argmax`, ties to the lowest). A state whose argmax differs at the episode's end from its
    // start had such an update, so the tracker sees the same changes as from every visit,
    // without a scalar push per lane and step.
    if track {
        let mut after = k.row;
        for (kk, v) in after.as_mut().iter_mut().enumerate().take(na) {
            *v = V::select(f.a.eq(s(kk as f64)), new_q, *v);
        }
        f.moved = (!greedy_lanes(&after.as_ref()[..na]).eq(f.a_greedy)).bitmask() & f.active;
    }
    k.row = f.row;
    k.last = f.sa;
    k.state = f.state2;
}

/// Per-lane bookkeeping that only changes at episode ends.
struct Lane {
    seed: u64,
    records: Vec<EpisodeRecord>,
    ft: FtState,
    epsilon: f64,
    total_steps: u64,
    first: Option<(u64, u64)>,
    /// The episode's (state, action) pairs for `target = episode`; for the tracker alone, the
    /// pairs whose update moved their state's greedy action, and a corrected last pair.
    visited: Vec<(u32, u8)>,
    /// docs#exact-values, on the toy-text tasks.
    tracker: exact::Tracker,
}

/// The environment as the lanes read it: its physics and the engine's own per-lane values (time
/// limit, rewards, docs#perturbations noise levels), each settable lane by lane for a shift.
#[derive(Clone, Copy)]
struct LaneTask<V: Lanes, E: LaneEnv> {
    p: E::LaneParams<V>,
    max_steps: V,
    step_reward: V,
    goal_reward: V,
    action_noise: V,
    /// All-ones in the lanes whose environment draws a dynamics-noise `u` each step.
    dyn_on: V,
    obs_noise: E::LaneObs<V>,
}

impl<V: Lanes, E: LaneEnv> LaneTask<V, E> {
    fn new(env: &E) -> Self {
        let crate::env::Rewards {
            step: step_reward,
            terminal: goal_reward,
        } = env.rewards();
        let mut obs_noise = E::LaneObs::<V>::splat(V::splat(0.0));
        for (v, &x) in obs_noise.as_mut().iter_mut().zip(env.obs_noise().as_ref()) {
            *v = V::splat(x);
        }
        LaneTask {
            p: env.lane_params(),
            max_steps: V::splat(env.max_steps() as f64),
            step_reward: V::splat(step_reward),
            goal_reward: V::splat(goal_reward),
            action_noise: V::splat(env.action_noise()),
            dyn_on: V::mask_from_bits(if env.dynamics_noisy() { u32::MAX } else { 0 }),
            obs_noise,
        }
    }

    fn set_lane(&mut self, i: usize, env: &E) {
        let one = Self::new(env);
        env.set_lane(&mut self.p, i);
        for (v, x) in [
            (&mut self.max_steps, one.max_steps),
            (&mut self.step_reward, one.step_reward),
            (&mut self.goal_reward, one.goal_reward),
            (&mut self.action_noise, one.action_noise),
            (&mut self.dyn_on, one.dyn_on),
        ] {
            v.lanes_mut()[i] = x.lane(i);
        }
        for (v, x) in self
            .obs_noise
            .as_mut()
            .iter_mut()
            .zip(one.obs_noise.as_ref())
        {
            v.lanes_mut()[i] = x.lane(i);
        }
    }
}

/// The state of N lanes, one vector per quantity (an array-of-structs-of-arrays layout): a tick
/// copies one `Chunk` into registers and writes it back once, so the hot loop neither reloads
/// vector pointers nor bounds-checks a dozen slices.
#[derive(Clone, Copy)]
struct Chunk<V: Lanes, E: LaneEnv> {
    /// The cars.
    car: E::LaneState<V>,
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
    /// `Q[state, 0..actions]`, carried from tick to tick: the row gathered for `s'` becomes the
    /// next tick's row (patched when `s' == s`), so a tick never gathers what it has just written.
    row: E::Row<V>,
    rng: [V::U; 4],
    /// Bit i: lane i is still learning.
    active: u32,
}

struct Group<'a, V: Lanes, E: TabularEnv> {
    cfg: &'a LearnerConfig,
    grid: Discretiser,
    /// The environment every lane starts with.
    lanes_env: LaneTask<V, E>,
    /// With a shift during training, per chunk (the shift reaches each lane at its own tick);
    /// empty without one, so the default tick reads `lanes_env` as before (measured: indexing
    /// this in every tick cost ~3% of the batch learner's instructions).
    shifting: Vec<LaneTask<V, E>>,
    env: E,
    /// The environment after a shift (`env` again without one).
    shifted: E,
    stride: usize,
    chunks: Vec<Chunk<V, E>>,
    q: Vec<f64>,
    lanes: Vec<Lane>,
    keep_all_visits: bool,
    /// Whether a tick records the visited pairs: for `target = episode`, and for the tracker
    /// against Q* (docs#exact-values).
    push_visits: bool,
    /// Q* of the unshifted task (docs#exact-values); `None` off the toy-text tasks.
    exact: Option<std::sync::Arc<exact::Solution>>,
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

    fn new(cfg: &'a LearnerConfig, seeds: &[u64]) -> Self {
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
                visited: Vec::with_capacity(env.max_steps() as usize),
                tracker: exact::Tracker::every(cfg.episodes),
            });
        }
        g
    }

    fn run(mut self, plan: Plan) -> Vec<RunOutput> {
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
