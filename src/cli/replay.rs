use super::usage;
use clap::Args;
use ftql::env::{Action, CosKind, MountainCar, Params};
use ftql::pyfmt::py_repr;
use std::io::{IsTerminal, Read, Write};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// Start position, in [-1.2, 0.6].
    #[arg(long)]
    position: f64,
    /// Start velocity, in [-0.07, 0.07].
    #[arg(long, default_value_t = 0.0)]
    velocity: f64,
    /// Actions (0 left, 1 idle, 2 right), separated by commas or spaces, e.g. 0,2,1.
    #[arg(long, conflicts_with = "actions_file")]
    actions: Option<String>,
    /// Read the actions from a file (commas, spaces or newlines). Without --actions or
    /// --actions-file they are read from standard input.
    #[arg(long, value_name = "FILE")]
    actions_file: Option<PathBuf>,
    /// Cosine of the dynamics: libm (Gymnasium-exact) or poly.
    #[arg(long, default_value = "libm")]
    cos: CosKind,
    /// Reward of the terminating step.
    #[arg(long, default_value_t = -1.0)]
    goal_reward: f64,
}

pub fn replay(a: ReplayArgs) -> anyhow::Result<()> {
    let p = Params {
        cos: a.cos,
        ..Params::with_goal_reward(a.goal_reward)?
    };
    if !(a.position.is_finite() && (p.min_position..=p.max_position).contains(&a.position)) {
        return Err(usage(format!(
            "invalid value {} for --position: allowed range is [-1.2, 0.6]",
            a.position
        )));
    }
    if !(a.velocity.is_finite() && (-p.max_speed..=p.max_speed).contains(&a.velocity)) {
        return Err(usage(format!(
            "invalid value {} for --velocity: allowed range is [-0.07, 0.07]",
            a.velocity
        )));
    }
    let text = match (&a.actions, &a.actions_file) {
        (Some(s), _) => s.clone(),
        (None, Some(f)) => std::fs::read_to_string(f).map_err(|source| ftql::Error::Read {
            path: f.display().to_string(),
            source,
        })?,
        (None, None) => {
            if std::io::stdin().is_terminal() {
                return Err(usage(
                    "give the actions with --actions, --actions-file, or on standard input",
                ));
            }
            let mut s = String::new();
            std::io::stdin().read_to_string(&mut s)?;
            s
        }
    };
    let actions = parse_actions(&text)?;
    print!("{}", render(p, a.position, a.velocity, &actions)?);
    std::io::stdout().flush()?;
    Ok(())
}

fn parse_actions(text: &str) -> anyhow::Result<Vec<Action>> {
    ftql::env::parse_actions(text).map_err(usage)
}

/// The whole CSV, built before anything is printed so a bad action list prints nothing.
fn render(p: Params, position: f64, velocity: f64, actions: &[Action]) -> anyhow::Result<String> {
    let mut env = MountainCar::new(p);
    env.reset_to(position, velocity);
    let mut s = String::from("step,action,position,velocity,reward,terminated,truncated\n");
    s.push_str(&format!(
        "0,,{},{},,,\n",
        py_repr(position),
        py_repr(velocity)
    ));
    for (i, &a) in actions.iter().enumerate() {
        let out = env.step(a);
        let st = env.state();
        s.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            i + 1,
            a,
            py_repr(st.position),
            py_repr(st.velocity),
            py_repr(out.reward),
            out.terminated as u8,
            out.truncated as u8
        ));
        if (out.terminated || out.truncated) && i + 1 < actions.len() {
            return Err(usage(format!(
                "{} actions given, but the episode ended at step {} ({}); drop the rest",
                actions.len(),
                i + 1,
                if out.terminated {
                    "terminated"
                } else {
                    "truncated"
                }
            )));
        }
    }
    Ok(s)
}
