//! Temporary files and folders that an interrupted run (SIGINT, SIGTERM) removes
//! before it exits, so a cancelled `gen graph` or `gen instances` leaves nothing
//! behind.
//!
//! A [`Pending`] guard registers a path; dropping it (the work failed, or the path was
//! renamed into place by [`Pending::finish`]) unregisters it. The signal handler,
//! installed with the first guard, removes whatever is registered and exits with 130.
//!
//! A long run that can end well when asked to (training, which writes its best
//! checkpoint) takes the first interrupt over with [`on_first_interrupt`]; a second
//! one exits as above.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard, Once};

static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
static INSTALL: Once = Once::new();
/// Interrupts received so far.
static INTERRUPTS: AtomicUsize = AtomicUsize::new(0);
/// Run on the first interrupt; `true` when it took it over (the run ends by itself).
type Graceful = Box<dyn Fn() -> bool + Send>;
static GRACEFUL: Mutex<Option<Graceful>> = Mutex::new(None);

/// Lets `stop` handle the first SIGINT or SIGTERM instead of exiting: it asks the run to
/// end well and returns `true`, or returns `false` when it cannot, and the run exits
/// with [`INTERRUPTED`] as usual. A second interrupt always exits.
#[cfg_attr(not(feature = "gcn"), allow(dead_code))] // Only `train` ends well.
pub fn on_first_interrupt(stop: impl Fn() -> bool + Send + 'static) {
    *GRACEFUL
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner) = Some(Box::new(stop));
    install();
}

/// The exit code of a run stopped by a signal: 128 + SIGINT, as shells report it.
pub const INTERRUPTED: i32 = 130;

fn pending() -> MutexGuard<'static, Vec<PathBuf>> {
    // A panic while the lock was held leaves a list that is still right.
    PENDING
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn remove(path: &Path) {
    // The work may still be writing into a folder while the handler runs: moved
    // aside first (one atomic rename), later writes find no folder, and the moved copy
    // is removed whole.
    let mut aside = path.as_os_str().to_owned();
    aside.push(".removing");
    let aside = PathBuf::from(aside);
    let target = if std::fs::rename(path, &aside).is_ok() {
        aside.as_path()
    } else {
        path
    };
    for _ in 0..10 {
        let gone = match std::fs::symlink_metadata(target) {
            Err(_) => true,
            Ok(m) if m.is_dir() => std::fs::remove_dir_all(target).is_ok(),
            Ok(_) => std::fs::remove_file(target).is_ok(),
        };
        if gone {
            break;
        }
    }
}

fn install() {
    INSTALL.call_once(|| {
        let installed = ctrlc::set_handler(|| {
            if INTERRUPTS.fetch_add(1, Ordering::SeqCst) == 0
                && GRACEFUL
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner)
                    .as_ref()
                    .is_some_and(|stop| stop())
            {
                return;
            }
            // Holding the lock until exit: a rename in `finish` is either done (the
            // path is no longer listed) or not started.
            let list = pending();
            for p in list.iter() {
                remove(p);
            }
            eprintln!(
                "copath: interrupted{}",
                if list.is_empty() {
                    String::new()
                } else {
                    format!("; removed {} temporary file(s)", list.len())
                }
            );
            std::process::exit(INTERRUPTED);
        });
        if let Err(e) = installed {
            eprintln!("copath: warning: no interrupt handler ({e}); an interrupted write may leave a temporary file");
        }
    });
}

/// A temporary path removed when the run is interrupted.
#[derive(Debug)]
pub struct Pending {
    path: PathBuf,
}

impl Pending {
    /// Registers `path` (not yet created, or just created).
    pub fn new(path: PathBuf) -> Pending {
        install();
        pending().push(path.clone());
        Pending { path }
    }

    /// Runs `rename` (which moves the temporary path into place) with the registry
    /// locked, then forgets the path: an interrupt cannot remove it half-way.
    pub fn finish<T>(self, rename: impl FnOnce(&Path) -> T) -> T {
        let mut list = pending();
        let out = rename(&self.path);
        list.retain(|p| p != &self.path);
        out
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        pending().retain(|p| p != &self.path);
    }
}
