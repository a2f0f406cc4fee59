use super::usage;
use clap::Args;
use ftql::engine::parallel::{self, Engine, Plan, RunSummary};
use ftql::engine::{RunOutput, batch, scalar};
use ftql::env::CosKind;
use ftql::grid::Grid;
use ftql::learn::options::{Algo, Options};
use ftql::learn::{LearnerConfig, QInit, Reference, Schedule, Target};
use ftql::metrics::cell;
use ftql::report::atomic::AtomicFile;
use ftql::simd::Width;
use std::path::PathBuf;
use std::time::Instant;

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
    /// Cosine of the dynamics: poly (the engines' shared polynomial, within 1e-12 of Gymnasium) or
    /// libm (Gymnasium-exact, scalar engine only).
    #[arg(long, default_value = "poly")]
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
    /// The flags as study-file options (so both go through one validation path).
    pub fn options(&self) -> Options {
        Options {
            algo: Some(self.algo),
            alpha: Some(self.alpha),
            gamma: Some(self.gamma),
            epsilon: Some(self.epsilon),
            episodes: Some(self.episodes),
            schedule: Some(self.schedule),
            q_init: Some(self.q_init),
            goal_reward: Some(self.goal_reward),
            grid: Some(self.grid),
            window: Some(self.window),
            cos: Some(self.cos),
            k: self.k,
            r: self.r,
            r_star: self.r_star,
            eta: self.eta,
            target: self.target,
            reference: self.reference,
        }
    }

    /// The validated learner configuration these flags describe.
    pub fn config(&self) -> anyhow::Result<LearnerConfig> {
        Ok(self.options().to_config()?)
    }
}

#[derive(Debug, Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub learner: LearnerArgs,
    /// Seed of the learner's Xoshiro256++ stream; with --seeds, the first of S, S+1, ...
    #[arg(long, alias = "base-seed", default_value_t = 0)]
    pub seed: u64,
    /// Train N independent learners (seeds S..S+N) and write one summary row per seed.
    #[arg(long, value_name = "N")]
    pub seeds: Option<u64>,
    #[command(flatten)]
    pub exec: ExecArgs,
    /// Write CSV to FILE: one row per episode (one learner), or one row per seed (--seeds).
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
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
}

impl ExecArgs {
    pub fn plan(&self, default_engine: Engine) -> Plan {
        Plan {
            engine: self.engine.unwrap_or(default_engine),
            width: self.width,
            threads: self.threads,
            ..Plan::default()
        }
    }
}

/// Largest --seeds.
pub const MAX_SEEDS: u64 = 100_000_000;

pub fn run(a: RunArgs) -> anyhow::Result<()> {
    let cfg = a.learner.config()?;
    match a.seeds {
        None => run_one(&a, &cfg),
        Some(n) => run_many(&a, &cfg, n),
    }
}

fn run_one(a: &RunArgs, cfg: &LearnerConfig) -> anyhow::Result<()> {
    let plan = a.exec.plan(Engine::Scalar);
    parallel::check_plan(cfg, &plan)?;
    let mut out = a.out.as_deref().map(AtomicFile::create).transpose()?;
    let res = match plan.engine {
        Engine::Scalar => scalar::run(cfg, a.seed),
        Engine::Batch => batch::run(cfg, &[a.seed], plan.width).remove(0),
    };
    print!("{}", summary(cfg, &res));
    if let (Some(file), Some(path)) = (out.as_mut(), a.out.as_ref()) {
        write_csv(file, path, &res.episodes)?;
        out.take().unwrap().commit()?;
        println!(
            "wrote {} episode rows to {}",
            res.episodes.len(),
            path.display()
        );
    }
    Ok(())
}

fn run_many(a: &RunArgs, cfg: &LearnerConfig, n: u64) -> anyhow::Result<()> {
    if !(1..=MAX_SEEDS).contains(&n) {
        return Err(usage(format!(
            "invalid value {n} for --seeds: allowed range is 1..=100000000"
        )));
    }
    let Some(last) = a.seed.checked_add(n - 1) else {
        return Err(usage(format!(
            "--seed {} + --seeds {n} overflows u64",
            a.seed
        )));
    };
    let plan = a.exec.plan(Engine::Batch);
    parallel::check_plan(cfg, &plan)?;
    let mut out = a.out.as_deref().map(AtomicFile::create).transpose()?;
    let seeds: Vec<u64> = (a.seed..=last).collect();
    let start = Instant::now();
    let rows = parallel::run_seeds(cfg, &seeds, &plan)?;
    let wall = start.elapsed().as_secs_f64();
    print!("{}", summary_many(cfg, &plan, &rows, wall));
    if let (Some(file), Some(path)) = (out.as_mut(), a.out.as_ref()) {
        write_csv(file, path, &rows)?;
        out.take().unwrap().commit()?;
        println!("wrote {} seed rows to {}", rows.len(), path.display());
    }
    Ok(())
}

fn write_csv<T: serde::Serialize>(
    file: &mut AtomicFile,
    path: &std::path::Path,
    rows: &[T],
) -> anyhow::Result<()> {
    let mut w = csv::Writer::from_writer(file.writer());
    for r in rows {
        w.serialize(r).map_err(|source| ftql::Error::Csv {
            path: path.display().to_string(),
            source,
        })?;
    }
    w.flush()?;
    Ok(())
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    Some(ftql::stats::quantile(&v, 0.5))
}

fn summary_many(cfg: &LearnerConfig, plan: &Plan, rows: &[RunSummary], wall: f64) -> String {
    let n = rows.len();
    let steps: u64 = rows.iter().map(|r| r.total_steps).sum();
    let succ: Vec<f64> = rows
        .iter()
        .filter_map(|r| r.first_success_episode.map(f64::from))
        .collect();
    let a_hi: Vec<f64> = rows
        .iter()
        .filter_map(|r| r.a.map(|a| a.hi as f64))
        .collect();
    let fmt_med = |v: Vec<f64>| {
        median(v)
            .map(|m| format!("{m}"))
            .unwrap_or_else(|| "never".into())
    };
    let mut s = format!(
        "ftql run seeds={}..={} engine={} width={} threads={} {}\n",
        rows.first().map(|r| r.seed).unwrap_or(0),
        rows.last().map(|r| r.seed).unwrap_or(0),
        plan.engine,
        plan.width,
        plan.threads
            .map(|t| t.to_string())
            .unwrap_or_else(|| "all".into()),
        describe(cfg)
    );
    s.push_str(&format!(
        "  learners reaching the top          {} of {n} ({:.1}%)\n",
        succ.len(),
        100.0 * succ.len() as f64 / n as f64
    ));
    s.push_str(&format!(
        "  median first success episode       {}\n",
        fmt_med(succ)
    ));
    s.push_str(&format!(
        "  median end of A (successful window) {}\n",
        fmt_med(a_hi)
    ));
    s.push_str(&format!(
        "  run                                {steps} car-steps in {wall:.3} s, {:.1} M car-steps/s\n",
        steps as f64 / wall / 1e6
    ));
    s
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
