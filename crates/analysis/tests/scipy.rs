//! `analysis::stats` against scipy (tests/python/stats_reference.py): the 95% t CI, one-sided
//! Welch t (statistic, df, p), one-sided Mann-Whitney U (exact and asymptotic, with ties), and the
//! power and n of the one-sided two-sample t-test. Skips without a Python that has scipy
//! (`COACH_PYTHON`, made by `.ci/run`), fails under CI.

use analysis::stats;
use serde_json::{json, Value};
use std::io::Write;
use std::process::{Command, Stdio};

fn close(what: &str, ours: f64, theirs: f64, tol: f64) {
    let ok = (ours - theirs).abs() <= tol * (1.0 + theirs.abs());
    assert!(ok, "{what}: coach {ours}, scipy {theirs}");
}

/// Samples of the kinds a study gives: scores in steps of 20 (many ties), small samples without
/// ties (the exact U), unequal sizes and spreads, an effect in the other direction.
/// Two samples and, optionally, an effect size and n to compute the power at.
type Case = (Vec<f64>, Vec<f64>, Option<(f64, u64)>);

fn cases() -> Vec<Case> {
    let soups = |xs: &[u32]| xs.iter().map(|&x| 20.0 * x as f64).collect::<Vec<_>>();
    vec![
        (
            soups(&[5, 6, 4, 7, 5, 6, 5, 8, 6, 5, 4, 6]),
            soups(&[3, 4, 2, 5, 3, 3, 4, 2, 3, 4, 3, 5]),
            Some((0.5, 30)),
        ),
        (
            vec![1.3, 2.9, 0.4, 5.5, 3.1],
            vec![0.2, 1.7, 2.2, -0.8, 0.9, 1.1, 0.05],
            Some((1.2, 8)),
        ),
        (
            vec![10.0, 12.5, 9.75, 14.0],
            vec![11.0, 30.0, 2.0, 25.0, 8.0, 19.0, 13.5, 16.0, 7.25, 22.0],
            Some((0.2, 50)),
        ),
        (
            soups(&[2, 2, 3, 1, 2, 2, 3, 2, 1]),
            soups(&[4, 5, 4, 3, 6, 5, 4, 4, 5, 3]),
            Some((2.0, 4)),
        ),
        (
            (0..20)
                .map(|i| (i * 7 % 13) as f64 + 0.5 * i as f64)
                .collect(),
            (0..15).map(|i| (i * 5 % 11) as f64).collect(),
            None,
        ),
    ]
}

#[test]
fn statistics_match_scipy() {
    let Some(py) = testdata::python("scipy", "the statistics' cross-check against scipy") else {
        return;
    };
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/python/stats_reference.py");
    let input: Vec<Value> = cases()
        .iter()
        .map(|(a, b, p)| match p {
            Some((d, n)) => json!({"a": a, "b": b, "d": d, "n": n}),
            None => json!({"a": a, "b": b}),
        })
        .collect();
    let mut child = Command::new(&py)
        .arg(&script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("running the scipy script");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(Value::Array(input).to_string().as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let theirs: Vec<Value> = serde_json::from_slice(&out.stdout).unwrap();
    let mut exact = 0;
    for (i, ((a, b, p), s)) in cases().iter().zip(&theirs).enumerate() {
        let d = stats::describe(a);
        let ci = d.ci95.unwrap();
        close(
            &format!("case {i} ci low"),
            ci[0],
            s["ci_a"][0].as_f64().unwrap(),
            1e-9,
        );
        close(
            &format!("case {i} ci high"),
            ci[1],
            s["ci_a"][1].as_f64().unwrap(),
            1e-9,
        );
        let w = stats::welch_greater(a, b).unwrap();
        close(
            &format!("case {i} welch t"),
            w.statistic,
            s["welch_t"].as_f64().unwrap(),
            1e-9,
        );
        close(
            &format!("case {i} welch p"),
            w.p,
            s["welch_p"].as_f64().unwrap(),
            1e-7,
        );
        if let Some(df) = s["welch_df"].as_f64().filter(|x| x.is_finite()) {
            close(&format!("case {i} welch df"), w.df, df, 1e-9);
        }
        let u = stats::mann_whitney_greater(a, b).unwrap();
        if u.method == stats::MwuMethod::Exact {
            exact += 1;
        }
        close(
            &format!("case {i} U"),
            u.statistic,
            s["mwu_u"].as_f64().unwrap(),
            1e-12,
        );
        close(
            &format!("case {i} U p ({:?})", u.method),
            u.p,
            s["mwu_p"].as_f64().unwrap(),
            1e-7,
        );
        if let Some((d, n)) = p {
            close(
                &format!("case {i} power"),
                stats::t_power(*d, *n, 0.05),
                s["power"].as_f64().unwrap(),
                1e-6,
            );
            assert_eq!(
                stats::n_for_power(*d, 0.05, 0.8),
                s["n_for_power"].as_u64(),
                "case {i}: n for 80% power at d = {d}"
            );
        }
    }
    assert!(exact >= 1, "no case took the exact Mann-Whitney path");
}
