//! The batch engine against the scalar reference with the same (polynomial) cos: every episode record
//! and the final Q table of every lane, bit for bit, for every option of Algorithms 1 and 2, both
//! lane widths (with every perturbation of SPEC §8 too), and seed counts that are not multiples of the lane width.

use crate::oracle::configs;
use ftql::engine::{RunOutput, batch, scalar};
use ftql::env::CosKind;
use ftql::learn::LearnerConfig;
use ftql::simd::Width;

fn same(a: &RunOutput, b: &RunOutput) -> Result<(), String> {
    if a.seed != b.seed {
        return Err(format!("seed {} vs {}", a.seed, b.seed));
    }
    if a.episodes.len() != b.episodes.len() {
        return Err("episode count".into());
    }
    for (x, y) in a.episodes.iter().zip(&b.episodes) {
        let eq = x.episode == y.episode
            && x.ret.to_bits() == y.ret.to_bits()
            && x.steps == y.steps
            && x.epsilon.to_bits() == y.epsilon.to_bits()
            && x.ft_fired == y.ft_fired
            && x.r_ref.map(f64::to_bits) == y.r_ref.map(f64::to_bits);
        if !eq {
            return Err(format!("episode {}: {x:?} vs {y:?}", x.episode));
        }
    }
    let qa = a.q.values();
    let qb = b.q.values();
    if qa.len() != qb.len() || qa.iter().zip(qb).any(|(x, y)| x.to_bits() != y.to_bits()) {
        return Err("Q tables differ".into());
    }
    if a.metrics != b.metrics
        || a.after_change != b.after_change
        || a.steps_to_first_success != b.steps_to_first_success
        || a.total_steps != b.total_steps
    {
        return Err("metrics differ".into());
    }
    Ok(())
}

#[test]
fn batch_equals_scalar_for_every_option() {
    let mut failures = 0;
    let seeds: Vec<u64> = (0..11).map(|i| 1000 + 37 * i).collect();
    for (name, cfg) in configs() {
        let cfg = LearnerConfig {
            cos: CosKind::Poly,
            ..cfg
        };
        let reference: Vec<RunOutput> = seeds.iter().map(|&s| scalar::run(&cfg, s)).collect();
        for width in [Width::X4, Width::X8] {
            let got = batch::run(&cfg, &seeds, width);
            assert_eq!(got.len(), seeds.len());
            for (g, r) in got.iter().zip(&reference) {
                if let Err(e) = same(g, r) {
                    failures += 1;
                    eprintln!("{name} {width} seed {}: {e}", r.seed);
                }
            }
        }
    }
    assert_eq!(failures, 0);
}

#[test]
fn batch_results_do_not_depend_on_how_seeds_are_grouped() {
    let cfg = LearnerConfig {
        cos: CosKind::Poly,
        episodes: 600,
        ..LearnerConfig::paper_ftql(1.0)
    };
    let seeds: Vec<u64> = (0..45).collect();
    let all = batch::run(&cfg, &seeds, Width::X8);
    let one_by_one: Vec<RunOutput> = seeds
        .iter()
        .flat_map(|&s| batch::run(&cfg, &[s], Width::X4))
        .collect();
    for (a, b) in all.iter().zip(&one_by_one) {
        same(a, b).unwrap();
    }
}
