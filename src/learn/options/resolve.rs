//! From options to a validated learner: layering ([`Options::over`]), each family's keys
//! ([`Options::for_algo`]), and the defaults and checks of [`Options::to_learner`] and
//! [`Options::to_config`].

use super::{
    Algo, DEEP_ALGOS, DeepOptions, FT_ALGOS, FiniteTimeOptions, Learner, Options, Preset,
    TABULAR_ALGOS, TabularOptions,
};
use crate::env::{EnvKind, Environment};
use crate::error::{ConfigError, flag};
use crate::grid::{Bounds, Grid};
use crate::learn::deep::DeepConfig;
use crate::learn::deep::c51::default_support_for;
use crate::learn::perturb::{EnvChanges, Perturb, Shift};
use crate::learn::profile::Profile;
use crate::learn::qfile::QFile;
use crate::learn::{FiniteTime, LearnerConfig, Task};

/// The name of the first option given among `flags` (`(given, name)` pairs).
fn first_given(flags: &[(bool, &'static str)]) -> Option<&'static str> {
    flags
        .iter()
        .find_map(|&(given, name)| given.then_some(name))
}

/// The first option of a group that is given, as the CLI names it.
fn first_set(given: Vec<&'static str>) -> Option<String> {
    given.first().map(|k| flag(k))
}

impl Options {
    /// Options from a study file's (or any TOML) keys.
    pub fn from_toml(text: &str) -> Result<Options, String> {
        toml::from_str(text).map_err(|e| e.to_string())
    }

    /// `self` on top of `base`: keys set here win, option by option (an environment's
    /// parameters too).
    pub fn over(&self, base: &Options) -> Options {
        let mut params = base.params.clone();
        params.0.extend(self.params.0.clone());
        Options {
            common: self.common.over(&base.common),
            tabular: self.tabular.over(&base.tabular),
            finite_time: self.finite_time.over(&base.finite_time),
            deep: self.deep.over(&base.deep),
            params,
        }
    }

    /// These options with the keys of the other family cleared: a study's `[defaults]` are shared
    /// by tabular and deep variants, so each takes only the keys that apply to it (the shared ones
    /// and Mountain Car's `goal_reward` apply to both).
    pub fn for_family(&self, deep: bool) -> Options {
        self.for_algo(if deep { Algo::Dqn } else { Algo::Ql })
    }

    /// [`Options::for_family`] for `algo`'s family; the finite-time deep learners also keep
    /// Algorithm 2's keys.
    pub fn for_algo(&self, algo: Algo) -> Options {
        let mut o = self.clone();
        if algo.is_deep() {
            o.tabular = TabularOptions::default();
            o.params.0.retain(|k, _| k == "goal_reward");
            if !algo.is_finite_time() {
                o.finite_time = FiniteTimeOptions::default();
            }
        } else {
            o.deep = DeepOptions::default();
        }
        o
    }

    /// The validated learner, tabular or deep, with each family's defaults for every key not set:
    /// the paper's for `ql`/`ftql`, the zoo preset's for the deep learners. A key of the other
    /// family is refused by name.
    pub fn to_learner(&self) -> Result<Learner, ConfigError> {
        let algo = self.common.algo.unwrap_or_default();
        if !algo.is_deep() {
            return self.to_config().map(Learner::Tabular);
        }
        let env = self.common.env.unwrap_or_default();
        self.refuse_for_deep(algo, env)?;
        let d = &self.deep;
        let rainbow = matches!(algo, Algo::Rainbow | Algo::FtRainbow);
        if rainbow && d.preset.is_some() {
            return Err(ConfigError::Invalid {
                name: "preset",
                value: "zoo".into(),
                reason: "the zoo preset is DQN's; --algo rainbow is its own preset (its switches and options can still be set one by one)".into(),
            });
        }
        let z = if rainbow {
            DeepConfig::rainbow_for(env)
        } else {
            match d.preset.unwrap_or(Preset::Zoo) {
                Preset::Zoo => DeepConfig::zoo_for(env),
            }
        };
        let c = &self.common;
        let goal = self.params.0.get("goal_reward").copied();
        let mut cfg = DeepConfig {
            double: z.double || algo == Algo::DoubleDqn,
            dueling: z.dueling || algo == Algo::DuelingDqn,
            gamma: c.gamma.unwrap_or(z.gamma),
            goal_reward: goal.unwrap_or(z.goal_reward),
            episodes: c.episodes.or(z.episodes),
            eval_episodes: c.eval_episodes.unwrap_or(z.eval_episodes),
            window: c.window.unwrap_or(z.window),
            cos: c.cos.unwrap_or(z.cos),
            robustness: c.robustness.unwrap_or(z.robustness),
            env,
            ..z.clone()
        };
        if c.gamma.is_some() || goal.is_some() {
            (cfg.v_min, cfg.v_max) = default_support_for(env, cfg.gamma, cfg.goal_reward);
        }
        d.apply_to(&mut cfg);
        cfg.double = d.double.unwrap_or(cfg.double);
        cfg.dueling = d.dueling.unwrap_or(cfg.dueling);
        // With noisy nets epsilon is 0 unless set (docs#dqn), whatever the base preset says;
        // noisy nets switched off a noisy preset (`rainbow --noisy=false`) bring back the zoo's
        // epsilon schedule, since nothing else would explore.
        match (cfg.noisy, z.noisy, d.initial_eps, d.final_eps) {
            (true, false, None, None) => (cfg.initial_eps, cfg.final_eps) = (0.0, 0.0),
            (false, true, None, None) => {
                let zoo = DeepConfig::zoo();
                (cfg.initial_eps, cfg.final_eps) = (zoo.initial_eps, zoo.final_eps);
            }
            _ => {}
        }
        cfg.ft = algo.is_finite_time().then(|| {
            let mut f = FiniteTime::default();
            self.finite_time.apply_to(&mut f);
            f
        });
        cfg.validate()?;
        Ok(Learner::Deep(cfg))
    }

    /// A deep learner refuses the tabular options, the task parameters (Mountain Car's goal
    /// reward aside, which its reward uses) and, unless finite-time, Algorithm 2's options.
    fn refuse_for_deep(&self, algo: Algo, env: EnvKind) -> Result<(), ConfigError> {
        let physics = self
            .params
            .0
            .keys()
            .find(|k| *k != "goal_reward" || env != EnvKind::MountainCar);
        if let Some(k) = first_set(self.tabular.given()).or(physics.map(|k| flag(k))) {
            return Err(ConfigError::OnlyFor {
                name: k,
                algos: TABULAR_ALGOS,
            });
        }
        if !algo.is_finite_time()
            && let Some(k) = first_set(self.finite_time.given())
        {
            return Err(ConfigError::OnlyFor {
                name: k,
                algos: FT_ALGOS,
            });
        }
        Ok(())
    }

    /// `E` with these options over its defaults (Gymnasium's): the physics parameters, the start
    /// range (one bound for every drawn state component, or one per component), the time limit and
    /// the noises, validated.
    fn env_of<E: Environment>(&self) -> Result<E, ConfigError> {
        let mut e = E::default();
        self.params.apply(&mut e)?;
        let t = &self.tabular;
        let mut s = e.settings();
        let n = s.start.dims();
        if n == 0
            && let Some(name) = first_given(&[
                (t.start_low.is_some(), "start-low"),
                (t.start_high.is_some(), "start-high"),
            ])
        {
            return Err(ConfigError::Misplaced {
                name: name.into(),
                reason: format!(
                    "--env {} draws its start state from Gymnasium's start distribution: no box",
                    E::SPEC.name
                ),
            });
        }
        if let Some(l) = &t.start_low {
            s.start.set_low(&l.per_component("start-low", n)?);
        }
        if let Some(h) = &t.start_high {
            s.start.set_high(&h.per_component("start-high", n)?);
        }
        if let Some(m) = t.max_steps {
            s.max_steps = m;
        }
        if let Some(p) = t.action_noise {
            s.action_noise = p;
        }
        if let Some(v) = &t.obs_noise {
            let dims = E::SPEC.obs_names.len();
            if v.len() != dims {
                return Err(ConfigError::Invalid {
                    name: "obs-noise",
                    value: format!("{v:?}"),
                    reason: format!(
                        "--env {} observes {dims} dimensions: give one half-width each",
                        E::SPEC.name
                    ),
                });
            }
            s.obs_noise.as_mut().copy_from_slice(v);
        }
        e.set_settings(s);
        e.validate()?;
        Ok(e)
    }

    /// The validated tabular configuration, with the paper's defaults for every key not set.
    /// Deep algorithms and keys are refused here: see [`Options::to_learner`].
    pub fn to_config(&self) -> Result<LearnerConfig, ConfigError> {
        let d = LearnerConfig::default();
        let (c, t) = (&self.common, &self.tabular);
        let alpha = t.alpha.unwrap_or(d.alpha);
        if let Some(k) = first_set(self.deep.given()) {
            return Err(ConfigError::OnlyFor {
                name: k,
                algos: DEEP_ALGOS,
            });
        }
        let finite_time = self.tabular_finite_time(alpha)?;
        let kind = c.env.unwrap_or_default();
        let shift = self.shift_changes()?;
        let perturb = self.damage()?;
        let (task, shift) = crate::with_env!(kind, E => {
            let e = self.env_of::<E>()?;
            let shift = match shift {
                Some((at, changes)) => Some(Shift {
                    at,
                    task: Task::from_env(changes.shift(e)?),
                }),
                None => None,
            };
            (Task::from_env(e), shift)
        });
        let (grid, grid_bounds) = self.grid_of(kind)?;
        let q_file = t
            .q_file
            .as_ref()
            .map(|p| q_file_of(p, grid, kind))
            .transpose()?;
        let mut cfg = LearnerConfig {
            gamma: c.gamma.unwrap_or(d.gamma),
            episodes: c.episodes.unwrap_or(d.episodes),
            grid,
            // The default window (10) shrinks to a shorter run's length: a user who asked for 3
            // episodes and no window gets windows of 3, not an error about a flag they never
            // passed. A window given explicitly is checked as it is.
            window: c
                .window
                .unwrap_or(d.window.min(c.episodes.unwrap_or(d.episodes))),
            cos: c.cos.unwrap_or(d.cos),
            finite_time,
            shift,
            perturb,
            q_file,
            eval_episodes: c.eval_episodes.unwrap_or(if c.robustness == Some(true) {
                100
            } else {
                0
            }),
            robustness: c.robustness.unwrap_or(false),
            task,
            grid_bounds,
            ..d
        };
        t.apply_to(&mut cfg);
        cfg.validate()?;
        Ok(cfg)
    }

    /// The tabular learner's Algorithm 2 settings: none for `ql` (which refuses them), the
    /// declared defaults with the options given for `ftql`.
    fn tabular_finite_time(&self, alpha: f64) -> Result<Option<FiniteTime>, ConfigError> {
        let (c, ft) = (&self.common, &self.finite_time);
        Ok(match c.algo.unwrap_or_default() {
            a if a.is_deep() => {
                return Err(ConfigError::Invalid {
                    name: "algo",
                    value: format!("{a:?}").to_lowercase(),
                    reason: "this command runs the tabular learners (ql, ftql) only".into(),
                });
            }
            Algo::Ql => {
                if let Some(k) = first_set(ft.given()) {
                    return Err(ConfigError::OnlyFor {
                        name: k,
                        algos: FT_ALGOS,
                    });
                }
                None
            }
            _ => {
                // Algorithm 2's step size is Algorithm 1's unless set (docs#algorithm-2).
                let mut f = FiniteTime {
                    eta: alpha,
                    ..FiniteTime::default()
                };
                ft.apply_to(&mut f);
                Some(f)
            }
        })
    }

    /// The grid and its box: a state-index task refuses them; both bounds or neither.
    fn grid_of(&self, kind: EnvKind) -> Result<(Grid, Option<Bounds>), ConfigError> {
        let t = &self.tabular;
        if kind.is_discrete()
            && let Some(name) = first_given(&[
                (t.grid.is_some(), "grid"),
                (t.grid_low.is_some(), "grid-low"),
                (t.grid_high.is_some(), "grid-high"),
            ])
        {
            return Err(ConfigError::Misplaced {
                name: name.into(),
                reason: format!(
                    "--env {kind} observes a state index: its table has one row per state, with \
                     no grid to choose"
                ),
            });
        }
        let grid = t
            .grid
            .unwrap_or_else(|| crate::with_env!(kind, E => E::default().default_grid()));
        let grid_bounds = match (&t.grid_low, &t.grid_high) {
            (None, None) => None,
            (Some(l), Some(h)) => Some(Bounds::new(l, h)?),
            (Some(_), None) | (None, Some(_)) => {
                return Err(ConfigError::Misplaced {
                    name: if t.grid_low.is_some() {
                        "grid-low"
                    } else {
                        "grid-high"
                    }
                    .into(),
                    reason: "a grid's box needs both --grid-low and --grid-high".into(),
                });
            }
        };
        Ok((grid, grid_bounds))
    }

    /// The episode and the changes of a shift during training, checked as a pair: `shift_at`
    /// needs non-empty changes, and changes need `shift_at`.
    fn shift_changes(&self) -> Result<Option<(u32, &EnvChanges)>, ConfigError> {
        let t = &self.tabular;
        match (t.shift_at, &t.shift) {
            (None, None) => Ok(None),
            (Some(at), Some(c)) if !c.is_empty() => Ok(Some((at, c))),
            (Some(at), _) => Err(ConfigError::Invalid {
                name: "shift-at",
                value: at.to_string(),
                reason: "needs the changed values: --shift force=0.0008 (study files: shift = { force = 0.0008 })".into(),
            }),
            (None, Some(c)) => Err(ConfigError::Invalid {
                name: "shift",
                value: c.to_string(),
                reason: "needs --shift-at E, the episode after which it applies".into(),
            }),
        }
    }

    /// The damaged policy, checked as a pair (`perturb_at` with `perturb_q`).
    fn damage(&self) -> Result<Option<Perturb>, ConfigError> {
        let t = &self.tabular;
        match (t.perturb_at, t.perturb_q) {
            (None, None) => Ok(None),
            (Some(at), Some(q)) => Ok(Some(Perturb { at, q })),
            (Some(at), None) => Err(ConfigError::Invalid {
                name: "perturb-at",
                value: at.to_string(),
                reason: "needs --perturb-q S, the size of the damage".into(),
            }),
            (None, Some(q)) => Err(ConfigError::Invalid {
                name: "perturb-q",
                value: q.to_string(),
                reason: "needs --perturb-at E, the episode after which it applies".into(),
            }),
        }
    }
}

/// `--q-file`: the table at `path`, of `grid`'s states and `kind`'s actions.
fn q_file_of(path: &std::path::Path, grid: Grid, kind: EnvKind) -> Result<QFile, ConfigError> {
    QFile::load(path, grid, kind.n_actions()).map_err(|e| ConfigError::Invalid {
        name: "q-file",
        value: path.display().to_string(),
        reason: match e {
            crate::Error::Input(m) => m,
            other => other.to_string(),
        },
    })
}
