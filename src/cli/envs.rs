//! `ftql envs`: every registered environment, the parameters an option can set and its robustness
//! suite, as its folder declares them (docs#parameters); the docs' parameter table is this
//! command's output.

use clap::Args;
use ftql::env::EnvKind;
use ftql::learn::options::EnvParams;

#[derive(Debug, Args)]
pub struct EnvsArgs {}

pub fn envs(_: EnvsArgs) -> anyhow::Result<()> {
    println!("| --env | Gymnasium id | actions | observation |");
    println!("|---|---|---|---|");
    for k in EnvKind::ALL {
        let names =
            ftql::with_env!(*k, E => <E as ftql::env::Environment>::SPEC.obs_names.join(", "));
        println!("| `{k}` | `{}` | {} | {names} |", k.gym_id(), k.n_actions());
    }
    println!();
    println!("| flag | --env | default | allowed | meaning |");
    println!("|---|---|---|---|---|");
    for (p, owners) in EnvParams::declared() {
        let defaults: Vec<String> = owners.iter().map(|(_, d)| p.show(*d)).collect();
        let envs: Vec<&str> = owners.iter().map(|(k, _)| k.name()).collect();
        println!(
            "| `--{}` | {} | {} | {} | {} |",
            p.flag(),
            envs.join(", "),
            defaults.join(", "),
            p.allowed,
            p.doc.trim()
        );
    }
    println!();
    println!("| --env | robustness column | change |");
    println!("|---|---|---|");
    for k in EnvKind::ALL {
        for p in k.perturbations() {
            println!("| `{k}` | `{}` | `{}` |", p.column, p.changes);
        }
    }
    Ok(())
}
