//! The policy files `policyfile` writes give the same logits in coach (tract) as in onnxruntime,
//! run by `tests/python/onnx_logits.py` with `COACH_PYTHON` (else `python3`). Skips with a reason
//! when onnxruntime is not importable, fails under `CI`.
#![cfg(feature = "onnx")] // the learned partners are behind bots' default feature `onnx`

use bots::{run_episode, Agent, AgentRng, OnnxPolicy};
use encodings::{Featurizer, Lossless};
use kitchen::{Kitchen, State};
use policyfile::{Conv2d, Encoding};
use rand::{Rng as _, SeedableRng};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The interpreter with onnxruntime importable, or None (skip) outside CI.
fn onnxruntime_python() -> Option<String> {
    testdata::python(
        "onnxruntime, numpy",
        "this test checks coach's ONNX files in onnxruntime",
    )
}

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("onnx_reference_{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn kitchen() -> Kitchen {
    Kitchen::new(layouts::parse_builtin("cramped_room").unwrap().unwrap()).unwrap()
}

/// States from a seeded game of two random agents, so the observations are varied.
fn states(k: &Kitchen, n: usize) -> Vec<State> {
    let mut agents: Vec<Box<dyn Agent>> = vec![
        bots::build("random6", k).unwrap(),
        bots::build("random6", k).unwrap(),
    ];
    let mut rng = AgentRng::seed_from_u64(5);
    let mut out = vec![k.start_state()];
    run_episode(
        k,
        &mut agents,
        k.start_state(),
        n - 1,
        &mut rng,
        |_, _, _, _, s| out.push(s.clone()),
    );
    out
}

/// Runs the model in onnxruntime on `rows` (each one observation) and returns its JSON answer.
fn onnxruntime(
    py: &str,
    dir: &Path,
    model: &Path,
    shape: &[usize],
    rows: &[Vec<f32>],
) -> serde_json::Value {
    let mut full = vec![rows.len()];
    full.extend(shape);
    let data: Vec<f32> = rows.iter().flatten().copied().collect();
    let inputs = dir.join("inputs.json");
    std::fs::write(
        &inputs,
        serde_json::json!({"shape": full, "data": data}).to_string(),
    )
    .unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/python/onnx_logits.py");
    let out = Command::new(py)
        .arg(script)
        .arg(model)
        .arg(&inputs)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "onnx_logits.py failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Compares tract's logits with onnxruntime's, row by row, to 1e-5 (relative above 1).
fn compare(policy: &OnnxPolicy, rows: &[Vec<f32>], answer: &serde_json::Value) -> f32 {
    let theirs = answer["logits"].as_array().unwrap();
    assert_eq!(theirs.len(), rows.len());
    let mut worst = 0f32;
    for (i, (row, t)) in rows.iter().zip(theirs).enumerate() {
        let ours = policy.logits(row).unwrap();
        let t: Vec<f32> = t
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap() as f32)
            .collect();
        assert_eq!(t.len(), 6, "row {i}");
        for (a, b) in ours.iter().zip(&t) {
            let err = (a - b).abs() / b.abs().max(1.0);
            worst = worst.max(err);
            assert!(err <= 1e-5, "row {i}: tract {ours:?} vs onnxruntime {t:?}");
        }
    }
    worst
}

#[test]
fn an_mlp_gives_the_same_logits_in_onnxruntime() {
    let Some(py) = onnxruntime_python() else {
        return;
    };
    let dir = scratch("mlp");
    let k = kitchen();
    let mut rng = AgentRng::seed_from_u64(21);
    let layers = policyfile::random_mlp(&[96, 64, 64, 6], &mut rng);
    let bytes = policyfile::mlp(&layers, Encoding::Featurized, &[("coach.note", "test")]).unwrap();
    let model = dir.join("mlp.onnx");
    std::fs::write(&model, &bytes).unwrap();
    let policy = OnnxPolicy::from_bytes("mlp.onnx", &bytes).unwrap();

    let f = Featurizer::new(&k, 2).unwrap();
    let mut rows = Vec::new();
    for s in states(&k, 40) {
        for p in 0..2 {
            let mut obs = vec![0f32; 96];
            f.encode_player(&s, p, &mut obs).unwrap();
            rows.push(obs);
        }
    }
    // And some wide-ranging random inputs.
    for _ in 0..20 {
        rows.push((0..96).map(|_| rng.gen_range(-10.0..10.0)).collect());
    }
    let answer = onnxruntime(&py, &dir, &model, &[96], &rows);
    assert_eq!(answer["input"], "obs");
    assert_eq!(answer["output"], "logits");
    assert_eq!(answer["input_shape"], serde_json::json!([null, 96]));
    assert_eq!(answer["metadata"]["coach.encoding"], "featurized");
    assert_eq!(answer["metadata"]["coach.note"], "test");
    let worst = compare(&policy, &rows, &answer);
    eprintln!(
        "mlp: {} rows, worst relative difference {worst:e}",
        rows.len()
    );
}

#[test]
fn a_conv_policy_gives_the_same_logits_in_onnxruntime() {
    let Some(py) = onnxruntime_python() else {
        return;
    };
    let dir = scratch("conv");
    let k = kitchen();
    let mut rng = AgentRng::seed_from_u64(22);
    let conv = Conv2d::random(k.width(), k.height(), 8, 3, &mut rng);
    let head = policyfile::random_mlp(&[conv.flat_len(), 6], &mut rng);
    let bytes = policyfile::conv(&conv, &head, &[]).unwrap();
    let model = dir.join("conv.onnx");
    std::fs::write(&model, &bytes).unwrap();
    let policy = OnnxPolicy::from_bytes("conv.onnx", &bytes).unwrap();

    let l = Lossless::new(&k, 400).unwrap();
    let shape = l.shape();
    let mut rows = Vec::new();
    for s in states(&k, 30) {
        for p in 0..2 {
            let mut obs = vec![0f32; l.len()];
            l.encode_player(&s, p, &mut obs).unwrap();
            rows.push(obs);
        }
    }
    let answer = onnxruntime(&py, &dir, &model, &shape, &rows);
    assert_eq!(
        answer["input_shape"],
        serde_json::json!([null, shape[0], shape[1], 26])
    );
    assert_eq!(answer["metadata"]["coach.encoding"], "lossless");
    let worst = compare(&policy, &rows, &answer);
    eprintln!(
        "conv: {} rows, worst relative difference {worst:e}",
        rows.len()
    );
}
