//! Persistence: one SQLite file (`DIR/nullspace.sqlite3`, WAL) holding each session as its
//! creation request plus the ordered log of the inputs applied to it, each with the tick at
//! which it applied. A rebuild creates the simulation from the request, steps to each input's
//! tick, applies it, and steps on to the last recorded tick — the same operations in the same
//! order, so a lockstep session comes back bit-identical (serde_json's `float_roundtrip` keeps
//! every f64 exact through the text).
//!
//! ```text
//! sessions(id TEXT PRIMARY KEY, seq INTEGER, create_json TEXT, steps INTEGER, speed REAL)
//! inputs(rowid INTEGER PRIMARY KEY AUTOINCREMENT, session TEXT, tick INTEGER, input_json TEXT)
//! ```
//!
//! Inputs are written before they are acknowledged. Realtime progress (`steps`) is written on
//! pause, step, reset, shutdown and every few seconds while playing, so after a SIGKILL a
//! realtime session comes back at most that much earlier. `synchronous = NORMAL` in WAL mode:
//! a commit survives the process being killed, not necessarily a power loss.
//!
//! The connection sits behind a `std::sync::Mutex`: every call is one short statement, never
//! held across an `.await`, so an async lock would buy nothing.

use std::path::Path;
use std::sync::Mutex;

use rusqlite::{Connection, params};
use uuid::Uuid;

use super::sessions::Input;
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
    /// Inputs in the order applied, with their tick.
    pub inputs: Vec<(u64, Input)>,
}

/// The session store.
#[derive(Debug)]
pub struct Store {
    conn: Mutex<Connection>,
}

impl Store {
    /// Opens (creating) `dir/nullspace.sqlite3`.
    pub fn open(dir: &Path) -> Result<Self, StoreError> {
        std::fs::create_dir_all(dir)?;
        let conn = Connection::open(dir.join("nullspace.sqlite3"))?;
        conn.execute_batch(
            "PRAGMA journal_mode = WAL;
             PRAGMA synchronous = NORMAL;
             CREATE TABLE IF NOT EXISTS sessions (
                 id TEXT PRIMARY KEY, seq INTEGER NOT NULL, create_json TEXT NOT NULL,
                 steps INTEGER NOT NULL DEFAULT 0, speed REAL NOT NULL DEFAULT 1);
             CREATE TABLE IF NOT EXISTS inputs (
                 rowid INTEGER PRIMARY KEY AUTOINCREMENT, session TEXT NOT NULL,
                 tick INTEGER NOT NULL, input_json TEXT NOT NULL);
             CREATE INDEX IF NOT EXISTS inputs_session ON inputs(session, rowid);",
        )?;
        Ok(Self {
            conn: Mutex::new(conn),
        })
    }

    fn conn(&self) -> std::sync::MutexGuard<'_, Connection> {
        // A panic while holding the lock leaves the connection usable: take it anyway.
        self.conn.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Records a new session.
    pub fn create(&self, id: Uuid, seq: u64, create: &CreateSession) -> Result<(), StoreError> {
        let json = serde_json::to_string(create)?;
        self.conn().execute(
            "INSERT INTO sessions (id, seq, create_json, steps, speed) VALUES (?1, ?2, ?3, 0, ?4)",
            params![id.to_string(), seq as i64, json, create.speed],
        )?;
        Ok(())
    }

    /// Appends an input applied at `tick`.
    pub fn append(&self, id: Uuid, tick: u64, input: &Input) -> Result<(), StoreError> {
        let json = serde_json::to_string(input)?;
        self.conn().execute(
            "INSERT INTO inputs (session, tick, input_json) VALUES (?1, ?2, ?3)",
            params![id.to_string(), tick as i64, json],
        )?;
        Ok(())
    }

    /// Records progress and speed.
    pub fn progress(&self, id: Uuid, steps: u64, speed: f64) -> Result<(), StoreError> {
        self.conn().execute(
            "UPDATE sessions SET steps = ?2, speed = ?3 WHERE id = ?1",
            params![id.to_string(), steps as i64, speed],
        )?;
        Ok(())
    }

    /// A reset: the session starts over from `create` with an empty log.
    pub fn reset(&self, id: Uuid, create: &CreateSession) -> Result<(), StoreError> {
        let json = serde_json::to_string(create)?;
        let mut conn = self.conn();
        let tx = conn.transaction()?;
        tx.execute(
            "DELETE FROM inputs WHERE session = ?1",
            params![id.to_string()],
        )?;
        tx.execute(
            "UPDATE sessions SET create_json = ?2, steps = 0, speed = ?3 WHERE id = ?1",
            params![id.to_string(), json, create.speed],
        )?;
        tx.commit()?;
        Ok(())
    }

    /// Forgets a session.
    pub fn delete(&self, id: Uuid) -> Result<(), StoreError> {
        let mut conn = self.conn();
        let tx = conn.transaction()?;
        tx.execute(
            "DELETE FROM inputs WHERE session = ?1",
            params![id.to_string()],
        )?;
        tx.execute(
            "DELETE FROM sessions WHERE id = ?1",
            params![id.to_string()],
        )?;
        tx.commit()?;
        Ok(())
    }

    /// Every stored session in creation order; rows that no longer parse are skipped (logged).
    pub fn load(&self) -> Result<Vec<StoredSession>, StoreError> {
        let conn = self.conn();
        let mut stmt =
            conn.prepare("SELECT id, create_json, steps, speed FROM sessions ORDER BY seq")?;
        let rows: Vec<(String, String, i64, f64)> = stmt
            .query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?)))?
            .collect::<Result<_, _>>()?;
        let mut inputs_stmt =
            conn.prepare("SELECT tick, input_json FROM inputs WHERE session = ?1 ORDER BY rowid")?;
        let mut out = Vec::with_capacity(rows.len());
        for (id_text, create_json, steps, speed) in rows {
            let (Ok(id), Ok(create)) = (
                Uuid::parse_str(&id_text),
                serde_json::from_str::<CreateSession>(&create_json),
            ) else {
                tracing::warn!(session = %id_text, "stored session does not parse; skipped");
                continue;
            };
            let mut inputs = Vec::new();
            let logged: Vec<(i64, String)> = inputs_stmt
                .query_map(params![id_text], |r| Ok((r.get(0)?, r.get(1)?)))?
                .collect::<Result<_, _>>()?;
            for (tick, json) in logged {
                match serde_json::from_str::<Input>(&json) {
                    Ok(input) => inputs.push((tick.max(0) as u64, input)),
                    Err(e) => tracing::warn!(session = %id, error = %e, "stored input skipped"),
                }
            }
            out.push(StoredSession {
                id,
                create,
                steps: steps.max(0) as u64,
                speed,
                inputs,
            });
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
