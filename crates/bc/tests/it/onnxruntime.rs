//! The exported ONNX file in onnxruntime (`tests/python/onnx_logits.py`): the same logits as the
//! candle model on the same inputs.

use bc::{train, Dataset, Recipe};
use kitchen::Action;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use std::process::Command;

/// An interpreter that imports onnxruntime (`COACH_PYTHON`, else `python3`), or None (skip) outside CI.
fn onnx_python() -> Option<String> {
    testdata::python(
        "onnxruntime",
        "this test runs the exported policy in onnxruntime",
    )
}

#[test]
fn onnxruntime_computes_the_candle_models_logits() {
    let Some(py) = onnx_python() else { return };
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut data = Dataset::new(96);
    for _ in 0..500 {
        let x: Vec<f32> = (0..96).map(|_| rng.gen_range(-1.0..3.0)).collect();
        let a = bc::argmax(&x[10..16]);
        data.push(&x, Action::ALL[a]).unwrap();
    }
    let recipe = Recipe {
        max_epochs: 3,
        ..Recipe::default()
    };
    let t = train(&data, &recipe, 1, |_| {}).unwrap();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("bc-onnxruntime");
    std::fs::create_dir_all(&dir).unwrap();
    let model = dir.join("m.onnx");
    std::fs::write(
        &model,
        bc::onnx(&t.model, &[("coach.layout", "test")]).unwrap(),
    )
    .unwrap();
    let n = 40;
    let inputs = &data.inputs()[..n * 96];
    let spec = serde_json::json!({ "shape": [n, 96], "data": inputs });
    let inputs_path = dir.join("inputs.json");
    std::fs::write(&inputs_path, spec.to_string()).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/python/onnx_logits.py");
    let out = Command::new(&py)
        .arg(&script)
        .arg(&model)
        .arg(&inputs_path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["metadata"]["coach.encoding"], "featurized");
    assert_eq!(v["metadata"]["coach.layout"], "test");
    assert_eq!(v["input_shape"][1], 96);
    assert_eq!(v["output_shape"][1], 6);
    let ours = t.model.logits(inputs).unwrap();
    let theirs: Vec<f32> = v["logits"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|row| {
            row.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap() as f32)
        })
        .collect();
    assert_eq!(theirs.len(), n * 6);
    let worst = ours
        .iter()
        .zip(&theirs)
        .map(|(a, b)| (a - b).abs())
        .fold(0f32, f32::max);
    let scale = ours.iter().map(|a| a.abs()).fold(0f32, f32::max);
    assert!(scale > 0.1, "logits too small to compare: {scale}");
    assert!(
        worst <= 1e-4 * scale.max(1.0),
        "largest difference {worst} (logits up to {scale})"
    );
}
