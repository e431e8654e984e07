//! The human-readable summary of a plan or an evaluated path.

use scarab_host::record::PlanRecord;

/// Prints `r` for a person at a terminal.
pub fn print_summary(r: &PlanRecord, unit: &str) {
    println!(
        "scenario {}  algorithm {}  encoding {}  cost model {}",
        r.scenario, r.algorithm, r.encoding, r.cost_model
    );
    if r.algorithm != "-" {
        println!(
            "seed {}  population {}  {} evaluations in {} iterations  {:.0} ms",
            r.seed, r.pop, r.evaluations, r.iterations, r.elapsed_ms
        );
    }
    if r.feasible {
        println!("FEASIBLE   cost {:.4}", r.cost);
    } else {
        println!(
            "INFEASIBLE cost {:.4}  violation V = {}",
            r.cost,
            num(r.violation)
        );
        for (k, v) in &r.violations {
            println!("  violated: {k:<14} {}", num(*v));
        }
    }
    let terms: Vec<String> = r
        .terms
        .iter()
        .map(|(k, v)| format!("{k} = {v:.4}"))
        .collect();
    println!("terms: {}", terms.join("  "));
    match r.min_response_time_s {
        Some(t) => println!("minimum response time {t:.2} s"),
        None => println!("minimum response time: no threat zone within range"),
    }
    println!(
        "length {:.1} {unit}, {} free waypoints",
        r.length,
        r.waypoints.len()
    );
    println!(
        "  {:>3} {:>10} {:>10} {:>8} {:>9} {:>9}",
        "#", "x", "y", "z_agl", "ground", "z_abs"
    );
    for (i, p) in r.path.iter().enumerate() {
        let tag = if i == 0 {
            "S".to_string()
        } else if i + 1 == r.path.len() {
            "G".to_string()
        } else {
            i.to_string()
        };
        println!(
            "  {:>3} {:>10.2} {:>10.2} {:>8.2} {:>9.2} {:>9.2}",
            tag, p.x, p.y, p.z_agl, p.ground, p.z_abs
        );
    }
    if !r.pareto.is_empty() {
        println!(
            "{} non-dominated (f_oil, f_threat) trade-offs archived in the record",
            r.pareto.len()
        );
    }
}

/// Four decimals, or scientific notation for the tiny values violations can take.
fn num(v: f64) -> String {
    if v != 0.0 && v.abs() < 1e-3 {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}
