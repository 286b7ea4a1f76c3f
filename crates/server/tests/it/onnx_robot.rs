//! An ONNX policy as the server's robot: the game runs, every on-time step records the robot's
//! think time (`extra.think_us`), and a bad policy file is refused at start, naming field and file.

use crate::common;

use common::*;
use rand::SeedableRng;

fn write_mlp(dir: &std::path::Path) -> std::path::PathBuf {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let layers = policyfile::random_mlp(&[96, 64, 64, 6], &mut rng);
    let bytes = policyfile::mlp(&layers, policyfile::Encoding::Featurized, &[]).unwrap();
    let path = dir.join("robot.onnx");
    std::fs::write(&path, bytes).unwrap();
    path
}

#[tokio::test]
async fn an_onnx_robot_plays_and_its_think_time_is_logged() {
    let mut cfg = config("onnx", 30, 20);
    let data = cfg.server.data.clone();
    let model = write_mlp(&data);
    let name = format!("onnx:{}?temp=0.5", model.display());
    cfg.game.robots = vec![name.clone()];
    let srv = start(cfg).await;
    let (_token, mut ws, welcome) = join(srv.addr).await;
    start_game(&mut ws).await;
    let (_states, end) = play_to_end(&mut ws, 0).await;
    assert_eq!(end["reason"], "horizon");
    srv.stop().await.unwrap();
    let (log, summary) = verified_log(&data, welcome["game_id"].as_str().unwrap());
    assert!(summary.complete());
    assert_eq!(log.header.agents, vec!["human".to_string(), name]);
    let thought: Vec<f64> = log
        .steps
        .iter()
        .filter_map(|s| s.extra.get("think_us"))
        .map(|t| {
            let t = t.as_array().unwrap();
            assert_eq!(t.len(), 1, "one robot");
            t[0].as_f64().unwrap()
        })
        .collect();
    let late = log
        .steps
        .iter()
        .filter(|s| s.extra.get("robot").is_some())
        .count();
    assert_eq!(
        thought.len() + late,
        log.steps.len(),
        "every step is timed or late"
    );
    assert!(thought.len() >= log.steps.len() / 2, "{late} late steps");
    assert!(thought.iter().all(|t| *t > 0.0), "{thought:?}");
    assert!(log
        .steps
        .iter()
        .all(|s| s.extra.get("robot_failures").is_none()));
}

#[tokio::test]
async fn a_bad_policy_file_is_refused_at_start() {
    let mut cfg = config("onnx-bad", 30, 20);
    let bad = cfg.server.data.join("bad.onnx");
    std::fs::write(&bad, b"PK\x03\x04 not a model").unwrap();
    cfg.game.robots = vec![format!("onnx:{}", bad.display())];
    let err = match server::start_default(cfg).await {
        Ok(_) => panic!("the server started with a bad policy file"),
        Err(e) => e.to_string(),
    };
    assert!(
        err.contains("game.robots") && err.contains("bad.onnx"),
        "{err}"
    );
    assert!(err.contains("not an ONNX model"), "{err}");
}
