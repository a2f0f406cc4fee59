//! Every number of the paper's Table 1, and Table 3's speed-increase formula on its own intervals.

use ftql::finite_time::{Varied, round_to, table1};
use ftql::metrics::{Interval, speed_increase};

#[test]
fn table1_t_values_and_sensitivities() {
    let rows = table1();
    assert_eq!(rows.len(), 12);
    // (varied, k, r, V0) -> T printed by the paper
    let paper_t = [
        2.0, 1.9802, 2.0202, 1.8182, 2.0, 2.0202, 1.9802, 2.2222, 6.3246, 6.3153, 6.3344, 6.2631,
    ];
    for (row, t) in rows.iter().zip(paper_t) {
        assert_eq!(round_to(row.t, 4), t, "{row:?}");
    }
    // Elasticities of the base rows: (2.6) = -1, (2.7) = 1 at V0 = 1, -0.1513 at V0 = 10.
    let base: Vec<f64> = rows
        .iter()
        .filter_map(|r| r.elasticity)
        .map(|e| round_to(e, 4))
        .collect();
    assert_eq!(base, vec![-1.0, 1.0, -0.1513]);
    assert_eq!(rows[0].varied, Varied::K);
}

#[test]
fn table1_change_amplitudes() {
    let rows = table1();
    let pct: Vec<(f64, usize)> = rows
        .iter()
        .filter_map(|r| r.change_pct.map(|c| (c, r.paper_decimals)))
        .collect();
    let ours: Vec<f64> = pct.iter().map(|&(c, d)| round_to(c, d)).collect();
    assert_eq!(
        ours,
        vec![
            -0.99, 1.01, -9.09, 1.01, -0.99, 11.11, -0.1470, 0.1550, -0.9724
        ]
    );
}

#[test]
fn table1_flags_the_one_misprint() {
    let rows = table1();
    let bad: Vec<_> = rows.iter().filter(|r| !r.matches_paper()).collect();
    assert_eq!(bad.len(), 1);
    let r = bad[0];
    assert_eq!((r.block, r.r, r.v0), (2, 0.495, 10.0));
    assert_eq!(r.paper_value, 0.1513);
    // The paper's +0.1513% is the linear estimate (2.7), while T moves by about +0.155%.
    assert_eq!(round_to(r.linear_pct.unwrap(), 4), 0.1513);
    assert_eq!(round_to(r.change_pct.unwrap(), 3), 0.155);
}

#[test]
fn table3_speed_increase_from_the_papers_intervals() {
    let ql = Interval::new(680, 690);
    let got: Vec<String> = ["540-550", "670-680", "540-550"]
        .iter()
        .map(|s| {
            format!(
                "{:.2}",
                100.0 * speed_increase(ql, s.parse().unwrap()).unwrap()
            )
        })
        .collect();
    assert_eq!(got, vec!["120.59", "101.47", "120.59"]);
}
