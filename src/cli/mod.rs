//! Subcommands, one file each. Every flag is documented once, here or in its file, and `--help` is
//! generated from those doc comments.

mod args;
mod bench;
mod bound;
mod deep;
mod defaults;
mod draw;
mod envs;
mod eval;
mod gif;
pub mod help;
mod output;
mod replay;
mod run;
mod solve;
mod study;

use clap::{Parser, Subcommand};

/// (Finite-time) Q-learning and the DQN family on Gymnasium-exact classic control: exact, fast, and
/// with statistics.
///
/// Reproduces "A finite-time Q-Learning algorithm with finite-time constraints" (Algorithm 1: Q-learning;
/// Algorithm 2: finite-time Q-learning) on MountainCar-v0, CartPole-v1 and Acrobot-v1, beside DQN,
/// Double, Dueling, Rainbow and their finite-time versions, and on Gymnasium's toy-text tasks
/// (FrozenLake, CliffWalking, Taxi), where Q* is computed exactly.
#[derive(Debug, Parser)]
#[command(
    name = "ftql",
    version,
    propagate_version = true,
    allow_negative_numbers = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Train a learner (Algorithm 1 or 2, or a deep learner) and print A, B, C and the first
    /// success; a deep learner also its greedy evaluation.
    #[command(allow_negative_numbers = true)]
    Run(Box<args::RunArgs>),
    /// Evaluate a saved network (`run --save-model`) or Q table (`run --save-q`) greedily, as
    /// training's final evaluation does, also under perturbations.
    #[command(allow_negative_numbers = true)]
    Eval(Box<eval::EvalArgs>),
    /// Step an environment through a list of actions and print every state as CSV (the toy-text
    /// tasks from `reset(seed=S)`, as Gymnasium).
    #[command(allow_negative_numbers = true)]
    Replay(replay::ReplayArgs),
    /// Exact optimal values of a toy-text task by value iteration on its model: V*(s0), and Q*
    /// as a float64 .npy.
    #[command(allow_negative_numbers = true)]
    Solve(Box<solve::SolveArgs>),
    /// Lemma 1's settling-time bound and its sensitivities; `--table1` recomputes the paper's Table 1.
    #[command(allow_negative_numbers = true)]
    Bound(bound::BoundArgs),
    /// The paper's Table 3 as distributions over many seeds: QL and FTQL k = 10, 1, 0.1.
    #[command(allow_negative_numbers = true)]
    Table3(study::Table3Args),
    /// Run any study file (named variants of every option) with the same statistics and outputs.
    #[command(allow_negative_numbers = true)]
    Study(study::StudyArgs),
    /// Combine the shard folders of one study (`--shard I/N`) into its results.
    Merge(study::MergeArgs),
    /// Measure car-steps/s of the scalar and batch environment and learners, 1 thread and all cores.
    Bench(bench::BenchArgs),
    /// List the environments and the parameters each takes, with defaults and allowed ranges.
    Envs(envs::EnvsArgs),
    /// Every learner option's default on each environment, as the code applies it.
    Defaults(defaults::DefaultsArgs),
}

pub fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Run(a) => run::run(*a),
        Command::Eval(a) => eval::eval(*a),
        Command::Replay(a) => replay::replay(a),
        Command::Solve(a) => solve::solve(*a),
        Command::Bound(a) => bound::bound(a),
        Command::Bench(a) => bench::bench(a),
        Command::Table3(a) => study::table3(a),
        Command::Study(a) => study::study(a),
        Command::Merge(a) => study::merge(a),
        Command::Envs(a) => envs::envs(a),
        Command::Defaults(a) => defaults::defaults(a),
    }
}

/// Bad input found by the CLI itself (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Usage(pub String);

pub fn usage(msg: impl Into<String>) -> anyhow::Error {
    Usage(msg.into()).into()
}

/// 2 for bad input (ours or the library's), 1 for anything else.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    for cause in e.chain() {
        if cause.is::<Usage>() || cause.is::<ftql::ConfigError>() {
            return 2;
        }
        if let Some(err) = cause.downcast_ref::<ftql::Error>() {
            return if err.is_usage() { 2 } else { 1 };
        }
    }
    1
}
