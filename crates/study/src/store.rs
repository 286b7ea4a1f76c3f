//! The study's data directory: one directory per participant, durable records, and the assignment log.
//! This is the one place its layout is written down; [`crate::Service`] owns every file in it.
//!
//! ```text
//! <data>/study.lock                       held (flock) while a store is open: one writer per data dir
//! <data>/assignments.jsonl                append-only, one Assignment per line, fsynced: the truth
//! <data>/participants/<id>/study.json     the participant's StudyRecord, replaced atomically
//! <data>/participants/<id>/access.key     the browser secret (crate::secrets); never listed or served
//! <data>/participants/<id>/resume.key     the researcher's outstanding resume link: token and expiry
//!                                         (crate::secrets), deleted when used; never listed or served
//! <data>/participants/<id>/<slot>.<attempt>.jsonl   the game's session log: a hard link to (or,
//!                                         when linking fails, a copy of) games/<game_id>.jsonl
//! <data>/participants/<id>/lobby.jsonl    the waiting room's events about them (crate::lobby)
//! <data>/participants/<id>/.study.json.tmpN, .access.key.tmp, .resume.key.tmp   temp files of
//!                                         unfinished saves,
//!                                         removed when the store opens
//! <data>/device-refusals.jsonl            the device check's refusals (crate::refusals), capped
//! <data>/full-refusals.jsonl              the recruits a full study turned away (crate::full)
//! <data>/games/<game_id>.jsonl            every game's log, written by the server's game task
//!                                         (the only files here the study does not write)
//! ```
//!
//! Whoever reads a data directory asks this module, not the paths: [`read_records`] (every
//! participant's record, for the export and the results), [`game_logs`] (every participant's game
//! logs, for `coach train-bc` and `coach export --to human-trials-csv`), [`data_files`] (what the
//! admin's download holds), [`participant_dir`], and the refusal logs ([`record_refusal`],
//! [`read_refusals`], [`record_full_refusal`], [`read_full_refusals`]).
//!
//! Single-writer design: one process owns a data directory (the advisory lock refuses a second
//! server and is released by the OS if the process dies). Inside the process, assignment is
//! serialised by a mutex around (read counts, pick, append + fsync, update counts), so many
//! participants arriving at once still get balanced, unique conditions; the server may share one
//! store between tasks (`Arc<StudyStore>`). The server keeps one [`Journey`] per participant behind
//! its own lock and calls [`StudyStore::save`] after every change; records are written to a temp
//! file, fsynced and renamed, so a crash leaves the old or the new record, never half of one.
//!
//! A crash between appending an assignment and saving the record is harmless: the assignment log
//! wins, and [`StudyStore::assign`] hands the participant the logged condition when they return.

use crate::assign::Assigner;
use crate::config::StudyConfig;
use crate::full::{FullRefusal, FULL_FILE};
use crate::journey::{Journey, JourneyError};
use crate::lobby::LOBBY_LOG;
use crate::participant::{Entry, ParticipantId};
use crate::record::{Assignment, Millis, StudyRecord};
use crate::refusals::{Refusal, RefusalError, RefusalLine, MAX_FILE, REFUSALS_FILE};
use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

/// Why the store cannot do what was asked.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// A file or directory could not be read or written.
    #[error("{}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// Another process holds the data directory.
    #[error("{}: another coach server holds this data directory (one writer per study)", .0.display())]
    Locked(PathBuf),
    /// A stored record that does not parse.
    #[error("{}: {reason}", path.display())]
    Record {
        /// The record file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// A bad line of the assignment log.
    #[error("{}:{line}: {reason}", path.display())]
    Assignments {
        /// The log.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// Why.
        reason: String,
    },
    /// Every condition has reached `study.target_per_condition`.
    #[error("this study is full: every condition has its {0} participants")]
    Full(u32),
    /// The journey refused (e.g. a record of another study).
    #[error(transparent)]
    Journey(#[from] JourneyError),
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> StoreError + '_ {
    move |source| StoreError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// What the assignment mutex guards.
struct Assignments {
    counts: Vec<u32>,
    by_participant: HashMap<ParticipantId, Assignment>,
    file: File,
}

/// A study's data directory, open for writing.
pub struct StudyStore {
    root: PathBuf,
    config: Arc<StudyConfig>,
    assigner: Assigner,
    assignments: Mutex<Assignments>,
    entering: Mutex<()>,
    temp_counter: AtomicU64,
    _lock: File,
}

impl std::fmt::Debug for StudyStore {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StudyStore")
            .field("root", &self.root)
            .finish_non_exhaustive()
    }
}

impl StudyStore {
    /// Opens (creating if needed) the data directory `root` for the study `config`: takes the lock,
    /// reads the assignment log (dropping a cut-off last line) and checks it names only known conditions.
    pub fn open(
        root: impl Into<PathBuf>,
        config: Arc<StudyConfig>,
    ) -> Result<StudyStore, StoreError> {
        let root = root.into();
        let participants = root.join("participants");
        std::fs::create_dir_all(&participants).map_err(io(&participants))?;
        let lock_path = root.join("study.lock");
        let lock = OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock_path)
            .map_err(io(&lock_path))?;
        lock_exclusive(&lock, &lock_path)?;
        // Temp files of saves that never finished (a crash or a full disk): the renamed-to files
        // are intact, so the leftovers are debris. Only this process writes here now (the lock).
        remove_temp_files(&participants);
        let log_path = root.join("assignments.jsonl");
        let (counts, by_participant) = read_assignments(&log_path, &config)?;
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&log_path)
            .map_err(io(&log_path))?;
        let assigner = Assigner::new(config.condition_names(), config.study.seed);
        Ok(StudyStore {
            root,
            config,
            assigner,
            assignments: Mutex::new(Assignments {
                counts,
                by_participant,
                file,
            }),
            entering: Mutex::new(()),
            temp_counter: AtomicU64::new(0),
            _lock: lock,
        })
    }

    /// The data directory.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The study file the store serves.
    pub fn config(&self) -> &Arc<StudyConfig> {
        &self.config
    }

    /// The participant's directory (their record and their games' logs).
    pub fn participant_dir(&self, id: &ParticipantId) -> PathBuf {
        participant_dir(&self.root, id)
    }

    /// Where the server writes the log of game `log` (a [`crate::GameRequest::log`]).
    pub fn log_path(&self, id: &ParticipantId, log: &str) -> PathBuf {
        self.participant_dir(id).join(log)
    }

    /// The participant's journey, if they have been here before.
    pub fn load(&self, id: &ParticipantId) -> Result<Option<Journey>, StoreError> {
        let path = self.participant_dir(id).join("study.json");
        let Some(text) = crate::append::read_text(&path).map_err(io(&path))? else {
            return Ok(None);
        };
        let record: StudyRecord = serde_json::from_str(&text).map_err(|e| StoreError::Record {
            path: path.clone(),
            reason: e.to_string(),
        })?;
        Ok(Some(Journey::resume(Arc::clone(&self.config), record)?))
    }

    /// The arriving participant's journey: resumed if they have a record, else new (and saved).
    pub fn enter(&self, entry: &Entry, at: Millis) -> Result<Journey, StoreError> {
        let _guard = lock(&self.entering);
        if let Some(j) = self.load(&entry.participant)? {
            return Ok(j);
        }
        let j = Journey::new(Arc::clone(&self.config), entry, at);
        self.save(&j)?;
        Ok(j)
    }

    /// Writes the journey's record atomically (temp file, fsync, rename, fsync of the directory).
    pub fn save(&self, journey: &Journey) -> Result<(), StoreError> {
        let record = journey.record();
        let dir = self.participant_dir(&record.participant);
        std::fs::create_dir_all(&dir).map_err(io(&dir))?;
        let n = self.temp_counter.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".study.json.tmp{n}"));
        let text = serde_json::to_string_pretty(record).map_err(|e| StoreError::Record {
            path: tmp.clone(),
            reason: e.to_string(),
        })?;
        let written = (|| {
            let mut f = File::create(&tmp)?;
            f.write_all(text.as_bytes())?;
            f.write_all(b"\n")?;
            f.sync_all()
        })();
        if let Err(e) = written {
            // A full disk: the old record stays, and so must nothing else.
            let _ = std::fs::remove_file(&tmp);
            return Err(io(&tmp)(e));
        }
        let path = dir.join("study.json");
        if let Err(e) = std::fs::rename(&tmp, &path) {
            let _ = std::fs::remove_file(&tmp);
            return Err(io(&path)(e));
        }
        sync_dir(&dir)
    }

    /// The participant's condition: the one already logged for them, or a new balanced pick that is
    /// appended (and fsynced) to the assignment log before it is given. The journey is updated and saved.
    pub fn assign(&self, journey: &mut Journey, at: Millis) -> Result<Assignment, StoreError> {
        let id = journey.record().participant.clone();
        let assignment = {
            let mut a = lock(&self.assignments);
            match a.by_participant.get(&id) {
                Some(existing) => existing.clone(),
                None => {
                    let sequence = a.by_participant.len() as u64;
                    let target = self.config.study.target_per_condition;
                    let pick = self
                        .assigner
                        .pick_toward(&a.counts, sequence, target)
                        .ok_or(StoreError::Full(target.unwrap_or(0)))?;
                    let assignment = Assignment {
                        participant: id.clone(),
                        condition: self.config.conditions[pick.index].name.clone(),
                        index: pick.index,
                        reason: pick.reason,
                        counts: a.counts.clone(),
                        sequence,
                        at,
                    };
                    let path = self.root.join("assignments.jsonl");
                    let mut line =
                        serde_json::to_string(&assignment).map_err(|e| StoreError::Record {
                            path: path.clone(),
                            reason: e.to_string(),
                        })?;
                    line.push('\n');
                    a.file.write_all(line.as_bytes()).map_err(io(&path))?;
                    a.file.sync_data().map_err(io(&path))?;
                    a.counts[pick.index] += 1;
                    a.by_participant.insert(id, assignment.clone());
                    assignment
                }
            }
        };
        journey.assign(assignment.clone())?;
        self.save(journey)?;
        Ok(assignment)
    }

    /// Whether every condition has reached `study.target_per_condition` (never without one).
    pub fn is_full(&self) -> bool {
        let target = self.config.study.target_per_condition;
        self.assigner.full(&lock(&self.assignments).counts, target)
    }

    /// Participants per condition so far (study-file order).
    pub fn counts(&self) -> Vec<u32> {
        lock(&self.assignments).counts.clone()
    }

    /// Every assignment so far, in log order.
    pub fn assignments(&self) -> Vec<Assignment> {
        let mut all: Vec<Assignment> = lock(&self.assignments)
            .by_participant
            .values()
            .cloned()
            .collect();
        all.sort_by_key(|a| a.sequence);
        all
    }

    /// Every participant with a directory, sorted.
    pub fn participants(&self) -> Result<Vec<ParticipantId>, StoreError> {
        list_participants(&self.root)
    }
}

/// The directory of participant `id` in data directory `root`.
pub fn participant_dir(root: &Path, id: &ParticipantId) -> PathBuf {
    root.join("participants").join(id.as_str())
}

/// A participant's record as read from their directory: the record, or why it could not be read
/// or parsed.
pub type RecordRead = (ParticipantId, Result<StudyRecord, String>);

/// Every participant's record in data directory `root`, by id; a participant directory with no
/// record yet is left out.
pub fn read_records(root: &Path) -> Result<Vec<RecordRead>, StoreError> {
    let mut out = Vec::new();
    for id in list_participants(root)? {
        let path = participant_dir(root, &id).join("study.json");
        let record = match crate::append::read_text(&path) {
            Ok(Some(text)) => serde_json::from_str::<StudyRecord>(&text).map_err(|e| e.to_string()),
            Ok(None) => continue,
            Err(e) => Err(e.to_string()),
        };
        out.push((id, record));
    }
    Ok(out)
}

/// A game's session log in a participant's directory.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GameLog {
    /// Whose directory it is in (a game several people played is in each of theirs).
    pub participant: ParticipantId,
    /// The log file.
    pub path: PathBuf,
}

/// Every game log of data directory `root` (`participants/<id>/*.jsonl` but the waiting room's
/// `lobby.jsonl`), by participant id and then by file name; `None` when `root` has no
/// `participants/` (it is no study's data directory).
pub fn game_logs(root: &Path) -> Result<Option<Vec<GameLog>>, StoreError> {
    if !root.join("participants").is_dir() {
        return Ok(None);
    }
    let mut out = Vec::new();
    for id in list_participants(root)? {
        let dir = participant_dir(root, &id);
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .map_err(io(&dir))?
            .filter_map(|e| e.ok())
            .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
            .filter_map(|e| e.file_name().into_string().ok())
            .filter(|n| n.ends_with(".jsonl") && n != LOBBY_LOG)
            .collect();
        names.sort();
        out.extend(names.into_iter().map(|n| GameLog {
            participant: id.clone(),
            path: dir.join(n),
        }));
    }
    Ok(Some(out))
}

/// The participant whose directory holds the file `path` (`…/participants/<id>/<file>`), if any.
pub fn participant_of(path: &Path) -> Option<ParticipantId> {
    let dir = path.parent()?;
    if dir.parent()?.file_name()? != "participants" {
        return None;
    }
    ParticipantId::new(dir.file_name()?.to_str()?).ok()
}

/// The files an admin may download from a participant's directory: the record and the logs.
pub(crate) fn listed_files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| !n.starts_with('.') && (n == "study.json" || n.ends_with(".jsonl")))
        .collect();
    names.sort();
    names
}

/// A file of the admin's data download.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DataFile {
    /// Its path relative to the data directory (`participants/p1/study.json`).
    pub rel: String,
    /// Its path on disk.
    pub path: PathBuf,
    /// The participant whose directory holds it (none for the study-wide logs).
    pub participant: Option<ParticipantId>,
}

/// Every file of data directory `root`'s download: `assignments.jsonl`, `device-refusals.jsonl`
/// and each participant's listed files (their record and logs), in that order.
pub fn data_files(root: &Path) -> Result<Vec<DataFile>, StoreError> {
    let mut out = Vec::new();
    for name in ["assignments.jsonl", REFUSALS_FILE] {
        let path = root.join(name);
        if path.is_file() {
            out.push(DataFile {
                rel: name.to_string(),
                path,
                participant: None,
            });
        }
    }
    for id in list_participants(root)? {
        let dir = participant_dir(root, &id);
        for name in listed_files(&dir) {
            out.push(DataFile {
                rel: format!("participants/{id}/{name}"),
                path: dir.join(&name),
                participant: Some(id.clone()),
            });
        }
    }
    Ok(out)
}

/// Appends `refusal`, received at `at`, to the refusals file of data directory `root`, unless the
/// file has reached [`MAX_FILE`]. Returns the bytes written (the line and its newline).
pub fn record_refusal(root: &Path, refusal: &Refusal, at: Millis) -> Result<u64, RefusalError> {
    let text = refusal.line(at)?;
    let path = root.join(REFUSALS_FILE);
    let size = match std::fs::metadata(&path) {
        Ok(m) => m.len(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => 0,
        Err(source) => return Err(RefusalError::Io { path, source }),
    };
    let bytes = text.len() as u64 + 1;
    if size + bytes > MAX_FILE {
        return Err(RefusalError::Full(format!(
            "{REFUSALS_FILE} has reached its cap of {MAX_FILE} bytes"
        )));
    }
    crate::append::append_line(&path, &text, false).map_err(|source| RefusalError::Io {
        path: path.clone(),
        source,
    })?;
    Ok(bytes)
}

/// Every refusal recorded in data directory `root` (none when the file does not exist yet);
/// an unreadable line is an error naming its line number.
pub fn read_refusals(root: &Path) -> Result<Vec<RefusalLine>, String> {
    crate::append::read_lines(&root.join(REFUSALS_FILE))
}

/// Appends one full-study refusal to `full-refusals.jsonl` in data directory `root`.
pub fn record_full_refusal(root: &Path, refusal: &FullRefusal) -> std::io::Result<()> {
    let line = serde_json::to_string(refusal).map_err(std::io::Error::other)?;
    crate::append::append_line(&root.join(FULL_FILE), &line, false)
}

/// Every full-study refusal of data directory `root`, oldest first (none when there is no file).
pub fn read_full_refusals(root: &Path) -> Result<Vec<FullRefusal>, String> {
    crate::append::read_lines(&root.join(FULL_FILE))
}

/// The participants under `<root>/participants`, sorted (directories whose name is not a valid id
/// are not participants and are skipped).
pub(crate) fn list_participants(root: &Path) -> Result<Vec<ParticipantId>, StoreError> {
    let dir = root.join("participants");
    let mut ids: Vec<ParticipantId> = std::fs::read_dir(&dir)
        .map_err(io(&dir))?
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir())
        .filter_map(|e| ParticipantId::new(e.file_name().to_str()?).ok())
        .collect();
    ids.sort();
    Ok(ids)
}

/// Removes `.study.json.tmp*`, `.access.key.tmp` and `.resume.key.tmp` from every participant
/// directory.
fn remove_temp_files(participants: &Path) {
    let Ok(dirs) = std::fs::read_dir(participants) else {
        return;
    };
    for dir in dirs.flatten() {
        let Ok(files) = std::fs::read_dir(dir.path()) else {
            continue;
        };
        for f in files.flatten() {
            let name = f.file_name();
            let name = name.to_string_lossy();
            if name.starts_with(".study.json.tmp")
                || name == ".access.key.tmp"
                || name == ".resume.key.tmp"
            {
                let _ = std::fs::remove_file(f.path());
            }
        }
    }
}

/// A poisoned mutex still guards consistent data here (every critical section either completes its
/// writes or returns before changing anything), so recover the guard rather than panic.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// Reads the assignment log; a cut-off last line (a crash mid-append) is cut from the file.
fn read_assignments(
    path: &Path,
    config: &StudyConfig,
) -> Result<(Vec<u32>, HashMap<ParticipantId, Assignment>), StoreError> {
    let mut counts = vec![0u32; config.conditions.len()];
    let mut by_participant = HashMap::new();
    let mut text = String::new();
    match File::open(path) {
        Ok(mut f) => {
            f.read_to_string(&mut text).map_err(io(path))?;
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((counts, by_participant)),
        Err(e) => return Err(io(path)(e)),
    }
    if !text.is_empty() && !text.ends_with('\n') {
        let keep = text.rfind('\n').map_or(0, |i| i + 1);
        text.truncate(keep);
        let f = OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(io(path))?;
        f.set_len(keep as u64).map_err(io(path))?;
        f.sync_all().map_err(io(path))?;
    }
    let bad = |line: usize, reason: String| StoreError::Assignments {
        path: path.to_path_buf(),
        line,
        reason,
    };
    for (i, l) in text.lines().enumerate() {
        if l.trim().is_empty() {
            continue;
        }
        let a: Assignment = serde_json::from_str(l).map_err(|e| bad(i + 1, e.to_string()))?;
        match config.condition(&a.condition) {
            Some((idx, _)) if idx == a.index => counts[idx] += 1,
            _ => {
                return Err(bad(
                    i + 1,
                    format!("condition {:?} (index {}) is not in the study file; conditions cannot change mid-study", a.condition, a.index),
                ))
            }
        }
        if by_participant.insert(a.participant.clone(), a).is_some() {
            return Err(bad(
                i + 1,
                "a second assignment for the same participant".into(),
            ));
        }
    }
    Ok((counts, by_participant))
}

#[cfg(unix)]
fn lock_exclusive(file: &File, path: &Path) -> Result<(), StoreError> {
    use rustix::fs::{flock, FlockOperation};
    match flock(file, FlockOperation::NonBlockingLockExclusive) {
        Ok(()) => Ok(()),
        Err(e) if e == rustix::io::Errno::WOULDBLOCK => Err(StoreError::Locked(path.to_path_buf())),
        Err(e) => Err(io(path)(e.into())),
    }
}

/// Without flock the single-writer rule is only documented.
#[cfg(not(unix))]
fn lock_exclusive(_file: &File, _path: &Path) -> Result<(), StoreError> {
    Ok(())
}

#[cfg(unix)]
fn sync_dir(dir: &Path) -> Result<(), StoreError> {
    File::open(dir).and_then(|d| d.sync_all()).map_err(io(dir))
}

#[cfg(not(unix))]
fn sync_dir(_dir: &Path) -> Result<(), StoreError> {
    Ok(())
}
