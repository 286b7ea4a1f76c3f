//! The robots' thinking, kept off the tick path when it is slow.
//!
//! Cheap robots (every built-in scripted bot: a greedy decision is about a microsecond) decide inline,
//! in [`Robots::request`] right after the step, so a game costs no thread hand-off and no wake-up per
//! tick for them; should one decision ever take longer than [`INLINE_BUDGET`], that game's robots move
//! off the tick for the rest of the game. Learned robots (`onnx:`) always think off the tick path:
//! after each step the game hands the new state to [`Robots::request`], which moves the agents into a
//! `spawn_blocking` job; the job sends agents and actions back through a oneshot channel. At the next tick
//! [`Robots::take`] looks without waiting: if the answer is there and is for the current state it is used,
//! otherwise the robots stay this step and the tick says so (`robot_late` in the log). A slow planner
//! therefore costs the robot a step, never the game its timing. At most one job per game is in flight,
//! so a slow agent cannot pile up work either. The job times each robot's `act` ([`Thought`]); the game
//! writes those times (`think_us`) and any robot failures (`robot_failures`) into the step's `extra`.

use crate::spec::Seat;
use bots::AgentRng;
use kitchen::{Action, Kitchen, State};
use std::panic::AssertUnwindSafe;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::oneshot;

/// The longest an inline decision may take before a game's robots move off the tick for good.
pub const INLINE_BUDGET: Duration = Duration::from_micros(500);

/// What a job gives back: the agents (they keep their memory), the RNG, and the actions for `timestep`.
struct Answer {
    crew: Crew,
    timestep: u32,
    actions: Vec<Action>,
    thought: Thought,
}

/// How the robots' decisions for one step went (for the step record's `extra`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Thought {
    /// Each robot's `act` wall time, in microseconds, in robot order.
    pub think_us: Vec<f64>,
    /// Robots that fell back to STAY this step, with why (`"robot index: message"`).
    pub failures: Vec<String>,
}

/// The agents of one game, with the RNG they draw from, moved between the game task and the job.
struct Crew {
    agents: Vec<Seat>,
    rng: AgentRng,
}

impl Crew {
    /// Each robot's action for `state`, timing each `act`.
    fn think(&mut self, kitchen: &Kitchen, state: &State) -> (Vec<Action>, Thought) {
        let mut thought = Thought::default();
        let actions = self
            .agents
            .iter_mut()
            .map(|(me, agent)| {
                let t = Instant::now();
                let a = agent.act(kitchen, state, *me, &mut self.rng);
                thought.think_us.push(t.elapsed().as_secs_f64() * 1e6);
                if let Some(why) = agent.take_failure() {
                    thought.failures.push(format!("robot {me}: {why}"));
                }
                a
            })
            .collect();
        (actions, thought)
    }
}

/// Why the robots have no action for this tick: the log's own type, so the step's `extra.robot` is
/// the miss itself.
pub use sessionlog::RobotMiss as Miss;

/// The robots of one game.
pub struct Robots {
    kitchen: Arc<Kitchen>,
    idle: Option<Crew>,
    pending: Option<oneshot::Receiver<Answer>>,
    ready: Option<(u32, Vec<Action>, Thought)>,
    failed: bool,
    /// Decide on the tick itself (cheap robots), not in a `spawn_blocking` job.
    inline: bool,
}

impl Robots {
    /// Robots playing `agents` (index, agent) with `rng`; `inline` when they are [`Robots::cheap`].
    pub fn new(kitchen: Arc<Kitchen>, agents: Vec<Seat>, rng: AgentRng, inline: bool) -> Robots {
        Robots {
            kitchen,
            idle: Some(Crew { agents, rng }),
            pending: None,
            ready: None,
            failed: false,
            inline,
        }
    }

    /// Whether these robots may decide inline: every agent says it is cheap ([`bots::Agent::cheap`];
    /// a learned policy says it is not).
    pub fn cheap(agents: &[Seat]) -> bool {
        agents.iter().all(|(_, a)| a.cheap())
    }

    /// Starts thinking about `state` unless a job is still running (it is then picked up later).
    pub fn request(&mut self, state: &State) {
        self.poll();
        let Some(mut crew) = self.idle.take() else {
            return;
        };
        if crew.agents.is_empty() {
            // Only people play: nothing to think about, no job.
            self.idle = Some(crew);
            self.ready = Some((state.timestep, Vec::new(), Thought::default()));
            return;
        }
        if self.inline {
            let started = Instant::now();
            let kitchen = &*self.kitchen;
            match std::panic::catch_unwind(AssertUnwindSafe(|| crew.think(kitchen, state))) {
                Ok((actions, thought)) => {
                    if started.elapsed() > INLINE_BUDGET {
                        self.inline = false;
                    }
                    self.idle = Some(crew);
                    self.ready = Some((state.timestep, actions, thought));
                }
                // As when a job panics: the agents are gone, the robots stay from now on.
                Err(_) => self.failed = true,
            }
            return;
        }
        let kitchen = Arc::clone(&self.kitchen);
        let state = state.clone();
        let (tx, rx) = oneshot::channel();
        tokio::task::spawn_blocking(move || {
            let (actions, thought) = crew.think(&kitchen, &state);
            // The game may have ended meanwhile; then nobody wants the answer.
            let _ = tx.send(Answer {
                crew,
                timestep: state.timestep,
                actions,
                thought,
            });
        });
        self.pending = Some(rx);
    }

    /// The robots' actions for the state at `timestep`, with how deciding them went, if ready now.
    pub fn take(&mut self, timestep: u32) -> Result<(Vec<Action>, Thought), Miss> {
        self.poll();
        if self.failed {
            return Err(Miss::Failed);
        }
        match self.ready.take() {
            Some((t, actions, thought)) if t == timestep => Ok((actions, thought)),
            _ => Err(Miss::Late),
        }
    }

    /// Collects a finished job without waiting.
    fn poll(&mut self) {
        let Some(rx) = self.pending.as_mut() else {
            return;
        };
        match rx.try_recv() {
            Ok(answer) => {
                self.idle = Some(answer.crew);
                self.ready = Some((answer.timestep, answer.actions, answer.thought));
                self.pending = None;
            }
            Err(oneshot::error::TryRecvError::Empty) => {}
            Err(oneshot::error::TryRecvError::Closed) => {
                // The job panicked and dropped the agents with it.
                self.pending = None;
                self.failed = true;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bots::Agent;
    use rand::SeedableRng;

    /// A robot that stands still for `calm` decisions, then panics.
    struct Breaks {
        calm: u32,
    }

    impl Agent for Breaks {
        fn act(&mut self, _: &Kitchen, _: &State, _: usize, _: &mut AgentRng) -> Action {
            if self.calm == 0 {
                panic!("this robot breaks");
            }
            self.calm -= 1;
            Action::Stay
        }
    }

    /// A robot that says it is not cheap, as a learned policy does.
    struct Costly;

    impl Agent for Costly {
        fn act(&mut self, _: &Kitchen, _: &State, _: usize, _: &mut AgentRng) -> Action {
            Action::Stay
        }

        fn cheap(&self) -> bool {
            false
        }
    }

    #[test]
    fn robots_decide_inline_only_when_every_agent_says_it_is_cheap() {
        let k = kitchen();
        let built: Vec<Seat> = ["greedy", "expert", "stay", "random"]
            .iter()
            .enumerate()
            .map(|(i, name)| (i, bots::build(name, &k).unwrap()))
            .collect();
        assert!(Robots::cheap(&built));
        assert!(Robots::cheap(&[]));
        let mut mixed = built;
        mixed.push((4, Box::new(Costly)));
        assert!(!Robots::cheap(&mixed));
    }

    fn kitchen() -> Arc<Kitchen> {
        let layout = layouts::parse_builtin("cramped_room").unwrap().unwrap();
        Arc::new(Kitchen::new(layout).unwrap())
    }

    /// Asks for the action of one state and takes it, waiting for an off-tick job to finish.
    async fn decide(robots: &mut Robots, state: &State) -> Result<Vec<Action>, Miss> {
        robots.request(state);
        for _ in 0..500 {
            match robots.take(state.timestep) {
                Err(Miss::Late) => tokio::time::sleep(Duration::from_millis(2)).await,
                done => return done.map(|(actions, _)| actions),
            }
        }
        robots.take(state.timestep).map(|(actions, _)| actions)
    }

    /// A robot that panics is `Failed` from that step on, whether it decides on the tick (the
    /// panic is caught there, never unwinding the game's task) or in a blocking job.
    #[tokio::test]
    async fn a_panicking_robot_fails_the_robots_inline_and_off_the_tick() {
        let kitchen = kitchen();
        for inline in [true, false] {
            let agents: Vec<Seat> = vec![(1, Box::new(Breaks { calm: 1 }))];
            let mut robots = Robots::new(
                Arc::clone(&kitchen),
                agents,
                AgentRng::seed_from_u64(0),
                inline,
            );
            let mut state = kitchen.start_state();
            assert_eq!(
                decide(&mut robots, &state).await,
                Ok(vec![Action::Stay]),
                "inline {inline}"
            );
            state.timestep += 1;
            assert_eq!(
                decide(&mut robots, &state).await,
                Err(Miss::Failed),
                "inline {inline}"
            );
            state.timestep += 1;
            assert_eq!(
                decide(&mut robots, &state).await,
                Err(Miss::Failed),
                "inline {inline}"
            );
        }
    }
}
