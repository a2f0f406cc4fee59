//! One tick of a chunk of lanes, stage by stage (the module docs of [`super`]): the draws and
//! the epsilon-greedy action, the environment's step, the row read and the Bellman update; what
//! a tick reads and writes (a chunk's state, [`Chunk`], and the environment as the lanes read it,
//! [`LaneTask`]), what a chunk carries from one stage to the next ([`Flight`]) and the stages'
//! stand-ins ([`Probe`]).

use crate::env::{LaneEnv, Vector};
use crate::grid::Discretiser;
use crate::learn::LearnerConfig;
use crate::rng::lanes as rng_lanes;
use crate::simd::{Lanes, ULanes};

/// The greedy action of each lane's row (`row[k]`: the lanes' values of action `k`), by the
/// comparisons of the learners' `argmax`: ties to the lowest action.
#[inline(always)]
pub(super) fn greedy_lanes<V: Lanes>(row: &[V]) -> V {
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
pub(super) fn draw<V: Lanes>(st: &mut [V::U; 4], on: V) -> V {
    let (x, next) = rng_lanes::next(*st);
    for (w, nx) in st.iter_mut().zip(next) {
        *w = V::U::select_by(on, nx, *w);
    }
    rng_lanes::to_unit::<V>(x)
}

/// Chunks the batch learner may advance side by side ([`run_interleaved`](super::run_interleaved)): the same choices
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

/// The environment as the lanes read it: its physics and the engine's own per-lane values (time
/// limit, rewards, docs#perturbations noise levels), each settable lane by lane for a shift.
#[derive(Clone, Copy)]
pub(super) struct LaneTask<V: Lanes, E: LaneEnv> {
    pub(super) p: E::LaneParams<V>,
    pub(super) max_steps: V,
    pub(super) step_reward: V,
    pub(super) goal_reward: V,
    pub(super) action_noise: V,
    /// All-ones in the lanes whose environment draws a dynamics-noise `u` each step.
    pub(super) dyn_on: V,
    pub(super) obs_noise: E::LaneObs<V>,
}

impl<V: Lanes, E: LaneEnv> LaneTask<V, E> {
    pub(super) fn new(env: &E) -> Self {
        let crate::env::Rewards {
            step: step_reward,
            terminal: goal_reward,
        } = env.rewards();
        let mut obs_noise = E::LaneObs::<V>::splat(V::splat(0.0));
        for (v, &x) in obs_noise
            .as_mut()
            .iter_mut()
            .zip(env.settings().obs_noise.as_ref())
        {
            *v = V::splat(x);
        }
        LaneTask {
            p: env.lane_params(),
            max_steps: V::splat(env.settings().max_steps as f64),
            step_reward: V::splat(step_reward),
            goal_reward: V::splat(goal_reward),
            action_noise: V::splat(env.settings().action_noise),
            dyn_on: V::mask_from_bits(if env.dynamics_noisy() { u32::MAX } else { 0 }),
            obs_noise,
        }
    }

    pub(super) fn set_lane(&mut self, i: usize, env: &E) {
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
pub(super) struct Chunk<V: Lanes, E: LaneEnv> {
    /// The cars.
    pub(super) car: E::LaneState<V>,
    /// Steps taken in the current episode.
    pub(super) steps: V,
    pub(super) ret: V,
    /// `1 - epsilon`: a lane is greedy when `u < thr`.
    pub(super) thr: V,
    /// Current discrete state (an integer, kept as f64 so index arithmetic stays in lanes).
    pub(super) state: V,
    /// Offset of each lane's Q table in the group's flat `q`, `lane * stride`, as f64.
    pub(super) qbase: V,
    /// Flat index in `q` of the lane's last (state, action) pair.
    pub(super) last: V,
    /// `Q[state, 0..actions]`, carried from tick to tick: the row gathered for `s'` becomes the
    /// next tick's row (patched when `s' == s`), so a tick never gathers what it has just written.
    pub(super) row: E::Row<V>,
    pub(super) rng: [V::U; 4],
    /// Bit i: lane i is still learning.
    pub(super) active: u32,
}

/// What one chunk's tick carries from one stage to the next (see [`Group::tick_block`]).
#[derive(Clone, Copy)]
pub(super) struct Flight<V: Lanes, E: LaneEnv> {
    /// The chunk's `active` at the start of the tick.
    pub(super) active: u32,
    /// The streams after this tick's draws.
    pub(super) st: [V::U; 4],
    pub(super) state: V,
    pub(super) a: V,
    pub(super) a_greedy: V,
    /// The executed action (`a`, or the action noise's pick).
    pub(super) act: V,
    pub(super) dyn_u: V,
    /// The lanes' table offsets (lane 0's for every lane under [`Probe::L1Table`]).
    pub(super) qbase: V,
    pub(super) q_sa: V,
    pub(super) sa: V,
    pub(super) term: V,
    pub(super) trunc: V,
    pub(super) reward: V,
    pub(super) state2: V,
    pub(super) row: E::Row<V>,
    /// Lanes whose update moved their row's greedy action (the tracker's visits).
    pub(super) moved: u32,
}

impl<V: Lanes, E: LaneEnv> Flight<V, E> {
    #[inline(always)]
    pub(super) fn blank() -> Self {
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
pub(super) fn stage_act<V: Lanes, E: LaneEnv, const NOISY: bool, const P: u8>(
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
pub(super) fn stage_step<V: Lanes, E: LaneEnv, const NOISY: bool, const P: u8>(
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
pub(super) fn stage_read<V: Lanes, E: LaneEnv, const P: u8>(q: &[f64], f: &mut Flight<V, E>) {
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
pub(super) fn stage_update<V: Lanes, E: LaneEnv, const P: u8>(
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
