//! Progress bars of data generation and training on standard error: indicatif's with
//! the `progress` feature (the `copath` command line turns it on), otherwise a no-op,
//! so a program that uses copath as a library pulls in no terminal dependency.

/// A progress bar, or nothing.
#[derive(Debug)]
pub(crate) struct Bar {
    #[cfg(feature = "progress")]
    inner: indicatif::ProgressBar,
}

impl Bar {
    /// A bar on stderr over `total` steps with `template` (indicatif syntax) when
    /// `show`, a hidden one otherwise.
    pub(crate) fn new(show: bool, total: u64, template: &str) -> Bar {
        #[cfg(feature = "progress")]
        {
            let inner = if show {
                let bar = indicatif::ProgressBar::new(total);
                if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
                    bar.set_style(style);
                }
                bar
            } else {
                indicatif::ProgressBar::hidden()
            };
            Bar { inner }
        }
        #[cfg(not(feature = "progress"))]
        {
            let _ = (show, total, template);
            Bar {}
        }
    }

    /// Advances by `n` steps.
    pub(crate) fn inc(&self, n: u64) {
        #[cfg(feature = "progress")]
        self.inner.inc(n);
        #[cfg(not(feature = "progress"))]
        let _ = n;
    }

    /// Sets the message after the bar.
    #[cfg_attr(not(feature = "gcn"), allow(dead_code))]
    pub(crate) fn set_message(&self, msg: String) {
        #[cfg(feature = "progress")]
        self.inner.set_message(msg);
        #[cfg(not(feature = "progress"))]
        let _ = msg;
    }

    /// Runs `f` with the bar hidden, so its output is not overdrawn.
    #[cfg_attr(not(feature = "gcn"), allow(dead_code))]
    pub(crate) fn suspend<R>(&self, f: impl FnOnce() -> R) -> R {
        #[cfg(feature = "progress")]
        return self.inner.suspend(f);
        #[cfg(not(feature = "progress"))]
        f()
    }

    /// Removes the bar.
    pub(crate) fn finish_and_clear(&self) {
        #[cfg(feature = "progress")]
        self.inner.finish_and_clear();
    }
}
