use super::output::AtomicFile;
use super::usage;
use clap::{Args, ValueEnum};
use ftql::engine::{RunOutput, scalar};
use ftql::env::CosKind;
use ftql::grid::Grid;
use ftql::learn::{FiniteTime, LearnerConfig, QInit, Reference, Schedule, Target};
use ftql::metrics::cell;
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Algo {
    /// Algorithm 1: tabular Q-learning.
    Ql,
    /// Algorithm 2: finite-time Q-learning.
    Ftql,
}

/// Hyper-parameters shared by `run` and later study commands. Defaults are the paper's.
#[derive(Debug, Args)]
pub struct LearnerArgs {
    /// Algorithm: ql (Algorithm 1) or ftql (Algorithm 2).
    #[arg(long, value_enum, default_value_t = Algo::Ql)]
    pub algo: Algo,
    /// Learning rate alpha, 0 < alpha <= 1.
    #[arg(long, default_value_t = 0.2)]
    pub alpha: f64,
    /// Discount factor gamma, 0 <= gamma <= 1.
    #[arg(long, default_value_t = 0.9)]
    pub gamma: f64,
    /// Initial exploration rate epsilon0, 0 <= epsilon <= 1.
    #[arg(long, default_value_t = 0.8)]
    pub epsilon: f64,
    /// Number of episodes M (1..=10000000).
    #[arg(long, default_value_t = 3000)]
    pub episodes: u32,
    /// Epsilon schedule: linear (epsilon -= epsilon0/M after each episode) or constant.
    #[arg(long, value_enum, default_value_t = Schedule::Linear)]
    pub schedule: Schedule,
    /// Initial Q values: zero (paper) or uniform in [-1, 1) (tutorial).
    #[arg(long, value_enum, default_value_t = QInit::Zero)]
    pub q_init: QInit,
    /// Reward of the terminating step (Gymnasium: -1; the paper's text: 0.5).
    #[arg(long, default_value_t = -1.0)]
    pub goal_reward: f64,
    /// Discretisation: tutorial (19 x 15 rounding grid) or NxM uniform bins, e.g. 40x30.
    #[arg(long, default_value = "tutorial")]
    pub grid: Grid,
    /// Window length w for A, B, C (1..=episodes).
    #[arg(long, default_value_t = 10)]
    pub window: u32,
    /// Cosine of the dynamics: libm (Gymnasium-exact) or poly (the engines' shared polynomial).
    #[arg(long, default_value = "libm")]
    pub cos: CosKind,
    /// [ftql] Gain k of the finite-time condition, k > 0. Default 1.
    #[arg(long, help_heading = "Algorithm 2 (--algo ftql)")]
    pub k: Option<f64>,
    /// [ftql] Exponent r, 0 < r < 1. Default 0.5.
    #[arg(long, help_heading = "Algorithm 2 (--algo ftql)")]
    pub r: Option<f64>,
    /// [ftql] Optimal return R*. Default 200 (the paper's; real returns never reach it).
    #[arg(long, help_heading = "Algorithm 2 (--algo ftql)")]
    pub r_star: Option<f64>,
    /// [ftql] Step size eta of the correction, any finite number. Default: alpha.
    #[arg(long, help_heading = "Algorithm 2 (--algo ftql)")]
    pub eta: Option<f64>,
    /// [ftql] Entries corrected: last (the episode's last state-action pair) or episode (every visit, by 1/T).
    #[arg(long, value_enum, help_heading = "Algorithm 2 (--algo ftql)")]
    pub target: Option<Target>,
    /// [ftql] Reference return after a correction: corrected (R_hat) or observed (R_t).
    #[arg(long, value_enum, help_heading = "Algorithm 2 (--algo ftql)")]
    pub reference: Option<Reference>,
}

impl LearnerArgs {
    /// The validated learner configuration these flags describe.
    pub fn config(&self) -> anyhow::Result<LearnerConfig> {
        let finite_time = match self.algo {
            Algo::Ql => {
                let given = [
                    ("--k", self.k.is_some()),
                    ("--r", self.r.is_some()),
                    ("--r-star", self.r_star.is_some()),
                    ("--eta", self.eta.is_some()),
                    ("--target", self.target.is_some()),
                    ("--reference", self.reference.is_some()),
                ];
                if let Some((flag, _)) = given.iter().find(|g| g.1) {
                    return Err(usage(format!("{flag} applies only to --algo ftql")));
                }
                None
            }
            Algo::Ftql => {
                let d = FiniteTime::paper(1.0);
                Some(FiniteTime {
                    k: self.k.unwrap_or(d.k),
                    r: self.r.unwrap_or(d.r),
                    r_star: self.r_star.unwrap_or(d.r_star),
                    eta: self.eta.unwrap_or(self.alpha),
                    target: self.target.unwrap_or(d.target),
                    reference: self.reference.unwrap_or(d.reference),
                })
            }
        };
        let cfg = LearnerConfig {
            alpha: self.alpha,
            gamma: self.gamma,
            epsilon: self.epsilon,
            episodes: self.episodes,
            schedule: self.schedule,
            q_init: self.q_init,
            goal_reward: self.goal_reward,
            grid: self.grid,
            window: self.window,
            cos: self.cos,
            finite_time,
        };
        cfg.validate()?;
        Ok(cfg)
    }
}

#[derive(Debug, Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub learner: LearnerArgs,
    /// Seed of the learner's Xoshiro256++ stream.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write one CSV row per episode (episode, return, steps, epsilon, ft_fired, r_ref) to FILE.
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
}

pub fn run(a: RunArgs) -> anyhow::Result<()> {
    let cfg = a.learner.config()?;
    let mut out = a.out.as_deref().map(AtomicFile::create).transpose()?;
    let res = scalar::run(&cfg, a.seed);
    print!("{}", summary(&cfg, &res));
    if let (Some(file), Some(path)) = (out.as_mut(), a.out.as_ref()) {
        let mut w = csv::Writer::from_writer(file.writer());
        for rec in &res.episodes {
            w.serialize(rec).map_err(|source| ftql::Error::Csv {
                path: path.display().to_string(),
                source,
            })?;
        }
        w.flush()?;
        drop(w);
        out.take().unwrap().commit()?;
        println!(
            "wrote {} episode rows to {}",
            res.episodes.len(),
            path.display()
        );
    }
    Ok(())
}

/// One-line description of every hyper-parameter (CleanRL: log what ran).
pub fn describe(cfg: &LearnerConfig) -> String {
    let mut s = format!(
        "algo={} alpha={} gamma={} epsilon={} episodes={} schedule={:?} q-init={:?} goal-reward={} grid={} window={} cos={}",
        cfg.algo_name(),
        cfg.alpha,
        cfg.gamma,
        cfg.epsilon,
        cfg.episodes,
        cfg.schedule,
        cfg.q_init,
        cfg.goal_reward,
        cfg.grid,
        cfg.window,
        cfg.cos
    )
    .to_lowercase();
    if let Some(ft) = &cfg.finite_time {
        s.push_str(
            &format!(
                " k={} r={} r-star={} eta={} target={:?} reference={:?}",
                ft.k, ft.r, ft.r_star, ft.eta, ft.target, ft.reference
            )
            .to_lowercase(),
        );
    }
    s
}

fn summary(cfg: &LearnerConfig, res: &RunOutput) -> String {
    let m = &res.metrics;
    let never = || "never".to_string();
    let first = match (
        m.first_success_episode,
        res.steps_to_first_success,
        res.wall_ns_to_first_success,
    ) {
        (Some(e), Some(s), Some(ns)) => {
            format!("episode {e}, after {s} steps, {:.3} ms", ns as f64 * 1e-6)
        }
        _ => never(),
    };
    let or_never = |s: String| if s.is_empty() { never() } else { s };
    let mut out = format!("ftql run seed={} {}\n", res.seed, describe(cfg));
    out.push_str(&format!(
        "  A (first successful window)      {}\n",
        or_never(cell(&m.a))
    ));
    out.push_str(&format!(
        "  B (3 successful windows in a row) {}\n",
        or_never(cell(&m.b))
    ));
    out.push_str(&format!(
        "  C (successful windows after B)    {}\n",
        or_never(cell(&m.c))
    ));
    out.push_str(&format!("  first success                     {first}\n"));
    if cfg.finite_time.is_some() {
        let fired = res.episodes.iter().filter(|e| e.ft_fired).count();
        out.push_str(&format!(
            "  finite-time corrections           {fired} of {} episodes\n",
            res.episodes.len()
        ));
    }
    out.push_str(&format!(
        "  run                               {} steps in {:.3} s, {:.2} M steps/s\n",
        res.total_steps,
        res.wall_ns as f64 * 1e-9,
        res.steps_per_sec() * 1e-6
    ));
    out
}
