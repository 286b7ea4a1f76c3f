//! How connections and the registry reach a game: [`GameHandle`] and the [`Control`] events.
//!
//! Keys go straight into a person's [`Mailbox`]; everything else a connection says (attach, detach,
//! start) is a [`Control`] on a small channel the game task drains before each tick. The status and the
//! live state come back through `watch` channels, so reading them never waits on the game.

use super::mailbox::Mailbox;
use super::{Ending, LiveState, Status};
use crate::outbox;
use sessionlog::EndReason;
use std::sync::Arc;
use tokio::sync::{mpsc, watch};

/// What connections tell the game.
#[derive(Debug)]
pub(crate) enum Control {
    /// A socket for this game's player is open; frames for it go to `tx`.
    Attach {
        conn: u64,
        player: usize,
        token: String,
        tx: outbox::Sender,
    },
    /// That socket closed.
    Detach {
        conn: u64,
        player: usize,
        reason: String,
    },
    /// The player sent `start`.
    Start { conn: u64, player: usize },
    /// Someone else needs the place: end now with `start_timeout` if nobody has started the game
    /// and no socket is open on it (an unopened study ticket); otherwise ignored.
    Expire,
}

/// A running (or finished) game, as connections and the registry see it. Cheap to clone.
#[derive(Clone)]
pub struct GameHandle {
    /// Server-generated id; also the log's file name.
    pub id: String,
    pub(crate) ctrl: mpsc::Sender<Control>,
    /// Each player index's mailbox (only people's are used).
    pub(super) mailboxes: Arc<[Mailbox]>,
    pub(super) status: watch::Receiver<Status>,
    pub(super) live: watch::Receiver<LiveState>,
}

impl GameHandle {
    /// The game's latest state (the start state before the first tick).
    pub fn live(&self) -> LiveState {
        self.live.borrow().clone()
    }

    /// The mailbox of the person at `player` (`None` past the last index).
    pub(crate) fn input(&self, player: usize) -> Option<&Mailbox> {
        self.mailboxes.get(player)
    }

    /// The game's current status.
    pub fn status(&self) -> Status {
        self.status.borrow().clone()
    }

    /// Asks the game to end now (reason `start_timeout`) if it has not started and no socket is
    /// open on it; a started or opened game ignores it. See [`GameHandle::ended`] for the outcome.
    pub fn expire_unopened(&self) {
        let _ = self.ctrl.try_send(Control::Expire);
    }

    /// Waits until the game has ended and written its end record.
    pub async fn ended(&self) -> Ending {
        let mut rx = self.status.clone();
        loop {
            if let Status::Ended(e) = &*rx.borrow_and_update() {
                return e.clone();
            }
            if rx.changed().await.is_err() {
                // The task is gone without an end status (it panicked).
                return Ending::new(EndReason::Aborted, 0, 0.0);
            }
        }
    }
}
