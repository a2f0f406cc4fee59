//! `ftql run --algo dqn|double-dqn|dueling-dqn|rainbow|ft-dqn|ft-rainbow`: one deep learner (per-episode CSV) or many seeds
//! (one row per seed), with a progress bar in env steps/s and ETA when stderr is a terminal.

use super::args::RunArgs;
use super::output::{abc_lines, median, seed_range, summary_sink, write_csv};
use super::usage;
use ftql::engine::deep::{DeepSummary, run_seeds_map};
use ftql::fsio::AtomicFile;
use ftql::learn::deep::model::Model;
use ftql::learn::deep::{DeepConfig, format_net};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::io::Write;
use std::time::Instant;

/// Every hyper-parameter on one line (CleanRL: log what ran).
pub fn describe(c: &DeepConfig) -> String {
    let env = if c.env.is_mountaincar() {
        String::new()
    } else {
        format!("env={} ", c.env)
    };
    env + &format!(
        "algo={} net={} lr={} batch-size={} buffer-size={} learning-starts={} train-freq={} gradient-steps={} \
         target-update-interval={} exploration-fraction={} initial-eps={} final-eps={} gamma={} max-grad-norm={} \
         adam-eps={} total-steps={} episodes={} eval-episodes={} obs-scale={:?} goal-reward={} window={} cos={}",
        c.algo_name(),
        format_net(&c.net),
        c.lr,
        c.batch_size,
        c.buffer_size,
        c.learning_starts,
        c.train_freq,
        c.gradient_steps,
        c.target_update_interval,
        c.exploration_fraction,
        c.initial_eps,
        c.final_eps,
        c.gamma,
        c.max_grad_norm,
        c.adam_eps,
        c.total_steps,
        c.episodes.map(|e| e.to_string()).unwrap_or_else(|| "-".into()),
        c.eval_episodes,
        c.obs_scale,
        c.goal_reward,
        c.window,
        c.cos
    )
    .to_lowercase()
        + &rainbow_parts(c)
}

/// The Rainbow parts that are on, and Algorithm 2's options, in `describe`'s form.
fn rainbow_parts(c: &DeepConfig) -> String {
    let mut s = String::new();
    if c.double {
        s += " double";
    }
    if c.dueling {
        s += " dueling";
    }
    if c.per {
        s += &format!(
            " per per-alpha={} per-beta0={} per-eps={}",
            c.per_alpha, c.per_beta0, c.per_eps
        );
    }
    if c.n_step > 1 {
        s += &format!(" n-step={}", c.n_step);
    }
    if c.c51 {
        s += &format!(" c51 atoms={} v-min={} v-max={}", c.atoms, c.v_min, c.v_max);
    }
    if c.noisy {
        s += &format!(
            " noisy noisy-sigma0={} noisy-layers={:?}",
            c.noisy_sigma0, c.noisy_layers
        )
        .to_lowercase();
    }
    if let Some(ft) = &c.ft {
        s += &format!(
            " k={} r={} r-star={} eta={} target={:?} reference={:?}",
            ft.k, ft.r, ft.r_star, ft.eta, ft.target, ft.reference
        )
        .to_lowercase();
    }
    s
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
    let mut s = if many {
        format!(
            "ftql run seeds={}..={} {}\n",
            rows[0].seed,
            rows[rows.len() - 1].seed,
            describe(cfg)
        )
    } else {
        format!("ftql run seed={} {}\n", rows[0].seed, describe(cfg))
    };
    if many {
        let n = rows.len();
        let succ: Vec<f64> = rows
            .iter()
            .filter_map(|r| r.first_success_episode.map(f64::from))
            .collect();
        let med = |v: Vec<f64>| median(v).map(|m| format!("{m}")).unwrap_or_else(never);
        s.push_str(&format!(
            "  learners reaching the top in training {} of {n} ({:.1}%)\n",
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
                "  greedy evaluation ({} episodes)  mean return {m:.2}, success rate {:.1}%\n",
                cfg.eval_episodes,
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
