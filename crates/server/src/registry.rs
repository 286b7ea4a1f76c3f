//! Sessions: the token that identifies a player across reconnects, and the game it is playing.
//!
//! A session is created by `POST /api/session` and lives on after its socket drops, which is what makes
//! reconnection work. Which game a session plays is not decided here but by a [`GameSource`]: the
//! default plays one game from the config; a study flow would implement `GameSource` to walk a
//! participant through tutorial, training rounds and evaluation, or call [`Registry::assign`] itself.

use crate::game::{spawn_game, Ending, GameEnv, GameHandle, SpawnError, Status};
use crate::spec::GameSpec;
use serde_json::json;
use std::collections::HashMap;
use std::sync::atomic::Ordering::Relaxed;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::Mutex as AsyncMutex;

/// A player's session.
#[derive(Clone)]
pub struct Session {
    /// The opaque token (32 hex digits).
    pub token: String,
    /// Participant label given at creation, if any (copied into game logs' `meta`).
    pub participant: Option<String>,
    /// Server wall clock (ms) at creation.
    pub created_ms: f64,
    /// The game being played, or the last one played.
    pub game: Option<GameHandle>,
    /// The player index this session plays in `game`.
    pub player: usize,
    /// Ids of every game this session has played, oldest first.
    pub history: Vec<String>,
    /// Made by the server for a study participant: outside the pool anonymous sessions share.
    pub reserved: bool,
    last_active: Instant,
}

/// Decides which game a session plays when it connects without a running game.
pub trait GameSource: Send + Sync + 'static {
    /// The next game for `session`, or `None` when it has nothing more to play.
    fn next_game(&self, session: &Session) -> Option<GameSpec>;
}

/// The default source: every session plays one game of this spec.
pub struct OneGame(pub GameSpec);

impl GameSource for OneGame {
    fn next_game(&self, session: &Session) -> Option<GameSpec> {
        if !session.history.is_empty() {
            return None;
        }
        let mut spec = self.0.clone();
        if let Some(p) = &session.participant {
            spec.meta.insert("participant".into(), json!(p));
        }
        Some(spec)
    }
}

/// Why a session or game could not be had.
#[derive(Debug, thiserror::Error)]
pub enum RegistryError {
    /// No session has this token.
    #[error("unknown session token")]
    BadToken,
    /// Too many games or sessions at once.
    #[error("the server is full ({0} games running)")]
    Full(usize),
    /// The game could not be started.
    #[error(transparent)]
    Spawn(#[from] SpawnError),
}

/// All sessions of a server.
///
/// The map is behind a plain mutex held only for lookups; each session has its own async mutex, held
/// while its next game is being built, so two sockets racing with one token cannot start two games and
/// a slow robot build holds up nobody else.
///
/// Anonymous sessions (`POST /api/session`) and their games come from a pool of their own, so
/// strangers who fill it never take a study participant's place: at most `max_games × 4`
/// anonymous sessions, and at most [`Registry::set_open_games`] of their games at once.
pub struct Registry {
    sessions: Mutex<HashMap<String, Arc<AsyncMutex<Session>>>>,
    env: GameEnv,
    max_games: usize,
    open_games_cap: std::sync::atomic::AtomicUsize,
    open_games: Arc<std::sync::atomic::AtomicUsize>,
    session_ttl: std::sync::atomic::AtomicU64,
    /// A plain game of several people that has free seats: the next session to connect takes one.
    /// Held across the spawn, so two sessions arriving together cannot each open a table.
    table: AsyncMutex<Option<Table>>,
}

/// A game of several people still waiting for some of them: its handle and the free player indices.
struct Table {
    game: GameHandle,
    free: std::collections::VecDeque<usize>,
}

/// How long a session whose game is over is kept after its last activity (its player may still
/// reconnect to be told how the game ended).
const SESSION_TTL: Duration = Duration::from_secs(15 * 60);

impl Registry {
    /// An empty registry whose games use `env`, allowing `max_games` at once.
    pub fn new(env: GameEnv, max_games: usize) -> Registry {
        Registry {
            sessions: Mutex::new(HashMap::new()),
            env,
            max_games,
            open_games_cap: std::sync::atomic::AtomicUsize::new(max_games),
            open_games: Arc::new(std::sync::atomic::AtomicUsize::new(0)),
            session_ttl: std::sync::atomic::AtomicU64::new(60_000),
            table: AsyncMutex::new(None),
        }
    }

    /// Most games of anonymous sessions at once (default: `max_games`; a study server lowers it).
    pub fn set_open_games(&self, cap: usize) {
        self.open_games_cap.store(cap, Relaxed);
    }

    /// How long a session that never played is kept (`net.session_ttl_ms`).
    pub fn set_session_ttl(&self, ttl: Duration) {
        self.session_ttl.store(ttl.as_millis() as u64, Relaxed);
    }

    /// Anonymous sessions' games running now.
    pub fn open_games(&self) -> usize {
        self.open_games.load(Relaxed)
    }

    /// The environment games are spawned in.
    pub fn env(&self) -> &GameEnv {
        &self.env
    }

    fn map(&self) -> std::sync::MutexGuard<'_, HashMap<String, Arc<AsyncMutex<Session>>>> {
        self.sessions.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn slot(&self, token: &str) -> Result<Arc<AsyncMutex<Session>>, RegistryError> {
        self.map()
            .get(token)
            .cloned()
            .ok_or(RegistryError::BadToken)
    }

    /// Games spawned and not yet ended.
    pub fn active_games(&self) -> usize {
        let m = &self.env.metrics;
        let started = m.games_started.load(Relaxed);
        let ended = m.games_ended.load(Relaxed);
        started.saturating_sub(ended) as usize
    }

    /// Creates an anonymous session (from the open pool) and returns its token.
    pub fn create_session(&self, participant: Option<String>) -> Result<String, RegistryError> {
        self.new_session(participant, false)
    }

    /// Creates a session outside the open pool (a study participant's) and returns its token.
    pub fn create_reserved_session(&self, participant: String) -> Result<String, RegistryError> {
        self.new_session(Some(participant), true)
    }

    fn new_session(
        &self,
        participant: Option<String>,
        reserved: bool,
    ) -> Result<String, RegistryError> {
        let mut map = self.map();
        // Sessions cost little, but unbounded creation would be a memory leak on request.
        let open = map
            .values()
            .filter(|s| s.try_lock().map_or(true, |s| !s.reserved))
            .count();
        if !reserved && open >= self.max_games.saturating_mul(4).max(64) {
            return Err(RegistryError::Full(self.active_games()));
        }
        let token = format!("{:032x}", rand::random::<u128>());
        let session = Session {
            token: token.clone(),
            participant,
            created_ms: crate::protocol::now_ms(),
            game: None,
            player: 0,
            history: Vec::new(),
            reserved,
            last_active: Instant::now(),
        };
        map.insert(token.clone(), Arc::new(AsyncMutex::new(session)));
        Ok(token)
    }

    /// A copy of the session with this token.
    pub async fn session(&self, token: &str) -> Option<Session> {
        let slot = self.slot(token).ok()?;
        let s = slot.lock().await;
        Some(s.clone())
    }

    /// Starts `spec` as the session's current game, playing its first person's index (the study
    /// layer's entry point).
    pub async fn assign(&self, token: &str, spec: GameSpec) -> Result<GameHandle, RegistryError> {
        let slot = self.slot(token)?;
        let mut session = slot.lock().await;
        self.assign_locked(&mut session, spec).await
    }

    /// Starts `spec` as the current game of several sessions: `tokens[i]` plays `spec.humans[i]`.
    pub async fn assign_group(
        &self,
        tokens: &[String],
        spec: GameSpec,
    ) -> Result<GameHandle, RegistryError> {
        if tokens.len() != spec.humans.len() {
            return Err(RegistryError::Spawn(SpawnError::Spec(
                crate::spec::SpecError::Human(format!(
                    "{} sessions for a game of {} people",
                    tokens.len(),
                    spec.humans.len()
                )),
            )));
        }
        let slots = tokens
            .iter()
            .map(|t| self.slot(t))
            .collect::<Result<Vec<_>, _>>()?;
        let seats = spec.humans.clone();
        let mut first = slots[0].lock().await;
        let handle = self.assign_locked(&mut first, spec).await?;
        drop(first);
        for (slot, &player) in slots.iter().zip(&seats).skip(1) {
            let mut s = slot.lock().await;
            Self::seat(&mut s, &handle, player);
        }
        Ok(handle)
    }

    /// Puts a session at `player` of `game`.
    fn seat(session: &mut Session, game: &GameHandle, player: usize) {
        session.history.push(game.id.clone());
        session.game = Some(game.clone());
        session.player = player;
        session.last_active = Instant::now();
    }

    /// Seats the session at a free place of the open plain game of several people, if there is one
    /// still waiting to start; otherwise starts `spec` and opens its other places.
    async fn join_table(
        &self,
        session: &mut Session,
        spec: GameSpec,
    ) -> Result<GameHandle, RegistryError> {
        let mut table = self.table.lock().await;
        if let Some(t) = table.as_mut() {
            if t.game.status() == Status::Waiting {
                if let Some(player) = t.free.pop_front() {
                    let game = t.game.clone();
                    if t.free.is_empty() {
                        *table = None;
                    }
                    Self::seat(session, &game, player);
                    return Ok(game);
                }
            }
            *table = None;
        }
        let free = spec.humans[1..].iter().copied().collect();
        let game = self.assign_locked(session, spec).await?;
        *table = Some(Table {
            game: game.clone(),
            free,
        });
        Ok(game)
    }

    async fn assign_locked(
        &self,
        session: &mut Session,
        spec: GameSpec,
    ) -> Result<GameHandle, RegistryError> {
        if self.active_games() >= self.max_games {
            return Err(RegistryError::Full(self.active_games()));
        }
        if !session.reserved && self.open_games() >= self.open_games_cap.load(Relaxed) {
            return Err(RegistryError::Full(self.active_games()));
        }
        let player = spec.humans.first().copied().unwrap_or(0);
        let handle = spawn_game(spec, &self.env).await?;
        if !session.reserved {
            self.open_games.fetch_add(1, Relaxed);
            let (count, game) = (Arc::clone(&self.open_games), handle.clone());
            tokio::spawn(async move {
                game.ended().await;
                count.fetch_sub(1, Relaxed);
            });
        }
        Self::seat(session, &handle, player);
        Ok(handle)
    }

    /// The game a connecting session should join and the player index it plays there: its running
    /// game, else the next one from `source` (a spec of several people seats sessions in turn at one
    /// game). `Ok(Err(ending))` when the session has nothing more to play (with its last game's
    /// ending as that session's person sees it, if any).
    pub async fn game_for(
        &self,
        token: &str,
        source: &dyn GameSource,
    ) -> Result<Result<(GameHandle, usize), Option<Ending>>, RegistryError> {
        let slot = self.slot(token)?;
        let mut session = slot.lock().await;
        session.last_active = Instant::now();
        let last = match session.game.as_ref().map(|g| (g, g.status())) {
            Some((_, Status::Ended(e))) => Some(e.for_player(session.player)),
            Some((g, _)) => return Ok(Ok((g.clone(), session.player))),
            None => None,
        };
        let game = match source.next_game(&session) {
            Some(spec) if spec.humans.len() > 1 => self.join_table(&mut session, spec).await?,
            Some(spec) => self.assign_locked(&mut session, spec).await?,
            None => return Ok(Err(last)),
        };
        Ok(Ok((game, session.player)))
    }

    /// Every game that has not ended.
    pub fn running_games(&self) -> Vec<GameHandle> {
        let slots: Vec<_> = self.map().values().cloned().collect();
        slots
            .iter()
            .filter_map(|s| s.try_lock().ok().and_then(|s| s.game.clone()))
            .filter(|g| !matches!(g.status(), Status::Ended(_)))
            .collect()
    }

    /// Forgets idle sessions: one that never played after `net.session_ttl_ms`, one whose game is
    /// over after 15 minutes. Sessions with a running game stay.
    pub fn prune(&self) {
        let unused_ttl = Duration::from_millis(self.session_ttl.load(Relaxed));
        self.map().retain(|_, slot| {
            let Ok(s) = slot.try_lock() else {
                return true; // busy right now, so not idle
            };
            let running = s
                .game
                .as_ref()
                .is_some_and(|g| !matches!(g.status(), Status::Ended(_)));
            let ttl = if s.history.is_empty() {
                unused_ttl
            } else {
                SESSION_TTL
            };
            running || s.last_active.elapsed() < ttl
        });
    }

    /// Waits until every game has ended (after shutdown was signalled).
    pub async fn wait_all(&self) {
        loop {
            let games = self.running_games();
            if games.is_empty() && self.active_games() == 0 {
                return;
            }
            for g in &games {
                g.ended().await;
            }
            if games.is_empty() {
                // A game is being spawned or its session is locked; look again shortly.
                tokio::time::sleep(Duration::from_millis(10)).await;
            }
        }
    }
}
