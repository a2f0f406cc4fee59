//! The command as clap builds it from the derives, with what a derive cannot say: each
//! subcommand's `--help` opening with examples, `-h` that fits a screen (each flag's first
//! sentence, the option groups left to `--help`), and the command line a run was given, in flag
//! form, for the headers (`ftql run --algo ftql --k 0.1`).

use clap::parser::ValueSource;
use clap::{ArgMatches, Command, CommandFactory};
use std::sync::OnceLock;

/// Each subcommand's examples, the first lines of its help. Every line runs from the clone's
/// root as written (tests/cli.rs runs them).
pub const EXAMPLES: &[(&str, &str)] = &[
    (
        "run",
        "ftql run --seed 1                          # Algorithm 1 on Mountain Car, one learner\n\
         ftql run --algo ftql --k 10 --seeds 100    # Algorithm 2, 100 seeds on the batch engine\n\
         ftql run --env cartpole --algo dqn --total-steps 5000 --net 32   # a small DQN",
    ),
    (
        "eval",
        "ftql eval --model results/models/cartpole-dqn-zoo.safetensors --episodes 10 --gif cartpole.gif",
    ),
    (
        "replay",
        "ftql replay --env frozenlake --seed 0 --actions 2,2,1,1,1,2",
    ),
    ("solve", "ftql solve --env taxi --out qstar.npy"),
    ("bound", "ftql bound --table1"),
    (
        "table3",
        "ftql table3 --seeds 200 --out t3      # the paper's Table 3 over 200 seeds per variant",
    ),
    (
        "study",
        "ftql study --config studies/recovery.toml --seeds 20 --out recovery",
    ),
    (
        "merge",
        "ftql table3 --seeds 40 --shard 0/2 --out part0\n\
         ftql table3 --seeds 40 --shard 1/2 --out part1\n\
         ftql merge part0 part1 --out merged   # the same results as one run of 40 seeds",
    ),
    (
        "bench",
        "ftql bench --env acrobot --reps 1   # a timing run of about half a minute",
    ),
    ("envs", "ftql envs"),
    ("defaults", "ftql defaults --algo dqn"),
];

/// What the top-level `--help` opens with: where to start.
const START: &str = "Start here (from the clone's root):\n  \
    ftql run --seed 1                  # Algorithm 1 on Mountain Car: A, B, C and the first success\n  \
    ftql run --algo ftql --k 10 --seeds 100   # Algorithm 2 over 100 seeds\n  \
    ftql table3 --seeds 200            # the paper's Table 3, as distributions\n  \
    ftql run -h                        # a command's flags (--help: all of them, in full)";

/// The help of a command with examples: its description, then the examples, then the rest.
const TEMPLATE: &str =
    "{about-with-newline}\n{before-help}{usage-heading} {usage}\n\n{all-args}{after-help}";

/// The command line interface: the derives' command with the examples and short helps.
pub fn command() -> Command {
    let mut cmd = super::Cli::command()
        .help_template(TEMPLATE)
        .before_help(START);
    for (name, examples) in EXAMPLES {
        cmd = cmd.mut_subcommand(*name, |c| {
            let examples = format!("Examples:\n{}", indent(examples));
            short_helps(c.help_template(TEMPLATE).before_help(examples))
        });
    }
    cmd
}

fn indent(lines: &str) -> String {
    lines
        .lines()
        .map(|l| format!("  {}", l.trim_start()))
        .collect::<Vec<_>>()
        .join("\n")
}

/// `-h`: each flag's first sentence, and a grouped flag (an environment's, Algorithm 2's, the
/// deep learners', the perturbations') only in `--help`, which keeps every word.
fn short_helps(cmd: Command) -> Command {
    let grouped = cmd.get_arguments().any(|a| a.get_help_heading().is_some());
    let cmd = cmd.mut_args(|a| {
        let Some(help) = a.get_help().map(|h| h.to_string()) else {
            return a;
        };
        let long = a
            .get_long_help()
            .map(|h| h.to_string())
            .unwrap_or_else(|| help.clone());
        // `--env` heads the environments' group but every run may want it.
        let hide = a.get_help_heading().is_some() && a.get_id() != "env";
        a.help(first_sentence(&help))
            .long_help(long)
            .hide_short_help(hide)
    });
    if grouped {
        // `-h` only: `--help` shows them.
        cmd.after_help(
            "The flags of Algorithm 2, the deep learners, the environments and the perturbations, \
             and every flag's allowed values and default: --help",
        )
        .after_long_help("")
    } else {
        cmd
    }
}

/// The text up to its first full stop (not one of "e.g." or a number's), parentheses kept whole.
fn first_sentence(text: &str) -> String {
    let b = text.as_bytes();
    let mut depth = 0i32;
    for (i, &c) in b.iter().enumerate() {
        match c {
            b'(' | b'[' => depth += 1,
            b')' | b']' => depth -= 1,
            b'.' if depth == 0 && b.get(i + 1).is_some_and(|n| *n == b' ') => {
                let before = &text[..i];
                if !before.ends_with("e.g") && !before.ends_with("i.e") && !before.ends_with('.') {
                    return before.to_string();
                }
            }
            _ => {}
        }
    }
    text.to_string()
}

static GIVEN: OnceLock<String> = OnceLock::new();

/// Keeps the command line as given (`ftql run --algo ftql --k 0.1`): every flag taken from the
/// command line, in the order the command declares them, none of the defaults.
pub fn keep_given(cmd: &Command, m: &ArgMatches) {
    let mut words = vec!["ftql".to_string()];
    if let Some((name, sub)) = m.subcommand() {
        words.push(name.to_string());
        if let Some(c) = cmd.find_subcommand(name) {
            words.extend(flags(c, sub));
        }
    }
    let _ = GIVEN.set(words.join(" "));
}

/// The given flags of one subcommand, each `--flag value` with its values as typed.
fn flags(cmd: &Command, m: &ArgMatches) -> Vec<String> {
    let mut out = Vec::new();
    for a in cmd.get_arguments() {
        let id = a.get_id().as_str();
        if m.value_source(id) != Some(ValueSource::CommandLine) {
            continue;
        }
        let values: Vec<String> = m
            .get_raw(id)
            .into_iter()
            .flatten()
            .map(|v| quoted(&as_bool(a, &v.to_string_lossy())))
            .collect();
        match a.get_long() {
            // A switch that takes no value (`--resume`).
            Some(long) if !a.get_action().takes_values() => out.push(format!("--{long}")),
            Some(long) => match a.get_value_delimiter() {
                Some(d) => out.push(format!("--{long} {}", values.join(&d.to_string()))),
                None => out.extend(values.iter().map(|v| format!("--{long} {v}"))),
            },
            None => out.extend(values),
        }
    }
    out
}

/// A switch's `1` or `0` as `true` or `false` (the flags whose value is a `BOOL`).
fn as_bool(a: &clap::Arg, v: &str) -> String {
    let switch = a
        .get_value_names()
        .is_some_and(|n| n.iter().any(|n| n == "BOOL"));
    match (switch, v) {
        (true, "1") => "true".into(),
        (true, "0") => "false".into(),
        _ => v.into(),
    }
}

/// A value as a shell reads it back: quoted when it holds anything but plain characters.
pub fn quoted(v: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "-_.,:=+/@%".contains(c);
    if !v.is_empty() && v.chars().all(plain) {
        v.to_string()
    } else {
        format!("'{}'", v.replace('\'', "'\\''"))
    }
}

/// The command line as given, for a header (`ftql` alone where none was kept: in tests of the
/// library's callers).
pub fn given() -> &'static str {
    GIVEN.get().map(String::as_str).unwrap_or("ftql")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_first_sentence_keeps_parentheses_and_abbreviations() {
        assert_eq!(
            first_sentence("Discount factor gamma. Allowed: 0..1"),
            "Discount factor gamma"
        );
        assert_eq!(
            first_sentence("Bins, e.g. 40x30 (one per dim. of it). More"),
            "Bins, e.g. 40x30 (one per dim. of it)"
        );
        assert_eq!(first_sentence("A value of 0.5 here"), "A value of 0.5 here");
        assert_eq!(
            first_sentence("The first of S, S+1, ..."),
            "The first of S, S+1, ..."
        );
    }

    #[test]
    fn the_given_flags_read_back_as_the_same_command() {
        let cmd = command();
        let argv = [
            "ftql",
            "run",
            "--k",
            "0.1",
            "--algo",
            "ftql",
            "--net",
            "64,64",
            "--robustness",
            "--out",
            "a b.csv",
        ];
        let m = cmd.clone().try_get_matches_from(argv).unwrap();
        let (_, sub) = m.subcommand().unwrap();
        let words = flags(cmd.find_subcommand("run").unwrap(), sub);
        // Declaration order, a list as one comma-joined value, a bare switch as its value.
        assert!(words.contains(&"--k 0.1".to_string()), "{words:?}");
        assert!(words.contains(&"--net 64,64".to_string()), "{words:?}");
        assert!(
            words.contains(&"--robustness true".to_string()),
            "{words:?}"
        );
        assert!(words.contains(&"--out 'a b.csv'".to_string()), "{words:?}");
        assert_eq!(words[0], "--algo ftql");
    }
}
