//! [`OnnxAgent`]: a player that encodes the state, runs an [`OnnxPolicy`] and samples an action.
//!
//! Each decision: encode the state for this player (featurized or lossless, from the `encodings`
//! crate, into a buffer reused across calls), run the policy, divide the six logits by `temp`, apply
//! the unstick rule when asked, then either take the first largest (`sample=argmax`, no RNG draw) or
//! draw one `f64` from the agent's RNG and walk the softmax's cumulative sums (`sample=softmax`).
//! The softmax is computed in `f64`, so the same logits and the same RNG give the same action.
//!
//! **Unstick** (`unstick=true`), the reference BC agent's rule (human_aware_rl's
//! `ImitationAgentFromPolicy`, `stuck_time = 3`): the agent remembers its last four decisions (the
//! player's position and facing then, and the action taken). Once it has four, if its position and
//! facing were the same at the last three decisions and are still the same now, those three actions
//! are ruled out and the remaining probabilities renormalized.
//!
//! If encoding or inference fails mid-game (load-time checks make that unreachable in practice),
//! the agent plays STAY and keeps the message for [`Agent::take_failure`].

use super::model::{pots_of_width, OnnxPolicy};
use super::options::{OnnxSpec, Sample};
use crate::{Agent, AgentRng, BotError};
use encodings::{Featurizer, Kind, Lossless};
use kitchen::{Action, Direction, Kitchen, Pos, State};
use rand::Rng as _;
use std::collections::VecDeque;
use std::sync::Arc;

/// How many decisions in the same place count as stuck (the reference's `stuck_time`).
pub const STUCK_TIME: usize = 3;

enum Encoder {
    Featurized(Featurizer),
    Lossless(Lossless),
}

/// A learned partner: an [`OnnxPolicy`] with its encoder and sampling options.
pub struct OnnxAgent {
    policy: Arc<OnnxPolicy>,
    spec: OnnxSpec,
    encoder: Encoder,
    obs: Vec<f32>,
    history: VecDeque<((Pos, Direction), Action)>,
    failure: Option<String>,
}

impl OnnxAgent {
    /// An agent playing `policy` on `kitchen` (two players) whose games last `horizon` steps (the
    /// lossless encoding's urgency channel counts down to it). Fails, naming the file, when the
    /// policy's input does not fit the layout.
    pub fn new(
        mut policy: Arc<OnnxPolicy>,
        spec: OnnxSpec,
        kitchen: &Kitchen,
        horizon: u32,
    ) -> Result<OnnxAgent, BotError> {
        let file = policy.file().to_string();
        let bad = |why: String| BotError::Policy {
            file: file.clone(),
            why,
        };
        let layout = &kitchen.layout().name;
        let encoder = match policy.encoding() {
            Kind::Featurized => {
                let width = policy.obs_shape()[0];
                let pots = pots_of_width(width)
                    .ok_or_else(|| bad(format!("{width} is not a featurized width")))?;
                Encoder::Featurized(
                    Featurizer::new(kitchen, pots)
                        .map_err(|e| bad(format!("layout {layout}: {e}")))?,
                )
            }
            Kind::Lossless => {
                let s = policy.obs_shape();
                let fits = |fixed: usize, want: usize| fixed == 0 || fixed == want;
                if !fits(s[0], kitchen.width()) || !fits(s[1], kitchen.height()) {
                    return Err(bad(format!(
                        "reads a {}×{} grid but layout {layout} is {}×{}",
                        s[0],
                        s[1],
                        kitchen.width(),
                        kitchen.height()
                    )));
                }
                // Binds symbolic W and H (shown as 0) to this layout.
                policy =
                    policy
                        .for_grid(kitchen.width(), kitchen.height())
                        .map_err(|e| match e {
                            BotError::Policy { why, .. } => bad(format!("layout {layout}: {why}")),
                            other => other,
                        })?;
                Encoder::Lossless(
                    Lossless::new(kitchen, horizon)
                        .map_err(|e| bad(format!("layout {layout}: {e}")))?,
                )
            }
        };
        let obs = vec![0f32; policy.obs_len()];
        Ok(OnnxAgent {
            policy,
            spec,
            encoder,
            obs,
            history: VecDeque::with_capacity(STUCK_TIME + 1),
            failure: None,
        })
    }

    /// The policy this agent plays.
    pub fn policy(&self) -> &Arc<OnnxPolicy> {
        &self.policy
    }

    fn logits(&mut self, state: &State, me: usize) -> Result<[f32; 6], String> {
        match &self.encoder {
            Encoder::Featurized(f) => f.encode_player(state, me, &mut self.obs),
            Encoder::Lossless(l) => l.encode_player(state, me, &mut self.obs),
        }
        .map_err(|e| format!("encoding the state: {e}"))?;
        self.policy
            .logits(&self.obs)
            .map_err(|e| format!("inference: {e}"))
    }

    /// Actions the unstick rule rules out now (none unless stuck).
    fn ruled_out(&self, here: (Pos, Direction)) -> [bool; 6] {
        let mut out = [false; 6];
        if !self.spec.unstick || self.history.len() < STUCK_TIME + 1 {
            return out;
        }
        let recent = self.history.iter().skip(self.history.len() - STUCK_TIME);
        if recent.clone().all(|(pos_or, _)| *pos_or == here) {
            for (_, a) in recent {
                out[a.index()] = true;
            }
        }
        out
    }
}

/// The action picked from `logits` (already divided by the temperature) among those not ruled out.
pub fn choose(
    logits: &[f64; 6],
    ruled_out: &[bool; 6],
    sample: Sample,
    rng: &mut AgentRng,
) -> Action {
    let allowed = |i: &usize| !ruled_out[*i] && logits[*i].is_finite();
    let mut best: Option<usize> = None;
    for i in (0..6).filter(allowed) {
        if best.is_none_or(|b| logits[i] > logits[b]) {
            best = Some(i);
        }
    }
    let Some(best) = best else {
        return Action::Stay;
    };
    if sample == Sample::Argmax {
        return Action::ALL[best];
    }
    let max = logits[best];
    let mut p = [0f64; 6];
    let mut sum = 0.0;
    for i in (0..6).filter(allowed) {
        p[i] = (logits[i] - max).exp();
        sum += p[i];
    }
    let u: f64 = rng.gen::<f64>() * sum;
    let mut acc = 0.0;
    let mut last = best;
    for i in (0..6).filter(allowed) {
        acc += p[i];
        last = i;
        if u < acc {
            return Action::ALL[i];
        }
    }
    Action::ALL[last]
}

impl Agent for OnnxAgent {
    fn act(&mut self, _: &Kitchen, state: &State, me: usize, rng: &mut AgentRng) -> Action {
        let Some(player) = state.players.get(me) else {
            self.failure = Some(format!("player {me} is not in the state"));
            return Action::Stay;
        };
        let here = (player.pos, player.facing);
        let action = match self.logits(state, me) {
            Ok(l) => {
                let t = self.spec.temp;
                let scaled = l.map(|x| x as f64 / t);
                choose(&scaled, &self.ruled_out(here), self.spec.sample, rng)
            }
            Err(e) => {
                self.failure = Some(format!("{}: {e}", self.policy.file()));
                Action::Stay
            }
        };
        if self.history.len() == STUCK_TIME + 1 {
            self.history.pop_front();
        }
        self.history.push_back((here, action));
        action
    }

    fn reset(&mut self) {
        self.history.clear();
        self.failure = None;
    }

    fn take_failure(&mut self) -> Option<String> {
        self.failure.take()
    }

    /// A network's forward pass takes tens of microseconds to milliseconds: not on a tick.
    fn cheap(&self) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn argmax_takes_the_first_largest_and_draws_nothing() {
        let mut rng = AgentRng::seed_from_u64(1);
        let before = rng.clone();
        let l = [0.0, 3.0, 3.0, 1.0, 0.0, 0.0];
        assert_eq!(
            choose(&l, &[false; 6], Sample::Argmax, &mut rng),
            Action::South
        );
        assert_eq!(rng, before);
        let mut out = [false; 6];
        out[1] = true;
        assert_eq!(choose(&l, &out, Sample::Argmax, &mut rng), Action::East);
    }

    #[test]
    fn softmax_follows_the_probabilities() {
        let mut rng = AgentRng::seed_from_u64(2);
        let l = [2f64.ln(), 0.0, f64::NEG_INFINITY, 0.0, 0.0, 0.0];
        let mut counts = [0usize; 6];
        for _ in 0..60_000 {
            counts[choose(&l, &[false; 6], Sample::Softmax, &mut rng).index()] += 1;
        }
        // p = 2/6 for north, 1/6 for the other four finite ones, 0 for east.
        assert_eq!(counts[2], 0);
        assert!(
            (counts[0] as f64 / 60_000.0 - 1.0 / 3.0).abs() < 0.01,
            "{counts:?}"
        );
        assert!(
            (counts[1] as f64 / 60_000.0 - 1.0 / 6.0).abs() < 0.01,
            "{counts:?}"
        );
        let mut out = [true; 6];
        out[5] = false;
        assert_eq!(
            choose(&l, &out, Sample::Softmax, &mut rng),
            Action::Interact
        );
        assert_eq!(
            choose(&l, &[true; 6], Sample::Softmax, &mut rng),
            Action::Stay
        );
    }
}
