//! The deep workloads of `ftql bench --deep`, measured in one run with the repetitions interleaved:
//!
//! * **FMA peak** — the core's f32 multiply-add peak ([`crate::nn::peak`]), the denominator;
//! * **training step** — one DQN gradient step at the zoo's sizes (`2 -> 256 -> 256 -> 3`, batch
//!   128): target forward, online forward and backward, clipping, Adam; as steps/s and as GFLOP/s
//!   (each multiply-add of the three passes counted as 2 flops), and their share of the peak;
//! * **largest product** — the 128 x 256 x 256 GEMM of the hidden layer alone, GFLOP/s: what the
//!   kernel reaches without the rest of the step around it;
//! * **zoo run** — a DQN run with the zoo's settings cut to a shorter step budget, in environment
//!   steps/s: one seed on one thread, and one seed per thread on every core (the "many seeds"
//!   workload), beside SB3's 627 env steps/s on one core of this machine type;
//! * **Rainbow training step** — one gradient step of the `rainbow` preset at the zoo's sizes
//!   (trunk `2 -> 256 -> 256`, a dueling C51 head of noisy layers with 51 atoms, batch 128):
//!   prioritized sampling, noise for the online and the target network, the double C51 target and
//!   its projection, the weighted cross-entropy, backward, clipping, Adam, priority updates;
//! * **Rainbow run** — the `rainbow` preset cut to the zoo run's step budget, one seed on one
//!   thread, in environment steps/s.

use super::Machine;
use crate::learn::deep::nstep::NStep;
use crate::learn::deep::replay::{Batch, Replay};
use crate::learn::deep::{DeepConfig, dqn};
use crate::nn::peak;
use crate::rng::Stream;
use crate::simd::Width;
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// SB3's DQN with the zoo's MountainCar-v0 settings, env steps/s on one core, measured with SB3 on this machine type.
pub const SB3_ENV_STEPS_PER_SEC: f64 = 627.0;

#[derive(Clone, Copy, Debug)]
pub struct DeepSizes {
    pub peak_iters: u64,
    pub train_steps: usize,
    pub zoo_total_steps: u64,
    pub zoo_net: &'static [usize],
    pub rainbow_atoms: u32,
}

impl DeepSizes {
    pub const FULL: DeepSizes = DeepSizes {
        peak_iters: 40_000_000,
        train_steps: 300,
        zoo_total_steps: 20_000,
        zoo_net: &[256, 256],
        rainbow_atoms: 51,
    };
    pub const QUICK: DeepSizes = DeepSizes {
        peak_iters: 100_000,
        train_steps: 3,
        zoo_total_steps: 1_200,
        zoo_net: &[16, 16],
        rainbow_atoms: 11,
    };
}

#[derive(Clone, Debug, Serialize)]
pub struct Samples {
    pub median: f64,
    pub samples: Vec<f64>,
}

impl Samples {
    fn of(v: Vec<f64>) -> Self {
        let mut s = v.clone();
        s.sort_by(|a, b| a.total_cmp(b));
        Samples {
            median: s[s.len() / 2],
            samples: v,
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct DeepReport {
    pub peak_gflops: Samples,
    pub peak_isa: &'static str,
    pub train_steps_per_sec: Samples,
    pub train_gflops: Samples,
    /// Multiply-adds of one gradient step.
    pub train_macs: u64,
    /// GFLOP/s of the largest product of a step (batch x 256 x 256) alone.
    pub gemm_gflops: Samples,
    /// Its shape, `m x n x k`.
    pub gemm_shape: (usize, usize, usize),
    pub zoo_total_steps: u64,
    pub zoo_env_steps_per_sec_1: Samples,
    pub zoo_env_steps_per_sec_all: Samples,
    pub threads_all: usize,
    pub rainbow_train_steps_per_sec: Samples,
    pub rainbow_env_steps_per_sec_1: Samples,
    pub reps: usize,
    pub machine: Machine,
}

/// Multiply-adds of one plain-DQN gradient step: target forward and online forward of the batch,
/// then the weight gradients of every layer and the input gradients of every layer but the first.
pub fn train_step_macs(cfg: &DeepConfig) -> u64 {
    let spec = dqn::net_spec(cfg);
    let b = cfg.batch_size as u64;
    let all: u64 = spec.layers.iter().map(|l| (l.inp * l.out) as u64).sum();
    let first = (spec.layers[0].inp * spec.layers[0].out) as u64;
    b * (all + all + all + (all - first))
}

use crate::learn::deep::nstep::obs as ftql_obs;

fn trainer_and_batch(cfg: &DeepConfig) -> (dqn::Trainer, Replay, Batch) {
    let tr = dqn::Trainer::new(dqn::Trainer::init(cfg, &mut Stream::new(1)), cfg);
    let mut s = Stream::new(2);
    let mut replay = if cfg.per {
        Replay::prioritized(cfg.buffer_size, cfg.per_alpha, cfg.per_eps)
    } else {
        Replay::new(cfg.buffer_size)
    };
    for _ in 0..cfg.buffer_size {
        let obs = [s.uniform(-1.2, 0.6) as f32, s.uniform(-0.07, 0.07) as f32];
        let next_obs = [s.uniform(-1.2, 0.6) as f32, s.uniform(-0.07, 0.07) as f32];
        replay.push(&NStep {
            obs: ftql_obs(&obs),
            action: s.action(),
            reward: -1.0,
            next_obs: ftql_obs(&next_obs),
            done: s.next_f64() < 0.01,
            discount: cfg.gamma as f32,
            steps: 1,
        });
    }
    let batch = Batch::new(cfg.batch_size);
    (tr, replay, batch)
}

// One piece: each rep times the figures in turn (interleaved, so that a slow phase of the
// machine falls on all of them), on the trainers, buffers and streams built once above it.
pub fn run(sizes: DeepSizes, reps: usize, threads_all: usize) -> Result<DeepReport, crate::Error> {
    let cfg = DeepConfig {
        net: sizes.zoo_net.to_vec(),
        total_steps: sizes.zoo_total_steps,
        eval_episodes: 0,
        ..DeepConfig::zoo()
    };
    cfg.validate()?;
    let pool = |t: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .map_err(|e| crate::Error::Input(format!("cannot start {t} threads: {e}")))
    };
    let (p1, pall) = (pool(1)?, pool(threads_all)?);
    let (mut tr, replay, mut batch) = trainer_and_batch(&cfg);
    let rcfg = DeepConfig {
        net: sizes.zoo_net.to_vec(),
        total_steps: sizes.zoo_total_steps,
        eval_episodes: 0,
        atoms: sizes.rainbow_atoms,
        ..DeepConfig::rainbow()
    };
    rcfg.validate()?;
    let (mut rtr, mut rreplay, mut rbatch) = trainer_and_batch(&rcfg);
    let mut noise = Stream::new(4);
    let (mut rsteps, mut r1) = (vec![], vec![]);
    let mut rs = Stream::new(3);
    let macs = train_step_macs(&cfg);
    let (mut pk, mut steps, mut gf, mut z1, mut zall) = (vec![], vec![], vec![], vec![], vec![]);
    let mut gm = vec![];
    // The gemm of the first layer's shape: the batch by the widths.
    let gemm_shape = (cfg.batch_size, cfg.net[cfg.net.len() - 1], cfg.net[0]);
    let mut isa = "";
    for _ in 0..reps.max(1) {
        let p = peak::fma_peak(sizes.peak_iters, 3);
        isa = p.isa;
        pk.push(p.gflops);
        // SAFETY: as in dqn::run: FTZ/DAZ for this thread while the closure runs.
        let secs = unsafe {
            no_denormals::no_denormals(|| {
                let t = Instant::now();
                for _ in 0..sizes.train_steps {
                    replay.sample(&mut rs, &mut batch);
                    tr.step(&batch, None);
                }
                t.elapsed().as_secs_f64()
            })
        };
        steps.push(sizes.train_steps as f64 / secs);
        // SAFETY: as above.
        let rsecs = unsafe {
            no_denormals::no_denormals(|| {
                let t = Instant::now();
                for _ in 0..sizes.train_steps {
                    rreplay.sample_with(&mut rs, &mut rbatch, 0.4);
                    rtr.step(&rbatch, Some(&mut noise));
                    rreplay.update_priorities(&rbatch.slots, rtr.errors());
                }
                t.elapsed().as_secs_f64()
            })
        };
        rsteps.push(sizes.train_steps as f64 / rsecs);
        gm.push(gemm_gflops(gemm_shape, sizes.train_steps * 4));
        gf.push(2.0 * macs as f64 * sizes.train_steps as f64 / secs / 1e9);
        let zoo = |threads: usize| -> f64 {
            let t = Instant::now();
            let total: u64 = (0..threads as u64)
                .into_par_iter()
                .map(|s| dqn::run(&cfg, s).total_steps)
                .sum();
            total as f64 / t.elapsed().as_secs_f64()
        };
        z1.push(p1.install(|| zoo(1)));
        zall.push(pall.install(|| zoo(threads_all)));
        let t = Instant::now();
        let n = dqn::run(&rcfg, 0).total_steps;
        r1.push(n as f64 / t.elapsed().as_secs_f64());
    }
    Ok(DeepReport {
        peak_gflops: Samples::of(pk),
        peak_isa: isa,
        train_steps_per_sec: Samples::of(steps),
        train_gflops: Samples::of(gf),
        train_macs: macs,
        gemm_gflops: Samples::of(gm),
        gemm_shape,
        zoo_total_steps: sizes.zoo_total_steps,
        zoo_env_steps_per_sec_1: Samples::of(z1),
        zoo_env_steps_per_sec_all: Samples::of(zall),
        threads_all,
        rainbow_train_steps_per_sec: Samples::of(rsteps),
        rainbow_env_steps_per_sec_1: Samples::of(r1),
        reps,
        machine: Machine::detect(Width::default()),
    })
}

/// GFLOP/s of `iters` f32 gemms of shape `(m, n, k)` (the kernel alone, on fixed inputs).
fn gemm_gflops((m, n, k): (usize, usize, usize), iters: usize) -> f64 {
    let a: Vec<f32> = (0..m * k).map(|i| (i % 7) as f32 * 0.1).collect();
    let b: Vec<f32> = (0..k * n).map(|i| (i % 5) as f32 * 0.1).collect();
    let mut c = vec![0.0f32; m * n];
    let t = Instant::now();
    for _ in 0..iters {
        crate::nn::gemm::gemm(
            m,
            n,
            k,
            &a,
            k,
            1,
            &b,
            n,
            &mut c,
            n,
            crate::nn::gemm::Start::Zero,
            false,
        );
        std::hint::black_box(&mut c);
    }
    2.0 * (m * n * k * iters) as f64 / t.elapsed().as_secs_f64() / 1e9
}

impl DeepReport {
    pub fn render(&self) -> String {
        let peak = self.peak_gflops.median;
        let share = self.train_gflops.median / peak;
        let (z1, za) = (
            self.zoo_env_steps_per_sec_1.median,
            self.zoo_env_steps_per_sec_all.median,
        );
        let per_core = za / self.threads_all as f64;
        let mut s = format!(
            "the deep learners: medians of {} interleaved runs\nmachine: {}, {} cores, {}\n\n",
            self.reps,
            self.machine.cpu,
            self.machine.cores,
            self.machine.target_features.join(" ")
        );
        s.push_str(&format!(
            "f32 FMA peak, 1 core ({})          {:>9.1} GFLOP/s\n",
            self.peak_isa, peak
        ));
        s.push_str(&format!(
            "training step (zoo sizes, batch 128)   {:>9.1} steps/s  {:>7.1} GFLOP/s  {:>5.1}% of peak  ({:.1} M multiply-adds a step)\n",
            self.train_steps_per_sec.median,
            self.train_gflops.median,
            100.0 * share,
            self.train_macs as f64 / 1e6
        ));
        let (gm, gn, gk) = self.gemm_shape;
        s.push_str(&format!(
            "largest product alone ({gm}x{gn}x{gk})    {:>9.1} GFLOP/s  {:>5.1}% of peak\n",
            self.gemm_gflops.median,
            100.0 * self.gemm_gflops.median / peak
        ));
        s.push_str(&format!(
            "zoo run ({} steps), 1 seed, 1 thread  {:>9.0} env steps/s  ({:.2}x SB3's {SB3_ENV_STEPS_PER_SEC})\n",
            self.zoo_total_steps,
            z1,
            z1 / SB3_ENV_STEPS_PER_SEC
        ));
        s.push_str(&format!(
            "zoo run, {} seeds on {} threads         {:>9.0} env steps/s  ({:.0} per core, {:.2}x one thread)\n",
            self.threads_all,
            self.threads_all,
            za,
            per_core,
            za / z1
        ));
        let r1 = self.rainbow_env_steps_per_sec_1.median;
        s.push_str(&format!(
            "Rainbow training step (same sizes)     {:>9.1} steps/s  ({:.2}x the DQN step's time)\n",
            self.rainbow_train_steps_per_sec.median,
            self.train_steps_per_sec.median / self.rainbow_train_steps_per_sec.median
        ));
        s.push_str(&format!(
            "Rainbow run ({} steps), 1 seed, 1 thread {:>7.0} env steps/s  ({:.2}x SB3's DQN rate, {:.2}x ours)\n",
            self.zoo_total_steps,
            r1,
            r1 / SB3_ENV_STEPS_PER_SEC,
            r1 / z1
        ));
        s
    }
}
