//! The checks of the fuzz targets (`fuzz/fuzz_targets/`), kept in the library so that the
//! regression tests (`tests/fuzz_regressions.rs`) run exactly what the fuzzers ran, on the committed
//! corpus and on every input that ever crashed one. Each takes arbitrary bytes and panics only on a
//! real bug: input is either refused with an error or accepted and then well-formed.

use crate::grid::Grid;
use crate::study::store::{Chunk, Manifest, Shard, from_checked_bytes, study_of};

/// A study file: refused, or parsed into variants that validate and a study that serialises.
pub fn study_file(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(study) = crate::study::config::parse("fuzz.toml", text)
    {
        for v in &study.variants {
            v.cfg.validate().expect("a parsed variant validates");
        }
        serde_json::to_vec(&study).expect("a parsed study serialises");
    }
}

/// A replay action list: refused, or replayed (up to 10,000 steps) with finite observations.
pub fn actions(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(actions) = crate::env::parse_actions(text)
    {
        let mut env = crate::env::MountainCar::new(crate::env::Params::default());
        env.reset_to(-0.5, 0.0);
        for a in actions.into_iter().take(10_000) {
            let out = env.step(a);
            assert!(out.observation.iter().all(|x| x.is_finite()));
        }
    }
}

/// `--grid` and `--shard` values: refused, or in range with every corner of the observation box
/// in the table and every shard range inside the seeds.
pub fn grid_shard(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(g) = text.parse::<Grid>() {
        let states = g.states();
        assert!(states > 0);
        for obs in [[-1.2f32, -0.07], [0.6, 0.07], [-0.3, 0.0], [0.6, -0.07]] {
            assert!(g.state_index(obs) < states);
        }
    }
    if let Ok(s) = text.parse::<Shard>() {
        assert!(s.index < s.count);
        for seeds in [0u64, 1, 7, 1000, 100_000_000] {
            let (lo, hi) = s.range(seeds);
            assert!(lo <= hi && hi <= seeds);
        }
    }
}

/// Chunk and manifest files: refused with a reason, or read (their checksum matched).
pub fn chunk_manifest(data: &[u8]) {
    if let Ok(m) = from_checked_bytes::<Manifest>(data) {
        let _ = study_of(&m);
    }
    let _ = from_checked_bytes::<Chunk>(data);
}
