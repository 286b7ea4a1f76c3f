//! The loop the human-human work closes, through the built binary only: `coach serve` seats two
//! people at each game (`[game] humans = [0, 1]`), `coach loadtest --humans-per-game 2` plays them
//! over real websockets, `coach export --to human-trials-csv` writes their games in the field's
//! format with both players marked human, `coach train-bc` trains a partner on them, and that
//! partner plays (`coach play`) and passes `coach study check` as a study's evaluation partner.

use crate::common;

use common::{coach, export_human_trials, ok, scratch, stderr};

#[test]
fn people_play_together_their_games_train_a_partner_and_a_study_can_serve_it() {
    let dir = scratch("closed_loop", "run");
    let data = dir.join("data");
    let config = dir.join("server.toml");
    std::fs::write(
        &config,
        "[game]\nlayout = \"cramped_room\"\nhorizon = 60\ntick_ms = 10\nhumans = [0, 1]\n\
         robots = []\nseed = 7\n\n[net]\nmax_connections_per_ip = 1000\n\
         requests_per_ip_per_s = 1000\nrequest_burst = 1000\n",
    )
    .unwrap();
    let (server, addr) = common::serve_game_only(&config, &data);

    // Two simulated people per game, each with their own session and socket, random keys.
    let report = ok(&[
        "loadtest",
        "--addr",
        &addr,
        "--games",
        "2",
        "--humans-per-game",
        "2",
        "--seconds",
        "4",
        "--ramp-ms",
        "100",
        "--seed",
        "3",
    ]);
    drop(server); // SIGTERM: the games in flight end, and every log is closed
    let games = data.join("games");
    let logs: Vec<_> = std::fs::read_dir(&games)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "jsonl"))
        .collect();
    assert!(
        logs.len() >= 2,
        "{} logs; loadtest said: {report}",
        logs.len()
    );

    // The field's format: one row per step, both players people.
    let csv = dir.join("human-trials.csv");
    let trials = export_human_trials(&games, &csv);
    let finished: Vec<_> = trials.iter().filter(|g| g.steps.len() == 60).collect();
    assert!(
        finished.len() >= 2,
        "{} whole games of {} exported",
        finished.len(),
        trials.len()
    );
    eprintln!(
        "{} logs, {} trials exported, {} of 60 steps",
        logs.len(),
        trials.len(),
        finished.len()
    );
    for g in &trials {
        for step in &g.steps {
            assert_eq!(step.player_is_human, [true, true], "trial {}", g.trial_id);
        }
    }

    // A partner trained on them, which plays, and which a study accepts as its partner.
    let model = dir.join("partner.onnx");
    ok(&[
        "train-bc",
        "--data",
        csv.to_str().unwrap(),
        "--layout",
        "cramped_room",
        "--max-epochs",
        "3",
        "--seed",
        "1",
        "--out",
        model.to_str().unwrap(),
    ]);
    let robot = format!("onnx:{}", model.display());
    let log = dir.join("with-partner.jsonl");
    ok(&[
        "play",
        "--layout",
        "cramped_room",
        "--agents",
        &format!("{robot},greedy"),
        "--horizon",
        "40",
        "--seed",
        "2",
        "--out",
        log.to_str().unwrap(),
    ]);
    let study = dir.join("study.toml");
    std::fs::write(
        &study,
        format!(
            "[study]\nname = \"closed-loop\"\nseed = 1\n\n[completion]\ncode = \"LOOP\"\n\n\
             [tutorial]\nlayout = \"cramped_room\"\n\n\
             [training]\nlayout = \"cramped_room\"\ngames = 1\nrounds_per_game = 1\n\n\
             [evaluation]\nlayout = \"cramped_room\"\ngames = 1\npartner = {robot:?}\n\n\
             [[conditions]]\nname = \"learned-partner\"\nteacher = \"thompson\"\n"
        ),
    )
    .unwrap();
    let out = coach(&["study", "check", study.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    // The check loads the model: a broken one is refused, naming the partner's key.
    std::fs::write(&model, b"not an onnx model").unwrap();
    let out = coach(&["study", "check", study.to_str().unwrap()]);
    assert!(!out.status.success(), "a broken model passed the check");
    assert!(
        stderr(&out).contains("evaluation.partner"),
        "{}",
        stderr(&out)
    );
}
