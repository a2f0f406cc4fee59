use super::usage;
use clap::Args;
use ftql::env::{Action, CosKind, EnvKind, Environment, MountainCar, Params, Vector};
use ftql::pyfmt::py_repr;
use std::io::{IsTerminal, Read, Write};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The environment, by name or Gymnasium id.
    #[arg(long, value_enum, default_value_t = EnvKind::MountainCar)]
    env: EnvKind,
    /// [toy-text tasks] `reset(seed=S)` as Gymnasium's: the start and every step's outcome drawn
    /// from numpy's PCG64 seeded with S. The CSV is `step,action,state,reward,terminated,truncated,prob`.
    #[arg(long, value_name = "S", value_parser = super::args::seed_arg)]
    seed: Option<u64>,
    /// The start state, comma-separated in Gymnasium's order: cartpole x,x_dot,theta,theta_dot;
    /// acrobot theta1,theta2,dtheta1,dtheta2; mountaincar position,velocity (or --position).
    #[arg(long, value_name = "A,B,..", allow_hyphen_values = true, conflicts_with_all = ["position", "velocity"])]
    state: Option<String>,
    /// [mountaincar] Start position, in [-1.2, 0.6].
    #[arg(long)]
    position: Option<f64>,
    /// [mountaincar] Start velocity, in [-0.07, 0.07]. Default 0.
    #[arg(long)]
    velocity: Option<f64>,
    /// Actions (mountaincar: 0 left, 1 idle, 2 right; cartpole: 0 left, 1 right; acrobot: torque
    /// -1, 0, +1 as 0, 1, 2), separated by commas or spaces, e.g. 0,2,1.
    #[arg(long, conflicts_with = "actions_file")]
    actions: Option<String>,
    /// Read the actions from a file (commas, spaces or newlines). Without --actions or
    /// --actions-file they are read from standard input.
    #[arg(long, value_name = "FILE")]
    actions_file: Option<PathBuf>,
    /// Trigonometry of the dynamics: libm (Gymnasium-exact) or poly (the engines' polynomial).
    #[arg(long, default_value = "libm")]
    cos: CosKind,
    /// The task's parameters, as `ftql run` takes them (Gymnasium's keyword arguments:
    /// `--is-slippery`, `--is-rainy`, `--fickle-passenger`, ...; Mountain Car's `--goal-reward`).
    #[command(flatten)]
    params: ftql::learn::options::EnvParams,
}

pub fn replay(a: ReplayArgs) -> anyhow::Result<()> {
    if a.env.is_discrete() {
        return replay_discrete(&a);
    }
    if a.seed.is_some() {
        return Err(usage(format!(
            "--seed is for the toy-text tasks ({}); --env {} starts from --state",
            EnvKind::discrete_names(),
            a.env
        )));
    }
    if a.env != EnvKind::MountainCar {
        for (set, flag) in [
            (a.position.is_some(), "position"),
            (a.velocity.is_some(), "velocity"),
        ] {
            if set {
                return Err(usage(format!(
                    "--{flag} is Mountain Car's; --env {} starts from --state {}",
                    a.env,
                    ftql::with_env!(a.env, E => E::SPEC.state_names.join(","))
                )));
            }
        }
    }
    let state: Option<Vec<f64>> = match &a.state {
        None => None,
        Some(t) => Some(parse_state(a.env, t)?),
    };
    let text = read_actions(&a)?;
    let out = if a.env == EnvKind::MountainCar {
        let mut p = Params {
            trig: a.cos,
            ..Params::default()
        };
        a.params.apply(&mut p)?;
        p.validate()?;
        let (position, velocity) = match &state {
            Some(s) => (s[0], s[1]),
            None => (
                a.position.ok_or_else(|| {
                    usage("give the start state: --position P [--velocity V] or --state P,V")
                })?,
                a.velocity.unwrap_or(0.0),
            ),
        };
        if !(position.is_finite() && (p.min_position..=p.max_position).contains(&position)) {
            return Err(usage(format!(
                "invalid value {position} for --position: allowed range is [-1.2, 0.6]"
            )));
        }
        if !(velocity.is_finite() && (-p.max_speed..=p.max_speed).contains(&velocity)) {
            return Err(usage(format!(
                "invalid value {velocity} for --velocity: allowed range is [-0.07, 0.07]"
            )));
        }
        let actions = parse_actions(&text)?;
        render(p, position, velocity, &actions)?
    } else {
        let state = state.ok_or_else(|| {
            usage(format!(
                "give the start state: --state {}",
                ftql::with_env!(a.env, E => E::SPEC.state_names.join(","))
            ))
        })?;
        ftql::with_env!(a.env, E => {
            let mut e = ftql::env::with_trig(E::default(), a.cos);
            a.params.apply(&mut e)?;
            e.validate()?;
            render_env(e, &state, &text)?
        })
    };
    print!("{out}");
    std::io::stdout().flush()?;
    Ok(())
}

/// A toy-text task's trajectory after `reset(seed)`, as Gymnasium's (docs#toy-text).
fn replay_discrete(a: &ReplayArgs) -> anyhow::Result<()> {
    for (set, flag) in [
        (a.state.is_some(), "state"),
        (a.position.is_some(), "position"),
        (a.velocity.is_some(), "velocity"),
    ] {
        if set {
            return Err(usage(format!(
                "--{flag} does not apply to --env {}: its start is drawn after --seed S",
                a.env
            )));
        }
    }
    let seed = a.seed.ok_or_else(|| {
        usage(format!(
            "--env {} starts from reset(seed=S): give --seed S",
            a.env
        ))
    })?;
    let text = read_actions(a)?;
    let rows = ftql::with_env!(a.env, E => {
        let mut e = E::default();
        a.params.apply(&mut e)?;
        e.validate()?;
        action_list::<E>(&text).and_then(|actions| ftql::env::discrete::gym_episode(&e, seed, &actions))
    })
    .map_err(usage)?;
    let mut out = String::from("step,action,state,reward,terminated,truncated,prob\n");
    for (k, r) in rows.iter().enumerate() {
        match r.action {
            None => out += &format!("0,,{},,,,{}\n", r.state, py_repr(r.prob)),
            Some(act) => {
                out += &format!(
                    "{k},{act},{},{},{},{},{}\n",
                    r.state,
                    py_repr(r.reward),
                    r.terminated as u8,
                    r.truncated as u8,
                    py_repr(r.prob)
                )
            }
        }
    }
    print!("{out}");
    std::io::stdout().flush()?;
    Ok(())
}

/// The actions of `text` (separated by commas or spaces), each one of `E`'s; the error names the
/// first that is not and the allowed range.
fn action_list<E: Environment>(text: &str) -> Result<Vec<usize>, String> {
    let n = E::N_ACTIONS;
    text.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .enumerate()
        .map(|(i, t)| {
            t.parse::<usize>().ok().filter(|&a| a < n).ok_or_else(|| {
                format!(
                    "action #{} : unknown action '{t}': allowed actions are 0..{} for --env {}",
                    i + 1,
                    n - 1,
                    E::SPEC.name
                )
            })
        })
        .collect()
}

/// A start state of `env`: one finite number per state component.
fn parse_state(env: EnvKind, text: &str) -> anyhow::Result<Vec<f64>> {
    let names = ftql::with_env!(env, E => E::SPEC.state_names);
    let v: Vec<f64> = text
        .split(',')
        .map(|t| t.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            usage(format!(
                "invalid value '{text}' for --state: numbers separated by commas"
            ))
        })?;
    if v.len() != names.len() {
        return Err(usage(format!(
            "invalid value '{text}' for --state: --env {env} has {} components ({})",
            names.len(),
            names.join(",")
        )));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(usage(format!(
            "invalid value {} for --state component {}: must be finite",
            v[i], names[i]
        )));
    }
    Ok(v)
}

/// The actions' text from --actions, --actions-file or standard input.
fn read_actions(a: &ReplayArgs) -> anyhow::Result<String> {
    Ok(match (&a.actions, &a.actions_file) {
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
    })
}

/// [`render`] for any environment: `step,action,` the state by Gymnasium's names, then
/// `reward,terminated,truncated` (the engines' rule: a terminating step is not truncated).
fn render_env<E: Environment>(env: E, start: &[f64], text: &str) -> anyhow::Result<String> {
    let actions = action_list::<E>(text).map_err(usage)?;
    let mut state = E::State::splat(0.0);
    state.as_mut().copy_from_slice(start);
    let names = E::SPEC.state_names.join(",");
    let row = |s: &E::State| {
        s.as_ref()
            .iter()
            .map(|&x| py_repr(x))
            .collect::<Vec<_>>()
            .join(",")
    };
    let mut out = format!("step,action,{names},reward,terminated,truncated\n");
    out.push_str(&format!("0,,{},,,\n", row(&state)));
    let ftql::env::Rewards {
        step: step_r,
        terminal: goal_r,
    } = env.rewards();
    for (i, &a) in actions.iter().enumerate() {
        state = env.step(&state, a, None);
        let steps = i as u32 + 1;
        let terminated = env.terminated(&state);
        let truncated = !terminated && steps >= env.settings().max_steps;
        let reward = if terminated { goal_r } else { step_r };
        out.push_str(&format!(
            "{steps},{a},{},{},{},{}\n",
            row(&state),
            py_repr(reward),
            terminated as u8,
            truncated as u8
        ));
        if (terminated || truncated) && i + 1 < actions.len() {
            return Err(usage(format!(
                "{} actions given, but the episode ended at step {steps} ({}); drop the rest",
                actions.len(),
                if terminated {
                    "terminated"
                } else {
                    "truncated"
                }
            )));
        }
    }
    Ok(out)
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
