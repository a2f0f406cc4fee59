//! The configuration of a tabular learner (Algorithms 1 and 2 on any environment): every option
//! of docs#algorithm-1, docs#algorithm-2, docs#random-streams, docs#perturbations and docs#tabular-learners, its validation, and the environment it trains in.

use super::table::{QInit, initial_values};
use crate::env::{CosKind, EnvKind, Environment};
use crate::error::{ConfigError, Range};
use crate::grid::{Bounds, Discretiser, Grid};
use crate::learn::ftql::FiniteTime;
use crate::learn::options::StartBound;
use crate::learn::options::declare::Floats;
#[cfg(feature = "cli")]
use crate::learn::options::declare::{ENVS, PERTURB, list_arg};
use crate::learn::perturb::{self, EnvChanges, Perturb, Shift};
use crate::learn::profile::Profile;
use crate::learn::qfile::QFile;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Epsilon schedule (docs#algorithm-1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Schedule {
    /// After each episode `epsilon -= epsilon0 / M`, never below 0 (the tutorial's decay).
    Linear,
    /// Epsilon stays at its initial value.
    Constant,
}

crate::env_registry!(__env_value!(
    /// The environment a tabular learner trains in (docs#cartpole-and-acrobot, docs#parameters),
    /// with its parameters, serialised as `{"name": "cartpole", ...parameters}`.
    Task
));

impl Task {
    pub fn is_mountaincar(&self) -> bool {
        self.kind() == EnvKind::MountainCar
    }

    /// The task after the changes `c` (a shift during training, a condition of the robustness
    /// suite), validated; a key of another environment is refused by name.
    pub fn changed(self, c: &EnvChanges) -> Result<Task, ConfigError> {
        crate::with_env!(self.kind(), E => {
            let p: E = self.get().expect("the task's own type");
            Ok(Task::from_env(c.apply(p)?))
        })
    }
}

/// An environment a tabular learner can be configured for: its parameters from a
/// [`LearnerConfig`] (with the config's trigonometry), before or after a shift. Every
/// environment with lanes is one.
pub trait TabularEnv: crate::env::LaneEnv + Profile {
    fn from_config(cfg: &LearnerConfig, shifted: bool) -> Self;
}

impl<E: crate::env::LaneEnv + Profile> TabularEnv for E {
    fn from_config(cfg: &LearnerConfig, shifted: bool) -> Self {
        cfg.task_for(shifted).env(cfg.cos)
    }
}

crate::learner_config! {
    /// Everything that defines one learner's run, except its seed, with the paper's values as
    /// the defaults. Serialised in the form every committed manifest has (`stored.rs`).
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct LearnerConfig;

    /// The tabular learners' options (`ql`, `ftql`; docs#tabular-learners), with the perturbations of docs#perturbations.
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    #[cfg_attr(feature = "cli", derive(clap::Args))]
    pub struct TabularOptions;

    /// [ql, ftql] Learning rate alpha.
    opt alpha: f64 = 0.2; in Range::above_to(0.0, 1.0),
    /// Discount (`--gamma`, an option of every learner).
    pub gamma: f64 = 0.9; in Range::closed(0.0, 1.0),
    /// [ql, ftql] Initial exploration rate epsilon0.
    opt epsilon: f64 = 0.8; in Range::closed(0.0, 1.0),
    /// Episodes M (`--episodes`).
    pub episodes: u32 = 3000; in Range::count(1, MAX_EPISODES as u64),
    /// [ql, ftql] Epsilon schedule: linear or constant. linear: epsilon -= epsilon0/M after each
    /// episode.
    opt schedule: Schedule = Schedule::Linear; arg(value_enum),
    /// [ql, ftql] Initial Q values: zero, uniform or file. zero is the paper's, uniform in
    /// [-1, 1) the tutorial's, file reads --q-file.
    opt q_init: QInit = QInit::Zero; arg(value_enum),
    /// [ql, ftql] Discretisation: tutorial or uniform bins, e.g. 40x30. tutorial is Mountain
    /// Car's 19 x 15 rounding grid; uniform bins take one count per observation dimension.
    opt grid: Grid = Grid::Tutorial,
    /// [ql, ftql] Lower bounds of a uniform grid's box, one per observation dimension,
    /// comma-separated.
    flag grid_low: Floats; arg(value_name = "LOW,..", value_parser = list_arg, allow_hyphen_values = true, help_heading = ENVS),
    /// [ql, ftql] Upper bounds of a uniform grid's box (see --grid-low).
    flag grid_high: Floats; arg(value_name = "HIGH,..", value_parser = list_arg, allow_hyphen_values = true, help_heading = ENVS),
    /// The start table of --q-init file: float64 .npy, C order, as numpy.save writes it; shape:
    /// the grid's counts, then the actions (as --save-q writes it: (19, 15, 3) on Mountain Car's
    /// default grid, (6, 6, 12, 12, 2) on CartPole's).
    flag q_file: PathBuf; arg(value_name = "FILE.npy", help_heading = PERTURB),
    /// Lower end of the start range (Mountain Car: -1.2..=0.6). CartPole and Acrobot: one value for
    /// every state component or one per component, comma-separated.
    flag start_low: StartBound; arg(allow_negative_numbers = true, allow_hyphen_values = true, help_heading = PERTURB),
    /// Upper end of the start range (start-low..; Mountain Car: ..=0.6). CartPole and Acrobot: as
    /// --start-low.
    flag start_high: StartBound; arg(allow_negative_numbers = true, allow_hyphen_values = true, help_heading = PERTURB),
    /// Time limit of an episode in steps, 1..=1000000.
    flag max_steps: u32; arg(help_heading = PERTURB),
    /// Probability p (0..=1) that the executed action is replaced by a uniform one; the learner
    /// updates the action it chose.
    flag action_noise: f64; arg(help_heading = PERTURB),
    /// [ql, ftql] Half-widths >= 0 of uniform noise on each observed dimension (Mountain Car: position, velocity),
    /// comma-separated (true state kept).
    flag obs_noise: Floats; arg(value_name = "S,..", value_parser = list_arg, help_heading = ENVS),
    /// Change the environment after episode E (1..episodes), with --shift.
    flag shift_at: u32; arg(value_name = "E", help_heading = PERTURB),
    /// The changed values, name=value[,name=value...].
    flag shift: EnvChanges; arg(value_name = "NAME=VALUE,..", allow_hyphen_values = true, help_heading = PERTURB),
    /// Damage the policy after episode E (1..episodes): every Q entry += S(2u-1), with --perturb-q.
    flag perturb_at: u32; arg(value_name = "E", help_heading = PERTURB),
    /// Size S > 0 of the damage of --perturb-at.
    flag perturb_q: f64; arg(value_name = "S", help_heading = PERTURB),
    /// Window length w of the A/B/C metrics (`--window`; at most `episodes`, checked beside the
    /// range, whose bound is the largest `episodes`).
    pub window: u32 = 10; in Range::count(1, MAX_EPISODES as u64),
    /// Cosine of the dynamics (`--cos`). The engines' shared polynomial by default, so every
    /// engine agrees bit for bit; `Libm` (Gymnasium-exact) is available to the scalar engine.
    pub cos: CosKind = CosKind::Poly,
    /// `Some` for Algorithm 2, `None` for Algorithm 1.
    pub finite_time: Option<FiniteTime> = None,
    /// A change of the environment during training.
    pub shift: Option<Shift> = None,
    /// A damaged policy during training.
    pub perturb: Option<Perturb> = None,
    /// The start table of [`QInit::File`].
    pub q_file: Option<QFile> = None,
    /// Greedy evaluation episodes of the final table (0: none; [`crate::learn::robustness`]).
    pub eval_episodes: u32 = 0,
    /// Also evaluate the final table under its environment's perturbations
    /// ([`crate::learn::robustness::suite`]).
    pub robustness: bool = false,
    /// The environment trained in, with its parameters (docs#perturbations; the paper's Mountain
    /// Car by default).
    pub task: Task = Task::default(),
    /// The box of a uniform grid, when not the environment's ([`Profile::grid_bounds`](crate::learn::profile::Profile::grid_bounds)).
    pub grid_bounds: Option<Bounds> = None,
}

/// Upper limit on episodes per run (keeps per-episode records of a run below ~1 GB).
pub const MAX_EPISODES: u32 = 10_000_000;

impl LearnerConfig {
    /// The time limit of an episode before any shift (Gymnasium's `max_episode_steps`).
    pub fn episode_step_limit(&self) -> u32 {
        crate::with_env!(self.task.kind(), E => self.env_for::<E>(false).settings().max_steps)
    }

    /// Algorithm 2 on the paper's hyper-parameters with gain `k`.
    pub fn paper_ftql(k: f64) -> Self {
        LearnerConfig {
            finite_time: Some(FiniteTime::paper(k)),
            ..LearnerConfig::default()
        }
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        self.check_ranges()?;
        if self.window == 0 || self.window > self.episodes {
            return Err(ConfigError::OutOfRange {
                name: "window",
                value: self.window.to_string(),
                allowed: "1..=episodes".into(),
            });
        }
        self.validate_grid()?;
        if let Some(ft) = &self.finite_time {
            ft.validate()?;
        }
        crate::with_env!(self.task.kind(), E => self.env_for::<E>(false).validate())?;
        self.validate_changes()?;
        match (self.q_init, &self.q_file) {
            (QInit::File, None) => {
                return Err(ConfigError::Invalid {
                    name: "q-init",
                    value: "file".into(),
                    reason: "needs --q-file FILE.npy (study files: q_file = \"FILE.npy\")".into(),
                });
            }
            (QInit::File, Some(f)) if f.values.len() != self.grid.states() * self.n_actions() => {
                return Err(ConfigError::Invalid {
                    name: "q-file",
                    value: f.path.to_string(),
                    reason: format!(
                        "holds {} values, grid {} needs {}",
                        f.values.len(),
                        self.grid,
                        self.grid.states() * self.n_actions()
                    ),
                });
            }
            (QInit::Zero | QInit::Uniform, Some(f)) => {
                return Err(ConfigError::Invalid {
                    name: "q-file",
                    value: f.path.to_string(),
                    reason: "applies only to --q-init file".into(),
                });
            }
            _ => {}
        }
        if self.eval_episodes > 1_000_000 {
            return Err(ConfigError::OutOfRange {
                name: "eval-episodes",
                value: self.eval_episodes.to_string(),
                allowed: "0..=1000000".into(),
            });
        }
        if self.robustness && self.eval_episodes == 0 {
            return Err(ConfigError::Invalid {
                name: "robustness",
                value: "true".into(),
                reason: "needs --eval-episodes of at least 1".into(),
            });
        }
        Ok(())
    }

    /// The grid must fit the environment's observation: the tutorial grid is Mountain Car's, a
    /// uniform grid has one count per observation dimension, and so do its bounds.
    fn validate_grid(&self) -> Result<(), ConfigError> {
        let kind = self.task.kind();
        let dims = crate::with_env!(kind, E => E::SPEC.obs_names.len());
        let names = crate::with_env!(kind, E => E::SPEC.obs_names.join(", "));
        let shape = self.grid.shape();
        if self.grid == Grid::Tutorial && kind != EnvKind::MountainCar {
            return Err(ConfigError::Invalid {
                name: "grid",
                value: "tutorial".into(),
                reason: format!(
                    "the tutorial grid is Mountain Car's; --env {kind} takes {dims} counts ({names}), e.g. {}",
                    crate::with_env!(kind, E => E::default().default_grid())
                ),
            });
        }
        if shape.len() != dims {
            return Err(ConfigError::Invalid {
                name: "grid",
                value: self.grid.to_string(),
                reason: format!(
                    "--env {kind} observes {dims} dimensions ({names}): give {dims} counts, e.g. {}",
                    crate::with_env!(kind, E => E::default().default_grid())
                ),
            });
        }
        if let Some(b) = &self.grid_bounds {
            if self.grid == Grid::Tutorial {
                return Err(ConfigError::Invalid {
                    name: "grid-low",
                    value: format!("{:?}", &b.low[..b.len as usize]),
                    reason: "the tutorial grid has fixed bins; bounds apply to a uniform grid"
                        .into(),
                });
            }
            if b.len as usize != dims {
                return Err(ConfigError::Invalid {
                    name: "grid-low",
                    value: format!("{:?}", &b.low[..b.len as usize]),
                    reason: format!("--env {kind} needs {dims} bounds ({names})"),
                });
            }
        }
        Ok(())
    }

    /// The task before (`shifted = false`) or after a shift.
    pub fn task_for(&self, shifted: bool) -> Task {
        match (shifted, self.shift) {
            (true, Some(sh)) => sh.task,
            _ => self.task,
        }
    }

    /// Actions of the environment.
    pub fn n_actions(&self) -> usize {
        self.task.kind().n_actions()
    }

    /// V*(s0) of the unshifted task at this config's gamma (docs#exact-values): `None` off the
    /// toy-text tasks and at gamma 1.
    pub fn exact_v_start(&self) -> Option<f64> {
        crate::with_env!(self.task.kind(), E => {
            let env: E = self.env_for(false);
            super::exact::shared_solution(&env, self.gamma).map(|s| s.v_start)
        })
    }

    /// The environment's parameters for this learner, before (`shifted = false`) or after a
    /// shift.
    pub fn env_for<E: TabularEnv>(&self, shifted: bool) -> E {
        E::from_config(self, shifted)
    }

    /// The grid resolved against the environment's bounds (or the configured ones).
    pub fn discretiser<E: TabularEnv>(&self) -> Discretiser {
        let bounds = self
            .grid_bounds
            .unwrap_or_else(|| self.env_for::<E>(false).grid_bounds());
        Discretiser::new(self.grid, &bounds)
    }

    /// A shift or a damage must happen between the first and the last episode, one at a time.
    fn validate_changes(&self) -> Result<(), ConfigError> {
        let at_ok = |name: &'static str, at: u32| {
            if (1..self.episodes).contains(&at) {
                Ok(())
            } else {
                Err(ConfigError::OutOfRange {
                    name,
                    value: at.to_string(),
                    allowed: "1..episodes (a change after episode E, before the last one)".into(),
                })
            }
        };
        if let Some(sh) = &self.shift {
            at_ok("shift-at", sh.at)?;
            let shifted =
                crate::with_env!(self.task.kind(), E => self.env_for::<E>(true).validate());
            shifted.map_err(|e| ConfigError::Invalid {
                name: "shift",
                value: match &e {
                    ConfigError::OutOfRange { name, value, .. } => format!("{name}={value}"),
                    ConfigError::Invalid { name, value, .. } => format!("{name}={value}"),
                    _ => String::new(),
                },
                reason: e.to_string(),
            })?;
        }
        if let Some(p) = &self.perturb {
            at_ok("perturb-at", p.at)?;
            Range::above(0.0).check("perturb-q", p.q)?;
            if self.shift.is_some() {
                return Err(ConfigError::Invalid {
                    name: "perturb-at",
                    value: p.at.to_string(),
                    reason: "a run takes one change, a shift or a damaged policy, not both (the \
                             metrics after a change count from it)"
                        .into(),
                });
            }
        }
        Ok(())
    }

    /// The initial Q values, in table order; `unit` supplies the stream's draws (uniform only).
    pub fn initial_q(&self, unit: impl FnMut() -> f64) -> Vec<f64> {
        match (self.q_init, &self.q_file) {
            (QInit::File, Some(f)) => f.values.to_vec(),
            (init, _) => initial_values(self.grid.states() * self.n_actions(), init, unit),
        }
    }

    /// The episode after which the world changed (a shift or a damaged policy), if any.
    pub fn change_at(&self) -> Option<u32> {
        perturb::change_at(&self.shift, &self.perturb)
    }

    /// Whether any noise of docs#perturbations draws during episodes, before or after a shift.
    pub fn noisy(&self) -> bool {
        crate::with_env!(self.task.kind(), E => {
            crate::env::draws_noise(&self.env_for::<E>(false))
                || crate::env::draws_noise(&self.env_for::<E>(true))
        })
    }

    /// Name of the algorithm, as the CLI spells it.
    pub fn algo_name(&self) -> &'static str {
        if self.finite_time.is_some() {
            "ftql"
        } else {
            "ql"
        }
    }
}

/// Epsilon for the next episode.
#[inline]
pub fn next_epsilon(epsilon: f64, cfg: &LearnerConfig) -> f64 {
    match cfg.schedule {
        Schedule::Constant => epsilon,
        Schedule::Linear => (epsilon - cfg.epsilon / cfg.episodes as f64).max(0.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::tabular::table::*;
    use crate::rng::Stream;

    #[test]
    fn argmax_ties_go_to_lowest_action() {
        assert_eq!(argmax(&[0.0, 0.0, 0.0]), 0);
        assert_eq!(argmax(&[-1.0, 2.0, 2.0]), 1);
        assert_eq!(argmax(&[-1.0, -2.0, -0.5]), 2);
        assert_eq!(argmax(&[3.0, 3.0]), 0);
        assert_eq!(max_of(&[0.0, -0.0]).to_bits(), 0.0f64.to_bits());
        assert_eq!(max_of(&[-0.0, 0.0]).to_bits(), (-0.0f64).to_bits());
    }

    #[test]
    fn linear_schedule_reaches_zero_and_stays() {
        let cfg = LearnerConfig {
            episodes: 4,
            ..LearnerConfig::default()
        };
        let mut e = cfg.epsilon;
        let mut seen = vec![e];
        for _ in 0..6 {
            e = next_epsilon(e, &cfg);
            seen.push(e);
        }
        assert!((seen[1] - 0.6).abs() < 1e-15 && (seen[2] - 0.4).abs() < 1e-15);
        assert!(seen[4] >= 0.0 && seen[4] < 1e-15);
        assert_eq!(seen[6], 0.0);
    }

    #[test]
    fn uniform_init_draws_table_order_from_the_stream() {
        let mut s = Stream::new(3);
        let q = QTable::new(2, QInit::Uniform, &mut s);
        let mut t = Stream::new(3);
        for i in 0..6 {
            assert_eq!(q.values()[i], -1.0 + 2.0 * t.next_f64());
        }
    }

    #[test]
    fn validation_names_each_parameter() {
        let base = LearnerConfig::paper_ftql(1.0);
        let cases: Vec<(LearnerConfig, &str)> = vec![
            (LearnerConfig { alpha: 0.0, ..base }, "--alpha"),
            (LearnerConfig { alpha: 1.5, ..base }, "--alpha"),
            (
                LearnerConfig {
                    gamma: -0.1,
                    ..base
                },
                "--gamma",
            ),
            (
                LearnerConfig {
                    epsilon: 1.1,
                    ..base
                },
                "--epsilon",
            ),
            (
                LearnerConfig {
                    epsilon: f64::NAN,
                    ..base
                },
                "--epsilon",
            ),
            (
                LearnerConfig {
                    episodes: 0,
                    ..base
                },
                "--episodes",
            ),
            (LearnerConfig { window: 0, ..base }, "--window"),
            (
                LearnerConfig {
                    task: Task::from_env(crate::env::Params {
                        goal_reward: f64::INFINITY,
                        ..Default::default()
                    }),
                    ..base
                },
                "--goal-reward",
            ),
        ];
        for (cfg, flag) in cases {
            let e = cfg.validate().unwrap_err().to_string();
            assert!(e.contains(flag), "{e}");
            assert!(e.contains("allowed"), "{e}");
        }
        for (ft, flag) in [
            (
                FiniteTime {
                    k: 0.0,
                    ..FiniteTime::paper(1.0)
                },
                "--k",
            ),
            (
                FiniteTime {
                    r: 1.0,
                    ..FiniteTime::paper(1.0)
                },
                "--r",
            ),
            (
                FiniteTime {
                    r_star: f64::NAN,
                    ..FiniteTime::paper(1.0)
                },
                "--r-star",
            ),
            (
                FiniteTime {
                    eta: f64::NEG_INFINITY,
                    ..FiniteTime::paper(1.0)
                },
                "--eta",
            ),
        ] {
            let e = ft.validate().unwrap_err().to_string();
            assert!(e.contains(flag), "{e}");
        }
    }
}
