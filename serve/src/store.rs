//! Missions on disk: SQLite (the bundled library), the mission's instance and its
//! event log being the source of truth. A batch is committed before the service
//! acknowledges it.

use std::path::Path;

use rusqlite::{Connection, OptionalExtension as _, params};

/// A stored mission: what [`crate::app::App::restore`] needs to rebuild it.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredMission {
    /// The mission id.
    pub id: String,
    /// The instance request as given (`graph` a loaded graph's name or inline), with
    /// its `solver` settings.
    pub request: String,
    /// The event batches in order, each a JSON list of resolved events.
    pub batches: Vec<String>,
}

/// The mission database.
#[derive(Debug)]
pub struct Store {
    conn: Connection,
}

/// A database error, as text.
pub type StoreResult<T> = std::result::Result<T, String>;

fn err(e: rusqlite::Error) -> String {
    format!("mission database: {e}")
}

impl Store {
    /// Opens (or creates) the database at `path`; `:memory:` keeps nothing.
    ///
    /// # Errors
    /// When the file cannot be opened or is not a mission database.
    pub fn open(path: &Path) -> StoreResult<Store> {
        let conn = if path.as_os_str() == ":memory:" {
            Connection::open_in_memory()
        } else {
            Connection::open(path)
        }
        .map_err(|e| format!("cannot open the mission database {}: {e}", path.display()))?;
        // WAL with full sync: a committed batch survives the process being killed
        // (and a power cut).
        conn.execute_batch(
            "PRAGMA journal_mode = WAL;
             PRAGMA synchronous = FULL;
             PRAGMA foreign_keys = ON;
             CREATE TABLE IF NOT EXISTS missions (
                 id TEXT PRIMARY KEY,
                 request TEXT NOT NULL,
                 created INTEGER NOT NULL DEFAULT (unixepoch())
             );
             CREATE TABLE IF NOT EXISTS batches (
                 mission TEXT NOT NULL REFERENCES missions(id) ON DELETE CASCADE,
                 seq INTEGER NOT NULL,
                 events TEXT NOT NULL,
                 PRIMARY KEY (mission, seq)
             );",
        )
        .map_err(|e| format!("mission database {}: {e}", path.display()))?;
        Ok(Store { conn })
    }

    /// Records a new mission.
    ///
    /// # Errors
    /// When the write fails.
    pub fn create(&self, id: &str, request: &str) -> StoreResult<()> {
        self.conn
            .execute(
                "INSERT INTO missions (id, request) VALUES (?1, ?2)",
                params![id, request],
            )
            .map(|_| ())
            .map_err(err)
    }

    /// Appends batch number `seq` (from 0) of a mission.
    ///
    /// # Errors
    /// When the write fails (the batch must then not be acknowledged).
    pub fn append(&self, id: &str, seq: usize, events: &str) -> StoreResult<()> {
        let seq = i64::try_from(seq).map_err(|e| e.to_string())?;
        self.conn
            .execute(
                "INSERT INTO batches (mission, seq, events) VALUES (?1, ?2, ?3)",
                params![id, seq, events],
            )
            .map(|_| ())
            .map_err(err)
    }

    /// Forgets a mission; whether it was there.
    ///
    /// # Errors
    /// When the write fails.
    pub fn delete(&self, id: &str) -> StoreResult<bool> {
        self.conn
            .execute("DELETE FROM missions WHERE id = ?1", params![id])
            .map(|n| n > 0)
            .map_err(err)
    }

    /// Whether a mission is stored.
    ///
    /// # Errors
    /// When the read fails.
    pub fn contains(&self, id: &str) -> StoreResult<bool> {
        self.conn
            .query_row("SELECT 1 FROM missions WHERE id = ?1", params![id], |_| {
                Ok(())
            })
            .optional()
            .map(|r| r.is_some())
            .map_err(err)
    }

    /// Every stored mission with its batches, oldest first.
    ///
    /// # Errors
    /// When the read fails.
    pub fn all(&self) -> StoreResult<Vec<StoredMission>> {
        let mut q = self
            .conn
            .prepare("SELECT id, request FROM missions ORDER BY created, rowid")
            .map_err(err)?;
        let missions = q
            .query_map([], |r| Ok((r.get::<_, String>(0)?, r.get::<_, String>(1)?)))
            .map_err(err)?
            .collect::<Result<Vec<_>, _>>()
            .map_err(err)?;
        let mut b = self
            .conn
            .prepare("SELECT events FROM batches WHERE mission = ?1 ORDER BY seq")
            .map_err(err)?;
        let mut out = Vec::with_capacity(missions.len());
        for (id, request) in missions {
            let batches = b
                .query_map(params![id], |r| r.get::<_, String>(0))
                .map_err(err)?
                .collect::<Result<Vec<_>, _>>()
                .map_err(err)?;
            out.push(StoredMission {
                id,
                request,
                batches,
            });
        }
        Ok(out)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // Tests unwrap what they built themselves.
mod tests {
    use super::*;

    #[test]
    fn missions_and_batches_round_trip_and_delete_cascades() {
        let s = Store::open(Path::new(":memory:")).unwrap();
        s.create("a", "{}").unwrap();
        s.append("a", 0, "[1]").unwrap();
        s.append("a", 1, "[2]").unwrap();
        assert!(
            s.append("a", 1, "[3]").is_err(),
            "a batch number is written once"
        );
        assert!(
            s.append("nope", 0, "[]").is_err(),
            "no batch without its mission"
        );
        let all = s.all().unwrap();
        assert_eq!(all.len(), 1);
        assert_eq!(all[0].batches, vec!["[1]", "[2]"]);
        assert!(s.contains("a").unwrap());
        assert!(s.delete("a").unwrap());
        assert!(!s.delete("a").unwrap());
        assert!(s.all().unwrap().is_empty());
    }
}
