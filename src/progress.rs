//! Progress reporting for long work: a trait the library reports to, a silent
//! sink, and a terminal bar for the command-line program.

use std::io::IsTerminal;

/// Something that is told how far long-running work has come.
pub trait Progress: Sync {
    /// A new phase named `phase` with `total` units of work begins.
    fn start(&self, phase: &str, total: u64);
    /// `n` more units are done.
    fn inc(&self, n: u64);
    /// The current phase is done.
    fn finish(&self);
}

/// Reports nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct Silent;

impl Progress for Silent {
    fn start(&self, _: &str, _: u64) {}
    fn inc(&self, _: u64) {}
    fn finish(&self) {}
}

/// A progress bar on stderr, drawn only when stderr is a terminal and not muted.
#[derive(Debug)]
pub(crate) struct Bar {
    bar: indicatif::ProgressBar,
}

impl Bar {
    /// A bar that draws when `enabled` and stderr is a terminal.
    pub(crate) fn new(enabled: bool) -> Bar {
        let target = if enabled && std::io::stderr().is_terminal() {
            indicatif::ProgressDrawTarget::stderr()
        } else {
            indicatif::ProgressDrawTarget::hidden()
        };
        let bar = indicatif::ProgressBar::with_draw_target(Some(0), target);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{msg:>16} [{bar:40}] {percent:>3}% {elapsed_precise} (eta {eta})",
        ) {
            bar.set_style(style.progress_chars("=> "));
        }
        Bar { bar }
    }
}

impl Progress for Bar {
    fn start(&self, phase: &str, total: u64) {
        self.bar.reset();
        self.bar.set_length(total);
        self.bar.set_position(0);
        self.bar.set_message(phase.to_string());
    }
    fn inc(&self, n: u64) {
        self.bar.inc(n);
    }
    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
