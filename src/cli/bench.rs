use super::usage;
use clap::Args;
use ftql::bench::{self, Sizes};
use ftql::simd::Width;

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Interleaved repetitions of every workload (1..=100); medians are reported.
    #[arg(long, default_value_t = 5)]
    reps: usize,
    /// Threads for the "all cores" column (1..=1024). Default: every core.
    #[arg(long)]
    threads: Option<usize>,
    /// SIMD lane width of the batch workloads.
    #[arg(long, value_enum, default_value_t = Width::default())]
    width: Width,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
    /// Tiny workloads (seconds become milliseconds; numbers are not meaningful). For smoke tests.
    #[arg(long, hide = true)]
    quick: bool,
}

pub fn bench(a: BenchArgs) -> anyhow::Result<()> {
    if !(1..=100).contains(&a.reps) {
        return Err(usage(format!(
            "invalid value {} for --reps: allowed range is 1..=100",
            a.reps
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
    let sizes = if a.quick { Sizes::QUICK } else { Sizes::FULL };
    if !a.json {
        eprintln!(
            "measuring 4 workloads x 2 thread counts x {} reps ...",
            a.reps
        );
    }
    let report = bench::run(sizes, a.reps, threads, a.width)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", report.render());
    }
    Ok(())
}
