use super::usage;
use clap::Args;
use ftql::finite_time::{self, Varied};

#[derive(Debug, Args)]
pub struct BoundArgs {
    /// Gain k of the finite-time condition dV/dt <= -k V^r (k > 0).
    #[arg(long, required_unless_present = "table1")]
    k: Option<f64>,
    /// Exponent r (0 < r < 1).
    #[arg(long, required_unless_present = "table1")]
    r: Option<f64>,
    /// Initial value V(x0) of the Lyapunov function (V0 > 0).
    #[arg(long, required_unless_present = "table1")]
    v0: Option<f64>,
    /// Print the paper's Table 1, recomputed, beside the printed values.
    #[arg(long, conflicts_with_all = ["k", "r", "v0"])]
    table1: bool,
}

pub fn bound(a: BoundArgs) -> anyhow::Result<()> {
    if a.table1 {
        print!("{}", render_table1());
        return Ok(());
    }
    let (k, r, v0) = (a.k.unwrap(), a.r.unwrap(), a.v0.unwrap());
    if !(k.is_finite() && k > 0.0) {
        return Err(usage(format!(
            "invalid value {k} for --k: allowed range is k > 0 (finite)"
        )));
    }
    if !(r.is_finite() && r > 0.0 && r < 1.0) {
        return Err(usage(format!(
            "invalid value {r} for --r: allowed range is 0 < r < 1"
        )));
    }
    if !(v0.is_finite() && v0 > 0.0) {
        return Err(usage(format!(
            "invalid value {v0} for --v0: allowed range is V0 > 0 (finite)"
        )));
    }
    let t = finite_time::settling_bound(v0, r, k);
    println!(
        "Lemma 1 (eq. 2.5): T(x0) <= V(x0)^(1-r) / (k (1-r))   with k = {k}, r = {r}, V(x0) = {v0}"
    );
    println!("T bound                    {t:.6}");
    println!(
        "(2.6) (dT/T)/(dk/k)        {:.6}",
        finite_time::elasticity_k()
    );
    println!(
        "(2.7) (dT/T)/(dr/r)        {:.6}",
        finite_time::elasticity_r(v0, r)
    );
    println!(
        "Remark 1: D = dT/dr        {:.6}",
        finite_time::d_bound_d_r(v0, r, k)
    );
    Ok(())
}

// One piece: the printed table, top to bottom.
pub fn render_table1() -> String {
    let rows = finite_time::table1();
    let mut s = String::new();
    s.push_str(
        "Table 1 of the paper, recomputed. T = V(x0)^(1-r) / (k (1-r)) (Lemma 1, eq. 2.5).\n",
    );
    s.push_str("Base rows give the elasticity (2.6) or (2.7); other rows the change amplitude of T against\n");
    s.push_str(
        "the base row, from T rounded to 4 decimals as the paper computes it, and the linear\n",
    );
    s.push_str("estimate elasticity x relative parameter change.\n");
    let mut mismatches = Vec::new();
    for block in 0..3 {
        let b: Vec<_> = rows.iter().filter(|r| r.block == block).collect();
        let base = b[0];
        let (name, header) = match base.varied {
            Varied::K => (
                "k",
                format!("r = {}, V(x0) = {}, k varies", base.r, base.v0),
            ),
            Varied::R => (
                "r",
                format!("k = {}, V(x0) = {}, r varies", base.k, base.v0),
            ),
        };
        s.push_str(&format!("\nBlock {}: {header}\n", block + 1));
        s.push_str(&format!(
            "  {:<6} {:>10} {:>8} {:>14} {:>11}  {:>8} {:>10}  {}\n",
            name,
            "T",
            "T (4 dp)",
            "(2.6/7)/change",
            "linear est",
            "paper T",
            "paper",
            "matches paper"
        ));
        for row in b {
            let p = match row.varied {
                Varied::K => row.k,
                Varied::R => row.r,
            };
            let (ours, linear, paper) = match row.change_pct {
                None => (
                    format!("{:.4}", row.elasticity.unwrap()),
                    "-".to_string(),
                    format!("{:.4}", row.paper_value),
                ),
                Some(c) => (
                    format!("{:+.*}%", row.paper_decimals, c),
                    format!("{:+.*}%", row.paper_decimals, row.linear_pct.unwrap()),
                    format!("{:+.*}%", row.paper_decimals, row.paper_value),
                ),
            };
            let ok = row.matches_paper();
            if !ok {
                mismatches.push((block, p, ours.clone(), paper.clone(), linear.clone()));
            }
            s.push_str(&format!(
                "  {:<6} {:>10.6} {:>8.4} {:>14} {:>11}  {:>8.4} {:>10}  {}\n",
                p,
                row.t,
                row.t_rounded,
                ours,
                linear,
                row.paper_t,
                paper,
                if ok { "yes" } else { "NO (see below)" }
            ));
        }
    }
    for (block, p, ours, paper, linear) in mismatches {
        s.push_str(&format!(
            "\nDISCREPANCY in block {} (r = {p}): the paper prints {paper}, but T changes by {ours} \
             (from the rounded T values); {paper} is the linear estimate (2.7) ({linear}), not the \
             change of T. Both are printed; the formula is not bent to the misprint.\n",
            block + 1
        ));
    }
    s
}
