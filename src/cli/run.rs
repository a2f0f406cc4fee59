//! `ftql run`: one tabular learner (its A, B, C, first success and per-episode CSV), or many with
//! `--seeds` on the batch engine; deep learners go to [`super::deep`].

use super::usage;
use ftql::engine::parallel::{self, Engine, Plan, RunSummary};
use ftql::engine::{EpisodeRecord, RunOutput, batch, scalar};
use ftql::env::Params;
use ftql::fsio::AtomicFile;
use ftql::learn::ftql::FiniteTime;
use ftql::learn::options::Learner;
use ftql::learn::tabular::exact;
use ftql::learn::{LearnerConfig, Task};
use std::time::Instant;

use super::args::RunArgs;
use super::output::{
    Flags, abc_lines, header, median, seed_range, summary_sink, write_csv, write_csv_extra,
};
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
            "  greedy evaluation ({} episode{})  mean return {:.2}, success rate {:.1}%",
            e.episodes,
            if e.episodes == 1 { "" } else { "s" },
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
    let mut all = settings(cfg);
    all.set("seed", rows.first().map(|r| r.seed).unwrap_or(0));
    all.set("seeds", n);
    all.set("engine", plan.engine);
    all.set("width", plan.width);
    if let Some(t) = plan.threads {
        all.set("threads", t);
    }
    let mut s = header(&all);
    // The task's own words for a success (Mountain Car: reached the top).
    let who = format!("learners that {}", cfg.task.kind().success_phrase());
    s.push_str(&format!(
        "  {who:<34} {} of {n} ({:.1}%)\n",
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

/// Every setting of a tabular learner in flag form (CleanRL: log what ran): the learner's
/// every option, the task's parameters where they differ from Gymnasium's.
pub fn settings(cfg: &LearnerConfig) -> Flags {
    let mut f = Flags::default();
    f.set("env", cfg.task.kind());
    f.set("algo", cfg.algo_name());
    f.set("alpha", cfg.alpha);
    f.set("gamma", cfg.gamma);
    f.set("epsilon", cfg.epsilon);
    f.set("episodes", cfg.episodes);
    f.choice("schedule", &cfg.schedule);
    f.choice("q-init", &cfg.q_init);
    if let Some(q) = &cfg.q_file {
        f.set("q-file", q.path);
    }
    // A toy-text task's table has a row per state, no grid to choose.
    if !cfg.task.kind().is_discrete() {
        f.set("grid", cfg.grid);
    }
    if let Some(b) = &cfg.grid_bounds {
        let n = b.len as usize;
        f.list("grid-low", &b.low[..n]);
        f.list("grid-high", &b.high[..n]);
    }
    f.set("window", cfg.window);
    f.set("cos", cfg.cos.to_string().to_lowercase());
    f.set("eval-episodes", cfg.eval_episodes);
    f.set("robustness", cfg.robustness);
    if let Some(ft) = &cfg.finite_time {
        finite_time_flags(&mut f, ft);
    }
    // Mountain Car's goal reward always (the paper's text and Gymnasium differ on it).
    if let Some(car) = cfg.task.get::<Params>() {
        f.set("goal-reward", car.goal_reward);
    }
    task_flags(&mut f, &cfg.task, &Task::of(cfg.task.kind()), "goal_reward");
    if let Some(sh) = &cfg.shift {
        f.set("shift-at", sh.at);
        f.set("shift", changes(&sh.task, &cfg.task));
    }
    if let Some(p) = &cfg.perturb {
        f.set("perturb-at", p.at);
        f.set("perturb-q", p.q);
    }
    f
}

/// Algorithm 2's settings (docs#algorithm-2).
pub fn finite_time_flags(f: &mut Flags, ft: &FiniteTime) {
    f.set("k", ft.k);
    f.set("r", ft.r);
    f.set("r-star", ft.r_star);
    f.set("eta", ft.eta);
    f.choice("target", &ft.target);
    f.choice("reference", &ft.reference);
}

/// The parameters and settings of `task` that differ from `base`'s (but `skip`), by key, a
/// switch as true or false and a list comma-separated.
fn differences(task: &Task, base: &Task, skip: &str) -> Vec<(String, String)> {
    let json = |t: &Task| serde_json::to_value(t).unwrap_or_default();
    let (now, was) = (json(task), json(base));
    let (Some(now), Some(was)) = (now.as_object(), was.as_object()) else {
        return Vec::new();
    };
    let params = task.kind().params();
    let show = |key: &str, v: &serde_json::Value| match (v, params.iter().find(|p| p.name == key)) {
        (serde_json::Value::Array(xs), _) => xs
            .iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>()
            .join(","),
        (v, Some(p)) => p.show(v.as_f64().unwrap_or(f64::NAN)),
        (v, None) => v.to_string(),
    };
    now.iter()
        .filter(|(key, v)| was.get(*key) != Some(*v) && *key != skip)
        .map(|(key, v)| (key.clone(), show(key, v)))
        .collect()
}

/// [`differences`] as flags (`--masscart 1.5`).
pub fn task_flags(f: &mut Flags, task: &Task, base: &Task, skip: &str) {
    for (key, v) in differences(task, base, skip) {
        f.set(&key.replace('_', "-"), v);
    }
}

/// [`differences`] as `--shift` takes them (`masspole=0.2,max_steps=300`).
fn changes(task: &Task, base: &Task) -> String {
    let d = differences(task, base, "");
    d.iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join(",")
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
    let mut all = settings(cfg);
    all.set("seed", res.seed);
    let mut out = header(&all);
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
