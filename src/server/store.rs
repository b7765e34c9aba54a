//! Persistence: one SQLite file (`DIR/nullspace.sqlite3`, WAL) holding each session as its
//! creation request, its latest **snapshot** (the whole state between two ticks:
//! [`CoreSnapshot`]) and the ordered log of the inputs applied since, each with the tick at which
//! it applied. A rebuild starts from the snapshot (or, before the first, from the request),
//! steps to each input's tick, applies it, and steps on to the last recorded tick — the same
//! operations in the same order, so a session comes back bit-identical (serde_json's
//! `float_roundtrip` keeps every f64 exact through the text). What a snapshot holds is restored
//! without stepping, so a build whose numerics differ restores it exactly; only the ticks after
//! it are computed again, by the restoring build.
//!
//! ```text
//! sessions(id TEXT PRIMARY KEY, seq INTEGER, create_json TEXT, steps INTEGER, speed REAL)
//! inputs(rowid INTEGER PRIMARY KEY AUTOINCREMENT, session TEXT, tick INTEGER, input_json TEXT)
//! snapshots(session TEXT PRIMARY KEY, tick INTEGER, through INTEGER, build TEXT, state_json TEXT)
//! ```
//!
//! A snapshot is written on pause, shutdown and finish, and at most every few seconds otherwise
//! (`sessions.rs`); in the same transaction the inputs it holds (rowid ≤ `through`) leave the
//! log, so the file does not grow with a session's age.
//!
//! Inputs are written before they are acknowledged. Realtime progress (`steps`) is written on
//! pause, step, reset, shutdown and every few seconds while playing, so after a SIGKILL a
//! realtime session comes back at most that much earlier. `synchronous = NORMAL` in WAL mode:
//! a commit survives the process being killed, not necessarily a power loss.
//!
//! Writes run on a thread of the store's own (`store-writer`), in the order they were asked
//! for, never on the async executor: a session awaits the ones it must acknowledge (create,
//! input, reset, delete) and queues its progress records. The connection sits behind a
//! `std::sync::Mutex` shared by that thread and the start-up reads.
//!
//! What the store refuses rather than serve from silently:
//! - a directory another server holds (an exclusive lock on `DIR/nullspace.lock` for the
//!   store's lifetime; the OS releases it when the process dies, even by SIGKILL);
//! - a database file that is empty (truncated), not a database, or fails SQLite's `quick_check`
//!   (the error names the file and what SQLite found);
//! - a store written in a newer format (`meta.format` above [`FORMAT`]).
//!
//! A session whose row, snapshot or inputs no longer parse is **quarantined**: left in the file as it is,
//! not rebuilt, counted in [`Loaded::quarantined`] and logged, so nothing is served changed.
//!
//! ```text
//! meta(key TEXT PRIMARY KEY, value TEXT)   -- format, written_by (the last build: [`BUILD`])
//! ```

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, mpsc};

use rusqlite::{Connection, ErrorCode, params};
use uuid::Uuid;

use super::command::Update;
use super::error::ApiError;
use super::replay::CoreSnapshot;
use super::types::CreateSession;

/// Errors of the store.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// SQLite failed.
    #[error("sqlite: {0}")]
    Sqlite(#[from] rusqlite::Error),
    /// A stored document did not parse.
    #[error("stored json: {0}")]
    Json(#[from] serde_json::Error),
    /// The directory could not be created.
    #[error("data directory: {0}")]
    Io(#[from] std::io::Error),
    /// Another process holds the directory.
    #[error("{} is in use by another nullspace server (it holds {})", .dir.display(), .lock.display())]
    Locked {
        /// The data directory.
        dir: PathBuf,
        /// The lock file.
        lock: PathBuf,
    },
    /// The database file is damaged.
    #[error("{}: {what}; nothing was changed (move the file away to start with an empty store)", .file.display())]
    Damaged {
        /// The database file.
        file: PathBuf,
        /// What is wrong with it.
        what: String,
    },
    /// The store cannot be written (a read-only file or file system, no permission).
    #[error("{}: {why}; the store needs a file it can write (nothing was changed)", .path.display())]
    Unwritable {
        /// The file that cannot be written.
        path: PathBuf,
        /// What the OS or SQLite said.
        why: String,
    },
    /// The writer thread is gone (the store is shutting down).
    #[error("the store's writer has stopped")]
    Stopped,
    /// Written by a newer build.
    #[error("{} was written in store format {found} (by nullspace {by}); this build reads format {FORMAT}", .file.display())]
    Newer {
        /// The database file.
        file: PathBuf,
        /// Its format.
        found: i64,
        /// The build that wrote it.
        by: String,
    },
}

/// The answer to a request the store could not record: nothing was changed (503).
pub fn store_unavailable(e: &StoreError) -> ApiError {
    ApiError::Unavailable(format!(
        "the session store cannot be written ({e}); nothing was changed"
    ))
}

/// The store's format: raised whenever the tables or the stored documents change meaning.
/// 2: snapshots. A format-1 store is read as it is (its sessions have no snapshot yet).
pub const FORMAT: i64 = 2;

/// This build, as stores record it: the version, and a feature that changes the numerics.
pub const BUILD: &str = if cfg!(feature = "altered-numerics") {
    concat!(
        "nullspace ",
        env!("CARGO_PKG_VERSION"),
        " +altered-numerics"
    )
} else {
    concat!("nullspace ", env!("CARGO_PKG_VERSION"))
};

/// What [`Store::load`] found.
#[derive(Debug, Default)]
pub struct Loaded {
    /// The sessions that parse, in creation order.
    pub sessions: Vec<StoredSession>,
    /// Sessions left in the store unread because their row or an input does not parse.
    pub quarantined: usize,
}

/// A session as stored.
#[derive(Debug, Clone)]
pub struct StoredSession {
    /// Its id.
    pub id: Uuid,
    /// The request it was created (or last reset) from.
    pub create: CreateSession,
    /// Ticks taken when last recorded.
    pub steps: u64,
    /// Speed factor when last recorded.
    pub speed: f64,
    /// The latest snapshot, with the build that wrote it; `None` before the first.
    pub snapshot: Option<(Box<CoreSnapshot>, String)>,
    /// Inputs applied after the snapshot (all of them, without one), in order, with their tick.
    pub inputs: Vec<(u64, Update)>,
}

/// A write, run on the writer thread.
type Job = Box<dyn FnOnce(&Connection) + Send>;

/// The session store.
pub struct Store {
    conn: Arc<Mutex<Connection>>,
    writer: mpsc::Sender<Job>,
    /// Held (locked) for the store's lifetime.
    _lock: File,
}

impl std::fmt::Debug for Store {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Store").finish_non_exhaustive()
    }
}

impl Store {
    /// Opens (creating) `dir/nullspace.sqlite3`, after taking the directory's lock; refuses a
    /// damaged or newer file (see the module docs).
    pub fn open(dir: &Path) -> Result<Self, StoreError> {
        std::fs::create_dir_all(dir)?;
        let lock_path = dir.join("nullspace.lock");
        let lock = File::options()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock_path)
            .map_err(|e| StoreError::Unwritable {
                path: lock_path.clone(),
                why: e.to_string(),
            })?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(StoreError::Locked {
                    dir: dir.to_path_buf(),
                    lock: lock_path,
                });
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(e.into()),
        }
        let file = dir.join("nullspace.sqlite3");
        let damaged = |what: String| StoreError::Damaged {
            file: file.clone(),
            what,
        };
        if std::fs::metadata(&file).is_ok_and(|m| m.len() == 0) {
            return Err(damaged("the file is empty (0 bytes): truncated".into()));
        }
        let conn = Connection::open(&file)?;
        Self::prepare(&conn, &file).map_err(|e| match e {
            StoreError::Sqlite(e) if is_corruption(&e) => damaged(e.to_string()),
            StoreError::Sqlite(e) if e.sqlite_error_code() == Some(ErrorCode::ReadOnly) => {
                StoreError::Unwritable {
                    path: file.clone(),
                    why: e.to_string(),
                }
            }
            e => e,
        })?;
        let conn = Arc::new(Mutex::new(conn));
        let (writer, jobs) = mpsc::channel::<Job>();
        let shared = conn.clone();
        std::thread::Builder::new()
            .name("store-writer".into())
            .spawn(move || {
                for job in jobs {
                    job(&lock_connection(&shared));
                }
            })?;
        Ok(Self {
            conn,
            writer,
            _lock: lock,
        })
    }

    /// Runs `f` on the writer thread, after every write asked for before; answers its result.
    async fn write<R: Send + 'static>(
        &self,
        f: impl FnOnce(&Connection) -> Result<R, StoreError> + Send + 'static,
    ) -> Result<R, StoreError> {
        let (tx, rx) = tokio::sync::oneshot::channel();
        self.writer
            .send(Box::new(move |conn| {
                let _ = tx.send(f(conn));
            }))
            .map_err(|_| StoreError::Stopped)?;
        rx.await.map_err(|_| StoreError::Stopped)?
    }

    /// Queues `f` on the writer thread without waiting; a failure is logged as `what`.
    fn write_later(
        &self,
        what: &'static str,
        f: impl FnOnce(&Connection) -> Result<(), StoreError> + Send + 'static,
    ) {
        let job: Job = Box::new(move |conn| {
            if let Err(e) = f(conn) {
                tracing::error!(error = %e, "store: {what}");
            }
        });
        if self.writer.send(job).is_err() {
            tracing::error!("store: {what}: the writer has stopped");
        }
    }

    /// Waits until every write asked for so far is done, then folds the WAL into the database
    /// file (at shutdown: the directory is then one self-contained file).
    pub async fn flush(&self) -> Result<(), StoreError> {
        self.write(|conn| {
            conn.execute_batch("PRAGMA wal_checkpoint(TRUNCATE);")?;
            Ok(())
        })
        .await
    }

    /// Checks the file, creates what is missing, records this build.
    fn prepare(conn: &Connection, file: &Path) -> Result<(), StoreError> {
        let problems: Vec<String> = conn
            .prepare("PRAGMA quick_check")?
            .query_map([], |r| r.get(0))?
            .collect::<Result<_, _>>()?;
        if problems != ["ok"] {
            return Err(StoreError::Damaged {
                file: file.to_path_buf(),
                what: format!("SQLite's quick_check: {}", problems.join("; ")),
            });
        }
        conn.execute_batch(
            "PRAGMA journal_mode = WAL;
             PRAGMA synchronous = NORMAL;
             CREATE TABLE IF NOT EXISTS sessions (
                 id TEXT PRIMARY KEY, seq INTEGER NOT NULL, create_json TEXT NOT NULL,
                 steps INTEGER NOT NULL DEFAULT 0, speed REAL NOT NULL DEFAULT 1);
             CREATE TABLE IF NOT EXISTS inputs (
                 rowid INTEGER PRIMARY KEY AUTOINCREMENT, session TEXT NOT NULL,
                 tick INTEGER NOT NULL, input_json TEXT NOT NULL);
             CREATE INDEX IF NOT EXISTS inputs_session ON inputs(session, rowid);
             CREATE TABLE IF NOT EXISTS snapshots (
                 session TEXT PRIMARY KEY, tick INTEGER NOT NULL, through INTEGER NOT NULL,
                 build TEXT NOT NULL, state_json TEXT NOT NULL);
             CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);",
        )?;
        conn.execute(
            "INSERT OR IGNORE INTO meta (key, value) VALUES ('format', ?1)",
            params![FORMAT.to_string()],
        )?;
        let meta = |key: &str| -> Result<String, rusqlite::Error> {
            conn.query_row("SELECT value FROM meta WHERE key = ?1", params![key], |r| {
                r.get(0)
            })
            .or_else(|e| match e {
                rusqlite::Error::QueryReturnedNoRows => Ok(String::new()),
                e => Err(e),
            })
        };
        let found: i64 = meta("format")?.parse().unwrap_or(i64::MAX);
        if found > FORMAT {
            return Err(StoreError::Newer {
                file: file.to_path_buf(),
                found,
                by: meta("written_by")?,
            });
        }
        conn.execute(
            "INSERT OR REPLACE INTO meta (key, value) VALUES ('format', ?1), ('written_by', ?2)",
            params![FORMAT.to_string(), BUILD],
        )?;
        Ok(())
    }

    fn conn(&self) -> std::sync::MutexGuard<'_, Connection> {
        lock_connection(&self.conn)
    }

    /// Records a new session.
    pub async fn create(
        &self,
        id: Uuid,
        seq: u64,
        create: &CreateSession,
    ) -> Result<(), StoreError> {
        let json = serde_json::to_string(create)?;
        let speed = create.speed;
        self.write(move |conn| {
            conn.execute(
                "INSERT INTO sessions (id, seq, create_json, steps, speed) VALUES (?1, ?2, ?3, 0, ?4)",
                params![id.to_string(), seq as i64, json, speed],
            )?;
            Ok(())
        })
        .await
    }

    /// Appends an input to apply at `tick`; answers its row, for [`Store::retract`].
    pub async fn append(&self, id: Uuid, tick: u64, input: &Update) -> Result<i64, StoreError> {
        let json = serde_json::to_string(input)?;
        self.write(move |conn| {
            conn.execute(
                "INSERT INTO inputs (session, tick, input_json) VALUES (?1, ?2, ?3)",
                params![id.to_string(), tick as i64, json],
            )?;
            Ok(conn.last_insert_rowid())
        })
        .await
    }

    /// Removes an appended input that was then refused.
    pub async fn retract(&self, row: i64) -> Result<(), StoreError> {
        self.write(move |conn| {
            conn.execute("DELETE FROM inputs WHERE rowid = ?1", params![row])?;
            Ok(())
        })
        .await
    }

    /// Queues a record of progress and speed (in order with the other writes; failures logged).
    pub fn progress(&self, id: Uuid, steps: u64, speed: f64) {
        self.write_later("progress", move |conn| {
            conn.execute(
                "UPDATE sessions SET steps = ?2, speed = ?3 WHERE id = ?1",
                params![id.to_string(), steps as i64, speed],
            )?;
            Ok(())
        });
    }

    /// Queues a snapshot at tick `steps` (serialised on the writer thread, in order with the
    /// other writes; failures logged): it replaces the last and takes the inputs applied so far
    /// out of the log.
    pub fn snapshot(&self, id: Uuid, steps: u64, speed: f64, snapshot: CoreSnapshot) {
        self.write_later("snapshot", move |conn| {
            let json = serde_json::to_string(&snapshot)?;
            let id = id.to_string();
            let tx = conn.unchecked_transaction()?;
            let through: i64 = tx.query_row(
                "SELECT COALESCE(MAX(rowid), 0) FROM inputs WHERE session = ?1",
                params![id],
                |r| r.get(0),
            )?;
            tx.execute(
                "INSERT OR REPLACE INTO snapshots (session, tick, through, build, state_json)
                 VALUES (?1, ?2, ?3, ?4, ?5)",
                params![id, steps as i64, through, BUILD, json],
            )?;
            tx.execute(
                "DELETE FROM inputs WHERE session = ?1 AND rowid <= ?2",
                params![id, through],
            )?;
            tx.execute(
                "UPDATE sessions SET steps = ?2, speed = ?3 WHERE id = ?1",
                params![id, steps as i64, speed],
            )?;
            tx.commit()?;
            Ok(())
        });
    }

    /// A reset: the session starts over from `create` with an empty log.
    pub async fn reset(&self, id: Uuid, create: &CreateSession) -> Result<(), StoreError> {
        let json = serde_json::to_string(create)?;
        let speed = create.speed;
        self.write(move |conn| {
            let tx = conn.unchecked_transaction()?;
            forget_log(&tx, id)?;
            tx.execute(
                "UPDATE sessions SET create_json = ?2, steps = 0, speed = ?3 WHERE id = ?1",
                params![id.to_string(), json, speed],
            )?;
            tx.commit()?;
            Ok(())
        })
        .await
    }

    /// Forgets a session.
    pub async fn delete(&self, id: Uuid) -> Result<(), StoreError> {
        self.write(move |conn| {
            let tx = conn.unchecked_transaction()?;
            forget_log(&tx, id)?;
            tx.execute(
                "DELETE FROM sessions WHERE id = ?1",
                params![id.to_string()],
            )?;
            tx.commit()?;
            Ok(())
        })
        .await
    }

    /// Every stored session in creation order; a session whose row or any input no longer
    /// parses is quarantined (counted, logged, left in the file).
    pub fn load(&self) -> Result<Loaded, StoreError> {
        let conn = self.conn();
        let mut stmt =
            conn.prepare("SELECT id, create_json, steps, speed FROM sessions ORDER BY seq")?;
        let rows: Vec<(String, String, i64, f64)> = stmt
            .query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?)))?
            .collect::<Result<_, _>>()?;
        let mut snapshot_stmt =
            conn.prepare("SELECT through, build, state_json FROM snapshots WHERE session = ?1")?;
        let mut inputs_stmt = conn.prepare(
            "SELECT tick, input_json FROM inputs WHERE session = ?1 AND rowid > ?2 ORDER BY rowid",
        )?;
        let mut out = Loaded::default();
        for (id_text, create_json, steps, speed) in rows {
            let snapshot: Option<(i64, String, String)> = snapshot_stmt
                .query_map(params![id_text], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)))?
                .next()
                .transpose()?;
            let through = snapshot.as_ref().map_or(0, |s| s.0);
            let logged: Vec<(i64, String)> = inputs_stmt
                .query_map(params![id_text, through], |r| Ok((r.get(0)?, r.get(1)?)))?
                .collect::<Result<_, _>>()?;
            let snapshot = snapshot.map(|(_, build, json)| (build, json));
            match parse_session(&id_text, &create_json, snapshot, &logged) {
                Ok(mut session) => {
                    session.steps = steps.max(0) as u64;
                    session.speed = speed;
                    out.sessions.push(session);
                }
                Err(why) => {
                    tracing::warn!(session = %id_text, error = %why, "stored session quarantined: left in the store, not rebuilt");
                    out.quarantined += 1;
                }
            }
        }
        Ok(out)
    }

    /// The next creation sequence number.
    pub fn next_seq(&self) -> Result<u64, StoreError> {
        let n: i64 =
            self.conn()
                .query_row("SELECT COALESCE(MAX(seq), 0) + 1 FROM sessions", [], |r| {
                    r.get(0)
                })?;
        Ok(n.max(0) as u64)
    }
}

/// A stored session from its id, request, snapshot (build, JSON) and inputs (progress not yet
/// filled in), or what does not parse.
fn parse_session(
    id: &str,
    create_json: &str,
    snapshot: Option<(String, String)>,
    logged: &[(i64, String)],
) -> Result<StoredSession, String> {
    let id = Uuid::parse_str(id).map_err(|e| format!("id: {e}"))?;
    let create = serde_json::from_str::<CreateSession>(create_json)
        .map_err(|e| format!("creation request: {e}"))?;
    let snapshot = snapshot
        .map(|(build, json)| {
            serde_json::from_str::<CoreSnapshot>(&json)
                .map(|s| (Box::new(s), build.clone()))
                .map_err(|e| format!("snapshot (written by {build}): {e}"))
        })
        .transpose()?;
    let inputs = logged
        .iter()
        .enumerate()
        .map(|(i, (tick, json))| {
            serde_json::from_str::<Update>(json)
                .map(|input| ((*tick).max(0) as u64, input))
                .map_err(|e| format!("input {i}: {e}"))
        })
        .collect::<Result<_, _>>()?;
    Ok(StoredSession {
        id,
        speed: create.speed,
        create,
        steps: 0,
        snapshot,
        inputs,
    })
}

/// Deletes a session's snapshot and input log (within the caller's transaction).
fn forget_log(conn: &Connection, id: Uuid) -> Result<(), StoreError> {
    let id = id.to_string();
    conn.execute("DELETE FROM inputs WHERE session = ?1", params![id])?;
    conn.execute("DELETE FROM snapshots WHERE session = ?1", params![id])?;
    Ok(())
}

/// The connection, also after a panic while it was held (it stays usable).
fn lock_connection(conn: &Mutex<Connection>) -> std::sync::MutexGuard<'_, Connection> {
    conn.lock().unwrap_or_else(|e| e.into_inner())
}

/// Whether SQLite says the file is damaged or not a database.
fn is_corruption(e: &rusqlite::Error) -> bool {
    matches!(
        e.sqlite_error_code(),
        Some(ErrorCode::DatabaseCorrupt | ErrorCode::NotADatabase)
    )
}
