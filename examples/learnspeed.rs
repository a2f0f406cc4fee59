use ftql::engine::batch;
use ftql::env::CosKind;
use ftql::learn::LearnerConfig;
use ftql::simd::Width;
use std::time::Instant;
fn main() {
    let cfg = LearnerConfig {
        cos: CosKind::Poly,
        episodes: 1000,
        ..LearnerConfig::default()
    };
    let seeds: Vec<u64> = (0..128).collect();
    let configs: Vec<(Width, usize)> = vec![
        (Width::X8, 1),
        (Width::X8, 2),
        (Width::X8, 4),
        (Width::X8, 8),
        (Width::X4, 2),
        (Width::X4, 4),
        (Width::X4, 8),
    ];
    let mut res: Vec<Vec<f64>> = vec![vec![]; configs.len()];
    for _ in 0..7 {
        for (k, &(w, g)) in configs.iter().enumerate() {
            let t = Instant::now();
            let out = batch::run_grouped(&cfg, &seeds, w, g);
            let steps: u64 = out.iter().map(|o| o.total_steps).sum();
            res[k].push(steps as f64 / t.elapsed().as_secs_f64() / 1e6);
        }
    }
    for (k, &(w, g)) in configs.iter().enumerate() {
        let mut v = res[k].clone();
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        println!(
            "{w} G={g}: median {:.1} M/s (min {:.1} max {:.1})",
            v[v.len() / 2],
            v[0],
            v[v.len() - 1]
        );
    }
}
