//! Shared test helpers: scratch directories and real session logs played by bots.
#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use study::{Entry, GameRequest, ParticipantId};

/// A fresh empty directory under the system temp dir (removed when the guard drops).
pub struct Scratch(pub PathBuf);

impl Scratch {
    pub fn new(tag: &str) -> Scratch {
        static N: AtomicU64 = AtomicU64::new(0);
        let dir = std::env::temp_dir().join(format!(
            "coach-study-{tag}-{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A game played to its end, with the teacher's observation `v` (training) or none.
pub fn finished(v: Option<f64>) -> study::GameOutcome {
    study::GameOutcome::Finished(study::GameResult {
        steps: 200,
        soups: 2,
        sparse_total: 40.0,
        human_output: None,
        expert_output: None,
        v,
        tasks_done: Vec::new(),
        parts: Vec::new(),
    })
}

pub fn entry(id: &str) -> Entry {
    Entry {
        participant: ParticipantId::new(id).unwrap(),
        prolific: None,
    }
}

/// Plays `req` with bot `human_bot` in the participant's seat and writes its session log to `path`.
pub fn play_log(req: &GameRequest, human_bot: &str, path: &std::path::Path) -> sessionlog::Log {
    use rand::SeedableRng;
    let source = layouts::builtin(&req.layout).expect("test layouts are built in");
    let layout = kitchen::Layout::parse("test", &req.layout, source).unwrap();
    let kitchen = kitchen::Kitchen::new(layout).unwrap();
    let mut agents: Vec<Box<dyn bots::Agent>> = Vec::new();
    for i in 0..2 {
        let name = if i == req.human {
            human_bot
        } else {
            req.robot.as_str()
        };
        agents.push(bots::build(name, &kitchen).unwrap());
    }
    let mut names = vec![req.robot.clone(), req.robot.clone()];
    names[req.human] = "human".into();
    let mut header = sessionlog::Header::new(
        sessionlog::LayoutSource {
            name: req.layout.clone(),
            source: source.to_string(),
            grid: Vec::new(),
        },
        sessionlog::Dynamics::New,
        Some(req.seed),
        names,
        req.horizon,
        50,
        kitchen.state_to_json(&kitchen.start_state()),
    );
    header.meta = req.meta.clone();
    let mut rec = sessionlog::Recorder::new(Vec::new(), &header).unwrap();
    let mut rng = bots::AgentRng::seed_from_u64(req.seed);
    bots::run_episode(
        &kitchen,
        &mut agents,
        kitchen.start_state(),
        req.horizon as usize,
        &mut rng,
        |_, _, joint, info, after| {
            rec.step(&kitchen, joint, info, after).unwrap();
        },
    );
    let (bytes, _) = rec.finish(sessionlog::EndReason::Horizon).unwrap();
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, &bytes).unwrap();
    sessionlog::read(std::str::from_utf8(&bytes).unwrap()).unwrap()
}
