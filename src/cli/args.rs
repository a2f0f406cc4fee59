//! The flags of `ftql run`, shared by the commands that train (`study` takes its execution flags):
//! every learner option documented once, `--help` generated from these doc comments.

use clap::Args;
use ftql::engine::batch;
use ftql::engine::parallel::{Engine, Plan};
use ftql::learn::defaults::{defaults, ranges};
use ftql::learn::options::{Learner, Options};
use ftql::learn::perturb::change_keys;
use ftql::simd::Width;
use std::path::PathBuf;

/// Hyper-parameters shared by `run` and later study commands: [`Options`], declared once in the
/// library (each field's doc comment is its help), each flag's help ending in the default the
/// learners take ([`defaults`]: the paper's for the tabular learners, rl-baselines3-zoo's for the
/// deep ones); a flag of the other family is refused.
#[derive(Debug)]
pub struct LearnerArgs {
    pub options: Options,
}

impl clap::FromArgMatches for LearnerArgs {
    fn from_arg_matches(m: &clap::ArgMatches) -> Result<Self, clap::Error> {
        Ok(LearnerArgs {
            options: <Options as clap::FromArgMatches>::from_arg_matches(m)?,
        })
    }
    fn update_from_arg_matches(&mut self, m: &clap::ArgMatches) -> Result<(), clap::Error> {
        clap::FromArgMatches::update_from_arg_matches(&mut self.options, m)
    }
}

impl Args for LearnerArgs {
    fn augment_args(cmd: clap::Command) -> clap::Command {
        with_defaults(Options::augment_args(cmd))
    }
    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        with_defaults(Options::augment_args_for_update(cmd))
    }
}

impl LearnerArgs {
    /// The validated learner these flags describe.
    pub fn learner(&self) -> anyhow::Result<Learner> {
        Ok(self.options.to_learner()?)
    }
}

/// Each learner flag's help with its allowed values and default appended, and `--shift`'s with
/// the names it takes.
fn with_defaults(mut cmd: clap::Command) -> clap::Command {
    let allowed = ranges();
    let ids: Vec<String> = cmd
        .get_arguments()
        .map(|a| a.get_id().to_string())
        .collect();
    let defaults = defaults();
    for key in ids {
        let mut add = String::new();
        if let Some(r) = allowed.get(&key) {
            add += &format!(". Allowed: {r}");
        }
        if let Some(d) = defaults.get(&key) {
            add += &format!(". Default: {d}");
        }
        if key == "shift" {
            add += &format!(". Names: {}", change_keys());
        }
        if add.is_empty() {
            continue;
        }
        cmd = cmd.mut_arg(key, |a| {
            let append = |h: Option<&clap::builder::StyledStr>| {
                h.map(|h| format!("{}{add}", h.to_string().trim_end_matches('.')))
            };
            let (help, long) = (append(a.get_help()), append(a.get_long_help()));
            let a = match help {
                Some(h) => a.help(h),
                None => a,
            };
            match long {
                Some(h) => a.long_help(h),
                None => a,
            }
        });
    }
    cmd
}

#[derive(Debug, Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub learner: LearnerArgs,
    /// Seed of the learner's Xoshiro256++ stream; with --seeds, the first of S, S+1, ...
    #[arg(long, alias = "base-seed", default_value_t = 0, value_parser = seed_arg)]
    pub seed: u64,
    /// Train N independent learners (seeds S..S+N) and write one summary row per seed.
    #[arg(long, value_name = "N", value_parser = count_arg)]
    pub seeds: Option<u64>,
    #[command(flatten)]
    pub exec: ExecArgs,
    /// Write CSV to FILE: one row per episode (one learner), or one row per seed (--seeds).
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// [ql, ftql, one learner] Save the learned Q table as a numpy .npy file. Float64, C order;
    /// its shape: the grid's counts, then the actions, e.g. (19, 15, 3) on Mountain Car's
    /// default grid, (6, 6, 12, 12, 2) on CartPole's; a toy-text task's (states, actions).
    /// `numpy.load` reads it, `--q-init file --q-file` starts from it, `ftql eval --q-file`
    /// evaluates it.
    #[arg(long, value_name = "FILE.npy")]
    pub save_q: Option<PathBuf>,
    /// [deep, one learner] Save the trained network as a safetensors file. Its metadata holds
    /// its architecture, environment, options and seed: `ftql eval --model` evaluates it,
    /// `ftql.load` (Python) acts with it, `safetensors.numpy.load_file` reads its tensors.
    #[arg(long, value_name = "FILE.safetensors")]
    pub save_model: Option<PathBuf>,
}

/// How learners are run; shared by the commands that train many of them.
#[derive(Debug, Args)]
pub struct ExecArgs {
    /// Engine: scalar (the reference) or batch (one learner per SIMD lane). Default: scalar for one
    /// learner, batch with --seeds. The batch engine needs --cos poly (the default).
    #[arg(long, value_enum)]
    pub engine: Option<Engine>,
    /// Worker threads (1..=1024). Default: every core.
    #[arg(long)]
    pub threads: Option<usize>,
    /// SIMD lane width of the batch engine.
    #[arg(long, value_enum, default_value_t = Width::default())]
    pub width: Width,
    /// Chunks of lanes a batch-engine tick advances side by side (one of 1, 2, 4; the build's
    /// default otherwise; runs with noise or a shift take one at a time). Results do not depend
    /// on it; for tests across builds and measurement.
    #[arg(long, hide = true, value_parser = parse_interleave)]
    pub interleave: Option<usize>,
}

/// A count (`--seeds`, `--chunk`): a whole number, a negative one refused as such (`u64`'s own
/// parser answers "invalid digit"); its upper bound is checked where it is used.
pub fn count_arg(s: &str) -> Result<u64, String> {
    whole(s, "must be at least 1")
}

/// A seed (`--seed`, `--base-seed`): a whole number from 0 to 2^64 - 1.
pub fn seed_arg(s: &str) -> Result<u64, String> {
    whole(s, "a seed is at least 0")
}

fn whole(s: &str, negative: &str) -> Result<u64, String> {
    match s.trim().parse::<i128>() {
        Ok(v) if v < 0 => Err(format!("{v} is negative: {negative}")),
        Ok(v) => u64::try_from(v).map_err(|_| format!("{v} is above the largest, {}", u64::MAX)),
        Err(_) => Err(format!("'{s}' is not a whole number")),
    }
}

/// One of [`batch::INTERLEAVES`] (`--interleave`, `--learner-interleave`).
pub fn parse_interleave(s: &str) -> Result<usize, String> {
    s.parse()
        .ok()
        .filter(|k| batch::INTERLEAVES.contains(k))
        .ok_or_else(|| format!("allowed values are {:?}", batch::INTERLEAVES))
}

impl ExecArgs {
    pub fn plan(&self, default_engine: Engine) -> Plan {
        let d = Plan::default();
        Plan {
            engine: self.engine.unwrap_or(default_engine),
            width: self.width,
            threads: self.threads,
            interleave: self.interleave.unwrap_or(d.interleave),
            ..d
        }
    }
}

/// Largest --seeds.
pub const MAX_SEEDS: u64 = 100_000_000;
