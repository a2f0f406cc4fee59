//! Throughput measurement behind `ftql bench`: car-steps per second of the four workloads the
//! project is judged by, each on one thread and on every core, measured in one run with the
//! repetitions interleaved (so a noisy neighbour hits all of them alike) and reported as medians,
//! on any environment (`--env`; "car-steps" are environment steps).
//!
//! * **scalar env** — one car per thread stepped with random actions (the shared polynomial
//!   trigonometry, as the batch engine): [`crate::env::batch_env::random_scalar`];
//! * **batch env** — [`crate::env::batch_env::BatchEnv`], random actions, auto-reset;
//! * **scalar learner** — [`crate::engine::scalar::run`], Algorithm 1, paper defaults;
//! * **batch learner** — [`crate::engine::batch::run`], the same learners in lanes.

pub mod deep;

use crate::engine::batch::{self, Probe};
use crate::engine::{parallel, scalar};
use crate::env::batch_env::{BatchEnv, INTERLEAVE, random_scalar};
use crate::env::{CosKind, EnvKind};
use crate::learn::{LearnerConfig, TabularEnv, Task};
use crate::simd::Width;
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// Median car-steps/s on one thread and on all of them, with every sample (this machine is noisy:
/// the spread is part of the result).
#[derive(Clone, Debug, Serialize)]
pub struct Measure {
    pub threads_1: f64,
    pub threads_all: f64,
    pub samples_1: Vec<f64>,
    pub samples_all: Vec<f64>,
    /// Car-steps taken by the timed samples, both columns (what a profile divides by).
    pub steps: u64,
}

impl Measure {
    pub fn scaling(&self) -> f64 {
        self.threads_all / self.threads_1
    }
}

/// What the numbers were measured on.
#[derive(Clone, Debug, Serialize)]
pub struct Machine {
    /// /proc/cpuinfo's model name.
    pub cpu: String,
    /// /proc/cpuinfo's `cpu family` and `model` (e.g. 25 and 1: AMD Zen 3), which name the
    /// microarchitecture where the model name does not.
    pub cpu_family: Option<u32>,
    pub cpu_model: Option<u32>,
    pub cores: usize,
    /// SIMD features this binary was compiled for.
    pub target_features: Vec<&'static str>,
    pub lane_width: String,
    pub ftql_version: &'static str,
}

impl Machine {
    pub fn detect(width: Width) -> Self {
        let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        // The first processor's value of `key` (the keys are padded with tabs before the colon).
        let field = |key: &str| {
            info.lines()
                .find_map(|l| l.split_once(':').filter(|(k, _)| k.trim() == key))
                .map(|(_, v)| v.trim().to_string())
        };
        let cpu = field("model name").unwrap_or_else(|| std::env::consts::ARCH.to_string());
        let mut target_features = Vec::new();
        macro_rules! feat {
            ($($f:literal),*) => { $( if cfg!(target_feature = $f) { target_features.push($f); } )* };
        }
        feat!(
            "sse2", "sse4.2", "avx", "avx2", "fma", "avx512f", "avx512dq", "avx512vl"
        );
        Machine {
            cpu,
            cpu_family: field("cpu family").and_then(|v| v.parse().ok()),
            cpu_model: field("model").and_then(|v| v.parse().ok()),
            cores: std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1),
            target_features,
            lane_width: format!("{} (f64x{})", width, width.lanes()),
            ftql_version: env!("CARGO_PKG_VERSION"),
        }
    }
}

/// The whole report (`ftql bench --json` prints it).
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The environment measured.
    pub env: EnvKind,
    pub scalar_env: Measure,
    pub batch_env: Measure,
    pub scalar_learner: Measure,
    pub batch_learner: Measure,
    pub ratios: Ratios,
    pub threads_all: usize,
    pub reps: usize,
    /// Lane vectors the batch env stepped side by side.
    pub batch_env_interleave: usize,
    /// Chunks the batch learner's tick advanced side by side.
    pub batch_learner_interleave: usize,
    /// The batch learner's stage stand-in, `None` for the real learner.
    pub probe: String,
    pub machine: Machine,
}

#[derive(Clone, Copy, Debug, Serialize)]
pub struct Ratios {
    /// batch env / scalar env, one thread.
    pub env_batch_over_scalar: f64,
    /// batch learner / scalar learner (same cos), one thread.
    pub learner_batch_over_scalar: f64,
    pub batch_env_all_over_1: f64,
    pub batch_learner_all_over_1: f64,
}

/// Size of the workloads; `quick` is for tests.
#[derive(Clone, Copy, Debug)]
pub struct Sizes {
    pub scalar_env_steps: u64,
    pub batch_env_cars: usize,
    pub batch_env_ticks: usize,
    pub scalar_learners: usize,
    pub batch_learners: usize,
    pub episodes: u32,
    /// Untimed warm-up before measuring, in seconds (at least one pass of every workload).
    pub warmup_secs: f64,
}

impl Sizes {
    pub const FULL: Sizes = Sizes {
        scalar_env_steps: 4_000_000,
        batch_env_cars: 4096,
        batch_env_ticks: 8000,
        scalar_learners: 4,
        batch_learners: 64,
        episodes: 3000,
        warmup_secs: 2.0,
    };
    /// Big enough that set-up is a small share of the instructions, small enough for valgrind
    /// (`scripts/zen3_limit.py`, `scripts/zen3_tick.py`).
    /// The learners run 1000 episodes, long enough that CartPole's and Acrobot's episodes are
    /// past their short first ones; 32 batch learners are one group of 4 f64x8 chunks, the
    /// group the batch engine uses (so its cache footprint is the real one).
    pub const PROFILE: Sizes = Sizes {
        scalar_env_steps: 1_000_000,
        batch_env_cars: 1024,
        batch_env_ticks: 2000,
        scalar_learners: 1,
        batch_learners: 32,
        episodes: 1000,
        warmup_secs: 0.0,
    };
    pub const QUICK: Sizes = Sizes {
        scalar_env_steps: 20_000,
        batch_env_cars: 64,
        batch_env_ticks: 200,
        scalar_learners: 1,
        batch_learners: 8,
        episodes: 20,
        warmup_secs: 0.0,
    };
}

/// The four workloads, in the report's order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Workload {
    ScalarEnv,
    BatchEnv,
    ScalarLearner,
    BatchLearner,
}

/// Which workloads to run and how long to warm up: every one and 2 s by default; a profile
/// (`scripts/zen3_limit.py`) runs one, without warm-up, so its instruction counts are that
/// workload's alone.
#[derive(Clone, Copy, Debug)]
pub struct Selection {
    pub only: Option<Workload>,
    pub warmup_secs: Option<f64>,
    /// Lane vectors the batch env steps side by side; None for the build's default
    /// ([`crate::env::batch_env::INTERLEAVE`]).
    pub interleave: Option<usize>,
    /// Chunks the batch learner's tick advances side by side; None for the build's default
    /// ([`batch::INTERLEAVE`]).
    pub learner_interleave: Option<usize>,
    /// A stand-in for one stage of the batch learner's tick (a diagnosis; [`Probe::None`] is
    /// the real learner).
    pub probe: Probe,
}

/// `(car-steps/s, car-steps)` of `work(threads)`, which returns the car-steps it took.
fn rate(pool: &rayon::ThreadPool, work: &(dyn Fn() -> u64 + Sync)) -> (f64, u64) {
    let t = Instant::now();
    let steps = pool.install(work);
    (steps as f64 / t.elapsed().as_secs_f64(), steps)
}

/// The median; NaN (`null` in JSON, "skipped" in the table) for a workload not run.
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// Run the four workloads on `env`, `reps` times each, on 1 thread and on `threads_all`.
pub fn run(
    env: EnvKind,
    sizes: Sizes,
    reps: usize,
    threads_all: usize,
    width: Width,
    select: Selection,
) -> Result<Report, crate::Error> {
    crate::with_env!(env, E => run_env::<E>(env, sizes, reps, threads_all, width, select))
}

// One piece: the four workloads side by side, each a closure over the same configuration,
// environment and sizes, then their timing; apart, each would take the same six arguments.
fn run_env<E: TabularEnv>(
    kind: EnvKind,
    sizes: Sizes,
    reps: usize,
    threads_all: usize,
    width: Width,
    select: Selection,
) -> Result<Report, crate::Error> {
    let pools = [1, threads_all].map(|t| {
        parallel::pool(&parallel::Plan {
            threads: Some(t),
            ..parallel::Plan::default()
        })
    });
    let [p1, pall] = pools;
    let (p1, pall) = (p1?, pall?);
    let cfg = LearnerConfig {
        episodes: sizes.episodes,
        task: Task::of(kind),
        grid: E::default().default_grid(),
        ..LearnerConfig::default()
    };
    let env_params: E = crate::env::with_trig(cfg.env_for::<E>(false), CosKind::Poly);
    let interleave = select.interleave.unwrap_or(INTERLEAVE);
    let learner_interleave = select.learner_interleave.unwrap_or(batch::INTERLEAVE);

    let scalar_env = |threads: usize| -> u64 {
        (0..threads as u64)
            .into_par_iter()
            .map(|t| {
                std::hint::black_box(random_scalar(
                    &env_params,
                    t,
                    sizes.scalar_env_steps as usize,
                ));
                sizes.scalar_env_steps
            })
            .sum()
    };
    let batch_env = |threads: usize| -> u64 {
        (0..threads as u64)
            .into_par_iter()
            .map(|t| {
                let seeds: Vec<u64> = (0..sizes.batch_env_cars as u64)
                    .map(|i| t << 32 | i)
                    .collect();
                BatchEnv::new(env_params, &seeds).run_random_interleaved(
                    width,
                    sizes.batch_env_ticks,
                    interleave,
                )
            })
            .sum()
    };
    let scalar_learner = |threads: usize| -> u64 {
        (0..(sizes.scalar_learners * threads) as u64)
            .into_par_iter()
            .map(|s| scalar::run(&cfg, s).total_steps)
            .sum()
    };
    let batch_learner = |threads: usize| -> u64 {
        let seeds: Vec<u64> = (0..(sizes.batch_learners * threads) as u64).collect();
        seeds
            .par_chunks(batch::group_lanes(width))
            .map(|c| {
                let g = batch::GROUP_CHUNKS;
                batch::run_probe(&cfg, c, width, g, learner_interleave, select.probe)
                    .iter()
                    .map(|o| o.total_steps)
                    .sum::<u64>()
            })
            .sum()
    };
    let all: [(Workload, Work); 4] = [
        (Workload::ScalarEnv, &scalar_env),
        (Workload::BatchEnv, &batch_env),
        (Workload::ScalarLearner, &scalar_learner),
        (Workload::BatchLearner, &batch_learner),
    ];
    // The selected ones (every one by default), by their place in the report.
    let works: Vec<(usize, Work)> = all
        .iter()
        .enumerate()
        .filter(|(_, (w, _))| select.only.is_none_or(|o| o == *w))
        .map(|(i, (_, work))| (i, *work))
        .collect();
    let warmup = select.warmup_secs.unwrap_or(sizes.warmup_secs);
    let m = time_works(&works, [&p1, &pall], threads_all, reps, warmup);
    let ratios = Ratios {
        env_batch_over_scalar: m[1].threads_1 / m[0].threads_1,
        learner_batch_over_scalar: m[3].threads_1 / m[2].threads_1,
        batch_env_all_over_1: m[1].scaling(),
        batch_learner_all_over_1: m[3].scaling(),
    };
    let mut m = m.into_iter();
    let mut next = || m.next().expect("four workloads");
    Ok(Report {
        env: kind,
        scalar_env: next(),
        batch_env: next(),
        scalar_learner: next(),
        batch_learner: next(),
        ratios,
        threads_all,
        reps,
        batch_env_interleave: interleave,
        batch_learner_interleave: learner_interleave,
        probe: format!("{:?}", select.probe),
        machine: Machine::detect(width),
    })
}

/// A workload: its steps on a number of threads.
type Work<'a> = &'a (dyn Fn(usize) -> u64 + Sync);

/// Each workload timed `reps` times on one thread and on `threads_all`, interleaved, after an
/// untimed warm-up: the measures of all four (empty for a workload not selected).
fn time_works(
    works: &[(usize, Work)],
    [p1, pall]: [&rayon::ThreadPool; 2],
    threads_all: usize,
    reps: usize,
    warmup_secs: f64,
) -> Vec<Measure> {
    // Warm-up, untimed: the first second or so of vector work runs markedly slower on these
    // machines (clock ramp / AVX-512 licence), which would otherwise land on whichever workload
    // happens to run first.
    let warm = Instant::now();
    while warm.elapsed().as_secs_f64() < warmup_secs {
        for (_, work) in works {
            pall.install(|| work(threads_all));
        }
    }
    let mut samples = vec![[Vec::new(), Vec::new()]; 4];
    let mut steps = [0u64; 4];
    for _ in 0..reps.max(1) {
        for &(w, work) in works {
            for (col, (pool, t)) in [(p1, 1), (pall, threads_all)].into_iter().enumerate() {
                let (r, n) = rate(pool, &|| work(t));
                samples[w][col].push(r);
                steps[w] += n;
            }
        }
    }
    samples
        .into_iter()
        .zip(steps)
        .map(|([a, b], steps)| Measure {
            threads_1: median(a.clone()),
            threads_all: median(b.clone()),
            samples_1: a,
            samples_all: b,
            steps,
        })
        .collect()
}

impl Report {
    /// The human-readable table.
    pub fn render(&self) -> String {
        let m = |x: f64| {
            if x.is_nan() {
                format!("{:>12}", "skipped")
            } else {
                format!("{:>10.1} M", x / 1e6)
            }
        };
        let mut s = format!(
            "{} ({}): {}/s, median of {} interleaved runs\nmachine: {}, {} cores, {}, lanes {}\n\n",
            self.env,
            self.env.gym_id(),
            self.env.step_word(),
            self.reps,
            self.machine.cpu,
            self.machine.cores,
            self.machine.target_features.join(" "),
            self.machine.lane_width
        );
        s.push_str(&format!(
            "{:<16} {:>12} {:>12} {:>8}\n",
            "workload",
            "1 thread",
            format!("{} threads", self.threads_all),
            "all/1"
        ));
        for (name, x) in [
            ("scalar env", &self.scalar_env),
            ("batch env", &self.batch_env),
            ("scalar learner", &self.scalar_learner),
            ("batch learner", &self.batch_learner),
        ] {
            s.push_str(&format!(
                "{name:<16} {} {} {:>7.2}x\n",
                m(x.threads_1),
                m(x.threads_all),
                x.scaling()
            ));
        }
        let r = &self.ratios;
        s.push_str(&format!(
            "\nbatch / scalar, 1 thread: env {:.1}x, learner {:.1}x\n",
            r.env_batch_over_scalar, r.learner_batch_over_scalar
        ));
        s
    }
}
