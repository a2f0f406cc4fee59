//! # ftql — Mountain Car and (finite-time) tabular Q-learning, exact and fast
//!
//! ftql reproduces, and puts statistics behind, the paper *"A finite-time Q-Learning algorithm with
//! finite-time constraints"*: its Algorithm 1 (tabular Q-learning on Gymnasium's MountainCar-v0) and
//! Algorithm 2 (the same learner plus a finite-time correction of the Q table after each episode,
//! eq. 3.1–3.4), with the paper's Table 1 and Table 3 metrics.
//!
//! The crate is built around one exact *scalar reference* — an environment that reproduces Gymnasium
//! bit for bit ([`env`]), the tutorial's discretisation ([`grid`]), one Xoshiro256++ stream per
//! learner with fixed conversions ([`rng`]), and the two learners ([`learn`]) — so that every faster
//! engine can be tested against it to the last bit.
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
//! ## Map
//!
//! | module | what |
//! |---|---|
//! | [`env`] | Mountain Car params, state, scalar step, cos |
//! | [`grid`] | observation → Q-table row |
//! | [`rng`] | per-seed streams and their conversions |
//! | [`learn`] | config, Q table, [`learn::ql`] (Alg. 1), [`learn::ftql`] (Alg. 2) |
//! | [`finite_time`] | Lemma 1 bound, Table 1, eq. 3.4 root |
//! | [`metrics`] | A, B, C, speed increase |
//! | [`engine`] | runners: scalar reference, SIMD batch, rayon over seeds |
//! | [`bench`] | the throughput measurements behind `ftql bench` |
//! | [`report`] | study outputs: markdown, CSV, JSON, figures |
//! | [`fsio`] | atomic file writes, below every room that writes |
//! | [`pyfmt`] | Python-style float printing for Gymnasium cross-checks |
//! | [`study`] | Monte-Carlo studies: variants, runs, statistics (Table 3 and any TOML study) |
//! | [`stats`] | quantiles, bootstrap, Mann–Whitney U, effect sizes with intervals, hdrhistogram percentiles |
//! | [`simd`] | the lane type batch engines are generic over (`wide` f64x4 / f64x8) |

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
