//! Algorithm 2: finite-time Q-learning (paper §3).
//!
//! Everything of Algorithm 1 stays. After the Bellman updates of each episode `t >= 2`, the episode
//! return `R_t` is checked against the finite-time condition, with the Lyapunov function of eq. (3.1)
//! `V = (R - R*)^2 / 2` and `R_ref` the reference return carried from episode `t - 1`:
//!
//! ```text
//! dV       = (R_t - R*)(R_t - R_ref)            eq. (3.2), one episode = one time unit
//! required = -k |R_t - R*|^(2r) / 2^r           = -k V^r, eq. (3.3)
//! dV <= required  ->  R_ref = R_t                (line 11: Q unchanged)
//! otherwise       ->  R_hat solves eq. (3.4) between R_ref and R*    (line 13)
//!                     Q[s_T, a_T] += eta (R_hat - R_t)               (target = last)
//!                  or Q[s, a] += eta (R_hat - R_t) / T per visit     (target = episode)
//!                     R_ref = R_hat (reference = corrected) or R_t (observed)
//! ```
//!
//! Episode 1 only sets `R_ref = R_1`. With the paper's `R* = 200` and returns `<= -1` the condition
//! can never hold, so the correction fires after every episode: this is reported, not hidden.
//!
//! ```
//! use ftql::learn::{FiniteTime, ftql::{FtState, Correction}};
//! let ft = FiniteTime::paper(1.0);
//! let mut st = FtState::default();
//! assert_eq!(st.end_episode(&ft, -200.0, 200), None); // episode 1: sets R_ref only
//! match st.end_episode(&ft, -200.0, 200) {           // episode 2: dV = 0 > -k V^r, fires
//!     Some(Correction { per_pair, .. }) => {
//!         // R_hat = -200 + 1/sqrt(2); eta = 0.2
//!         assert!((per_pair - 0.2 / 2f64.sqrt()).abs() < 1e-12);
//!     }
//!     None => unreachable!(),
//! }
//! ```

use crate::error::{ConfigError, Range, check_finite};
use crate::finite_time::{condition_holds, corrected_return};
#[cfg(doc)]
use crate::learn::QTable;
#[cfg(feature = "cli")]
use crate::learn::options::declare::FT;
use serde::{Deserialize, Serialize};

/// Which Q entries the finite-time correction moves (docs#algorithm-2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Target {
    /// The last state-action pair of the episode (Algorithm 2, line 13).
    Last,
    /// Every visited pair, once per visit, by `1/T` of the correction.
    Episode,
}

/// What the reference return becomes after a correction (docs#algorithm-2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Reference {
    /// `R_ref = R_hat` (the text's "update R").
    Corrected,
    /// `R_ref = R_t`, the observed return.
    Observed,
}

crate::learner_config! {
    /// Parameters of Algorithm 2 on top of Algorithm 1's; the declared defaults are the paper's
    /// at `k = 1` (`r = 0.5`, `R* = 200`, `eta = alpha = 0.2`, last pair, corrected reference).
    #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
    pub struct FiniteTime;

    /// Algorithm 2's options (`ftql`, `ft-dqn`, `ft-rainbow`; docs#algorithm-2).
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    #[cfg_attr(feature = "cli", derive(clap::Args))]
    pub struct FiniteTimeOptions;

    /// [ftql, ft-*] Gain k of the finite-time condition.
    opt k: f64 = 1.0; in Range::above(0.0); arg(help_heading = FT),
    /// [ftql, ft-*] Exponent r.
    opt r: f64 = 0.5; in Range::open(0.0, 1.0); arg(help_heading = FT),
    /// [ftql, ft-*] Optimal return R* (the default is the paper's, which real returns never reach).
    opt r_star: f64 = 200.0; arg(help_heading = FT),
    /// [ftql, ft-*] Step size eta of the correction, any finite number (ftql: alpha unless set; ft-dqn,
    /// ft-rainbow: in reward units).
    opt eta: f64 = 0.2; arg(help_heading = FT),
    /// [ftql, ft-*] Entries corrected: last (the episode's last state-action pair, or its last reward) or episode (every visit or step, by 1/T).
    opt target: Target = Target::Last; arg(value_enum, help_heading = FT),
    /// [ftql, ft-*] Reference return after a correction: corrected (R_hat) or observed (R_t).
    opt reference: Reference = Reference::Corrected; arg(value_enum, help_heading = FT),
}

impl FiniteTime {
    /// The paper's setting for a given `k`: r = 0.5, R* = 200, eta = alpha = 0.2, last pair,
    /// corrected reference.
    pub fn paper(k: f64) -> Self {
        FiniteTime {
            k,
            ..FiniteTime::default()
        }
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        self.check_ranges()?;
        check_finite("r-star", self.r_star)?;
        check_finite("eta", self.eta)?;
        Ok(())
    }
}

/// A correction of line 13 to apply to the Q table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Correction {
    pub target: Target,
    /// The corrected return `R_hat`.
    pub r_hat: f64,
    /// Amount added to each targeted entry: `eta (R_hat - R_t)` for `last`, that divided by `T`
    /// for `episode` (once per visit).
    pub per_pair: f64,
}

/// The reference return a learner carries between episodes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FtState {
    pub r_ref: Option<f64>,
}

impl FtState {
    /// The end-of-episode check of Algorithm 2 (lines 10–14) for return `ret` of an episode of
    /// `steps` steps. Updates `R_ref` and returns the correction to apply, if the condition failed.
    pub fn end_episode(&mut self, ft: &FiniteTime, ret: f64, steps: u32) -> Option<Correction> {
        let Some(r_ref) = self.r_ref else {
            self.r_ref = Some(ret);
            return None;
        };
        if condition_holds(ret, r_ref, ft.r_star, ft.k, ft.r) {
            self.r_ref = Some(ret);
            return None;
        }
        let r_hat = corrected_return(r_ref, ft.r_star, ft.k, ft.r);
        let total = ft.eta * (r_hat - ret);
        let per_pair = match ft.target {
            Target::Last => total,
            Target::Episode => total / steps as f64,
        };
        self.r_ref = Some(match ft.reference {
            Reference::Corrected => r_hat,
            Reference::Observed => ret,
        });
        Some(Correction {
            target: ft.target,
            r_hat,
            per_pair,
        })
    }
}

/// Apply a correction to one learner's table (`q` in [`QTable`] layout, `states x actions`).
/// `visited` holds the episode's `(state, action)` pairs in visit order; only the last is needed
/// for [`Target::Last`]. Both engines call this, so the correction is the same arithmetic
/// everywhere.
pub fn apply(q: &mut [f64], actions: usize, c: &Correction, visited: &[(u32, u8)]) {
    let idx = |&(s, a): &(u32, u8)| s as usize * actions + a as usize;
    match c.target {
        Target::Last => {
            if let Some(p) = visited.last() {
                q[idx(p)] += c.per_pair;
            }
        }
        Target::Episode => {
            for p in visited {
                q[idx(p)] += c.per_pair;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::{QInit, QTable};
    use crate::rng::Stream;

    fn ft(k: f64, target: Target, reference: Reference) -> FiniteTime {
        FiniteTime {
            k,
            r: 0.5,
            r_star: 200.0,
            eta: 0.2,
            target,
            reference,
        }
    }

    #[test]
    fn passing_condition_only_moves_the_reference() {
        // R* = -100 (reachable), R_ref = -200, R_t = -150:
        // dV = (-50)(50) = -2500 <= -1 * 50 / sqrt(2) = -35.36: holds.
        let f = FiniteTime {
            r_star: -100.0,
            ..ft(1.0, Target::Last, Reference::Corrected)
        };
        let mut st = FtState {
            r_ref: Some(-200.0),
        };
        assert_eq!(st.end_episode(&f, -150.0, 151), None);
        assert_eq!(st.r_ref, Some(-150.0));
    }

    #[test]
    fn failing_condition_last_target_corrected_reference() {
        // R_ref = -180, R_t = -200, R* = 200, k = 10, r = 0.5:
        // dV = (-400)(-20) = 8000 > -10 * 400 / sqrt 2: fails.
        // R_hat = -180 + 10 / sqrt 2 = -172.928932...; correction 0.2 * (R_hat + 200) = 5.41421...
        let f = ft(10.0, Target::Last, Reference::Corrected);
        let mut st = FtState {
            r_ref: Some(-180.0),
        };
        let c = st.end_episode(&f, -200.0, 200).unwrap();
        let r_hat = -180.0 + 10.0 / 2f64.sqrt();
        assert!((c.r_hat - r_hat).abs() < 1e-12);
        assert!((c.per_pair - 0.2 * (r_hat + 200.0)).abs() < 1e-12);
        assert_eq!(st.r_ref, Some(c.r_hat));

        let mut q = QTable::new(4, QInit::Zero, &mut Stream::new(0));
        apply(q.values_mut(), 3, &c, &[(0, 1), (2, 2), (3, 0)]);
        assert_eq!(q.get(3, 0), c.per_pair);
        assert_eq!(q.values().iter().filter(|v| **v != 0.0).count(), 1);
    }

    #[test]
    fn failing_condition_episode_target_observed_reference() {
        let f = ft(1.0, Target::Episode, Reference::Observed);
        let mut st = FtState {
            r_ref: Some(-200.0),
        };
        let c = st.end_episode(&f, -200.0, 4).unwrap();
        // R_hat = -200 + 1/sqrt 2; per visit 0.2 * (1/sqrt 2) / 4.
        let per = 0.2 * (1.0 / 2f64.sqrt()) / 4.0;
        assert!((c.per_pair - per).abs() < 1e-15);
        assert_eq!(st.r_ref, Some(-200.0));
        let mut q = QTable::new(4, QInit::Zero, &mut Stream::new(0));
        // State 1 action 2 is visited twice: corrected twice.
        apply(q.values_mut(), 3, &c, &[(1, 2), (0, 0), (1, 2), (3, 1)]);
        assert_eq!(q.get(1, 2), c.per_pair + c.per_pair);
        assert_eq!(q.get(0, 0), c.per_pair);
        assert_eq!(q.get(3, 1), c.per_pair);
        assert_eq!(q.get(2, 0), 0.0);
    }

    #[test]
    fn negative_eta_flips_the_correction() {
        let f = FiniteTime {
            eta: -0.2,
            ..ft(1.0, Target::Last, Reference::Corrected)
        };
        let c = FtState {
            r_ref: Some(-200.0),
        }
        .end_episode(&f, -200.0, 200)
        .unwrap();
        assert!(c.per_pair < 0.0);
    }
}
