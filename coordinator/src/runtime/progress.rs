//! What the operator sees while a pool runs: on a terminal, one redrawn line with a bar, the
//! ETA and each worker's live throughput; otherwise (CI, pipes) plain log lines.

use super::stats::WorkerStats;
use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// The progress display.
pub struct Display {
    tty: bool,
    start: Instant,
    last_draw: Option<Instant>,
    drawn: bool,
}

impl Default for Display {
    fn default() -> Display {
        Display::new()
    }
}

impl Display {
    /// A display on stderr.
    pub fn new() -> Display {
        Display {
            tty: std::io::stderr().is_terminal(),
            start: Instant::now(),
            last_draw: None,
            drawn: false,
        }
    }

    /// A log line (lifecycle events: worker started, died, replaced).
    pub fn log(&mut self, line: &str) {
        let mut err = std::io::stderr().lock();
        if self.drawn {
            let _ = write!(err, "\r\x1b[2K");
            self.drawn = false;
        }
        let _ = writeln!(err, "{line}");
    }

    /// Redraws the bar (at most ten times a second, always for the last job).
    pub fn update(&mut self, done: usize, total: usize, workers: &[WorkerStats]) {
        if !self.tty {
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
        let elapsed = self.start.elapsed().as_secs_f64();
        let frac = if total == 0 {
            1.0
        } else {
            done as f64 / total as f64
        };
        let width = 30;
        let filled = (frac * width as f64).round() as usize;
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
        let mut err = std::io::stderr().lock();
        let _ = write!(
            err,
            "\r\x1b[2K[{}{}] {done}/{total} {:.0}% ETA {eta} | {}",
            "=".repeat(filled),
            " ".repeat(width - filled.min(width)),
            frac * 100.0,
            rates.join(" ")
        );
        if done >= total {
            let _ = writeln!(err);
            self.drawn = false;
        } else {
            self.drawn = true;
        }
        let _ = err.flush();
    }
}
