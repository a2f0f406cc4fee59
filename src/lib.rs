//! # ftql: Gymnasium's classic-control and toy-text tasks and the paper's Q-learners, exact and fast
//!
//! ftql reproduces, and puts statistics behind, the paper *"A finite-time Q-Learning algorithm with
//! finite-time constraints"*: its Algorithm 1 (tabular Q-learning) and Algorithm 2 (the same learner
//! plus a finite-time correction of the Q table after each episode, eq. 3.1–3.4), the paper's
//! Table 1–3 metrics and its deep baselines (the DQN family and Rainbow, and finite-time versions
//! of them), on Gymnasium's MountainCar-v0 (the paper's task), CartPole-v1 and Acrobot-v1, and on
//! its toy-text tasks FrozenLake-v1, FrozenLake8x8-v1, CliffWalking-v1, CliffWalkingSlippery-v1
//! and Taxi-v4, where the exact optimum Q* is computed too ([`learn::tabular::exact`]).
//!
//! Everything is built on one exact *scalar reference*: environments that reproduce Gymnasium
//! bit for bit ([`mod@env`]), the tutorial's discretisation ([`grid`]), one Xoshiro256++ stream per
//! learner with fixed conversions ([`rng`]), and the learners ([`learn`]). Every faster engine
//! (SIMD lanes, batches, threads; [`engine`]) is tested against it to the last bit, and every build
//! level gives the same bits. Studies of thousands to millions of runs ([`study`]) turn the runs
//! into the statistics of `docs/statistics.md` ([`stats`]) and into reports ([`report`]).
//!
//! ## Quick start
//!
//! ```
//! use ftql::engine::scalar::run;
//! use ftql::learn::LearnerConfig;
//!
//! // Algorithm 1 on the paper's hyper-parameters, shortened to 300 episodes for the doc test.
//! let cfg = LearnerConfig { episodes: 300, ..LearnerConfig::default() };
//! cfg.validate().unwrap();
//! let out = run(&cfg, 1);
//! assert_eq!(out.episodes.len(), 300);
//! // Every failed episode returns exactly -200 under the default reward.
//! assert!(out.episodes.iter().all(|e| e.ret >= -200.0));
//! println!("A = {:?}, first success = {:?}", out.metrics.a, out.metrics.first_success_episode);
//! ```
//!
//! ## Features
//!
//! `cli` (on by default) adds the command line's option parsing (clap), the report's Markdown and
//! figures (plotters) and `ftql defaults`' tables; `--no-default-features` builds the
//! environments, learners, engines and studies without them.
//!
//! ## Map
//!
//! Arrows run downward: a module uses only those below it in its room (`scripts/check_layout.py`).
//!
//! | module | what |
//! |---|---|
//! | [`mod@env`] | the environments (Mountain Car, CartPole, Acrobot; the toy-text FrozenLake, CliffWalking, Taxi with their models): parameters, scalar step, SIMD lanes, Gymnasium vector envs, the registry |
//! | [`grid`] | observation to Q-table row |
//! | [`rng`] | per-seed streams and their conversions |
//! | [`numpy_random`] | numpy's `SeedSequence` and `PCG64`, for Gymnasium's own seeding |
//! | [`learn`] | learner options, the tabular learners ([`learn::ql`], Algorithm 1; [`learn::ftql`], Algorithm 2), the exact optimum Q* ([`learn::tabular::exact`]), the deep learners, perturbations, robustness suites |
//! | [`nn`] | the network room: matrix kernel, MLP, Adam, loss; no reinforcement learning in it |
//! | [`finite_time`] | Lemma 1's bound, Table 1, the root of eq. 3.4 |
//! | [`metrics`] | A, B, C, first success, the speed increase |
//! | [`engine`] | runners: scalar reference, SIMD batch, rayon over seeds |
//! | [`study`] | Monte-Carlo studies: variants, chunks, resume, shards, merge, statistics |
//! | [`stats`] | quantiles, bootstrap, Mann–Whitney U, Holm, effect sizes with intervals, hdrhistogram percentiles |
//! | [`report`] | study outputs: Markdown, CSV, JSON, figures |
//! | [`mod@bench`] | the throughput measurements behind `ftql bench` |
//! | [`simd`] | the lane type batch engines are generic over (`wide` f64x4 / f64x8) |
//! | [`cpu`] | the start-up check that this build may run on this CPU |
//! | [`fsio`] | atomic file writes, below every room that writes |
//! | [`pyfmt`] | Python-style float printing for Gymnasium cross-checks |
//! | [`error`] | the library's typed errors, which the binary maps to exit codes |

pub mod bench;
pub mod cpu;
pub mod engine;
pub mod env;
pub mod error;
pub mod finite_time;
pub mod fsio;
#[doc(hidden)]
pub mod fuzzing;
pub mod grid;
pub mod learn;
pub mod metrics;
pub mod nn;
pub mod numpy_random;
pub mod pyfmt;
pub mod report;
pub mod rng;
pub mod simd;
pub mod stats;
pub mod study;

pub use error::{ConfigError, Error, Result};
