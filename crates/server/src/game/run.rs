//! The game task's loop (the biased `select!` the module doc explains) and its end.

use super::handle::Control;
use super::{round3, Ending, Game, Status};
use crate::outbox::Outgoing;
use crate::protocol::now_ms;
use sessionlog::{EndExtra, EndReason, NoteExtra};
use std::sync::atomic::Ordering::Relaxed;
use tokio::sync::{mpsc, watch};
use tokio::time::{Instant, Interval, MissedTickBehavior};

impl Game {
    pub(super) async fn run(
        mut self,
        mut ctrl: mpsc::Receiver<Control>,
        mut shutdown: watch::Receiver<bool>,
    ) {
        let mut ticks: Option<Interval> = None;
        let reason = loop {
            if *shutdown.borrow() {
                break EndReason::Shutdown;
            }
            let tick = async {
                match ticks.as_mut() {
                    Some(i) => i.tick().await,
                    None => std::future::pending().await,
                }
            };
            let grace_at = self.people.iter().filter_map(|s| s.grace_deadline).min();
            let grace = async move {
                match grace_at {
                    Some(d) => tokio::time::sleep_until(d).await,
                    None => std::future::pending().await,
                }
            };
            let start = async {
                match self.start_deadline {
                    Some(d) => tokio::time::sleep_until(d).await,
                    None => std::future::pending().await,
                }
            };
            tokio::select! {
                biased;
                _ = shutdown.changed() => break EndReason::Shutdown,
                cmd = ctrl.recv() => match cmd {
                    Some(cmd) => self.control(cmd, &mut ticks),
                    None => break EndReason::Shutdown,
                },
                scheduled = tick => {
                    if let Err(e) = self.tick(scheduled) {
                        tracing::error!(game = %self.id, "writing the log failed: {e}");
                        break EndReason::LogError;
                    }
                    if self.state.timestep >= self.spec.horizon {
                        break EndReason::Horizon;
                    }
                }
                _ = grace => {
                    let now = Instant::now();
                    self.left = self
                        .people
                        .iter()
                        .filter(|s| s.grace_deadline.is_some_and(|d| d <= now))
                        .map(|s| s.player)
                        .collect();
                    break EndReason::DisconnectTimeout;
                }
                _ = start => break EndReason::StartTimeout,
            }
        };
        self.finish(reason).await;
    }

    pub(super) fn steps(&self) -> u32 {
        self.state.timestep
    }

    pub(super) fn new_ticks(&self) -> Interval {
        let tick = self.spec.tick;
        let mut i = tokio::time::interval_at(Instant::now() + tick, tick);
        i.set_missed_tick_behavior(MissedTickBehavior::Skip);
        i
    }

    /// Appends a note to the log (a failure is logged, not fatal).
    pub(super) fn note(&mut self, kind: &str, message: Option<String>, extra: &NoteExtra) {
        if let Err(e) = self.log.note(kind, message, extra) {
            tracing::error!(game = %self.id, "writing a note failed: {e}");
        }
    }

    async fn finish(mut self, reason: EndReason) {
        if let Some(at) = self.counters.paused_at.take() {
            self.counters.paused_ms += at.elapsed().as_secs_f64() * 1000.0;
        }
        let extra = EndExtra {
            game_id: Some(self.id.clone()),
            wall_ms: Some(now_ms()),
            robot_late: Some(self.counters.robot_late),
            frames_dropped: Some(self.counters.frames_dropped),
            disconnects: Some(self.counters.disconnects),
            paused_ms: Some(round3(self.counters.paused_ms)),
            left: self.left.clone(),
        };
        let ending = Ending {
            reason,
            steps: self.steps(),
            score: self.score,
            left: std::mem::take(&mut self.left),
        };
        if let Err(e) = self.log.end(reason, &extra) {
            tracing::error!(game = %self.id, "writing the end record failed: {e}");
        }
        self.status.send_replace(Status::Ended(ending.clone()));
        self.metrics.games_ended.fetch_add(1, Relaxed);
        for seat in &mut self.people {
            if let Some((_, tx)) = seat.conn.take() {
                // Control frames are never dropped: the client gets the end, then the close.
                tx.push(Outgoing::Control(ending.for_player(seat.player).to_frame()));
                tx.push(Outgoing::Close(1000, "game over"));
            }
        }
    }
}
