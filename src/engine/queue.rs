//! The event queue: one entry per particle (its next event), keyed by
//! absolute event time. [`EventQueue`] is an indexed 4-ary min-heap (the
//! four children of a node fill one aligned 64-byte cache line);
//! [`BlockQueue`] (the fall-back) keeps the particles' times in blocks of 16 and an
//! [`EventQueue`] over the blocks' minima. The default is the calendar
//! queue ([`super::calendar`]).
//!
//! Why indexed and not lazy deletion: with one entry per particle every
//! re-prediction *replaces* the particle's entry, so the queue never holds
//! stale entries and stays at exactly N entries (no growth, no purge). An
//! update is one sift, O(log N). The calendar queue ([`super::calendar`]),
//! O(1) amortised, needed a robust day width and a sorted current day to
//! survive a lattice start; with them it takes about half the block
//! queue's instructions (BENCHMARKS.md, "Event engine", "Measured choices").

use crate::pages::PageVec;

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
    /// Call `hint` with particles likely to hold one of the next few events
    /// (for prefetching their state); none by default.
    #[inline(always)]
    fn upcoming(&self, hint: impl FnMut(usize)) {
        let _ = hint;
    }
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
    #[inline(always)]
    fn upcoming(&self, hint: impl FnMut(usize)) {
        self.children_of_root(hint);
    }
}

/// Children per node.
const ARITY: usize = 4;

/// Unused entries before the root, so that the four children of every node
/// (logical 4k + 1 … 4k + 4, stored at 4(k + 1) … 4(k + 1) + 3) fill one
/// aligned cache line.
const PAD: usize = ARITY - 1;

/// One heap entry: event time (s) and particle.
#[derive(Clone, Copy)]
#[repr(C)]
struct Entry {
    time: f64,
    particle: u32,
}

/// Four entries, one 64-byte cache line.
#[derive(Clone, Copy)]
#[repr(C, align(64))]
struct Line([Entry; ARITY]);

/// Indexed 4-ary min-heap over particle ids `0..n` with `f64` keys. The
/// entries are stored from index `PAD` = 3 on in 64-byte aligned lines, so a
/// sift-down reads one cache line per level (unaligned, four 16-byte
/// children straddle two lines three times in four).
pub struct EventQueue {
    /// entries in heap order, logical index k at `PAD + k`.
    lines: Vec<Line>,
    len: usize,
    /// logical position of each particle in the heap.
    slot: Vec<u32>,
}

impl EventQueue {
    /// A queue holding every particle `0..n` at time +∞.
    pub fn new(n: usize) -> Self {
        let empty = Entry {
            time: f64::INFINITY,
            particle: u32::MAX,
        };
        let mut queue = EventQueue {
            lines: vec![Line([empty; ARITY]); (n + PAD).div_ceil(ARITY)],
            len: n,
            slot: (0..n as u32).collect(),
        };
        for k in 0..n {
            *queue.entry_mut(k) = Entry {
                time: f64::INFINITY,
                particle: k as u32,
            };
        }
        queue
    }

    #[inline(always)]
    fn base(&self) -> *const Entry {
        self.lines.as_ptr() as *const Entry
    }

    #[inline(always)]
    fn base_mut(&mut self) -> *mut Entry {
        self.lines.as_mut_ptr() as *mut Entry
    }

    /// Entry at logical index `k` (< len).
    #[inline(always)]
    fn entry(&self, k: usize) -> Entry {
        debug_assert!(k < self.len);
        // SAFETY: k < len and lines hold PAD + len entries.
        unsafe { *self.base().add(PAD + k) }
    }

    #[inline(always)]
    fn entry_mut(&mut self, k: usize) -> &mut Entry {
        debug_assert!(k < self.len);
        // SAFETY: as in `entry`.
        unsafe { &mut *self.base_mut().add(PAD + k) }
    }

    /// Set every key at once and rebuild the heap in O(n).
    pub fn rebuild(&mut self, times: impl Fn(usize) -> f64) {
        for i in 0..self.len {
            *self.entry_mut(i) = Entry {
                time: times(i),
                particle: i as u32,
            };
            self.slot[i] = i as u32;
        }
        for k in (0..self.len / ARITY + 1).rev() {
            if k < self.len {
                self.sift_down(k);
            }
        }
    }

    /// Earliest (time, particle), if any particle exists.
    #[inline(always)]
    pub fn peek(&self) -> Option<(f64, usize)> {
        (self.len > 0).then(|| {
            let e = self.entry(0);
            (e.time, e.particle as usize)
        })
    }

    /// Set the event time of `particle` to `time`.
    #[inline]
    pub fn update(&mut self, particle: usize, time: f64) {
        let k = self.slot[particle] as usize;
        let old = self.entry(k).time;
        self.entry_mut(k).time = time;
        if time < old {
            self.sift_up(k);
        } else {
            self.sift_down(k);
        }
    }

    /// The particles in the root's children (the next minimum is among
    /// them unless an update moves another entry up).
    #[inline(always)]
    pub fn children_of_root(&self, mut visit: impl FnMut(usize)) {
        for k in 1..self.len.min(ARITY + 1) {
            visit(self.entry(k).particle as usize);
        }
    }

    /// Event time currently stored for `particle`.
    pub fn time_of(&self, particle: usize) -> f64 {
        self.entry(self.slot[particle] as usize).time
    }

    /// Bytes of heap memory per particle (16-byte entries, 4-byte slots;
    /// the three padding entries are not counted).
    pub const BYTES_PER_PARTICLE: usize = std::mem::size_of::<Entry>() + std::mem::size_of::<u32>();

    #[inline]
    fn sift_up(&mut self, mut k: usize) {
        let entry = self.entry(k);
        while k > 0 {
            let parent = (k - 1) / ARITY;
            let above = self.entry(parent);
            if above.time <= entry.time {
                break;
            }
            *self.entry_mut(k) = above;
            self.slot[above.particle as usize] = k as u32;
            k = parent;
        }
        *self.entry_mut(k) = entry;
        self.slot[entry.particle as usize] = k as u32;
    }

    #[inline]
    fn sift_down(&mut self, mut k: usize) {
        let n = self.len;
        let entry = self.entry(k);
        let heap = self.base_mut();
        let slot = self.slot.as_mut_ptr();
        loop {
            let first = ARITY * k + 1;
            let (child, best) = if first + ARITY <= n {
                // SAFETY: first + 3 < n, all four children exist (one line).
                unsafe {
                    let c = heap.add(PAD + first);
                    let t = [
                        (*c).time,
                        (*c.add(1)).time,
                        (*c.add(2)).time,
                        (*c.add(3)).time,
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
                let mut best = self.entry(first).time;
                for c in first + 1..n {
                    let t = self.entry(c).time;
                    if t < best {
                        best = t;
                        child = c;
                    }
                }
                (child, best)
            } else {
                break;
            };
            if best >= entry.time {
                break;
            }
            // SAFETY: k and child are < n; ids are < slot.len().
            unsafe {
                let moved = *heap.add(PAD + child);
                *heap.add(PAD + k) = moved;
                *slot.add(moved.particle as usize) = k as u32;
            }
            k = child;
        }
        *self.entry_mut(k) = entry;
        self.slot[entry.particle as usize] = k as u32;
    }
}

/// Particles per block of [`BlockQueue`].
pub const BLOCK: usize = 16;

/// Two-level queue: particles in blocks of [`BLOCK`] consecutive ids, each
/// block keyed by its earliest event in an indexed 4-ary heap over the
/// blocks ([`EventQueue`], N / 16 entries).
///
/// Why: at N = 10⁶ the per-particle heap (16 MB of entries, 4 MB of slots)
/// misses the caches on its lower levels, and every sift level writes the
/// slot of a random particle. Here an update only touches the block's 16
/// times (two cache lines) unless the block's minimum changes — a partner
/// re-predicted later than its block's minimum costs no heap operation at
/// all — and the heap over the blocks is 16 times smaller (1.3 MB at
/// N = 10⁶). Ties inside a block go to the lowest id. Measured against the
/// heap and other block sizes: BENCHMARKS.md ("Tried and not kept").
pub struct BlockQueue {
    /// event time of each particle (s), padded with +∞ to whole blocks.
    times: PageVec<f64>,
    /// earliest time of each block and the particle holding it.
    block_min: Vec<f64>,
    block_arg: Vec<u32>,
    heap: EventQueue,
    particles: usize,
}

impl BlockQueue {
    /// Earliest (time, particle) of block `b`, lowest id on ties.
    #[inline(always)]
    fn scan(&self, b: usize) -> (f64, u32) {
        let times = &self.times[b * BLOCK..(b + 1) * BLOCK];
        let mut best = (times[0], 0usize);
        for (k, &t) in times.iter().enumerate().skip(1) {
            if t < best.0 {
                best = (t, k);
            }
        }
        (best.0, (b * BLOCK + best.1) as u32)
    }
}

impl Scheduler for BlockQueue {
    fn with_particles(n: usize) -> Self {
        let blocks = n.div_ceil(BLOCK);
        BlockQueue {
            times: PageVec::filled(blocks * BLOCK, f64::INFINITY),
            block_min: vec![f64::INFINITY; blocks],
            block_arg: (0..blocks).map(|b| (b * BLOCK) as u32).collect(),
            heap: EventQueue::new(blocks),
            particles: n,
        }
    }

    fn rebuild(&mut self, times: impl Fn(usize) -> f64) {
        let n = self.times.len();
        for i in 0..n {
            self.times[i] = if i < self.particles {
                times(i)
            } else {
                f64::INFINITY
            };
        }
        for b in 0..self.block_min.len() {
            let (t, i) = self.scan(b);
            self.block_min[b] = t;
            self.block_arg[b] = i;
        }
        let block_min = &self.block_min;
        self.heap.rebuild(|b| block_min[b]);
    }

    #[inline(always)]
    fn peek(&mut self) -> Option<(f64, usize)> {
        self.heap
            .peek()
            .map(|(t, b)| (t, self.block_arg[b] as usize))
    }

    #[inline]
    fn update(&mut self, particle: usize, time: f64) {
        let b = particle / BLOCK;
        self.times[particle] = time;
        let (min, arg) = (self.block_min[b], self.block_arg[b]);
        if time < min || (time == min && (particle as u32) < arg) {
            self.block_min[b] = time;
            self.block_arg[b] = particle as u32;
            self.heap.update(b, time);
        } else if particle as u32 == arg {
            let (t, i) = self.scan(b);
            self.block_min[b] = t;
            self.block_arg[b] = i;
            if t != min {
                self.heap.update(b, t);
            }
        }
    }

    #[inline(always)]
    fn upcoming(&self, mut hint: impl FnMut(usize)) {
        self.heap
            .children_of_root(|b| hint(self.block_arg[b] as usize));
    }

    fn bytes_per_particle(&self) -> f64 {
        let n = self.particles.max(1) as f64;
        (8 * self.times.len() + (8 + 4 + EventQueue::BYTES_PER_PARTICLE) * self.block_min.len())
            as f64
            / n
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

    /// Reference for the queue tests: the smallest key and the first
    /// particle holding it, by a linear search.
    fn linear_minimum(keys: &[f64]) -> (f64, usize) {
        keys.iter().enumerate().fold(
            (f64::INFINITY, 0),
            |b, (k, &t)| if t < b.0 { (t, k) } else { b },
        )
    }

    #[test]
    fn matches_a_linear_search_under_random_updates() {
        // Reference: the minimum of the same keys by a linear search, for a
        // size whose last node has fewer than four children.
        use rand::{RngExt, SeedableRng};
        let n = 1003;
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let mut keys: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..1.0)).collect();
        let mut q = EventQueue::new(n);
        q.rebuild(|i| keys[i]);
        for _ in 0..20_000 {
            let (t, i) = q.peek().unwrap();
            let reference = linear_minimum(&keys);
            assert_eq!((t, i), reference);
            keys[i] = t + rng.random_range(0.0..1.0);
            q.update(i, keys[i]);
            let other = rng.random_range(0..n);
            keys[other] = t + rng.random_range(0.0..2.0);
            q.update(other, keys[other]);
            assert_eq!(q.time_of(other), keys[other]);
        }
    }

    #[test]
    fn block_queue_matches_a_linear_search_under_random_updates() {
        // Reference: the minimum of the same keys by a linear search; on
        // ties (frequent with the coarse keys below) any particle holding
        // the minimum is right. 1003 particles leave a partly padded last
        // block.
        use rand::{RngExt, SeedableRng};
        let n = 1003;
        let mut rng = rand_pcg::Pcg64::seed_from_u64(4);
        let coarse = |x: f64| (x * 64.0).floor() / 64.0;
        let mut keys: Vec<f64> = (0..n).map(|_| coarse(rng.random_range(0.0..1.0))).collect();
        keys[5] = f64::INFINITY;
        let mut q = BlockQueue::with_particles(n);
        q.rebuild(|i| keys[i]);
        for _ in 0..20_000 {
            let (t, i) = q.peek().unwrap();
            let reference = linear_minimum(&keys);
            assert_eq!(t, reference.0);
            assert_eq!(keys[i], t, "particle {i} does not hold the minimum");
            keys[i] = t + coarse(rng.random_range(0.0..1.0));
            q.update(i, keys[i]);
            let other = rng.random_range(0..n);
            keys[other] = if other % 97 == 0 {
                f64::INFINITY
            } else {
                t + coarse(rng.random_range(0.0..2.0))
            };
            q.update(other, keys[other]);
        }
    }
}
