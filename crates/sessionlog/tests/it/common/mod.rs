//! Builds real logs for the tests: a random game on cramped_room, recorded with the crate's Recorder.

use kitchen::{Action, Kitchen, Layout, StepInfo};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sessionlog::{Dynamics, Header, LayoutSource, Recorder};

/// cramped_room as the reference ships it.
pub const CRAMPED: &str = r#"{
    "grid":  """XXPXX
                O  2O
                X1  X
                XDXSX""",
    "start_bonus_orders": [],
    "start_all_orders" : [
        { "ingredients" : ["onion", "onion", "onion"]}
    ],
    "rew_shaping_params": None
}
"#;

/// The cramped_room kitchen.
pub fn kitchen() -> Kitchen {
    Kitchen::new(Layout::parse("test", "cramped_room", CRAMPED).unwrap()).unwrap()
}

/// A header for `horizon` steps on cramped_room.
pub fn header(k: &Kitchen, horizon: u32, state_every: u32) -> Header {
    let layout = LayoutSource::of(k.layout());
    let start = k.state_to_json(&k.start_state());
    let agents = vec!["random".to_string(), "random".to_string()];
    Header::new(
        layout,
        Dynamics::New,
        Some(7),
        agents,
        horizon,
        state_every,
        start,
    )
}

/// A log text of `steps` uniformly random joint actions (all six actions), ended if `end`.
pub fn random_log(seed: u64, horizon: u32, steps: u32, state_every: u32, end: bool) -> String {
    let k = kitchen();
    let h = header(&k, horizon, state_every);
    let mut rec = Recorder::new(Vec::new(), &h).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut state = k.start_state();
    let mut info = StepInfo::default();
    for t in 0..steps {
        let joint: Vec<Action> = (0..2).map(|_| Action::ALL[rng.gen_range(0..6)]).collect();
        k.step(&mut state, &joint, &mut info);
        rec.step(&k, &joint, &info, &state).unwrap();
        if t == 3 {
            rec.note("pause", Some("test note".into()), Default::default())
                .unwrap();
        }
    }
    if end {
        String::from_utf8(rec.finish(sessionlog::EndReason::Horizon).unwrap().0).unwrap()
    } else {
        // No end record, as when the writer crashed between steps.
        String::from_utf8(rec.into_inner()).unwrap()
    }
}
