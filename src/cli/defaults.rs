//! `ftql defaults`: what every learner option is when not set, per environment, read from the
//! code that applies it (`ftql::learn::defaults`); the docs' default tables are this output.

use clap::Args;
use ftql::learn::defaults::{envs_of, table};
use ftql::learn::options::Algo;

#[derive(Debug, Args)]
pub struct DefaultsArgs {
    /// The learner whose defaults to print.
    #[arg(long, value_enum, default_value_t = Algo::Ql)]
    pub algo: Algo,
}

pub fn defaults(a: DefaultsArgs) -> anyhow::Result<()> {
    let envs: Vec<String> = envs_of(a.algo).iter().map(|k| format!("`{k}`")).collect();
    println!("| flag | {} |", envs.join(" | "));
    println!("|---|{}", "---|".repeat(envs.len()));
    for (flag, values) in table(a.algo) {
        let cells: Vec<String> = values
            .iter()
            .map(|v| {
                if v == "-" {
                    v.clone()
                } else {
                    format!("`{v}`")
                }
            })
            .collect();
        println!("| `{flag}` | {} |", cells.join(" | "));
    }
    Ok(())
}
