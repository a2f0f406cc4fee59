//! `ftql run`: one tabular learner (its A, B, C, first success and per-episode CSV), or many with
//! `--seeds` on the batch engine; deep learners go to [`super::deep`].

use super::usage;
use ftql::engine::parallel::{self, Engine, Plan, RunSummary};
use ftql::engine::{EpisodeRecord, RunOutput, batch, scalar};
use ftql::env::Params;
use ftql::fsio::AtomicFile;
use ftql::learn::LearnerConfig;
use ftql::learn::options::Learner;
use ftql::learn::tabular::exact;
use std::time::Instant;

use super::args::RunArgs;
use super::output::{abc_lines, median, seed_range, summary_sink, write_csv, write_csv_extra};
use std::io::Write;

pub fn run(a: RunArgs) -> anyhow::Result<()> {
    match (a.learner.learner()?, a.seeds) {
        (Learner::Tabular(cfg), None) => run_one(&a, &cfg),
        (Learner::Tabular(cfg), Some(n)) => run_many(&a, &cfg, n),
        (Learner::Deep(cfg), seeds) => super::deep::run_deep(&a, &cfg, seeds),
    }
}

fn run_one(a: &RunArgs, cfg: &LearnerConfig) -> anyhow::Result<()> {
    if a.save_model.is_some() {
        return Err(usage(
            "--save-model saves a deep learner's network: a tabular learner's table is saved by --save-q",
        ));
    }
    let plan = a.exec.plan(Engine::Scalar);
    parallel::check_plan(cfg, &plan)?;
    ftql::learn::tabular::exact::check_config(cfg)?;
    let mut out = a.out.as_deref().map(AtomicFile::create).transpose()?;
    // Created before the work, so an unwritable path fails at once (exit 2) and no file appears.
    let save_q = a.save_q.as_deref().map(AtomicFile::create).transpose()?;
    let mut say = summary_sink(a.out.as_deref());
    let res = match plan.engine {
        Engine::Scalar => scalar::run(cfg, a.seed),
        Engine::Batch => batch::run(cfg, &[a.seed], plan.width).remove(0),
    };
    write!(say, "{}", summary(cfg, &res))?;
    if cfg.eval_episodes > 0 {
        let e = ftql::learn::robustness::evaluate_table(cfg, &res.q, a.seed);
        writeln!(
            say,
            "  greedy evaluation ({} episodes)  mean return {:.2}, success rate {:.1}%",
            e.episodes,
            e.mean_return,
            100.0 * e.success_rate
        )?;
        if let Some(r) = e.robust_success {
            writeln!(
                say,
                "  under perturbations (success)     {}",
                ftql::learn::robustness::describe(cfg.task.kind(), &r)
            )?;
        }
    }
    if let (Some(mut file), Some(path)) = (save_q, a.save_q.as_ref()) {
        let bytes = ftql::learn::qfile::to_npy(res.q.values(), cfg.grid)?;
        std::io::Write::write_all(file.writer(), &bytes)?;
        file.commit()?;
        let shape: Vec<String> = ftql::learn::qfile::shape(cfg.grid, cfg.n_actions())
            .iter()
            .map(|n| n.to_string())
            .collect();
        writeln!(
            say,
            "wrote the Q table ({}) to {}",
            shape.join(", "),
            path.display()
        )?;
    }
    if let (Some(file), Some(path)) = (out.as_mut(), a.out.as_ref()) {
        write_csv(file, path, &res.episodes)?;
        out.take().unwrap().commit()?;
        writeln!(
            say,
            "wrote {} episode rows to {}",
            res.episodes.len(),
            path.display()
        )?;
    }
    Ok(())
}

fn run_many(a: &RunArgs, cfg: &LearnerConfig, n: u64) -> anyhow::Result<()> {
    if a.save_model.is_some() {
        return Err(usage(
            "--save-model saves a deep learner's network: a tabular learner's table is saved by --save-q (one learner)",
        ));
    }
    if a.save_q.is_some() {
        return Err(usage(
            "--save-q saves one learner's table: use it without --seeds".to_string(),
        ));
    }
    if cfg.eval_episodes > 0 {
        return Err(usage(
            "--eval-episodes/--robustness of tabular learners: use them for one learner (without --seeds) or in a study file, whose runs.csv has the evaluation columns".to_string(),
        ));
    }
    let seeds = seed_range(a.seed, n)?;
    let plan = a.exec.plan(Engine::Batch);
    parallel::check_plan(cfg, &plan)?;
    let mut out = a.out.as_deref().map(AtomicFile::create).transpose()?;
    let start = Instant::now();
    // docs#exact-values: on the toy-text tasks every row also gets its columns against Q*, and
    // Lemma 1's under each reading of R* for Algorithm 2, as a study's runs.csv has them.
    let readings = exact::readings_of(cfg);
    if let Some(why) = exact::refusal(cfg) {
        eprintln!("note: no columns against Q* in these rows: {why} (docs#exact-values)");
    }
    let both = parallel::run_seeds_map(cfg, &seeds, &plan, &|_, _| {}, &|o| {
        let row = o.exact_row(cfg.finite_time.as_ref(), readings.as_ref());
        (RunSummary::from_output(o), row)
    })?;
    let (rows, exact_rows): (Vec<RunSummary>, Vec<_>) = both.into_iter().unzip();
    let exact: Vec<_> = exact_rows.iter().flatten().map(|r| r.result).collect();
    let mut say = summary_sink(a.out.as_deref());
    let wall = start.elapsed().as_secs_f64();
    write!(say, "{}", summary_many(cfg, &plan, &rows, wall))?;
    if !exact.is_empty() {
        let first: Vec<f64> = exact
            .iter()
            .filter_map(|e| e.first_optimal_episode.map(f64::from))
            .collect();
        let stay = exact.iter().filter(|e| e.stays_optimal).count();
        writeln!(
            say,
            "  learners reaching an optimal policy {} of {} ({:.1}%), {} staying optimal; median first optimal episode {}",
            first.len(),
            exact.len(),
            100.0 * first.len() as f64 / exact.len() as f64,
            stay,
            median(first)
                .map(|m| m.to_string())
                .unwrap_or_else(|| "never".into())
        )?;
    }
    if let (Some(file), Some(path)) = (out.as_mut(), a.out.as_ref()) {
        if exact.is_empty() {
            write_csv(file, path, &rows)?;
        } else {
            let lemma = exact_rows.iter().flatten().any(|r| r.lemma1.is_some());
            let cells: Vec<Vec<String>> = exact_rows
                .iter()
                .map(|r| exact::ExactRow::fields(r.as_ref(), lemma))
                .collect();
            write_csv_extra(file, path, &rows, &exact::ExactRow::header(lemma), &cells)?;
        }
        out.take().unwrap().commit()?;
        writeln!(say, "wrote {} seed rows to {}", rows.len(), path.display())?;
    }
    Ok(())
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
        "  run                                {steps} {w} in {wall:.3} s, {:.1} M {w}/s\n",
        steps as f64 / wall / 1e6,
        w = cfg.task.kind().step_word()
    ));
    s
}

/// One-line description of every hyper-parameter (CleanRL: log what ran).
// One piece: one line naming every hyper-parameter, in the order it prints them.
pub fn describe(cfg: &LearnerConfig) -> String {
    let kind = cfg.task.kind();
    // Mountain Car's line reads as it always has; another task is named first and has no goal
    // reward option.
    let car = cfg.task.get::<Params>();
    let (env, goal) = match car {
        Some(p) => (String::new(), format!(" goal-reward={}", p.goal_reward)),
        None => (format!("env={kind} "), String::new()),
    };
    let mut s = format!(
        "{env}algo={} alpha={} gamma={} epsilon={} episodes={} schedule={:?} q-init={:?}{goal} grid={} window={} cos={}",
        cfg.algo_name(),
        cfg.alpha,
        cfg.gamma,
        cfg.epsilon,
        cfg.episodes,
        cfg.schedule,
        cfg.q_init,
        cfg.grid,
        cfg.window,
        cfg.cos
    )
    .to_lowercase();
    if let Some(b) = &cfg.grid_bounds {
        let n = b.len as usize;
        s.push_str(&format!(
            " grid-low={:?} grid-high={:?}",
            &b.low[..n],
            &b.high[..n]
        ));
    }
    // The other tasks' parameters, those that differ from Gymnasium's, as name=value.
    let diff = |p: serde_json::Value, d: serde_json::Value| -> String {
        let (Some(p), Some(d)) = (p.as_object(), d.as_object()) else {
            return String::new();
        };
        p.iter()
            .filter(|(k, v)| d.get(*k) != Some(*v))
            .map(|(k, v)| format!(" {}={v}", k.replace('_', "-")))
            .collect()
    };
    let json = |v: Result<serde_json::Value, serde_json::Error>| v.unwrap_or_default();
    if !cfg.task.is_mountaincar() {
        let default = ftql::learn::Task::of(cfg.task.kind());
        s.push_str(&diff(
            json(serde_json::to_value(cfg.task)),
            json(serde_json::to_value(default)),
        ));
    }
    // docs#perturbations: only what differs from the paper's Mountain Car, so default runs read as before.
    if let Some(e) = car {
        let d = Params::default();
        for (name, v, dv) in [
            ("force", e.force, d.force),
            ("gravity", e.gravity, d.gravity),
            ("start-low", e.start_low, d.start_low),
            ("start-high", e.start_high, d.start_high),
            ("max-steps", e.max_steps as f64, d.max_steps as f64),
            ("action-noise", e.action_noise, d.action_noise),
            ("velocity-noise", e.velocity_noise, d.velocity_noise),
            (
                "obs-noise-position",
                e.obs_noise_position,
                d.obs_noise_position,
            ),
            (
                "obs-noise-velocity",
                e.obs_noise_velocity,
                d.obs_noise_velocity,
            ),
        ] {
            if v != dv {
                s.push_str(&format!(" {name}={v}"));
            }
        }
    }
    if let Some(sh) = &cfg.shift {
        // The shifted parameters that differ from the task's own.
        let after = serde_json::to_value(sh.task).unwrap_or_default();
        let before = serde_json::to_value(cfg.task).unwrap_or_default();
        s.push_str(&format!(
            " shift-at={} shift=[{}]",
            sh.at,
            diff(after, before).trim()
        ));
    }
    if let Some(p) = &cfg.perturb {
        s.push_str(&format!(" perturb-at={} perturb-q={}", p.at, p.q));
    }
    if let Some(f) = &cfg.q_file {
        s.push_str(&format!(" q-file={}", f.path));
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
    let mut out = format!("ftql run seed={} {}\n", res.seed, describe(cfg));
    out.push_str(&abc_lines(&m.a, &m.b, &m.c));
    out.push_str(&format!("  first success                     {first}\n"));
    if let Some(c) = &res.after_change {
        out.push_str(&format!(
            "  after the change (episode {})     re-success in {}, successful windows {}\n",
            c.at,
            c.re_success
                .map(|e| format!("{e} episodes"))
                .unwrap_or_else(never),
            c.share
        ));
    }
    if cfg.finite_time.is_some() {
        let fired = EpisodeRecord::corrections(&res.episodes);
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
