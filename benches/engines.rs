//! `cargo bench`: car-steps/s of the environment and the learners, scalar vs batch, both lane
//! widths. Throughput is in elements = car-steps, so criterion reports car-steps/s. Inputs (cars,
//! seeds, configs) are built outside the timed closures.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group};
use ftql::engine::{batch, scalar};
use ftql::env::batch::BatchEnv;
use ftql::env::{Action, CosKind, MountainCar, Params};
use ftql::learn::LearnerConfig;
use ftql::rng::Stream;
use ftql::simd::Width;
use std::hint::black_box;
use std::time::Duration;

fn env_step(c: &mut Criterion) {
    let p = Params {
        cos: CosKind::Poly,
        ..Params::default()
    };
    let mut g = c.benchmark_group("env_step");
    g.measurement_time(Duration::from_secs(3)).sample_size(20);

    let steps = 100_000u64;
    g.throughput(Throughput::Elements(steps));
    for cos in [CosKind::Libm, CosKind::Poly] {
        let params = Params { cos, ..p };
        let mut s = Stream::new(1);
        let mut env = MountainCar::new(params);
        env.reset(s.next_f64());
        let actions: Vec<Action> = (0..steps)
            .map(|_| Action::from_index(s.action()).unwrap())
            .collect();
        g.bench_function(BenchmarkId::new("scalar", cos), |b| {
            b.iter(|| {
                for &a in &actions {
                    let out = env.step(a);
                    if out.terminated || out.truncated {
                        env.reset_to(-0.5, 0.0);
                    }
                }
                black_box(env.state())
            })
        });
    }

    let cars = 4096usize;
    let ticks = 100usize;
    g.throughput(Throughput::Elements((cars * ticks) as u64));
    for width in [Width::X4, Width::X8] {
        let seeds: Vec<u64> = (0..cars as u64).collect();
        let mut env = BatchEnv::new(p, &seeds);
        g.bench_function(BenchmarkId::new("batch", width), |b| {
            b.iter(|| black_box(env.run_random(width, ticks)))
        });
    }
    g.finish();
}

fn learner(c: &mut Criterion) {
    let cfg = LearnerConfig {
        episodes: 300,
        ..LearnerConfig::default()
    };
    let mut g = c.benchmark_group("learner");
    g.measurement_time(Duration::from_secs(4)).sample_size(10);

    // Learner runs are whole runs; their car-steps are counted once, beforehand.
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

criterion_group!(benches, env_step, learner);

// criterion_main!'s `main`, with the embedded font registered first: criterion draws its report
// plots through the plotters text backend this crate selects (ab_glyph), which has no system fonts.
fn main() {
    ftql::report::plots::register_font();
    benches();
    Criterion::default().configure_from_args().final_summary();
}
