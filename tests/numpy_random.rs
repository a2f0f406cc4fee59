//! numpy's SeedSequence, PCG64 and `Generator.uniform` against numpy's own outputs for 311 seeds,
//! small and beyond 64 bits (`tests/data/numpy_pcg64.json`, from `scripts/numpy_rng_fixtures.py`).

use ftql::numpy_random::{Pcg64, SeedSequence};

#[test]
fn seed_sequence_pcg64_and_uniform_equal_numpys() {
    let text = std::fs::read_to_string(crate::common::data("numpy_pcg64.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 311);
    for r in rows {
        let seed: u128 = r["seed"].as_str().unwrap().parse().unwrap();
        let want = |k: &str| -> Vec<u64> {
            r[k].as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_str().unwrap().parse().unwrap())
                .collect()
        };
        assert_eq!(
            SeedSequence::new(seed).generate_state_u64(4),
            want("state"),
            "seed {seed}"
        );
        let mut g = Pcg64::from_seed(seed);
        let raw: Vec<u64> = (0..8).map(|_| g.next_u64()).collect();
        assert_eq!(raw, want("raw"), "seed {seed}");
        let mut g = Pcg64::from_seed(seed);
        for (k, u) in r["uniforms"].as_array().unwrap().iter().enumerate() {
            let u: f64 = u.as_str().unwrap().parse().unwrap();
            assert_eq!(
                g.uniform(-0.6, -0.4).to_bits(),
                u.to_bits(),
                "seed {seed} draw {k}"
            );
        }
    }
}
