use super::args::ExecArgs;
use super::output::{Flags, header};
use super::usage;
use clap::Args;
use ftql::bench::Machine;
use ftql::engine::parallel::Engine;
use ftql::report::{self, Meta};
use ftql::study::store::{self, Shard};
use ftql::study::{self, Study, analysis, config};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

/// Seeds per variant of a default `ftql table3` (about a minute on this project's 2-core machine).
pub const TABLE3_DEFAULT_SEEDS: u64 = 4000;

/// Chunking, resuming and sharding; shared by `table3` and `study`.
#[derive(Debug, Args)]
pub struct StoreArgs {
    /// Finish the study already in --out (its finished chunks are kept; the study must be the same).
    #[arg(long)]
    resume: bool,
    /// Run only slice I of N of every variant's seeds (0 <= I < N) into --out; combine the shards
    /// with `ftql merge`.
    #[arg(long, value_name = "I/N")]
    shard: Option<Shard>,
    /// Seeds per chunk file (1..=1000000): the unit of work that an interruption can lose
    /// [default: 1000, or for studies of over 32,000 seeds at most 32 chunks a variant]
    #[arg(long, value_parser = super::args::count_arg)]
    chunk: Option<u64>,
    /// Also write each variant, once all its chunks are done, to --out's variants/: its rows and
    /// its curves condensed to what the reports read, a file that stands for its chunks. Commit
    /// the folder's study.json and variants/ to carry a study longer than one machine's session to
    /// another (whole studies only; a resume reads the finished variants with or without it)
    #[arg(long)]
    condense: bool,
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Shard folders written by `--shard I/N`, one per shard.
    #[arg(required = true, value_name = "DIR")]
    dirs: Vec<PathBuf>,
    /// Output folder for the merged results.
    #[arg(long)]
    out: PathBuf,
}

#[derive(Debug, Args)]
pub struct Table3Args {
    /// Learners per variant (1..=100000000); every variant uses the same seeds.
    #[arg(long, default_value_t = TABLE3_DEFAULT_SEEDS, value_parser = super::args::count_arg)]
    seeds: u64,
    /// First seed (seeds are S, S+1, ...).
    #[arg(long, default_value_t = 0, value_parser = super::args::seed_arg)]
    base_seed: u64,
    #[command(flatten)]
    exec: ExecArgs,
    #[command(flatten)]
    store: StoreArgs,
    /// Output folder (the committed results/table3 is remade with an explicit --out).
    #[arg(long, default_value = "out/table3")]
    out: PathBuf,
}

#[derive(Debug, Args)]
pub struct StudyArgs {
    /// Study file (TOML): variants, seeds, options. See studies/*.toml.
    #[arg(long, value_name = "FILE.toml")]
    config: PathBuf,
    /// Override the file's seeds per variant.
    #[arg(long, value_parser = super::args::count_arg)]
    seeds: Option<u64>,
    /// Override the file's first seed.
    #[arg(long, value_parser = super::args::seed_arg)]
    base_seed: Option<u64>,
    #[command(flatten)]
    exec: ExecArgs,
    #[command(flatten)]
    store: StoreArgs,
    /// Output folder. Default: out/<study name> (committed results are remade with an explicit
    /// --out results/<name>).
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
    let mut given = Flags::default();
    given.set("seeds", a.seeds);
    given.set("base-seed", a.base_seed);
    execute(
        Study::table3(a.seeds, a.base_seed),
        given,
        &a.exec,
        &a.store,
        &a.out,
    )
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
        .unwrap_or_else(|| PathBuf::from("out").join(&s.name));
    let mut given = Flags::default();
    given.set("config", a.config.display());
    given.set("seeds", s.seeds);
    given.set("base-seed", s.base_seed);
    execute(s, given, &a.exec, &a.store, &out)
}

pub fn merge(a: MergeArgs) -> anyhow::Result<()> {
    let start = Instant::now();
    let dirs: Vec<(PathBuf, store::Manifest)> = a
        .dirs
        .iter()
        .map(|d| store::manifest(d).map(|m| (d.clone(), m)))
        .collect::<Result<_, _>>()?;
    let study = store::study_of(&dirs[0].1)?;
    let results = store::merge(&study, &dirs)?;
    ftql::fsio::prepare_dir(&a.out)?;
    let total_steps = results
        .iter()
        .flat_map(|r| r.runs.iter().map(|x| x.total_steps))
        .sum();
    finish(
        &study,
        &results,
        &a.out,
        start.elapsed().as_secs_f64(),
        total_steps,
        0,
        "merged",
        "-",
    )
}

/// A chunk changed or damaged since it was written is never used: report it and remove it, so
/// that the run recomputes it.
fn drop_damaged(
    out: &std::path::Path,
    study: &Study,
    shard: Shard,
    chunk: u64,
) -> anyhow::Result<()> {
    for (path, why) in store::damaged_chunks(out, study, shard, chunk) {
        eprintln!("{}: {why}: recomputing it", path.display());
        std::fs::remove_file(&path).map_err(|source| ftql::Error::Write {
            path: path.display().to_string(),
            source,
        })?;
    }
    Ok(())
}

/// `--chunk` (its default from the seeds) and `--shard`, checked against each other.
fn chunk_and_shard(st: &StoreArgs, study: &Study) -> anyhow::Result<(u64, Shard)> {
    let chunk = st
        .chunk
        .unwrap_or_else(|| store::default_chunk(study.seeds));
    if !(1..=1_000_000).contains(&chunk) {
        return Err(usage(format!(
            "invalid value {chunk} for --chunk: allowed range is 1..=1000000"
        )));
    }
    let shard = st.shard.unwrap_or(Shard::WHOLE);
    if st.condense && shard != Shard::WHOLE {
        return Err(usage(
            "--condense applies to a whole study, not to a shard: condensed curves do not merge \
             across shards (their chunks do)"
                .to_string(),
        ));
    }
    Ok((chunk, shard))
}

/// The learners' progress bar on a terminal (hidden otherwise: `execute` logs lines instead).
fn progress_bar(tty: bool, total: u64) -> ProgressBar {
    let bar = if tty {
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
    bar
}

/// Ctrl-C sets the flag: the chunk under way finishes, then the study stops (finished chunks are
/// already on disk); a second Ctrl-C quits at once.
fn stop_on_ctrl_c() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let _ = ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("\ninterrupt: stopping after the chunk under way (Ctrl-C again to quit at once)");
    });
    stop
}

fn execute(
    study: Study,
    mut all: Flags,
    exec: &ExecArgs,
    st: &StoreArgs,
    out: &std::path::Path,
) -> anyhow::Result<()> {
    let plan = exec.plan(Engine::Batch);
    study.validate(&plan)?;
    let (chunk, shard) = chunk_and_shard(st, &study)?;
    all.set("engine", plan.engine);
    all.set("width", plan.width);
    if let Some(t) = plan.threads {
        all.set("threads", t);
    }
    all.set("chunk", chunk);
    if shard.count > 1 {
        all.set("shard", format!("{}/{}", shard.index, shard.count));
    }
    all.set("out", out.display());
    // A long study's names would fill the screen: its first few, the rest counted.
    let mut names: Vec<&str> = study.variants.iter().map(|v| v.name.as_str()).collect();
    let n = names.len();
    if n > 6 {
        names.truncate(4);
    }
    let more = if n > 6 {
        format!(" and {} more", n - 4)
    } else {
        String::new()
    };
    print!("{}", header(&all));
    println!(
        "  study {}: {n} variants ({}{more}); each one's settings in {}",
        study.name,
        names.join(", "),
        out.join("study.json").display()
    );
    let _writer = store::open(out, &study, shard, chunk, st.resume)?;
    drop_damaged(out, &study, shard, chunk)?;
    let (done, units) = store::count_done(out, &study, shard, chunk);
    let (lo, hi) = shard.range(study.seeds);
    let total = (hi - lo) * study.variants.len() as u64;
    let tty = std::io::stderr().is_terminal();
    let bar = progress_bar(tty, total);
    bar.set_position(done as u64 * chunk.min(hi - lo));
    let start = Instant::now();
    let steps = AtomicU64::new(0);
    let first = bar.position();
    // Without a terminal (Slurm, nohup) the bar is hidden: a line instead, at most every
    // LOG_EVERY and at the end, so a log file shows the progress and the time left.
    let logged = std::sync::Mutex::new(start);
    let progress = |n: usize, s: u64| {
        let total_steps = steps.fetch_add(s, Ordering::Relaxed) + s;
        bar.inc(n as u64);
        let rate = format!(
            "{} {}/s",
            report::per_sec(total_steps as f64 / start.elapsed().as_secs_f64()),
            report::steps_word(&study)
        );
        if !tty && n > 0 {
            let pos = bar.position();
            let mut last = logged.lock().expect("not poisoned");
            if pos == total || last.elapsed() >= LOG_EVERY {
                *last = Instant::now();
                eprintln!(
                    "{}",
                    progress_line(pos, first, total, start.elapsed(), &rate)
                );
            }
        }
        bar.set_message(rate);
    };
    let stop = stop_on_ctrl_c();
    if done > 0 {
        eprintln!("resuming: {done} of {units} chunks already done");
    }
    let outcome = store::run_units(
        out,
        &study,
        shard,
        chunk,
        st.condense,
        &plan,
        &stop,
        &progress,
    )?;
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let new_steps = steps.load(Ordering::Relaxed);
    if stopped_here(&outcome, shard, out, wall, new_steps, &study) {
        return Ok(());
    }
    let m = store::manifest(out)?;
    let results = store::merge(&study, &[(out.to_path_buf(), m)])?;
    let threads = plan.threads.unwrap_or_else(rayon::current_num_threads);
    finish(
        &study,
        &results,
        out,
        wall,
        new_steps,
        threads,
        &plan.engine.to_string(),
        &plan.width.to_string(),
    )
}

/// An interrupted study says how to resume and exits (130); a shard's run ends with its line
/// and how to merge (true). A whole study, finished, goes on to its results (false).
fn stopped_here(
    outcome: &store::Outcome,
    shard: Shard,
    out: &std::path::Path,
    wall: f64,
    new_steps: u64,
    study: &Study,
) -> bool {
    if let store::Outcome::Interrupted { done, total } = outcome {
        let cmd: Vec<String> = std::env::args().filter(|x| x != "--resume").collect();
        eprintln!(
            "interrupted: {done} of {total} chunks are saved in {}.\nresume with: {} --resume",
            out.display(),
            cmd.join(" ")
        );
        std::process::exit(130);
    }
    if shard.count > 1 {
        println!(
            "shard {}/{} complete in {:.1} s ({new_steps} {w}, {} {w}/s): {}\nmerge all shards with: ftql merge DIR... --out DIR",
            shard.index,
            shard.count,
            wall,
            report::per_sec(new_steps as f64 / wall),
            out.display(),
            w = report::steps_word(study)
        );
        return true;
    }
    false
}

/// How often a study without a terminal logs its progress.
const LOG_EVERY: std::time::Duration = std::time::Duration::from_secs(60);

/// `12000/32000 learners (37.5%), 61.2 M steps/s, 0:18:40 elapsed, 0:31:06 left`: the time left
/// from this process's pace (`first` learners were done before it started).
fn progress_line(
    pos: u64,
    first: u64,
    total: u64,
    elapsed: std::time::Duration,
    rate: &str,
) -> String {
    let hms = |secs: f64| {
        let t = secs.round() as u64;
        format!("{}:{:02}:{:02}", t / 3600, t / 60 % 60, t % 60)
    };
    let e = elapsed.as_secs_f64();
    let left = if pos > first {
        hms(e * (total - pos) as f64 / (pos - first) as f64)
    } else {
        "?".to_string()
    };
    format!(
        "{pos}/{total} learners ({:.1}%), {rate}, {} elapsed, {left} left",
        100.0 * pos as f64 / total.max(1) as f64,
        hms(e)
    )
}

#[allow(clippy::too_many_arguments)]
fn finish(
    study: &Study,
    results: &[study::VariantRuns],
    out: &std::path::Path,
    wall: f64,
    total_steps: u64,
    threads: usize,
    engine: &str,
    width: &str,
) -> anyhow::Result<()> {
    let stats = analysis::analyse(study, results);
    let meta = Meta {
        command: std::env::args().collect::<Vec<_>>().join(" "),
        wall_secs: wall,
        total_steps,
        threads,
        engine: engine.to_string(),
        width: width.to_string(),
        ftql_version: env!("CARGO_PKG_VERSION"),
        git_revision: report::git_revision(),
        machine: Machine::detect(ftql::simd::Width::default()),
    };
    let files = report::write_all(out, study, results, &stats, &meta)?;
    print!("{}", report::console_table(&stats));
    println!("wrote {} files to {}", files.len(), out.display());
    if engine == "merged" {
        println!(
            "{} learners merged ({} {}) in {:.1} s",
            study.total_learners(),
            total_steps,
            report::steps_word(study),
            wall
        );
    } else {
        println!(
            "{} learners; this run computed {} {w} in {:.1} s: {} {w}/s",
            study.total_learners(),
            total_steps,
            wall,
            report::per_sec(total_steps as f64 / wall.max(1e-9)),
            w = report::steps_word(study)
        );
    }
    Ok(())
}
