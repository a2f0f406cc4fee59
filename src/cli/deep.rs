//! `ftql run --algo dqn|double-dqn|dueling-dqn|rainbow|ft-dqn|ft-rainbow`: one deep learner (per-episode CSV) or many seeds
//! (one row per seed), with a progress bar in env steps/s and ETA when stderr is a terminal.

use super::args::RunArgs;
use super::output::{Flags, abc_lines, header, median, seed_range, summary_sink, write_csv};
use super::usage;
use ftql::engine::deep::{DeepSummary, run_seeds_map};
use ftql::fsio::AtomicFile;
use ftql::learn::deep::model::Model;
use ftql::learn::deep::{DeepConfig, format_net};
use ftql::learn::options::Algo;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::io::Write;
use std::time::Instant;

/// Every setting of a deep learner in flag form (CleanRL: log what ran).
// One piece: every option, in the order `--help` lists them.
pub fn settings(c: &DeepConfig) -> Flags {
    use clap::ValueEnum;
    let mut f = Flags::default();
    f.set("env", c.env);
    // A combination of parts without a name of its own (dqn+per+n2) is --algo dqn (or ft-dqn)
    // with its parts' switches below, and its name in a shell comment at the end.
    let name = c.algo_name();
    let named = Algo::from_str(&name, false).is_ok();
    let algo = match (named, c.ft.is_some()) {
        (true, _) => name.as_str(),
        (false, true) => "ft-dqn",
        (false, false) => "dqn",
    };
    f.set("algo", algo);
    f.set("net", format_net(&c.net).replace('-', ","));
    f.set("lr", c.lr);
    f.set("batch-size", c.batch_size);
    f.set("buffer-size", c.buffer_size);
    f.set("learning-starts", c.learning_starts);
    f.set("train-freq", c.train_freq);
    f.set("gradient-steps", c.gradient_steps);
    f.set("target-update-interval", c.target_update_interval);
    f.set("exploration-fraction", c.exploration_fraction);
    f.set("initial-eps", c.initial_eps);
    f.set("final-eps", c.final_eps);
    f.set("gamma", c.gamma);
    f.set("max-grad-norm", c.max_grad_norm);
    f.set("adam-eps", c.adam_eps);
    f.set("total-steps", c.total_steps);
    if let Some(e) = c.episodes {
        f.set("episodes", e);
    }
    f.set("eval-episodes", c.eval_episodes);
    f.set("robustness", c.robustness);
    f.choice("obs-scale", &c.obs_scale);
    if c.env.is_mountaincar() {
        f.set("goal-reward", c.goal_reward);
    }
    f.set("window", c.window);
    f.set("cos", c.cos.to_string().to_lowercase());
    rainbow_parts(&mut f, c);
    if let Some(ft) = &c.ft {
        super::run::finite_time_flags(&mut f, ft);
    }
    if !named {
        f.comment(&name);
    }
    f
}

/// The Rainbow parts, each on or off, and the settings of those that are on.
fn rainbow_parts(f: &mut Flags, c: &DeepConfig) {
    f.set("double", c.double);
    f.set("dueling", c.dueling);
    f.set("per", c.per);
    if c.per {
        f.set("per-alpha", c.per_alpha);
        f.set("per-beta0", c.per_beta0);
        f.set("per-eps", c.per_eps);
    }
    f.set("n-step", c.n_step);
    f.set("c51", c.c51);
    if c.c51 {
        f.set("atoms", c.atoms);
        f.set("v-min", c.v_min);
        f.set("v-max", c.v_max);
    }
    f.set("noisy", c.noisy);
    if c.noisy {
        f.set("noisy-sigma0", c.noisy_sigma0);
        f.choice("noisy-layers", &c.noisy_layers);
    }
}

fn bar(total_steps: u64) -> ProgressBar {
    let bar = if std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(total_steps), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40} {human_pos}/{human_len} env steps  {per_sec}  {elapsed_precise} ETA {eta}",
        )
        .expect("valid template"),
    );
    bar
}

/// The `run` flags that a deep learner refuses: the tabular engine and table, and a saved
/// network of many seeds.
fn refuse_for_deep(a: &RunArgs, seeds: Option<u64>) -> anyhow::Result<()> {
    if a.exec.engine.is_some() {
        return Err(usage(
            "--engine applies only to --algo ql or ftql: deep learners run one seed per thread",
        ));
    }
    if a.save_q.is_some() {
        return Err(usage(
            "--save-q applies only to --algo ql or ftql (deep learners have no Q table)",
        ));
    }
    if a.save_model.is_some() && seeds.is_some() {
        return Err(usage(
            "--save-model saves one learner's network: use it without --seeds",
        ));
    }
    Ok(())
}

pub fn run_deep(a: &RunArgs, cfg: &DeepConfig, seeds: Option<u64>) -> anyhow::Result<()> {
    refuse_for_deep(a, seeds)?;
    let seed_list = match seeds {
        None => vec![a.seed],
        Some(n) => seed_range(a.seed, n)?,
    };
    let mut out = a.out.as_deref().map(AtomicFile::create).transpose()?;
    // Created before the work, so an unwritable path fails at once (exit 2) and no file appears.
    let save_model = a
        .save_model
        .as_deref()
        .map(AtomicFile::create)
        .transpose()?;
    let pb = bar(cfg.total_steps * seed_list.len() as u64);
    let start = Instant::now();
    let keep_episodes = seeds.is_none();
    let save_model_wanted = save_model.is_some();
    let runs = run_seeds_map(cfg, &seed_list, a.exec.threads, &|n| pb.inc(n), &|o| {
        // The summary first, then the records move out (kept only for one seed's CSV).
        let summary = DeepSummary::from_output(&o);
        let model = save_model_wanted.then(|| Model::from_run(cfg, &o));
        (
            summary,
            if keep_episodes {
                o.episodes
            } else {
                Vec::new()
            },
            model,
        )
    })?;
    pb.finish_and_clear();
    let mut say = summary_sink(a.out.as_deref());
    let wall = start.elapsed().as_secs_f64();
    let rows: Vec<DeepSummary> = runs.iter().map(|r| r.0.clone()).collect();
    write!(say, "{}", summary(cfg, &rows, wall, seeds.is_some()))?;
    if let (Some(mut file), Some(path), Some(model)) =
        (save_model, a.save_model.as_ref(), runs[0].2.as_ref())
    {
        std::io::Write::write_all(file.writer(), &model.to_bytes())?;
        file.commit()?;
        writeln!(
            say,
            "wrote the network ({}, {}) to {}",
            model.architecture(),
            cfg.env.gym_id(),
            path.display()
        )?;
    }
    if let (Some(file), Some(path)) = (out.as_mut(), a.out.as_ref()) {
        if seeds.is_some() {
            let bytes = DeepSummary::to_csv(&rows, cfg.env).map_err(|source| ftql::Error::Csv {
                path: path.display().to_string(),
                source,
            })?;
            std::io::Write::write_all(file.writer(), &bytes)?;
            out.take().unwrap().commit()?;
            writeln!(say, "wrote {} seed rows to {}", rows.len(), path.display())?;
        } else {
            write_csv(file, path, &runs[0].1)?;
            out.take().unwrap().commit()?;
            writeln!(
                say,
                "wrote {} episode rows to {}",
                runs[0].1.len(),
                path.display()
            )?;
        }
    }
    Ok(())
}

// One piece: the printed summary, top to bottom.
fn summary(cfg: &DeepConfig, rows: &[DeepSummary], wall: f64, many: bool) -> String {
    let steps: u64 = rows.iter().map(|r| r.total_steps).sum();
    let grads: u64 = rows.iter().map(|r| r.gradient_steps).sum();
    let never = || "never".to_string();
    let mut all = settings(cfg);
    all.set("seed", rows[0].seed);
    if many {
        all.set("seeds", rows.len());
    }
    let mut s = header(&all);
    if many {
        let n = rows.len();
        let succ: Vec<f64> = rows
            .iter()
            .filter_map(|r| r.first_success_episode.map(f64::from))
            .collect();
        let med = |v: Vec<f64>| median(v).map(|m| format!("{m}")).unwrap_or_else(never);
        let who = format!("learners that {} in training", cfg.env.success_phrase());
        s.push_str(&format!(
            "  {who:<37} {} of {n} ({:.1}%)\n",
            succ.len(),
            100.0 * succ.len() as f64 / n as f64
        ));
        s.push_str(&format!(
            "  median first success episode          {}\n",
            med(succ)
        ));
        let ev = |f: fn(&DeepSummary) -> Option<f64>| rows.iter().filter_map(f).collect::<Vec<_>>();
        s.push_str(&format!(
            "  median greedy eval return             {}\n",
            med(ev(|r| r.eval_mean_return))
        ));
        s.push_str(&format!(
            "  median greedy eval success rate       {}\n",
            med(ev(|r| r.eval_success_rate))
        ));
    } else {
        let r = &rows[0];
        s.push_str(&abc_lines(&r.a, &r.b, &r.c));
        let first = match (
            r.first_success_episode,
            r.steps_to_first_success,
            r.wall_ns_to_first_success,
        ) {
            (Some(e), Some(st), Some(ns)) => {
                format!("episode {e}, after {st} steps, {:.3} s", ns as f64 * 1e-9)
            }
            _ => never(),
        };
        s.push_str(&format!("  first success                     {first}\n"));
        s.push_str(&format!(
            "  training episodes                 {}\n",
            r.episodes
        ));
        if cfg.ft.is_some() {
            s.push_str(&format!(
                "  finite-time corrections           {} of {} episodes\n",
                r.ft_corrections, r.episodes
            ));
        }
        match (r.eval_mean_return, r.eval_success_rate) {
            (Some(m), Some(sr)) => s.push_str(&format!(
                "  greedy evaluation ({} episode{})  mean return {m:.2}, success rate {:.1}%\n",
                cfg.eval_episodes,
                if cfg.eval_episodes == 1 { "" } else { "s" },
                100.0 * sr
            )),
            _ => s.push_str("  greedy evaluation                 none (--eval-episodes 0)\n"),
        }
        if let Some(r) = &r.robust_success {
            s.push_str(&format!(
                "  under perturbations (success)     {}\n",
                ftql::learn::robustness::describe(cfg.env, r)
            ));
        }
    }
    s.push_str(&format!(
        "  run                               {steps} env steps, {grads} gradient steps in {wall:.2} s: {:.0} env steps/s, {:.0} gradient steps/s\n",
        steps as f64 / wall,
        grads as f64 / wall
    ));
    s
}
