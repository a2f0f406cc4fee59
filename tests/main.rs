//! One integration-test binary (ripgrep style). Modules:
//!
//! * `golden`  — the environment against Gymnasium MountainCar-v0 recordings (tests/data/);
//! * `classic` — CartPole-v1 and Acrobot-v1 against Gymnasium recordings (tests/data/);
//! * `oracle`  — the learners against a line-by-line transcription of the tutorial's loop;
//! * `perturb` — docs#perturbations's options by hand: what each changes, draw order, the numpy reset;
//! * `engines` — the batch (SIMD) engine against the scalar reference, lane by lane, bit for bit;
//! * `table1`  — the paper's Table 1 and Table 3 formulas;
//! * `cli`     — the binary as a user runs it: outputs, exit codes, no partial files;
//! * `builds`  — builds for other CPU levels: the same results bit for bit, each on its oldest CPU;
//! * `studies` — interruption (SIGKILL, SIGINT) and --resume, shards and merge;
//! * `nn`      — the network room against PyTorch-computed fixtures and finite differences;
//! * `deep`    — the DQN family: an SB3 step against PyTorch, determinism, budgets;
//! * `models`  — `run --save-model`, `--save-q` and `ftql eval`: saved learners evaluate as in training;
//! * `numpy_random` — numpy's SeedSequence and PCG64 against numpy's own outputs;
//! * `props`   — property tests (proptest): engines, statistics and eq. 3.4 against references;
//! * `fuzz_regressions` — the fuzz targets' checks on the committed corpus and past crashes;
//! * `claims`  — scripts/check_claims.py fails, naming the line, when a stated number is changed.

mod builds;
mod claims;
mod classic;
mod cli;
mod common;
mod deep;
mod engines;
mod fuzz_regressions;
mod golden;
mod models;
mod nn;
mod numpy_random;
mod oracle;
mod perturb;
mod props;
mod rainbow;
mod robust_envs;
mod studies;
mod table1;
mod toy_text;
