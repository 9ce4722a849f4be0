//! The event queue: one entry per particle (its next event), in an indexed
//! 4-ary min-heap keyed by absolute event time (the four children of a node
//! are adjacent: 64 bytes, one cache line).
//!
//! Why indexed and not lazy deletion: with one entry per particle every
//! re-prediction *replaces* the particle's entry, so the queue never holds
//! stale entries and stays at exactly N entries (no growth, no purge). An
//! update is one sift, O(log N). This heap is the engine's default: the
//! calendar queue ([`super::calendar`]) is a few per cent faster in a
//! steady gas but degrades badly when its day width is mis-estimated (from a
//! lattice start, whose event times have a heavy tail), measured in
//! BENCHMARKS.md ("queue").

/// What the event loop needs from a priority queue with one entry per
/// particle. Keys are absolute event times (s), never earlier than the
/// current minimum when set.
pub trait Scheduler {
    /// A queue holding every particle `0..n` at time +∞.
    fn with_particles(n: usize) -> Self;
    /// Set every key at once.
    fn rebuild(&mut self, times: impl Fn(usize) -> f64);
    /// Earliest (time, particle), if any particle exists.
    fn peek(&mut self) -> Option<(f64, usize)>;
    /// Set the event time of `particle` to `time`.
    fn update(&mut self, particle: usize, time: f64);
    /// Bytes of memory per particle.
    fn bytes_per_particle(&self) -> f64;
}

impl Scheduler for EventQueue {
    fn with_particles(n: usize) -> Self {
        EventQueue::new(n)
    }
    fn rebuild(&mut self, times: impl Fn(usize) -> f64) {
        EventQueue::rebuild(self, times)
    }
    #[inline(always)]
    fn peek(&mut self) -> Option<(f64, usize)> {
        EventQueue::peek(self)
    }
    #[inline(always)]
    fn update(&mut self, particle: usize, time: f64) {
        EventQueue::update(self, particle, time)
    }
    fn bytes_per_particle(&self) -> f64 {
        Self::BYTES_PER_PARTICLE as f64
    }
}

/// Children per node.
const ARITY: usize = 4;

/// Indexed 4-ary min-heap over particle ids `0..n` with `f64` keys.
pub struct EventQueue {
    /// (time, particle) in heap order.
    heap: Vec<(f64, u32)>,
    /// position of each particle in `heap`.
    slot: Vec<u32>,
}

impl EventQueue {
    /// A queue holding every particle `0..n` at time +∞.
    pub fn new(n: usize) -> Self {
        EventQueue {
            heap: (0..n as u32).map(|i| (f64::INFINITY, i)).collect(),
            slot: (0..n as u32).collect(),
        }
    }

    /// Set every key at once and rebuild the heap in O(n).
    pub fn rebuild(&mut self, times: impl Fn(usize) -> f64) {
        for (i, entry) in self.heap.iter_mut().enumerate() {
            *entry = (times(i), i as u32);
        }
        for (k, &(_, i)) in self.heap.iter().enumerate() {
            self.slot[i as usize] = k as u32;
        }
        for k in (0..self.heap.len() / ARITY + 1).rev() {
            self.sift_down(k);
        }
    }

    /// Earliest (time, particle), if any particle exists.
    #[inline(always)]
    pub fn peek(&self) -> Option<(f64, usize)> {
        self.heap.first().map(|&(t, i)| (t, i as usize))
    }

    /// Set the event time of `particle` to `time`.
    #[inline]
    pub fn update(&mut self, particle: usize, time: f64) {
        let k = self.slot[particle] as usize;
        let old = self.heap[k].0;
        self.heap[k].0 = time;
        if time < old {
            self.sift_up(k);
        } else {
            self.sift_down(k);
        }
    }

    /// Event time currently stored for `particle`.
    pub fn time_of(&self, particle: usize) -> f64 {
        self.heap[self.slot[particle] as usize].0
    }

    /// Bytes of heap memory per particle.
    pub const BYTES_PER_PARTICLE: usize =
        std::mem::size_of::<(f64, u32)>() + std::mem::size_of::<u32>();

    #[inline]
    fn sift_up(&mut self, mut k: usize) {
        let entry = self.heap[k];
        while k > 0 {
            let parent = (k - 1) / ARITY;
            if self.heap[parent].0 <= entry.0 {
                break;
            }
            self.heap[k] = self.heap[parent];
            self.slot[self.heap[k].1 as usize] = k as u32;
            k = parent;
        }
        self.heap[k] = entry;
        self.slot[entry.1 as usize] = k as u32;
    }

    #[inline]
    fn sift_down(&mut self, mut k: usize) {
        let n = self.heap.len();
        let entry = self.heap[k];
        let heap = self.heap.as_mut_ptr();
        let slot = self.slot.as_mut_ptr();
        loop {
            let first = ARITY * k + 1;
            let (child, best) = if first + ARITY <= n {
                // SAFETY: first + 3 < n, all four children exist.
                unsafe {
                    let t = [
                        (*heap.add(first)).0,
                        (*heap.add(first + 1)).0,
                        (*heap.add(first + 2)).0,
                        (*heap.add(first + 3)).0,
                    ];
                    let (a, ta) = if t[1] < t[0] {
                        (first + 1, t[1])
                    } else {
                        (first, t[0])
                    };
                    let (b, tb) = if t[3] < t[2] {
                        (first + 3, t[3])
                    } else {
                        (first + 2, t[2])
                    };
                    if tb < ta { (b, tb) } else { (a, ta) }
                }
            } else if first < n {
                let mut child = first;
                let mut best = self.heap[first].0;
                for c in first + 1..n {
                    let t = self.heap[c].0;
                    if t < best {
                        best = t;
                        child = c;
                    }
                }
                (child, best)
            } else {
                break;
            };
            if best >= entry.0 {
                break;
            }
            // SAFETY: k and child are < n; ids are < slot.len().
            unsafe {
                let moved = *heap.add(child);
                *heap.add(k) = moved;
                *slot.add(moved.1 as usize) = k as u32;
            }
            k = child;
        }
        self.heap[k] = entry;
        self.slot[entry.1 as usize] = k as u32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pops_in_time_order_after_updates() {
        // Reference: a sorted list of the same keys.
        let mut q = EventQueue::new(50);
        let key = |i: usize| ((i * 37) % 50) as f64 + 0.5;
        q.rebuild(key);
        for i in (0..50).step_by(3) {
            q.update(i, 100.0 - i as f64);
        }
        let mut expected: Vec<(f64, usize)> = (0..50)
            .map(|i| (if i % 3 == 0 { 100.0 - i as f64 } else { key(i) }, i))
            .collect();
        expected.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
        for &(t, i) in &expected {
            let (tq, iq) = q.peek().unwrap();
            assert_eq!((tq, iq), (t, i));
            q.update(iq, f64::INFINITY);
        }
    }
}
