//! One episode's record, what every learner of either family writes per episode (a row of
//! `ftql run --out`); the engines and studies above collect them.

use serde::Serialize;

/// One episode of one learner (a row of `ftql run --out`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct EpisodeRecord {
    pub episode: u32,
    #[serde(rename = "return")]
    pub ret: f64,
    pub steps: u32,
    /// Epsilon used during the episode.
    pub epsilon: f64,
    /// Whether Algorithm 2's correction fired at the end of the episode.
    pub ft_fired: bool,
    /// The reference return after the episode (empty for Algorithm 1).
    pub r_ref: Option<f64>,
    /// Whether the episode was a success (docs#success). Not a column of `ftql run --out`: it
    /// follows from the return and the steps.
    #[serde(skip)]
    pub success: bool,
}

impl EpisodeRecord {
    /// How many of `episodes` ended with Algorithm 2's correction firing (a run's
    /// `ft_corrections`; 0 for learners without the check).
    pub fn corrections(episodes: &[EpisodeRecord]) -> u32 {
        episodes.iter().filter(|e| e.ft_fired).count() as u32
    }
}
