use super::output::{Flags, header};
use super::usage;
use clap::Args;
use ftql::bench::{self, Sizes};
use ftql::env::EnvKind;
use ftql::simd::Width;

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Interleaved repetitions of every workload (1..=100); medians are reported. Default 5 (3 with
    /// --deep).
    #[arg(long)]
    reps: Option<usize>,
    /// Threads for the "all cores" column (1..=1024). Default: every core.
    #[arg(long)]
    threads: Option<usize>,
    /// SIMD lane width of the batch workloads.
    #[arg(long, value_enum, default_value_t = Width::default())]
    width: Width,
    /// The environment of the workloads, by name or Gymnasium id (`ftql envs` lists them).
    #[arg(long, value_enum, default_value_t = EnvKind::MountainCar)]
    env: EnvKind,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
    /// Measure the deep learners instead: the f32 FMA peak, the DQN training step at the zoo's
    /// sizes (steps/s, GFLOP/s, share of peak) and zoo runs in env steps/s, 1 thread and all cores
    /// (about 40 s per repetition; default 3 repetitions unless --reps is given).
    #[arg(long)]
    deep: bool,
    /// Run only this workload (for profiles: its instruction counts are then its own).
    #[arg(long, value_enum)]
    only: Option<bench::Workload>,
    /// Untimed warm-up before measuring, in seconds (0..=60). Default 2.
    #[arg(long, value_name = "SECS")]
    warmup: Option<f64>,
    /// Tiny workloads (seconds become milliseconds; numbers are not meaningful). For smoke tests.
    #[arg(long, hide = true)]
    quick: bool,
    /// Lane vectors the batch env steps side by side (one of batch_env::INTERLEAVES; the build's
    /// default otherwise). For measuring the default (results/zen3/kernels.md).
    #[arg(long, hide = true, value_parser = super::args::parse_interleave)]
    interleave: Option<usize>,
    /// Chunks of lanes the batch learner's tick advances side by side (one of 1, 2, 4; the
    /// build's default otherwise). For measuring the default (results/zen3/learner.md).
    #[arg(long, hide = true, value_parser = super::args::parse_interleave)]
    learner_interleave: Option<usize>,
    /// A stand-in for one stage of the batch learner's tick (results/zen3/learner.md's stage
    /// table); the learner's results then differ from the reference.
    #[cfg(feature = "stage-probes")]
    #[arg(long, hide = true, value_enum)]
    probe: Option<ftql::engine::batch::Probe>,
    /// Workloads sized for an instruction profile under valgrind (scripts/zen3_limit.py).
    #[arg(long, hide = true)]
    profile: bool,
}

pub fn bench(a: BenchArgs) -> anyhow::Result<()> {
    let reps = a.reps.unwrap_or(if a.deep { 3 } else { 5 });
    if !(1..=100).contains(&reps) {
        return Err(usage(format!(
            "invalid value {reps} for --reps: allowed range is 1..=100"
        )));
    }
    let threads = match a.threads {
        Some(t) if !(1..=1024).contains(&t) => {
            return Err(usage(format!(
                "invalid value {t} for --threads: allowed range is 1..=1024"
            )));
        }
        Some(t) => t,
        None => std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
    };
    if a.deep {
        if a.env != EnvKind::MountainCar {
            return Err(usage(
                "--deep measures the deep learners on mountaincar only in this version",
            ));
        }
        let sizes = if a.quick {
            bench::deep::DeepSizes::QUICK
        } else {
            bench::deep::DeepSizes::FULL
        };
        if !a.json {
            eprintln!("measuring the FMA peak, the training step and zoo runs x {reps} reps ...");
        }
        let report = bench::deep::run(sizes, reps, threads)?;
        if a.json {
            println!("{}", serde_json::to_string_pretty(&report)?);
        } else {
            print!(
                "{}{}",
                header(&settings(&a, reps, threads, None)),
                report.render()
            );
        }
        return Ok(());
    }
    let sizes = match (a.quick, a.profile) {
        (true, _) => Sizes::QUICK,
        (_, true) => Sizes::PROFILE,
        _ => Sizes::FULL,
    };
    if !a.json {
        eprintln!(
            "measuring 4 workloads x 2 thread counts x {} reps ...",
            reps
        );
    }
    if let Some(w) = a.warmup
        && !(0.0..=60.0).contains(&w)
    {
        return Err(usage(format!(
            "invalid value {w} for --warmup: allowed range is 0..=60"
        )));
    }
    let select = bench::Selection {
        only: a.only,
        warmup_secs: a.warmup,
        interleave: a.interleave,
        learner_interleave: a.learner_interleave,
        #[cfg(feature = "stage-probes")]
        probe: a.probe.unwrap_or(ftql::engine::batch::Probe::None),
        #[cfg(not(feature = "stage-probes"))]
        probe: ftql::engine::batch::Probe::None,
    };
    let report = bench::run(a.env, sizes, reps, threads, a.width, select)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        let warmup = a.warmup.unwrap_or(sizes.warmup_secs);
        let all = settings(&a, reps, threads, Some(warmup));
        print!("{}{}", header(&all), report.render());
    }
    Ok(())
}

/// The bench's settings in flag form, the defaults resolved.
fn settings(a: &BenchArgs, reps: usize, threads: usize, warmup: Option<f64>) -> Flags {
    let mut f = Flags::default();
    if a.deep {
        f.set("deep", true);
    } else {
        f.set("env", a.env);
        f.set("width", a.width);
    }
    if let Some(w) = warmup {
        f.set("warmup", w);
    }
    if let Some(w) = &a.only {
        f.choice("only", w);
    }
    f.set("reps", reps);
    f.set("threads", threads);
    f
}
