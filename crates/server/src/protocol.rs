//! The websocket wire format (docs/protocol.md): parsing client messages, writing server messages.
//!
//! Only this module knows the JSON shapes. Parsing never panics and never fails the connection: every
//! problem becomes a [`ProtocolError`] with a stable `code`, which the connection sends back as an
//! `error` message while the game goes on.

use kitchen::{Action, EventSet, Layout};
use serde::Serialize;
use serde_json::{json, Value};

/// The protocol version, sent as `"v"` in every message and required in every client message.
pub const VERSION: u64 = 1;

/// A message from the client, validated.
#[derive(Clone, Debug, PartialEq)]
pub enum ClientMsg {
    /// The player's latest key.
    Action {
        /// Client sequence number, strictly increasing on one connection.
        seq: u64,
        /// The action.
        action: Action,
        /// Client clock in ms when the key was pressed.
        client_time: f64,
    },
    /// A round-trip probe from the client; answered with `pong` at once.
    Ping {
        /// Echoed back.
        id: Value,
        /// Echoed back.
        client_time: Value,
    },
    /// The answer to the server's `ping`.
    Pong {
        /// The server ping's id.
        id: u64,
    },
    /// The participant is ready: the game may start ticking.
    Start,
}

/// Why a client message was rejected: a stable `code` and a human-readable `message`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ProtocolError {
    /// `bad_json`, `bad_message`, `bad_version`, `unknown_type`, `too_large`, `bad_action`, `binary`...
    pub code: &'static str,
    /// What exactly was wrong.
    pub message: String,
}

impl ProtocolError {
    /// An error with this code and message.
    pub fn new(code: &'static str, message: impl Into<String>) -> ProtocolError {
        ProtocolError {
            code,
            message: message.into(),
        }
    }

    /// The `error` message for the client.
    pub fn to_frame(&self) -> String {
        json!({"type": "error", "v": VERSION, "code": self.code, "message": self.message})
            .to_string()
    }
}

/// Parses one text frame; `max_bytes` is the protocol's size limit.
pub fn parse_client(text: &str, max_bytes: usize) -> Result<ClientMsg, ProtocolError> {
    if text.len() > max_bytes {
        return Err(ProtocolError::new(
            "too_large",
            format!(
                "message of {} bytes exceeds the limit of {max_bytes}",
                text.len()
            ),
        ));
    }
    let value: Value = serde_json::from_str(text)
        .map_err(|e| ProtocolError::new("bad_json", format!("not JSON: {e}")))?;
    let obj = value
        .as_object()
        .ok_or_else(|| ProtocolError::new("bad_message", "a message must be a JSON object"))?;
    let ty = obj
        .get("type")
        .and_then(Value::as_str)
        .ok_or_else(|| ProtocolError::new("bad_message", "field `type` (a string) is missing"))?;
    match obj.get("v").and_then(Value::as_u64) {
        Some(VERSION) => {}
        other => {
            return Err(ProtocolError::new(
                "bad_version",
                format!("field `v` must be {VERSION}, got {other:?}"),
            ))
        }
    }
    let field = |name: &str| obj.get(name);
    match ty {
        "action" => {
            let seq = field("seq").and_then(Value::as_u64).ok_or_else(|| {
                ProtocolError::new("bad_action", "`seq` must be a non-negative integer")
            })?;
            let client_time = field("client_time")
                .and_then(Value::as_f64)
                .ok_or_else(|| {
                    ProtocolError::new("bad_action", "`client_time` must be a number (ms)")
                })?;
            let action = parse_action(field("action").unwrap_or(&Value::Null))?;
            Ok(ClientMsg::Action {
                seq,
                action,
                client_time,
            })
        }
        "ping" => Ok(ClientMsg::Ping {
            id: field("id").cloned().unwrap_or(Value::Null),
            client_time: field("client_time").cloned().unwrap_or(Value::Null),
        }),
        "pong" => {
            let id = field("id").and_then(Value::as_u64).ok_or_else(|| {
                ProtocolError::new(
                    "bad_message",
                    "`pong` needs the integer `id` of the server's ping",
                )
            })?;
            Ok(ClientMsg::Pong { id })
        }
        "start" => Ok(ClientMsg::Start),
        other => Err(ProtocolError::new(
            "unknown_type",
            format!("unknown message type {:?}", truncate(other, 40)),
        )),
    }
}

/// Parses an action with the kitchen's reader, as a protocol error on failure.
fn parse_action(v: &Value) -> Result<Action, ProtocolError> {
    kitchen::action_from_json(v).map_err(|_| {
        ProtocolError::new(
            "bad_action",
            format!(
                "`action` must be [dx, dy] (one of [0,-1] [0,1] [1,0] [-1,0] [0,0]) or \"interact\"; got {}",
                truncate(&v.to_string(), 40)
            ),
        )
    })
}

fn truncate(s: &str, n: usize) -> &str {
    match s.char_indices().nth(n) {
        Some((i, _)) => &s[..i],
        None => s,
    }
}

/// The layout as `welcome` sends it: name, size, and the grid as row strings (digits = start cells).
pub fn layout_json(layout: &Layout) -> Value {
    let mut rows: Vec<Vec<char>> = (0..layout.height)
        .map(|y| {
            (0..layout.width)
                .map(|x| layout.tiles[y * layout.width + x].to_char())
                .collect()
        })
        .collect();
    for (k, p) in layout.start_positions.iter().enumerate() {
        if let Some(c) = rows
            .get_mut(p.y as usize)
            .and_then(|r| r.get_mut(p.x as usize))
        {
            *c = char::from_digit(k as u32 + 1, 10).unwrap_or(' ');
        }
    }
    json!({
        "name": layout.name,
        "width": layout.width,
        "height": layout.height,
        "grid": rows.into_iter().map(|r| r.into_iter().collect::<String>()).collect::<Vec<_>>(),
    })
}

/// The per-tick `state` message; serialized directly (no intermediate `Value`) since it is the hot path.
#[derive(Serialize)]
pub struct StateMsg<'a> {
    /// Always `"state"`.
    #[serde(rename = "type")]
    pub ty: &'static str,
    /// [`VERSION`].
    pub v: u64,
    /// Steps taken so far (the state is the one after step `tick - 1`).
    pub tick: u32,
    /// Server wall clock (ms since the Unix epoch) when this tick fired.
    pub server_time: f64,
    /// The state, `to_dict` form.
    pub state: &'a Value,
    /// Team score so far (sum of sparse rewards).
    pub score: f64,
    /// Steps until the horizon.
    pub steps_left: u32,
    /// Sparse reward by agent, this step.
    pub sparse: &'a [f64],
    /// `[event, agent]` pairs that fired this step.
    pub events: Vec<(&'static str, usize)>,
    /// The last action `seq` applied this tick, if one was.
    pub ack_seq: Option<u64>,
}

impl StateMsg<'_> {
    /// The `[name, agent]` list of a step's events.
    pub fn events_of(events: &[EventSet]) -> Vec<(&'static str, usize)> {
        events
            .iter()
            .enumerate()
            .flat_map(|(agent, set)| set.iter().map(move |e| (e.name(), agent)))
            .collect()
    }
}

/// Server wall clock in ms since the Unix epoch, with sub-millisecond precision.
pub fn now_ms() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64() * 1000.0)
        .unwrap_or(0.0)
}

/// A server message of `ty` with extra fields from a JSON object.
pub fn frame(ty: &str, fields: Value) -> String {
    let mut m = serde_json::Map::new();
    m.insert("type".into(), json!(ty));
    m.insert("v".into(), json!(VERSION));
    if let Value::Object(f) = fields {
        m.extend(f);
    }
    Value::Object(m).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn code(text: &str) -> &'static str {
        parse_client(text, 4096).expect_err(text).code
    }

    #[test]
    fn good_messages_parse() {
        let a = parse_client(
            r#"{"type":"action","v":1,"seq":3,"action":[0,-1],"client_time":12.5}"#,
            4096,
        );
        assert_eq!(
            a,
            Ok(ClientMsg::Action {
                seq: 3,
                action: Action::North,
                client_time: 12.5
            })
        );
        let i = parse_client(
            r#"{"type":"action","v":1,"seq":4,"action":"interact","client_time":1}"#,
            4096,
        );
        assert!(matches!(
            i,
            Ok(ClientMsg::Action {
                action: Action::Interact,
                ..
            })
        ));
        assert_eq!(
            parse_client(r#"{"type":"start","v":1}"#, 4096),
            Ok(ClientMsg::Start)
        );
        assert_eq!(
            parse_client(r#"{"type":"pong","v":1,"id":7,"server_time":1}"#, 4096),
            Ok(ClientMsg::Pong { id: 7 })
        );
    }

    #[test]
    fn bad_messages_get_codes() {
        let cases = [
            ("not json", "bad_json"),
            ("[1,2]", "bad_message"),
            (r#"{"v":1}"#, "bad_message"),
            (r#"{"type":"start"}"#, "bad_version"),
            (r#"{"type":"start","v":2}"#, "bad_version"),
            (r#"{"type":"jump","v":1}"#, "unknown_type"),
            (
                r#"{"type":"action","v":1,"seq":1,"action":[1,1],"client_time":0}"#,
                "bad_action",
            ),
            (
                r#"{"type":"action","v":1,"seq":1,"action":"dance","client_time":0}"#,
                "bad_action",
            ),
            (
                r#"{"type":"action","v":1,"seq":-1,"action":[0,0],"client_time":0}"#,
                "bad_action",
            ),
            (
                r#"{"type":"action","v":1,"seq":1,"action":[0,0]}"#,
                "bad_action",
            ),
            (r#"{"type":"pong","v":1}"#, "bad_message"),
        ];
        for (text, want) in cases {
            assert_eq!(code(text), want, "{text}");
        }
        let big = format!(r#"{{"type":"ping","v":1,"id":"{}"}}"#, "x".repeat(5000));
        assert_eq!(code(&big), "too_large");
    }

    #[test]
    fn actions_round_trip_through_the_wire_form() {
        for a in Action::ALL {
            assert_eq!(parse_action(&kitchen::action_to_json(a)), Ok(a));
        }
    }
}
