//! Progress inside one long job — SDP solves of the synthesis search, CEGIS rounds with the
//! verifier's boxes — reported to an observer the host installs for the process (the
//! coordinator's display when it solves in-process, stderr in a worker process). Nothing is
//! reported while no observer is installed; observers throttle their own output.

use std::sync::{Arc, RwLock};

/// What a running job has done so far.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event {
    /// The synthesis search started its `solves`-th SDP.
    Sdp {
        /// SDP solves so far in this job.
        solves: usize,
    },
    /// A CEGIS round ended without a verified certificate.
    CegisRound {
        /// The round (from 1).
        round: usize,
        /// Learner LPs so far.
        solves: usize,
        /// Boxes the verifier examined in this round, over all conditions.
        boxes: usize,
    },
}

impl std::fmt::Display for Event {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Event::Sdp { solves } => write!(f, "{solves} SDP solve(s)"),
            Event::CegisRound {
                round,
                solves,
                boxes,
            } => write!(
                f,
                "CEGIS round {round}: {solves} learner LP(s), {boxes} verifier box(es) in the round"
            ),
        }
    }
}

/// An observer of [`Event`]s.
pub type Observer = Arc<dyn Fn(&Event) + Send + Sync>;

static OBSERVER: RwLock<Option<Observer>> = RwLock::new(None);

/// Installs `observer` for the process (replacing any other); `None` removes it.
pub fn set_observer(observer: Option<Observer>) {
    if let Ok(mut o) = OBSERVER.write() {
        *o = observer;
    }
}

/// Reports `e` to the installed observer, if any.
pub fn report(e: Event) {
    let observer = OBSERVER.read().ok().and_then(|o| o.clone());
    if let Some(f) = observer {
        f(&e);
    }
}

/// An observer that writes `PREFIX: EVENT` lines to stderr, at most one per `every` (plain
/// lines, so they read the same on a terminal and in a CI log).
pub fn stderr_observer(prefix: String, every: std::time::Duration) -> Observer {
    let last = std::sync::Mutex::new(std::time::Instant::now());
    Arc::new(move |e: &Event| {
        let Ok(mut t) = last.lock() else { return };
        if t.elapsed() >= every {
            *t = std::time::Instant::now();
            eprintln!("{prefix}: {e}");
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[test]
    fn events_reach_the_installed_observer_only() {
        let seen = Arc::new(AtomicUsize::new(0));
        let s = seen.clone();
        report(Event::Sdp { solves: 1 });
        set_observer(Some(Arc::new(move |e: &Event| {
            if let Event::Sdp { solves } = e {
                s.fetch_add(*solves, Ordering::SeqCst);
            }
        })));
        report(Event::Sdp { solves: 2 });
        set_observer(None);
        report(Event::Sdp { solves: 4 });
        assert_eq!(seen.load(Ordering::SeqCst), 2);
        let e = Event::CegisRound {
            round: 3,
            solves: 5,
            boxes: 1200,
        };
        assert_eq!(
            e.to_string(),
            "CEGIS round 3: 5 learner LP(s), 1200 verifier box(es) in the round"
        );
    }
}
