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
//! 3. step the cars ([`LaneEnv::step_lanes`](crate::env::LaneEnv::step_lanes)), end-of-episode masks;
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

mod lanes;
mod tick;

use super::RunOutput;
use crate::env::CosKind;
use crate::learn::{LearnerConfig, TabularEnv};
use crate::simd::{Lanes, Width};
use lanes::Group;
pub use tick::{INTERLEAVE, INTERLEAVES, Probe};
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
