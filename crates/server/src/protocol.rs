//! The websocket wire format (docs/protocol.md): parsing client messages, writing server messages.
//!
//! Only this module knows the JSON shapes. Parsing never panics and never fails the connection: every
//! problem becomes a [`ProtocolError`] with a stable `code`, which the connection sends back as an
//! `error` message while the game goes on.

use kitchen::{Action, EventSet, Layout};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use sessionlog::{EndReason, Num};

/// The protocol version, sent as `"v"` in every message and required in every client message.
pub const VERSION: u64 = 1;

/// A message from the client, validated by [`parse_client`] (which names the field in error).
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

impl ClientMsg {
    /// The `type` of every client message.
    pub const TYPES: [&'static str; 4] = ["action", "ping", "pong", "start"];
}

/// Why a client message was rejected: a stable `code` and a human-readable `message`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ProtocolError {
    /// The stable code.
    pub code: ErrorCode,
    /// What exactly was wrong.
    pub message: String,
}

impl ProtocolError {
    /// An error with this code and message.
    pub fn new(code: ErrorCode, message: impl Into<String>) -> ProtocolError {
        ProtocolError {
            code,
            message: message.into(),
        }
    }

    /// The `error` message for the client.
    pub fn to_frame(&self) -> String {
        ServerMsg::Error(ErrorMsg {
            v: V,
            code: self.code,
            message: self.message.clone(),
        })
        .to_frame()
    }
}

/// Parses one text frame; `max_bytes` is the protocol's size limit.
pub fn parse_client(text: &str, max_bytes: usize) -> Result<ClientMsg, ProtocolError> {
    if text.len() > max_bytes {
        return Err(ProtocolError::new(
            ErrorCode::TooLarge,
            format!(
                "message of {} bytes exceeds the limit of {max_bytes}",
                text.len()
            ),
        ));
    }
    let value: Value = serde_json::from_str(text)
        .map_err(|e| ProtocolError::new(ErrorCode::BadJson, format!("not JSON: {e}")))?;
    let obj = value.as_object().ok_or_else(|| {
        ProtocolError::new(ErrorCode::BadMessage, "a message must be a JSON object")
    })?;
    let ty = obj.get("type").and_then(Value::as_str).ok_or_else(|| {
        ProtocolError::new(ErrorCode::BadMessage, "field `type` (a string) is missing")
    })?;
    match obj.get("v").and_then(Value::as_u64) {
        Some(VERSION) => {}
        other => {
            return Err(ProtocolError::new(
                ErrorCode::BadVersion,
                format!("field `v` must be {VERSION}, got {other:?}"),
            ))
        }
    }
    let field = |name: &str| obj.get(name);
    match ty {
        "action" => {
            let seq = field("seq").and_then(Value::as_u64).ok_or_else(|| {
                ProtocolError::new(ErrorCode::BadAction, "`seq` must be a non-negative integer")
            })?;
            let client_time = field("client_time")
                .and_then(Value::as_f64)
                .ok_or_else(|| {
                    ProtocolError::new(ErrorCode::BadAction, "`client_time` must be a number (ms)")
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
                    ErrorCode::BadMessage,
                    "`pong` needs the integer `id` of the server's ping",
                )
            })?;
            Ok(ClientMsg::Pong { id })
        }
        "start" => Ok(ClientMsg::Start),
        other => Err(ProtocolError::new(
            ErrorCode::UnknownType,
            format!("unknown message type {:?}", truncate(other, 40)),
        )),
    }
}

/// Parses an action with the kitchen's reader, as a protocol error on failure.
fn parse_action(v: &Value) -> Result<Action, ProtocolError> {
    kitchen::action_from_json(v).map_err(|_| {
        ProtocolError::new(
            ErrorCode::BadAction,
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

/// `"v"` in every message: always [`VERSION`]; reading any other value is an error.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct V;

impl Serialize for V {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u64(VERSION)
    }
}

impl<'de> Deserialize<'de> for V {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<V, D::Error> {
        match u64::deserialize(d)? {
            VERSION => Ok(V),
            other => Err(serde::de::Error::custom(format_args!(
                "`v` must be {VERSION}, got {other}"
            ))),
        }
    }
}

/// A message from the server. Every number in it is a [`Num`], so a non-finite one travels as
/// `"inf"`/`"-inf"`/`"nan"` ([`kitchen::number_to_json`]), never as `null`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ServerMsg {
    /// The first message on every connection.
    Welcome(Welcome),
    /// One tick's state.
    State(StateMsg),
    /// The game is over; the socket closes next.
    End(EndMsg),
    /// A client message was ignored, or the connection is refused.
    Error(ErrorMsg),
    /// The server's round-trip probe.
    Ping(PingMsg),
    /// The answer to the client's `ping`.
    Pong(PongMsg),
    /// After a reconnect's `welcome`: the game ticks again.
    Resumed(ResumedMsg),
    /// In a game of several people: another person's connection dropped or came back.
    Partner(PartnerMsg),
}

impl ServerMsg {
    /// The `type` of every server message, in declaration order.
    pub const TYPES: [&'static str; 8] = [
        "welcome", "state", "end", "error", "ping", "pong", "resumed", "partner",
    ];

    /// The JSON text frame.
    pub fn to_frame(&self) -> String {
        // Serializing these types cannot fail: string keys, no maps with non-string keys.
        serde_json::to_string(self).unwrap_or_default()
    }
}

/// The `state` frame of `msg`, the same text as `ServerMsg::State(msg).to_frame()` without moving
/// the state (the game logs it next).
pub fn state_frame(msg: &StateMsg) -> String {
    #[derive(Serialize)]
    struct Tagged<'a> {
        #[serde(rename = "type")]
        ty: &'static str,
        #[serde(flatten)]
        body: &'a StateMsg,
    }
    serde_json::to_string(&Tagged {
        ty: "state",
        body: msg,
    })
    .unwrap_or_default()
}

/// The `state` frame as the tick writes it: the bytes of `ServerMsg::State` (the same keys in the
/// same order as [`StateMsg`]) with the state from a direct writer such as
/// `kitchen::json::view::StateView`, so no JSON value is built per tick.
#[derive(Serialize)]
pub struct StateFrame<'a, S: Serialize> {
    /// Always `"state"`.
    #[serde(rename = "type")]
    pub ty: &'static str,
    /// [`VERSION`].
    pub v: V,
    /// As [`StateMsg::tick`].
    pub tick: u32,
    /// As [`StateMsg::server_time`].
    pub server_time: Num,
    /// The state, `to_dict` form.
    pub state: S,
    /// As [`StateMsg::score`].
    pub score: Num,
    /// As [`StateMsg::steps_left`].
    pub steps_left: u32,
    /// As [`StateMsg::sparse`].
    pub sparse: &'a [Num],
    /// As [`StateMsg::events`].
    pub events: &'a [(&'static str, usize)],
    /// As [`StateMsg::ack_seq`].
    pub ack_seq: Option<u64>,
}

/// The layout as `welcome` sends it: name, size, and the parsed terrain.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayoutMsg {
    /// Layout name.
    pub name: String,
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// One string per row ([`sessionlog::terrain_rows`]: tile characters, digits = start cells).
    pub grid: Vec<String>,
    /// The recipe size: most ingredients a pot takes (`max_num_ingredients`; the pages' "n of 3").
    pub max_ingredients: usize,
}

impl LayoutMsg {
    /// The message form of `layout`.
    pub fn of(layout: &Layout) -> LayoutMsg {
        LayoutMsg {
            name: layout.name.clone(),
            width: layout.width,
            height: layout.height,
            grid: sessionlog::terrain_rows(layout),
            max_ingredients: layout.recipes.max_ingredients,
        }
    }
}

/// [`LayoutMsg`] as a JSON value (the admin's live view embeds it).
pub fn layout_json(layout: &Layout) -> Value {
    serde_json::to_value(LayoutMsg::of(layout)).unwrap_or(Value::Null)
}

/// What each player does this round (a study's teacher sets it), shown by the client.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Roles {
    /// The role of each player, by player index (the client shows its own and its partners').
    pub labels: Vec<String>,
    /// A heading for the round, e.g. "Training game 1 of 3, round 2 of 4".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub title: Option<String>,
    /// What the player is asked to do this round.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub instruction: Option<String>,
}

/// `welcome`: who the connection plays, the layout and where the game is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Welcome {
    /// [`VERSION`].
    pub v: V,
    /// The session token (reconnect with it).
    pub token: String,
    /// The game's id (its log's name).
    pub game_id: String,
    /// The player index this connection controls.
    pub player: usize,
    /// Layout and terrain.
    pub layout: LayoutMsg,
    /// Game length in steps.
    pub horizon: u32,
    /// Tick period.
    pub tick_ms: Num,
    /// Steps taken so far.
    pub tick: u32,
    /// The current state, `to_dict` form.
    pub state: Value,
    /// Team score so far.
    pub score: Num,
    /// Whether the game has started ticking.
    pub started: bool,
    /// The round's roles, or `null`.
    #[serde(default)]
    pub roles: Option<Roles>,
    /// Every player index a person plays (this connection's included), with its connection state.
    #[serde(default)]
    pub people: Vec<Person>,
}

/// A player index played by a person, and whether their connection is open now.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Person {
    /// The player index.
    pub player: usize,
    /// Whether that person's socket is open.
    pub connected: bool,
}

/// `partner`: another person of the game dropped or came back.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartnerMsg {
    /// [`VERSION`].
    pub v: V,
    /// The partner's player index.
    pub player: usize,
    /// Whether their socket is open now.
    pub connected: bool,
    /// When they are away, milliseconds until the game ends without them (0 when connected).
    pub grace_ms: u64,
}

/// `state`: the state after one tick.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateMsg {
    /// [`VERSION`].
    pub v: V,
    /// Steps taken so far (the state is the one after step `tick - 1`).
    pub tick: u32,
    /// Server wall clock (ms since the Unix epoch) when this tick fired.
    pub server_time: Num,
    /// The state, `to_dict` form.
    pub state: Value,
    /// Team score so far (sum of sparse rewards).
    pub score: Num,
    /// Steps until the horizon.
    pub steps_left: u32,
    /// Sparse reward by agent, this step.
    pub sparse: Vec<Num>,
    /// `[event, agent]` pairs that fired this step.
    pub events: Vec<(String, usize)>,
    /// The last action `seq` applied this tick, if one was.
    pub ack_seq: Option<u64>,
}

impl StateMsg {
    /// The `[name, agent]` list of a step's events.
    pub fn events_of(events: &[EventSet]) -> Vec<(String, usize)> {
        events
            .iter()
            .enumerate()
            .flat_map(|(agent, set)| set.iter().map(move |e| (e.name().to_string(), agent)))
            .collect()
    }
}

/// `end`: how the game ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndMsg {
    /// [`VERSION`].
    pub v: V,
    /// Why it ended.
    pub reason: EndReason,
    /// Team score.
    pub score: Num,
    /// Steps played.
    pub steps: u32,
    /// The player indices whose person stayed away past the grace (empty unless someone left).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub left: Vec<usize>,
}

/// `error`: a stable code and what exactly was wrong.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ErrorMsg {
    /// [`VERSION`].
    pub v: V,
    /// The error's code.
    pub code: ErrorCode,
    /// Human-readable detail.
    pub message: String,
}

/// `ping` from the server: answer with `pong` and the same `id`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PingMsg {
    /// [`VERSION`].
    pub v: V,
    /// Echo it in the `pong`.
    pub id: u64,
    /// Server wall clock, ms.
    pub server_time: Num,
}

/// `pong` from the server: the client's `id` and `client_time` echoed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PongMsg {
    /// [`VERSION`].
    pub v: V,
    /// The client's `id`, echoed (any JSON).
    pub id: Value,
    /// The client's `client_time`, echoed (any JSON).
    pub client_time: Value,
    /// Server wall clock, ms.
    pub server_time: Num,
}

/// `resumed`: the game ticks again.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResumedMsg {
    /// [`VERSION`].
    pub v: V,
    /// Why.
    pub reason: ResumeReason,
}

/// Why a paused game resumed.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ResumeReason {
    /// The player's connection came back.
    Reconnected,
}

/// The code of an `error` message (docs/protocol.md lists them all; a test checks it).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorCode {
    /// Not JSON.
    BadJson,
    /// Not an object, no `type`, a `pong` without `id`.
    BadMessage,
    /// `v` missing or not [`VERSION`].
    BadVersion,
    /// A `type` the server does not know.
    UnknownType,
    /// Over the message size limit.
    TooLarge,
    /// A bad `action`, `seq` or `client_time`.
    BadAction,
    /// `seq` not above the previous one.
    BadSeq,
    /// A binary frame.
    Binary,
    /// The token names no session.
    BadToken,
    /// No room for another game.
    ServerFull,
    /// The game could not be created.
    ServerError,
}

impl ErrorCode {
    /// Every code, in declaration order.
    pub const ALL: [ErrorCode; 11] = [
        ErrorCode::BadJson,
        ErrorCode::BadMessage,
        ErrorCode::BadVersion,
        ErrorCode::UnknownType,
        ErrorCode::TooLarge,
        ErrorCode::BadAction,
        ErrorCode::BadSeq,
        ErrorCode::Binary,
        ErrorCode::BadToken,
        ErrorCode::ServerFull,
        ErrorCode::ServerError,
    ];

    /// The wire spelling, e.g. `"bad_json"`.
    pub fn as_str(self) -> &'static str {
        match self {
            ErrorCode::BadJson => "bad_json",
            ErrorCode::BadMessage => "bad_message",
            ErrorCode::BadVersion => "bad_version",
            ErrorCode::UnknownType => "unknown_type",
            ErrorCode::TooLarge => "too_large",
            ErrorCode::BadAction => "bad_action",
            ErrorCode::BadSeq => "bad_seq",
            ErrorCode::Binary => "binary",
            ErrorCode::BadToken => "bad_token",
            ErrorCode::ServerFull => "server_full",
            ErrorCode::ServerError => "server_error",
        }
    }
}

impl std::fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Server wall clock in ms since the Unix epoch, with sub-millisecond precision.
pub fn now_ms() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64() * 1000.0)
        .unwrap_or(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_written_state_frame_has_the_bytes_of_the_typed_state_message() {
        let layout = layouts::parse_builtin("cramped_room").unwrap().unwrap();
        let k = kitchen::Kitchen::new(layout).unwrap();
        let mut state = k.start_state();
        let mut info = kitchen::StepInfo::default();
        // Random keys for long enough that held objects, soups in pots and events appear.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut seen_events = false;
        for t in 0..2000u32 {
            let joint: Vec<Action> = (0..k.num_players())
                .map(|_| Action::ALL[rng.gen_range(0..6)])
                .collect();
            k.step(&mut state, &joint, &mut info);
            let n = joint.len();
            let sparse: Vec<Num> = info.sparse[..n].iter().copied().map(Num).collect();
            let events = StateMsg::events_of(&info.events[..n]);
            seen_events |= !events.is_empty();
            let borrowed: Vec<(&'static str, usize)> = info.events[..n]
                .iter()
                .enumerate()
                .flat_map(|(a, set)| set.iter().map(move |e| (e.name(), a)))
                .collect();
            let (score, ack) = match t % 3 {
                0 => (f64::INFINITY, None),
                1 => (20.5, Some(u64::from(t))),
                _ => (40.0, Some(0)),
            };
            let msg = StateMsg {
                v: V,
                tick: state.timestep,
                server_time: Num(1.5e12 + f64::from(t) * 0.25),
                state: k.state_to_json(&state),
                score: Num(score),
                steps_left: 2000 - state.timestep,
                sparse: sparse.clone(),
                events,
                ack_seq: ack,
            };
            let frame = StateFrame {
                ty: "state",
                v: V,
                tick: msg.tick,
                server_time: msg.server_time,
                state: k.state_view(&state),
                score: msg.score,
                steps_left: msg.steps_left,
                sparse: &sparse,
                events: &borrowed,
                ack_seq: ack,
            };
            assert_eq!(
                serde_json::to_string(&frame).unwrap(),
                state_frame(&msg),
                "step {t}"
            );
        }
        assert!(
            seen_events,
            "the game fired no event, so events were not compared"
        );
    }

    fn code(text: &str) -> &'static str {
        parse_client(text, 4096).expect_err(text).code.as_str()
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
