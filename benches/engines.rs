//! `cargo bench`: steps/s of every environment and of the learners on it, scalar vs batch, both
//! lane widths. Throughput is in elements = environment steps, so criterion reports steps/s.
//! Inputs (cars, seeds, configs) are built outside the timed closures. Benchmark ids read
//! `env_step/<env>/...` and `learner/<env>/...`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group};
use ftql::engine::{batch, scalar};
use ftql::env::batch_env::BatchEnv;
use ftql::env::{CosKind, EnvKind, LaneEnv};
use ftql::learn::profile::Profile;
use ftql::learn::{LearnerConfig, Task};
use ftql::rng::{Stream, unit_to_index};
use ftql::simd::Width;
use std::hint::black_box;
use std::time::Duration;

/// One car of `E` stepped through pre-drawn random actions (reset to the start box's middle when
/// an episode ends, so the timed loop draws nothing), and a batch of 4096 random-action cars.
fn env_step_of<E: LaneEnv>(c: &mut Criterion) {
    let mut g = c.benchmark_group(format!("env_step/{}", E::SPEC.name));
    g.measurement_time(Duration::from_secs(3)).sample_size(20);
    let steps = 100_000u64;
    g.throughput(Throughput::Elements(steps));
    for trig in [CosKind::Libm, CosKind::Poly] {
        let env = ftql::env::with_trig(E::default(), trig);
        let mut s = Stream::new(1);
        let start = env.reset(|| 0.5);
        let actions: Vec<usize> = (0..steps)
            .map(|_| unit_to_index(s.next_f64(), E::N_ACTIONS))
            .collect();
        // The dynamics draws of the tasks that take one every step (the toy-text tasks).
        let noisy = env.dynamics_noisy();
        let us: Vec<f64> = (0..steps).map(|_| s.next_f64()).collect();
        g.bench_function(BenchmarkId::new("scalar", trig), |b| {
            b.iter(|| {
                let mut st = start;
                let mut n = 0;
                for (&a, &u) in actions.iter().zip(&us) {
                    st = env.step(&st, a, noisy.then_some(u));
                    n += 1;
                    if env.terminated(&st) || n >= env.settings().max_steps {
                        st = start;
                        n = 0;
                    }
                }
                black_box(st)
            })
        });
    }
    let cars = 4096usize;
    let ticks = 100usize;
    g.throughput(Throughput::Elements((cars * ticks) as u64));
    let env = ftql::env::with_trig(E::default(), CosKind::Poly);
    for width in [Width::X4, Width::X8] {
        let seeds: Vec<u64> = (0..cars as u64).collect();
        let mut b_env = BatchEnv::new(env, &seeds);
        g.bench_function(BenchmarkId::new("batch", width), |b| {
            b.iter(|| black_box(b_env.run_random(width, ticks)))
        });
    }
    g.finish();
}

fn env_step(c: &mut Criterion) {
    env_step_of::<ftql::env::Params>(c);
    env_step_of::<ftql::env::cartpole::CartPole>(c);
    env_step_of::<ftql::env::acrobot::Acrobot>(c);
    env_step_of::<ftql::env::frozenlake::FrozenLake>(c);
    env_step_of::<ftql::env::frozenlake::FrozenLake8x8>(c);
    env_step_of::<ftql::env::cliffwalking::CliffWalking>(c);
    env_step_of::<ftql::env::cliffwalking::CliffWalkingSlippery>(c);
    env_step_of::<ftql::env::taxi::Taxi>(c);
}

/// Algorithm 1 with the paper's defaults on `kind`, 300 episodes: one scalar learner, and 64 in
/// lanes of each width.
fn learner_on(c: &mut Criterion, kind: EnvKind) {
    let cfg = LearnerConfig {
        episodes: 300,
        task: Task::of(kind),
        grid: ftql::with_env!(kind, E => E::default().default_grid()),
        ..LearnerConfig::default()
    };
    cfg.validate().expect("valid config");
    let mut g = c.benchmark_group(format!("learner/{kind}"));
    g.measurement_time(Duration::from_secs(4)).sample_size(10);

    // Learner runs are whole runs; their steps are counted once, beforehand.
    let seed = 3u64;
    let steps = scalar::run(&cfg, seed).total_steps;
    g.throughput(Throughput::Elements(steps));
    g.bench_function("scalar", |b| {
        b.iter(|| black_box(scalar::run(&cfg, seed).total_steps))
    });

    let seeds: Vec<u64> = (0..64).collect();
    let steps: u64 = seeds
        .iter()
        .map(|&s| scalar::run(&cfg, s).total_steps)
        .sum();
    g.throughput(Throughput::Elements(steps));
    for width in [Width::X4, Width::X8] {
        g.bench_function(BenchmarkId::new("batch", width), |b| {
            b.iter(|| black_box(batch::run(&cfg, &seeds, width).len()))
        });
    }
    g.finish();
}

fn learner(c: &mut Criterion) {
    for kind in EnvKind::ALL {
        learner_on(c, *kind);
    }
}

criterion_group!(benches, env_step, learner);

// criterion_main!'s `main`, with the embedded font registered first: criterion draws its report
// plots through the plotters text backend this crate selects (ab_glyph), which has no system fonts.
fn main() {
    ftql::report::plots::register_font();
    benches();
    Criterion::default().configure_from_args().final_summary();
}
