//! `ftql eval`: the greedy evaluation of a saved network (`--model`, written by `ftql run
//! --save-model`) or Q table (`--q-file`, written by `--save-q`), printed as training prints its
//! own. With the training run's defaults (its episodes, seed and suite, no `--shift`) the numbers
//! are the training run's final evaluation, bit for bit.

use super::gif::{Film, STRIP_FRAMES};
use super::output::{Flags, header};
use super::usage;
use clap::Args;
use ftql::env::{CosKind, EnvKind, Params};
use ftql::fsio::AtomicFile;
use ftql::grid::Grid;
use ftql::learn::Task;
use ftql::learn::deep::model::Model;
use ftql::learn::options::{Algo, Learner, Options};
use ftql::learn::perturb::EnvChanges;
use ftql::learn::profile::Profile;
use ftql::learn::robustness::{self, Episode, EvalResult};
use ftql::learn::{QInit, QTable};
use ftql::rng::Stream;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// A network saved by `ftql run --save-model` (safetensors; its metadata holds the
    /// environment, the options and the seed).
    #[arg(
        long,
        value_name = "FILE.safetensors",
        required_unless_present = "q_file",
        conflicts_with = "q_file"
    )]
    pub model: Option<PathBuf>,
    /// A Q table saved by `ftql run --save-q` (.npy). The file holds no options: give the
    /// training run's --env, --grid, --grid-low, --grid-high, --cos (and --goal-reward).
    #[arg(long, value_name = "FILE.npy")]
    pub q_file: Option<PathBuf>,
    /// Greedy episodes (1..=1000000). Default: the training run's --eval-episodes (--model; 100
    /// if it had none), 100 (--q-file).
    #[arg(long)]
    pub episodes: Option<u32>,
    /// Seed whose evaluation stream (its fifth split, docs#deep-random-streams) draws the start states.
    /// Default: the model's training seed (--model), 0 (--q-file): the training run's own.
    #[arg(long, value_parser = super::args::seed_arg)]
    pub seed: Option<u64>,
    /// Also the success rate under each condition of the environment's robustness suite.
    /// Default: as the training run (--model), off (--q-file).
    #[arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "BOOL")]
    pub robustness: Option<bool>,
    /// Evaluate in the task with these values changed, NAME=VALUE[,NAME=VALUE..], the names of
    /// `ftql run --shift` (e.g. link_mass_2=1.2, force_mag=8, action_noise=0.1).
    #[arg(long, value_name = "NAME=VALUE,..", allow_hyphen_values = true)]
    pub shift: Option<EnvChanges>,
    /// The environment. --model: checked against the model's (refused if it differs); --q-file:
    /// the table's (default mountaincar).
    #[arg(long, value_enum)]
    pub env: Option<EnvKind>,
    /// [--q-file] The training run's grid (default tutorial on mountaincar).
    #[arg(long)]
    pub grid: Option<Grid>,
    /// [--q-file] The training run's --grid-low, comma-separated.
    #[arg(
        long,
        value_name = "LOW,..",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub grid_low: Option<Vec<f64>>,
    /// [--q-file] The training run's --grid-high, comma-separated.
    #[arg(
        long,
        value_name = "HIGH,..",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub grid_high: Option<Vec<f64>>,
    /// [--q-file] The training run's --cos.
    #[arg(long)]
    pub cos: Option<CosKind>,
    /// [--q-file, mountaincar] The training run's --goal-reward.
    #[arg(long)]
    pub goal_reward: Option<f64>,
    /// Also draw the evaluation's first greedy episode (the seed's, in the task --shift gives)
    /// as an animated GIF at Gymnasium's frame rate for the task.
    #[arg(long, value_name = "FILE.gif")]
    pub gif: Option<PathBuf>,
    /// Also draw that episode as a PNG strip of six of its frames, the first and the last among
    /// them (for a README).
    #[arg(long, value_name = "FILE.png")]
    pub strip: Option<PathBuf>,
}

const MAX_EPISODES: u32 = 1_000_000;

pub fn eval(a: EvalArgs) -> anyhow::Result<()> {
    if let Some(n) = a.episodes
        && !(1..=MAX_EPISODES).contains(&n)
    {
        return Err(usage(format!(
            "invalid value {n} for --episodes: allowed range is 1..={MAX_EPISODES}"
        )));
    }
    let changes = a.shift.clone().unwrap_or_default();
    // The picture files are opened first, so that a path that cannot be written fails before
    // the evaluation runs.
    let watch = Watch {
        gif: a.gif.as_deref().map(AtomicFile::create).transpose()?,
        strip: a.strip.as_deref().map(AtomicFile::create).transpose()?,
    };
    match (&a.model, &a.q_file) {
        (Some(path), _) => eval_model(&a, path, &changes, watch),
        (None, Some(path)) => eval_table(&a, path, &changes, watch),
        (None, None) => Err(usage("give --model FILE.safetensors or --q-file FILE.npy")),
    }
}

fn eval_model(
    a: &EvalArgs,
    path: &std::path::Path,
    changes: &EnvChanges,
    watch: Watch,
) -> anyhow::Result<()> {
    for (flag, set) in [
        ("--grid", a.grid.is_some()),
        ("--grid-low", a.grid_low.is_some()),
        ("--grid-high", a.grid_high.is_some()),
        ("--cos", a.cos.is_some()),
        ("--goal-reward", a.goal_reward.is_some()),
    ] {
        if set {
            return Err(usage(format!(
                "{flag} applies only to --q-file: a model file holds its own options"
            )));
        }
    }
    let model = Model::load(path)?;
    if let Some(env) = a.env {
        model
            .check_env(env)
            .map_err(|e| usage(format!("{}: {e}", path.display())))?;
    }
    let trained = model.cfg.eval_episodes;
    let episodes = a
        .episodes
        .unwrap_or(if trained > 0 { trained } else { 100 });
    let robust = a.robustness.unwrap_or(model.cfg.robustness);
    let seed = a.seed.unwrap_or(model.seed);
    let e = model.evaluate(episodes, robust, changes, seed)?;
    let mut all = Flags::default();
    all.set("model", path.display());
    all.set("env", model.cfg.env);
    all.set("episodes", episodes);
    all.set("seed", seed);
    all.set("robustness", robust);
    shift_flag(&mut all, changes);
    // The model's learner and network, from its file, as a shell comment.
    all.comment(&format!(
        "{} {}",
        model.cfg.algo_name(),
        model.architecture().replace(' ', ",")
    ));
    print!("{}", header(&all));
    print!("{}", rows(model.cfg.env, &e));
    let same = a.episodes.is_none_or(|n| n == trained)
        && robust == model.cfg.robustness
        && seed == model.seed
        && changes.is_empty();
    if same && let Some(t) = &model.eval {
        println!(
            "  the training run's final evaluation {}",
            if *t == e { "is the same" } else { "DIFFERS" }
        );
    }
    if watch.wanted() {
        let mut policy = model.policy();
        let mut act = |obs: &[f64]| {
            let o: Vec<f32> = obs.iter().map(|&x| x as f32).collect();
            policy.predict(&o)[0]
        };
        let kind = model.cfg.env;
        let watched = if kind == EnvKind::MountainCar {
            record(&changes.shift(model.cfg.env_params())?, seed, &mut act)
        } else {
            let task = Task::of(kind).changed(changes)?;
            ftql::with_env!(kind, E => record(&task.env::<E>(model.cfg.cos), seed, &mut act))
        };
        watch.write(kind, seed, watched)?;
    }
    Ok(())
}

fn eval_table(
    a: &EvalArgs,
    path: &std::path::Path,
    changes: &EnvChanges,
    watch: Watch,
) -> anyhow::Result<()> {
    let episodes = a.episodes.unwrap_or(100);
    let mut opts = Options::default();
    opts.common.algo = Some(Algo::Ql);
    opts.common.env = a.env;
    opts.common.cos = a.cos;
    opts.common.eval_episodes = Some(episodes);
    opts.common.robustness = a.robustness;
    opts.tabular.grid = a.grid;
    opts.tabular.grid_low = a.grid_low.clone();
    opts.tabular.grid_high = a.grid_high.clone();
    opts.tabular.q_init = Some(QInit::File);
    opts.tabular.q_file = Some(path.to_path_buf());
    if let Some(g) = a.goal_reward {
        opts.params.0.insert("goal_reward".into(), g);
    }
    let Learner::Tabular(mut cfg) = opts.to_learner()? else {
        unreachable!("ql is tabular")
    };
    cfg.eval_episodes = episodes;
    if !changes.is_empty() {
        cfg.task = Task::changed(cfg.task, changes)?;
    }
    let q = cfg.q_file.expect("the table was read");
    let table = QTable::with_actions(q.values.to_vec(), cfg.n_actions());
    let seed = a.seed.unwrap_or(0);
    let e = robustness::evaluate_table(&cfg, &table, seed);
    let mut all = Flags::default();
    all.set("q-file", path.display());
    all.set("env", cfg.task.kind());
    if !cfg.task.kind().is_discrete() {
        all.set("grid", cfg.grid);
    }
    all.set("episodes", episodes);
    all.set("seed", seed);
    all.set("robustness", cfg.robustness);
    shift_flag(&mut all, changes);
    print!("{}", header(&all));
    print!("{}", rows(cfg.task.kind(), &e));
    if watch.wanted() {
        let kind = cfg.task.kind();
        let watched = if kind == EnvKind::MountainCar {
            let mut act =
                |o: &[f64]| table.argmax(cfg.grid.state_index([o[0] as f32, o[1] as f32]));
            record(&cfg.task.env::<Params>(cfg.cos), seed, &mut act)
        } else {
            ftql::with_env!(kind, E => {
                let grid = cfg.discretiser::<E>();
                record(&cfg.task.env::<E>(cfg.cos), seed, &mut |o| table.argmax(grid.index(o)))
            })
        };
        watch.write(kind, seed, watched)?;
    }
    Ok(())
}

/// The states of the evaluation's first greedy episode of `policy` in `env` (`seed`'s
/// evaluation stream, as [`robustness::evaluate_table`] and the models' evaluation draw it).
fn record<E: Profile>(env: &E, seed: u64, policy: &mut dyn FnMut(&[f64]) -> usize) -> Watched {
    let [.., mut stream] = Stream::split::<5>(seed);
    let mut states = Vec::new();
    let e = robustness::episode(env, &mut stream, policy, &mut |s| {
        states.push(s.as_ref().to_vec())
    });
    Watched {
        states,
        success: env.success(e.ret, e.terminated, e.steps),
        episode: e,
    }
}

/// A recorded episode: its states, the start's first, its end, and whether it is a success by
/// docs#success's rule.
struct Watched {
    states: Vec<Vec<f64>>,
    episode: Episode,
    success: bool,
}

/// The files of `--gif` and `--strip`, opened before the evaluation.
struct Watch {
    gif: Option<AtomicFile>,
    strip: Option<AtomicFile>,
}

impl Watch {
    fn wanted(&self) -> bool {
        self.gif.is_some() || self.strip.is_some()
    }

    /// The episode drawn and written, and a line that says so.
    fn write(self, kind: EnvKind, seed: u64, w: Watched) -> anyhow::Result<()> {
        let (film, e) = (Film::draw(kind, &w.states), w.episode);
        let mut wrote = Vec::new();
        if let Some(mut file) = self.gif {
            file.writer().write_all(&film.gif()?)?;
            wrote.push(format!(
                "{} ({} frames at {} fps)",
                file.target().display(),
                film.frames.len(),
                film.fps
            ));
            file.commit()?;
        }
        if let Some(mut file) = self.strip {
            file.writer().write_all(&film.strip()?)?;
            wrote.push(format!(
                "{} ({} frames)",
                file.target().display(),
                STRIP_FRAMES.min(film.frames.len())
            ));
            file.commit()?;
        }
        println!(
            "  greedy episode 1 of seed {seed}: {} steps, return {}, {}, {} -> {}",
            e.steps,
            e.ret,
            if e.terminated {
                "terminated"
            } else {
                "time limit"
            },
            if w.success { "a success" } else { "no success" },
            wrote.join(", ")
        );
        Ok(())
    }
}

fn shift_flag(f: &mut Flags, c: &EnvChanges) {
    if !c.is_empty() {
        f.set("shift", c);
    }
}

/// The lines `ftql run` prints for its final evaluation.
fn rows(env: EnvKind, e: &EvalResult) -> String {
    let mut s = format!(
        "  greedy evaluation ({} episode{})  mean return {:.2}, success rate {:.1}%\n",
        e.episodes,
        if e.episodes == 1 { "" } else { "s" },
        e.mean_return,
        100.0 * e.success_rate
    );
    if let Some(r) = &e.robust_success {
        s += &format!(
            "  under perturbations (success)     {}\n",
            robustness::describe(env, r)
        );
    }
    s
}
