//! One websocket connection: reads the player's messages, writes the game's frames, pings, times out.
//!
//! The connection never steps the game. Keys go into the game's one-slot mailbox, `start` and the
//! socket's coming and going into its control channel; frames from the game arrive through a bounded
//! queue, so a client that reads slowly loses stale states rather than growing the server's memory.
//! Every bad message is answered with an `error` and otherwise ignored.

use crate::app::App;
use crate::game::{Control, Ending, GameHandle, Key};
use crate::outbox::{self, Outgoing};
use crate::protocol::{
    now_ms, parse_client, ClientMsg, ErrorCode, PingMsg, PongMsg, ProtocolError, ServerMsg, V,
};
use axum::extract::ws::{CloseFrame, Message, Utf8Bytes, WebSocket, WebSocketUpgrade};
use axum::extract::{Query, State};
use axum::response::Response;
use futures_util::SinkExt;
use sessionlog::{EndReason, Num};
use std::collections::{HashMap, VecDeque};
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
use std::sync::Arc;
use tokio::time::{Instant, MissedTickBehavior};

/// State frames queued for one client before the game drops the oldest for a newer one.
const SEND_QUEUE: usize = 8;

/// How long a socket that sent an over-size frame stays open after its 1009 close frame.
const OVERSIZE_LINGER: std::time::Duration = std::time::Duration::from_millis(500);

static NEXT_CONN: AtomicU64 = AtomicU64::new(1);

/// `GET /ws?token=...`: upgrades, then runs the connection.
pub async fn upgrade(
    State(app): State<Arc<App>>,
    Query(query): Query<HashMap<String, String>>,
    slot: Option<axum::Extension<Arc<crate::serve::ConnSlot>>>,
    ws: WebSocketUpgrade,
) -> Response {
    let net = &app.config.net;
    let token = query.get("token").cloned().unwrap_or_default();
    ws.max_message_size(net.max_frame_bytes)
        .max_frame_size(net.max_frame_bytes)
        .read_buffer_size(8 * 1024)
        .write_buffer_size(0)
        .on_upgrade(move |socket| async move {
            // The connection's place under the per-IP limit lasts as long as the websocket.
            let _slot = slot;
            connection(app, token, socket).await
        })
}

/// Sends a close frame and waits briefly for the client's answer (the closing handshake), so the TCP
/// connection is not reset while the client still has our last frames unread.
async fn close(socket: &mut WebSocket, code: u16, reason: &'static str) {
    let frame = CloseFrame {
        code,
        reason: Utf8Bytes::from_static(reason),
    };
    if socket.send(Message::Close(Some(frame))).await.is_err() {
        return;
    }
    let _ = tokio::time::timeout(std::time::Duration::from_secs(1), async {
        while let Some(Ok(m)) = socket.recv().await {
            if matches!(m, Message::Close(_)) {
                break;
            }
        }
    })
    .await;
}

async fn send_text(socket: &mut WebSocket, text: String) -> bool {
    socket.send(Message::Text(text.into())).await.is_ok()
}

/// Sends one item of the game's queue to the socket; returns why the connection ends, if it does
/// (a close the game asked for, the game's end, or a failed send).
async fn forward(socket: &mut WebSocket, out: Option<Outgoing>) -> Option<String> {
    match out {
        Some(Outgoing::State(t) | Outgoing::Control(t)) => {
            (!send_text(socket, t).await).then(|| "send failed".into())
        }
        Some(Outgoing::Close(code, why)) => {
            close(socket, code, why).await;
            Some(why.into())
        }
        None => {
            close(socket, 1000, "game over").await;
            Some("game over".into())
        }
    }
}

async fn connection(app: Arc<App>, token: String, mut socket: WebSocket) {
    app.metrics.connections.fetch_add(1, Relaxed);
    let (game, player) = match app.registry.game_for(&token, app.source.as_ref()).await {
        Ok(Ok(found)) => found,
        Ok(Err(last)) => {
            // Nothing (more) to play: say how the last game ended.
            let ending = last.unwrap_or(Ending::new(EndReason::NoGame, 0, 0.0));
            send_text(&mut socket, ending.to_frame()).await;
            close(&mut socket, 1000, "no game to play").await;
            return;
        }
        Err(e) => {
            let code = match e {
                crate::registry::RegistryError::BadToken => ErrorCode::BadToken,
                crate::registry::RegistryError::Full(_) => ErrorCode::ServerFull,
                crate::registry::RegistryError::Spawn(_) => ErrorCode::ServerError,
            };
            app.metrics.refused.fetch_add(1, Relaxed);
            if let Some(quiet) = app.metrics.refused_log.allow() {
                tracing::warn!(
                    "refusing a websocket: {} ({quiet} more refused since the last line)",
                    report::Chain(&e)
                );
            }
            let message = report::Chain(&e).to_string();
            send_text(&mut socket, ProtocolError::new(code, message).to_frame()).await;
            close(&mut socket, 4001, "refused").await;
            return;
        }
    };
    let conn = NEXT_CONN.fetch_add(1, Relaxed);
    let (tx, rx) = outbox::channel(SEND_QUEUE);
    let attach = Control::Attach {
        conn,
        player,
        token,
        tx,
    };
    if game.ctrl.send(attach).await.is_err() {
        // The game ended between the lookup and now.
        let ending = game.ended().await.for_player(player);
        send_text(&mut socket, ending.to_frame()).await;
        close(&mut socket, 1000, "game over").await;
        return;
    }
    let reason = Connection {
        app: &app,
        game: &game,
        conn,
        player,
        last_seq: None,
        pings: VecDeque::new(),
        next_ping: 1,
    }
    .run(&mut socket, rx)
    .await;
    let _ = game
        .ctrl
        .send(Control::Detach {
            conn,
            player,
            reason,
        })
        .await;
}

struct Connection<'a> {
    app: &'a App,
    game: &'a GameHandle,
    conn: u64,
    /// The player index this connection's person plays.
    player: usize,
    last_seq: Option<u64>,
    pings: VecDeque<(u64, Instant)>,
    next_ping: u64,
}

impl Connection<'_> {
    /// Serves the socket until it closes; returns why.
    async fn run(&mut self, socket: &mut WebSocket, mut rx: outbox::Receiver) -> String {
        let net = &self.app.config.net;
        let mut last_heard = Instant::now();
        let mut pinger =
            tokio::time::interval_at(Instant::now() + net.ping_interval(), net.ping_interval());
        pinger.set_missed_tick_behavior(MissedTickBehavior::Delay);
        // `welcome` is the first message (docs/protocol.md): nothing the client sent is answered
        // before it. The game puts it in the queue as soon as it sees the attach.
        if let Some(why) = forward(socket, rx.recv().await).await {
            return why;
        }
        let (rate, burst) = (
            f64::from(net.ws_messages_per_s),
            f64::from(net.ws_message_burst),
        );
        let mut budget = crate::limiter::Bucket::full(burst, std::time::Instant::now());
        loop {
            tokio::select! {
                out = rx.recv() => if let Some(why) = forward(socket, out).await {
                    return why;
                },
                msg = socket.recv() => {
                    last_heard = Instant::now();
                    // Every frame the client sends, pings included, spends from the socket's
                    // budget (`net.ws_messages_per_s`); past it the socket is closed with 1008.
                    if matches!(msg, Some(Ok(_)))
                        && budget.take(rate, burst, std::time::Instant::now()).is_err()
                    {
                        self.app.metrics.bad_messages.fetch_add(1, Relaxed);
                        close(socket, 1008, "too many messages (net.ws_messages_per_s)").await;
                        return "message rate".into();
                    }
                    match msg {
                        Some(Ok(Message::Text(t))) => {
                            if let Some(reply) = self.handle(t.as_str()).await {
                                if !send_text(socket, reply).await {
                                    return "send failed".into();
                                }
                            }
                        }
                        Some(Ok(Message::Binary(_))) => {
                            let e = ProtocolError::new(ErrorCode::Binary, "binary frames are not part of the protocol");
                            self.app.metrics.bad_messages.fetch_add(1, Relaxed);
                            if !send_text(socket, e.to_frame()).await {
                                return "send failed".into();
                            }
                        }
                        Some(Ok(Message::Ping(_) | Message::Pong(_))) => {}
                        Some(Ok(Message::Close(_))) => {
                            // The transport has queued its answer (the same code, or 1002 for a
                            // code that may not be sent): flush it so the handshake completes.
                            let _ = socket.flush().await;
                            return "client closed".into();
                        }
                        None => return "client closed".into(),
                        Some(Err(e)) => {
                            // Oversized frames, invalid UTF-8 and protocol violations end up here:
                            // the transport cannot resynchronise, so the socket closes with the
                            // code that says why; the game pauses and the player may reconnect.
                            let text = e.to_string();
                            if let Some((code, why)) = close_code_for(e) {
                                close(socket, code, why).await;
                                if code == 1009 {
                                    // The transport stopped at the frame's header, so the rest of
                                    // the frame is unread: dropping the socket now would reset the
                                    // connection before the client reads the close frame. Give it
                                    // a moment to arrive (issue 22: "a 70 KB frame resets").
                                    tokio::time::sleep(OVERSIZE_LINGER).await;
                                }
                            }
                            return format!("socket error: {text}");
                        }
                    }
                }
                _ = pinger.tick() => {
                    if last_heard.elapsed() > net.idle_timeout() {
                        close(socket, 4000, "idle timeout").await;
                        return "idle timeout".into();
                    }
                    let id = self.next_ping;
                    self.next_ping += 1;
                    if self.pings.len() >= 8 {
                        self.pings.pop_front();
                    }
                    self.pings.push_back((id, Instant::now()));
                    let ping = ServerMsg::Ping(PingMsg { v: V, id, server_time: Num(now_ms()) });
                    if !send_text(socket, ping.to_frame()).await {
                        return "send failed".into();
                    }
                }
            }
        }
    }

    /// Handles one client text message; returns the direct reply, if any.
    async fn handle(&mut self, text: &str) -> Option<String> {
        let recv_ms = now_ms();
        let msg = match parse_client(text, self.app.config.net.max_message_bytes) {
            Ok(m) => m,
            Err(e) => {
                self.app.metrics.bad_messages.fetch_add(1, Relaxed);
                return Some(e.to_frame());
            }
        };
        match msg {
            ClientMsg::Action {
                seq,
                action,
                client_time,
            } => {
                if self.last_seq.is_some_and(|last| seq <= last) {
                    self.app.metrics.bad_messages.fetch_add(1, Relaxed);
                    let e = ProtocolError::new(
                        ErrorCode::BadSeq,
                        format!(
                            "seq {seq} is not above the last one ({})",
                            self.last_seq.unwrap_or(0)
                        ),
                    );
                    return Some(e.to_frame());
                }
                self.last_seq = Some(seq);
                if let Some(input) = self.game.input(self.player) {
                    input.put_key(Key {
                        seq,
                        action,
                        client_time,
                        recv_ms,
                        conn: self.conn,
                    });
                }
                None
            }
            ClientMsg::Ping { id, client_time } => Some(
                ServerMsg::Pong(PongMsg {
                    v: V,
                    id,
                    client_time,
                    server_time: Num(now_ms()),
                })
                .to_frame(),
            ),
            ClientMsg::Pong { id } => {
                if let Some(i) = self.pings.iter().position(|(p, _)| *p == id) {
                    let (_, sent) = self.pings.remove(i).unwrap_or((id, Instant::now()));
                    if let Some(input) = self.game.input(self.player) {
                        input.put_rtt(sent.elapsed().as_secs_f64() * 1000.0);
                    }
                }
                None
            }
            ClientMsg::Start => {
                let _ = self
                    .game
                    .ctrl
                    .send(Control::Start {
                        conn: self.conn,
                        player: self.player,
                    })
                    .await;
                None
            }
        }
    }
}

/// The close code for a socket error, if the peer is still there to be told: 1009 for the
/// transport's size limit, 1007 for a text frame that is not UTF-8, 1002 for a protocol violation
/// (reserved opcodes or bits, a bad close frame, unmasked client frames).
fn close_code_for(e: axum::Error) -> Option<(u16, &'static str)> {
    use tokio_tungstenite::tungstenite::error::ProtocolError as P;
    use tokio_tungstenite::tungstenite::Error as WsError;
    match e.into_inner().downcast_ref::<WsError>()? {
        WsError::Capacity(_) => Some((1009, "message too big")),
        WsError::Utf8(_) => Some((1007, "text frame is not valid UTF-8")),
        WsError::Protocol(P::ResetWithoutClosingHandshake | P::SendAfterClosing) => None,
        WsError::Protocol(_) => Some((1002, "protocol error")),
        _ => None,
    }
}
