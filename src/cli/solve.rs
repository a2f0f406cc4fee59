//! `ftql solve`: exact optimal values of a discrete task by value iteration on its model
//! (docs#exact-values), Q* written as a float64 `.npy` of shape (states, actions).

use super::args::LearnerArgs;
use super::usage;
use clap::Args;
use ftql::fsio::AtomicFile;
use ftql::learn::tabular::exact::{self, value_iteration};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct SolveArgs {
    /// The task (--env), its parameters, its time limit and --gamma, read as `ftql run` reads
    /// them; the learners' other options do not change Q*.
    #[command(flatten)]
    pub learner: LearnerArgs,
    /// Stop when value iteration's error bound, gamma / (1 - gamma) times the last sweep's
    /// largest change, is at most TOL (so |Q - Q*| <= TOL everywhere). Allowed: 0 < TOL <= 1.
    #[arg(long, default_value_t = 1e-10)]
    pub tol: f64,
    /// Also solve the task cut at T steps, by backward induction: the optimum of the
    /// time-limited task, whose best policy depends on the steps left (`--horizon 100` is
    /// FrozenLake's time limit). Without it, Q* is the optimum of the discounted task without a
    /// time limit. Allowed: 1..=1000000.
    #[arg(long, value_name = "T")]
    pub horizon: Option<u32>,
    /// Write Q* here as a float64 .npy of shape (states, actions) (with --horizon, the first
    /// step's Q of the task cut at T steps): `numpy.load` reads it, `ftql run --q-init file
    /// --q-file` starts from it.
    #[arg(long, value_name = "FILE.npy")]
    pub out: Option<PathBuf>,
}

pub fn solve(a: SolveArgs) -> anyhow::Result<()> {
    let cfg = a.learner.options.to_config()?;
    let kind = cfg.task.kind();
    ftql::with_env!(kind, E => solve_env::<E>(&cfg, &a))
}

/// What `solve` refuses of a task with a model: a hidden state, action noise, a time limit
/// without `--horizon` (Q* has none), a horizon out of range.
fn solvable<E: ftql::learn::TabularEnv>(
    task: &dyn ftql::env::model::DiscreteTask,
    env: &E,
    a: &SolveArgs,
) -> anyhow::Result<()> {
    if task.observations() < task.states() {
        return Err(usage(format!(
            "--env {}: with a fickle passenger the state has a hidden part (the fickleness), so \
             the observed task is not a Markov decision process and has no Q* over its \
             observations; use --fickle-passenger 0",
            E::SPEC.name
        )));
    }
    let settings = env.settings();
    if settings.action_noise != 0.0 {
        return Err(usage(format!(
            "--action-noise {}: solve computes the optimum of the noise-free task, which action \
             noise changes; leave it at 0",
            settings.action_noise
        )));
    }
    let default_steps = E::default().settings().max_steps;
    if a.horizon.is_none() && settings.max_steps != default_steps {
        return Err(usage(format!(
            "--max-steps {}: Q* is the optimum of the discounted task without a time limit, which \
             --max-steps does not change; --horizon {} gives the optimum of the task cut at that \
             many steps",
            settings.max_steps, settings.max_steps
        )));
    }
    if let Some(t) = a.horizon
        && !(1..=ftql::env::MAX_STEPS).contains(&t)
    {
        return Err(usage(format!(
            "invalid value {t} for --horizon: allowed range is 1..={}",
            ftql::env::MAX_STEPS
        )));
    }
    Ok(())
}

fn solve_env<E: ftql::learn::TabularEnv>(
    cfg: &ftql::learn::LearnerConfig,
    a: &SolveArgs,
) -> anyhow::Result<()> {
    let env: E = cfg.env_for(false);
    let Some(task) = env.as_discrete() else {
        return Err(usage(format!(
            "--env {}: solve needs a task with a known finite model (a toy-text task: {})",
            E::SPEC.name,
            ftql::env::EnvKind::discrete_names()
        )));
    };
    solvable::<E>(task, &env, a)?;
    let settings = env.settings();
    let file = a.out.as_deref().map(AtomicFile::create).transpose()?;
    let sol = value_iteration(task, E::N_ACTIONS, cfg.gamma, a.tol)?;
    let scale = exact::value_scale(task, E::N_ACTIONS, cfg.gamma);
    let mut out = String::new();
    out += &format!(
        "{} ({}) gamma={} tol={:e}: {} states x {} actions, {} sweeps, |Q - Q*| <= {:e} \
         (value scale max|r|/(1-gamma) = {:.3e})\n",
        E::SPEC.name,
        E::SPEC.gym_id,
        cfg.gamma,
        a.tol,
        sol.states,
        sol.actions,
        sol.sweeps,
        sol.tol,
        scale
    );
    out += &format!(
        "V*(s0) over the start distribution (discounted, no time limit): {}\n",
        sol.v_start
    );
    let fh = a
        .horizon
        .map(|t| exact::finite_horizon(task, E::N_ACTIONS, cfg.gamma, t));
    if let Some(fh) = &fh {
        out += &format!(
            "V*_{}(s0) of the task cut at {} steps (backward induction): {}\n",
            fh.horizon, fh.horizon, fh.v_start
        );
    }
    out += &format!(
        "best return of an episode within {} steps (undiscounted, over policies and outcomes): {}\n",
        settings.max_steps,
        exact::best_return(task, E::N_ACTIONS, settings.max_steps)
    );
    if let Some(t) = E::SPEC.reward_threshold {
        out += &format!("Gymnasium's reward_threshold: {t}\n");
    }
    out += "start_state,probability,v_star\n";
    for (s, &p) in sol.start.iter().enumerate().filter(|(_, p)| **p > 0.0) {
        out += &format!("{s},{p},{}\n", sol.v[s]);
    }
    if let (Some(mut f), Some(path)) = (file, a.out.as_ref()) {
        let (q, what) = match &fh {
            Some(fh) => (&fh.q, format!("Q of the first of {} steps", fh.horizon)),
            None => (&sol.q, "Q*".to_string()),
        };
        f.writer().write_all(&exact::table_npy(q, sol.states)?)?;
        f.commit()?;
        out += &format!(
            "wrote {what} ({}, {}) to {}\n",
            sol.states,
            sol.actions,
            path.display()
        );
    }
    print!("{out}");
    Ok(())
}
