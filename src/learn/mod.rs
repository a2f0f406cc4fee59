//! Tabular learners: the shared plumbing (configuration, Q table, epsilon-greedy, epsilon schedule)
//! and, one file per algorithm, the paper's two update rules:
//!
//! * [`ql`] — Algorithm 1, tabular Q-learning (the Bellman update of line 7);
//! * [`ftql`] — Algorithm 2, finite-time Q-learning (eq. 3.1–3.4, lines 10–14).
//!
//! The per-step and per-episode rules are free functions over plain numbers so that the scalar
//! reference ([`crate::engine::scalar`]) and any batch engine apply literally the same arithmetic.
//!
//! ```
//! use ftql::learn::LearnerConfig;
//! let cfg = LearnerConfig::default(); // Algorithm 1 on the paper's hyper-parameters
//! assert_eq!((cfg.alpha, cfg.gamma, cfg.epsilon, cfg.episodes), (0.2, 0.9, 0.8, 3000));
//! cfg.validate().unwrap();
//! let ft = LearnerConfig::paper_ftql(10.0);
//! assert_eq!(ft.finite_time.unwrap().k, 10.0);
//! ```

pub mod deep;
#[cfg(feature = "cli")]
pub mod defaults;
pub mod ftql;
pub mod options;
pub mod perturb;
pub mod profile;
pub mod qfile;
mod record;
pub mod robustness;
pub mod tabular;

pub use ftql::{FiniteTime, Reference, Target};
pub use record::EpisodeRecord;
pub use tabular::{
    LearnerConfig, MAX_EPISODES, N_ACTIONS, QInit, QTable, Schedule, TabularEnv, Task, argmax,
    epsilon_greedy, initial_values, max_of, next_epsilon, ql,
};
