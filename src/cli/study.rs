use super::run::ExecArgs;
use super::usage;
use clap::Args;
use ftql::bench::Machine;
use ftql::engine::parallel::Engine;
use ftql::report::{self, Meta};
use ftql::study::{self, Study, analysis, config};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Seeds per variant of a default `ftql table3` (about a minute on this project's 2-core machine).
pub const TABLE3_DEFAULT_SEEDS: u64 = 4000;

#[derive(Debug, Args)]
pub struct Table3Args {
    /// Learners per variant (1..=100000000); every variant uses the same seeds.
    #[arg(long, default_value_t = TABLE3_DEFAULT_SEEDS)]
    seeds: u64,
    /// First seed (seeds are S, S+1, ...).
    #[arg(long, default_value_t = 0)]
    base_seed: u64,
    #[command(flatten)]
    exec: ExecArgs,
    /// Output folder.
    #[arg(long, default_value = "results/table3")]
    out: PathBuf,
}

#[derive(Debug, Args)]
pub struct StudyArgs {
    /// Study file (TOML): variants, seeds, options. See studies/*.toml.
    #[arg(long, value_name = "FILE.toml")]
    config: PathBuf,
    /// Override the file's seeds per variant.
    #[arg(long)]
    seeds: Option<u64>,
    /// Override the file's first seed.
    #[arg(long)]
    base_seed: Option<u64>,
    #[command(flatten)]
    exec: ExecArgs,
    /// Output folder. Default: results/<study name>.
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn table3(a: Table3Args) -> anyhow::Result<()> {
    if !(1..=100_000_000).contains(&a.seeds) {
        return Err(usage(format!(
            "invalid value {} for --seeds: allowed range is 1..=100000000",
            a.seeds
        )));
    }
    execute(Study::table3(a.seeds, a.base_seed), &a.exec, &a.out)
}

pub fn study(a: StudyArgs) -> anyhow::Result<()> {
    let mut s = config::load(&a.config)?;
    if let Some(n) = a.seeds {
        if !(1..=100_000_000).contains(&n) {
            return Err(usage(format!(
                "invalid value {n} for --seeds: allowed range is 1..=100000000"
            )));
        }
        s.seeds = n;
    }
    if let Some(b) = a.base_seed {
        s.base_seed = b;
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&s.name));
    execute(s, &a.exec, &out)
}

fn execute(study: Study, exec: &ExecArgs, out: &std::path::Path) -> anyhow::Result<()> {
    let plan = exec.plan(Engine::Batch);
    study.validate(&plan)?;
    report::prepare_dir(out)?;
    let total = study.total_learners();
    let bar = if std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40} {pos}/{len} learners  {msg}  {elapsed_precise} ETA {eta}",
        )
        .expect("valid template"),
    );
    let start = Instant::now();
    let steps = AtomicU64::new(0);
    let progress = |n: usize, s: u64| {
        let total_steps = steps.fetch_add(s, Ordering::Relaxed) + s;
        bar.inc(n as u64);
        bar.set_message(format!(
            "{:.0} M car-steps/s",
            total_steps as f64 / start.elapsed().as_secs_f64() / 1e6
        ));
    };
    let results = study::run_study(&study, &plan, &progress)?;
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let total_steps = steps.load(Ordering::Relaxed);
    let stats = analysis::analyse(&study, &results);
    let threads = plan.threads.unwrap_or_else(rayon::current_num_threads);
    let meta = Meta {
        command: std::env::args().collect::<Vec<_>>().join(" "),
        wall_secs: wall,
        total_steps,
        threads,
        engine: plan.engine.to_string(),
        width: plan.width.to_string(),
        ftql_version: env!("CARGO_PKG_VERSION"),
        git_revision: report::git_revision(),
        machine: Machine::detect(plan.width),
    };
    let files = report::write_all(out, &study, &results, &stats, &meta)?;
    for v in &stats {
        let a = &v.metric("A").summary;
        let fmt = |x: f64| {
            if x.is_finite() {
                format!("{x:.0}")
            } else {
                "never".into()
            }
        };
        println!(
            "{:<28} median A {:>6}  never {:>5.1}%  speed increase (paper's formula on medians) {}",
            v.name,
            fmt(a.median),
            100.0 * a.share_never,
            v.speed_increase_medians
                .map(|x| format!("{:.1}%", 100.0 * x))
                .unwrap_or_else(|| "–".into())
        );
    }
    println!("wrote {} files to {}", files.len(), out.display());
    println!(
        "{} learners, {} car-steps in {:.1} s: {:.1} M car-steps/s",
        total,
        total_steps,
        wall,
        total_steps as f64 / wall / 1e6
    );
    Ok(())
}
