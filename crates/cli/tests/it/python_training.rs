//! Real training runs in CI: builds the `coach-kitchen` wheel into the training venv named by
//! `COACH_TRAIN_VENV` (made by `.ci/run` from `python/requirements-train.txt`: torch,
//! stable-baselines3, ray[rllib]) and runs `python/tests_train/` with pytest. Those tests train SB3
//! PPO and RLlib PPO on cramped_room for a few thousand steps, export each to ONNX and load it with
//! this crate's `coach play` (`COACH_BIN`), and check that SB3 self-play beats random play within a
//! stated budget; `test_zoo.py` runs the zoo's training script (`models/train/train_ppo.py`) on a
//! tiny budget.
//!
//! On a laptop without that venv the test prints why and skips; when `CI` is set it fails. The wheel
//! is built and installed by `testdata::wheel`, shared with `python/tests/pytest.rs`.
//! A slow test (about 4 minutes): it runs with `COACH_SLOW=1` (`testdata::slow`).

use std::process::Command;
use testdata::wheel;

#[test]
fn sb3_and_rllib_train_export_and_play_in_coach() {
    if !testdata::slow("training SB3 and RLlib PPO") {
        return;
    }
    let Some(venv) = wheel::venv(
        "COACH_TRAIN_VENV",
        "the training tests need a venv with python/requirements-train.txt \
         (torch, stable-baselines3, ray[rllib], maturin, pytest)",
    ) else {
        return;
    };
    let python = wheel::install(&venv);
    let root = testdata::repo_root();
    wheel::run(
        Command::new(&python)
            .args(["-m", "pytest", "-q", "-s", "-p", "no:cacheprovider"])
            .arg(root.join("python/tests_train"))
            .env("COACH_BIN", env!("CARGO_BIN_EXE_coach"))
            .env("RAY_DISABLE_USAGE_STATS", "1")
            .current_dir(&root),
        "pytest python/tests_train",
    );
}
