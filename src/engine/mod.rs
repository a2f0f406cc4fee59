//! Runners that turn a [`LearnerConfig`](crate::learn::LearnerConfig) and a seed into a learned Q
//! table, per-episode records and metrics.
//!
//! * [`scalar`] — one learner, one car, one step at a time: the reference every faster engine is
//!   compared to, bit for bit;
//! * [`batch`] — one learner per SIMD lane, many lanes stepped together;
//! * [`parallel`] — many seeds over all cores with rayon, in seed order.

pub mod batch;
pub mod deep;
pub mod parallel;
pub mod scalar;

pub use crate::learn::EpisodeRecord;
use crate::learn::QTable;
use crate::learn::tabular::exact;
use crate::metrics::{AfterChange, WindowMetrics};

/// Everything one learner's run produced.
#[derive(Clone, Debug)]
pub struct RunOutput {
    pub seed: u64,
    pub episodes: Vec<EpisodeRecord>,
    pub metrics: WindowMetrics,
    /// Re-success and the share of successful windows after a shift or a damage (docs#perturbations).
    pub after_change: Option<AfterChange>,
    /// Environment steps up to and including the first successful episode.
    pub steps_to_first_success: Option<u64>,
    /// Wall-clock time from the start of the run to the end of its first successful episode.
    pub wall_ns_to_first_success: Option<u64>,
    pub total_steps: u64,
    pub wall_ns: u64,
    /// Learners that shared the run's clock: the lanes of its batch group (1 on the scalar engine).
    pub group_lanes: u32,
    pub q: QTable,
    /// Against Q*, on the toy-text tasks (docs#exact-values); `None` elsewhere and at gamma 1.
    pub exact: Option<exact::ExactResult>,
    /// The exact curves' points ([`exact::Tracker::every`]); empty
    /// where `exact` is `None`.
    pub exact_curve: Vec<exact::ExactPoint>,
}

impl RunOutput {
    pub fn returns(&self) -> Vec<f64> {
        self.episodes.iter().map(|e| e.ret).collect()
    }

    /// Each episode's success (docs#success).
    pub fn successes(&self) -> Vec<bool> {
        self.episodes.iter().map(|e| e.success).collect()
    }

    /// The run's row against the exact solution, with Lemma 1's columns for Algorithm 2 (`ft`)
    /// under `readings` ([`exact::readings_of`]); `None` off the toy-text tasks.
    pub fn exact_row(
        &self,
        ft: Option<&crate::learn::FiniteTime>,
        readings: Option<&[Option<f64>; 3]>,
    ) -> Option<exact::ExactRow> {
        let (res, rd) = self.exact.zip(readings)?;
        Some(exact::ExactRow::new(res, &self.returns(), ft, rd))
    }

    /// Car-steps per second over the whole run.
    pub fn steps_per_sec(&self) -> f64 {
        self.total_steps as f64 / (self.wall_ns.max(1) as f64 * 1e-9)
    }
}
