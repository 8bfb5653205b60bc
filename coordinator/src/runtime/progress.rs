//! What the operator sees while a pool runs: on a terminal, one redrawn line with a bar, the
//! ETA and each worker's live throughput; otherwise (CI, pipes) plain log lines. An interrupted
//! run's bar stays where it stopped ([`Display::interrupted`]): the jobs resolved as
//! interrupted all at once do not move it to 100 %.

use super::stats::WorkerStats;
use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// The progress display.
pub struct Display {
    tty: bool,
    start: Instant,
    last_draw: Option<Instant>,
    drawn: bool,
    /// The last `(done, total)` drawn.
    last: Option<(usize, usize)>,
    /// Interrupted: the bar is frozen where it stopped.
    stopped: bool,
    out: Box<dyn Write + Send>,
}

impl Default for Display {
    fn default() -> Display {
        Display::new()
    }
}

impl Display {
    /// A display on stderr.
    pub fn new() -> Display {
        Display::to(std::io::stderr().is_terminal(), Box::new(std::io::stderr()))
    }

    /// A display on `out`, drawing the bar iff `tty`.
    fn to(tty: bool, out: Box<dyn Write + Send>) -> Display {
        Display {
            tty,
            start: Instant::now(),
            last_draw: None,
            drawn: false,
            last: None,
            stopped: false,
            out,
        }
    }

    /// The run was interrupted: the bar is redrawn where it stopped (the last `done` of
    /// `total` drawn), marked as interrupted, and later updates (the unfinished jobs resolved
    /// as interrupted at once) no longer move it.
    pub fn interrupted(&mut self) {
        if self.stopped {
            return;
        }
        self.stopped = true;
        if !self.tty {
            return;
        }
        let (done, total) = self.last.unwrap_or((0, 0));
        let line = self.bar(done, total);
        let _ = writeln!(self.out, "\r\x1b[2K{line} INTERRUPTED");
        let _ = self.out.flush();
        self.drawn = false;
    }

    /// A log line (lifecycle events: worker started, died, replaced).
    pub fn log(&mut self, line: &str) {
        let err = &mut self.out;
        if self.drawn {
            let _ = write!(err, "\r\x1b[2K");
            self.drawn = false;
        }
        let _ = writeln!(err, "{line}");
    }

    /// Redraws the bar (at most ten times a second, always for the last job).
    pub fn update(&mut self, done: usize, total: usize, workers: &[WorkerStats]) {
        if !self.tty || self.stopped {
            return;
        }
        let now = Instant::now();
        if done < total
            && self
                .last_draw
                .is_some_and(|t| now - t < Duration::from_millis(100))
        {
            return;
        }
        self.last_draw = Some(now);
        self.last = Some((done, total));
        let elapsed = self.start.elapsed().as_secs_f64();
        let eta = if done == 0 {
            "?".to_string()
        } else {
            let s = elapsed / done as f64 * (total - done) as f64;
            format!("{}:{:02}", (s / 60.0) as u64, (s % 60.0) as u64)
        };
        let rates: Vec<String> = workers
            .iter()
            .map(|w| {
                format!(
                    "w{} {:.1}/s",
                    w.index,
                    if elapsed > 0.0 {
                        w.jobs_done as f64 / elapsed
                    } else {
                        0.0
                    }
                )
            })
            .collect();
        let bar = self.bar(done, total);
        let err = &mut self.out;
        let _ = write!(err, "\r\x1b[2K{bar} ETA {eta} | {}", rates.join(" "));
        if done >= total {
            let _ = writeln!(err);
            self.drawn = false;
        } else {
            self.drawn = true;
        }
        let _ = err.flush();
    }

    /// `[=====     ] done/total pct%`.
    fn bar(&self, done: usize, total: usize) -> String {
        let frac = if total == 0 {
            1.0
        } else {
            done as f64 / total as f64
        };
        let width = 30;
        let filled = ((frac * width as f64).round() as usize).min(width);
        format!(
            "[{}{}] {done}/{total} {:.0}%",
            "=".repeat(filled),
            " ".repeat(width - filled),
            frac * 100.0
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    /// A writer the test reads back.
    #[derive(Clone, Default)]
    struct Shared(Arc<Mutex<Vec<u8>>>);

    impl Write for Shared {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            self.0
                .lock()
                .map_err(|_| std::io::ErrorKind::Other)?
                .extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    /// Ctrl-C after 3 of 10 jobs: the unfinished 7 are resolved as interrupted at once (the
    /// pool reports 10/10 afterwards), but the last line drawn says where the run stopped.
    #[test]
    fn an_interrupted_bar_shows_where_it_stopped() {
        let buf = Shared::default();
        let mut d = Display::to(true, Box::new(buf.clone()));
        d.update(3, 10, &[]);
        d.log("interrupted: stopping workers; finished results are kept as partial");
        d.interrupted();
        d.update(10, 10, &[]);
        let text = String::from_utf8(buf.0.lock().map(|b| b.clone()).unwrap_or_default())
            .unwrap_or_default();
        let last = text.rsplit('\r').next().unwrap_or_default();
        assert!(
            last.contains("3/10 30%") && last.contains("INTERRUPTED"),
            "{text:?}"
        );
        assert!(!text.contains("10/10"), "{text:?}");
    }
}
