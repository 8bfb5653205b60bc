//! Which job a worker gets next. Jobs are split into contiguous regions of the network (by the
//! position of their representative subsystem), one region per worker slot; a slot serves its
//! own region largest-first, then steals from the region with most work left. Re-queued jobs
//! (their worker died) go first, preferably to another slot than the one that failed them.

use std::collections::VecDeque;

/// One job as the scheduler sees it.
#[derive(Clone, Copy, Debug)]
pub struct Slot {
    /// The job's index.
    pub job: usize,
    /// Position in the network (the representative subsystem's index).
    pub position: usize,
    /// Relative size (larger first).
    pub size: u64,
}

/// The queue of jobs not yet handed out.
#[derive(Debug)]
pub struct Schedule {
    regions: Vec<VecDeque<usize>>,
    retry: VecDeque<(usize, usize)>,
}

impl Schedule {
    /// Splits `jobs` into `slots` contiguous regions.
    pub fn new(jobs: &[Slot], slots: usize) -> Schedule {
        let slots = slots.max(1);
        let mut order: Vec<usize> = (0..jobs.len()).collect();
        order.sort_by_key(|&j| (jobs[j].position, j));
        let per = order.len().div_ceil(slots).max(1);
        let regions = order
            .chunks(per)
            .map(|c| {
                let mut r: Vec<usize> = c.to_vec();
                // Largest first; ties keep network order (stable sort).
                r.sort_by(|&a, &b| jobs[b].size.cmp(&jobs[a].size));
                r.into_iter().map(|i| jobs[i].job).collect()
            })
            .chain(std::iter::repeat_with(VecDeque::new))
            .take(slots)
            .collect();
        Schedule {
            regions,
            retry: VecDeque::new(),
        }
    }

    /// The next job for worker slot `slot`.
    pub fn next_for(&mut self, slot: usize) -> Option<usize> {
        if let Some(p) = self.retry.iter().position(|&(_, avoid)| avoid != slot) {
            return self.retry.remove(p).map(|(j, _)| j);
        }
        if let Some(j) = self.regions.get_mut(slot).and_then(|r| r.pop_front()) {
            return Some(j);
        }
        let fullest = (0..self.regions.len()).max_by_key(|&r| self.regions[r].len())?;
        if let Some(j) = self.regions[fullest].pop_front() {
            return Some(j);
        }
        self.retry.pop_front().map(|(j, _)| j)
    }

    /// Puts a job back that failed on slot `failed_on`.
    pub fn requeue(&mut self, job: usize, failed_on: usize) {
        self.retry.push_back((job, failed_on));
    }

    /// Jobs not handed out.
    #[cfg(test)]
    pub fn remaining(&self) -> usize {
        self.retry.len() + self.regions.iter().map(VecDeque::len).sum::<usize>()
    }

    /// Drops every queued job (on interruption); returns them.
    pub fn drain(&mut self) -> Vec<usize> {
        let mut out: Vec<usize> = self.retry.drain(..).map(|(j, _)| j).collect();
        for r in &mut self.regions {
            out.extend(r.drain(..));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slots(sizes: &[u64]) -> Vec<Slot> {
        sizes
            .iter()
            .enumerate()
            .map(|(i, &size)| Slot {
                job: i,
                position: i,
                size,
            })
            .collect()
    }

    #[test]
    fn every_job_once_regions_contiguous_largest_first() {
        let jobs = slots(&[1, 1, 5, 1, 1, 1, 9, 1, 1, 1]);
        let mut s = Schedule::new(&jobs, 2);
        let mut first = Vec::new();
        while let Some(j) = s.regions[0].front().copied() {
            first.push(j);
            s.regions[0].pop_front();
        }
        assert_eq!(
            first,
            vec![2, 0, 1, 3, 4],
            "region 0 is 0..5, largest first"
        );
        let mut s = Schedule::new(&jobs, 2);
        let mut seen = vec![0; jobs.len()];
        while let Some(j) = s.next_for(1) {
            seen[j] += 1;
        }
        assert!(seen.iter().all(|&c| c == 1), "{seen:?}");
        assert_eq!(s.remaining(), 0);
    }

    #[test]
    fn retries_go_first_and_avoid_the_failing_slot() {
        let mut s = Schedule::new(&slots(&[1, 1, 1, 1]), 2);
        let a = s.next_for(0).expect("job");
        s.requeue(a, 0);
        assert_ne!(s.next_for(0), Some(a), "slot 0 failed it");
        assert_eq!(s.next_for(1), Some(a), "slot 1 takes the retry first");
        let mut s = Schedule::new(&slots(&[1]), 1);
        let a = s.next_for(0).expect("job");
        s.requeue(a, 0);
        assert_eq!(s.next_for(0), Some(a), "a single slot still gets it back");
    }

    #[test]
    fn more_slots_than_jobs() {
        let mut s = Schedule::new(&slots(&[1, 2]), 5);
        assert_eq!(s.remaining(), 2);
        assert!(s.next_for(4).is_some());
        assert!(s.next_for(3).is_some());
        assert!(s.next_for(0).is_none());
    }
}
