//! One tick: exactly one step of the kitchen, whatever arrived.
//!
//! In order: write the previous tick's log lines if the writer thread has not ([`crate::log_writer`]),
//! take each person's key from their mailbox (none = stay), take the robots' prepared actions (none
//! ready = stay, noted as `robot: late`), step the kitchen, ask the robots to think about the new
//! state, send the state to every socket ([`super::fanout`]), and hand the step's log line with its
//! typed `extra` (`sessionlog::StepExtra`) to the writer thread.

use super::{round3, Game};
use crate::protocol::now_ms;
use kitchen::Action;
use sessionlog::input::RttRecord;
use std::sync::atomic::Ordering::Relaxed;
use tokio::time::Instant;

impl Game {
    /// One step. Only the log can fail (a write the writer thread or the catch-up could not make).
    pub(super) fn tick(&mut self, scheduled: Instant) -> std::io::Result<()> {
        let fired = Instant::now();
        let wall = now_ms();
        let late = fired.saturating_duration_since(scheduled);
        self.metrics.tick_lateness.record(late);
        self.log.catch_up()?;

        self.extra.clear();
        self.extra.wall_ms = Some(round3(wall));
        self.extra.late_ms = Some(round3(late.as_secs_f64() * 1000.0));
        self.joint.fill(Action::Stay);
        self.take_inputs();
        self.take_robots();

        self.kitchen
            .step(&mut self.state, &self.joint, &mut self.info);
        if self.state.timestep < self.spec.horizon {
            self.robots.request(&self.state);
        }
        let n = self.joint.len();
        self.score += self.info.sparse[..n].iter().sum::<f64>();
        self.live.send_modify(|live| {
            live.tick = self.state.timestep;
            live.score = self.score;
            live.state.clone_from(&self.state);
        });

        self.send_state(wall);
        let (kitchen, state) = (&self.kitchen, &self.state);
        self.log.step(
            &self.joint,
            &self.info,
            || kitchen.state_view(state),
            &self.extra,
        )?;
        self.set_status();
        Ok(())
    }

    /// Each person's waiting key into the joint action and the log, and their round-trip times.
    fn take_inputs(&mut self) {
        let several = self.people.len() > 1;
        self.acks.clear();
        for seat in &self.people {
            let (p, mailbox) = (seat.player, &self.mailboxes[seat.player]);
            let (key, superseded) = mailbox.take_key();
            mailbox.take_rtts(&mut self.rtt_scratch);
            if let Some(k) = key {
                self.joint[p] = k.action;
                self.acks.push((p, k.seq));
                let record = k.record(several.then_some(p), superseded);
                if several {
                    self.extra.keys.push(record);
                } else {
                    self.extra.key = Some(record);
                }
            }
            if !self.rtt_scratch.is_empty() {
                let ms = self.rtt_scratch.clone();
                if several {
                    self.extra.rtts.push(RttRecord { player: p, ms });
                } else {
                    self.extra.rtt_ms = Some(ms);
                }
            }
        }
    }

    /// The robots' actions for this state into the joint action, and how deciding them went.
    fn take_robots(&mut self) {
        match self.robots.take(self.state.timestep) {
            Ok((actions, thought)) => {
                for (i, a) in self.spec.robot_indices().zip(actions) {
                    self.joint[i] = a;
                }
                let mut think_us = thought.think_us;
                for us in &mut think_us {
                    *us = (*us * 10.0).round() / 10.0;
                }
                self.extra.think_us = Some(think_us);
                if !thought.failures.is_empty() {
                    tracing::warn!("robot failures: {:?}", thought.failures);
                    self.extra.robot_failures = thought.failures;
                }
            }
            Err(miss) => {
                self.counters.robot_late += 1;
                self.metrics.robot_late.fetch_add(1, Relaxed);
                self.extra.robot = Some(miss);
            }
        }
    }
}
