//! Fixed-length arrays in memory advised for 2 MiB transparent huge pages
//! (Linux), for the engine's large per-particle and per-cell arrays and
//! the rule table's node values.
//!
//! Why: at N = 10⁶ the engine touches ~140 MB at random. On 4 KiB pages
//! nearly every access misses the TLB (the second-level TLB of the
//! development machine covers ~6 MB of 4 KiB pages) and costs a page walk;
//! on 2 MiB pages it covers all of it. With the kernel setting
//! `transparent_hugepage/enabled = madvise` (common, and the development
//! machine's) only mappings marked with `madvise(MADV_HUGEPAGE)` get huge
//! pages, and a `Vec`'s allocation is not marked; hence this buffer.
//!
//! [`PageVec`] is generic over `T: Copy` so that any fixed-size array of
//! plain records (particles, predictions, cell heads, a queue's entries)
//! can use it. Arrays below [`PageVec::MAP_THRESHOLD`] bytes, zero-sized
//! types, types aligned to more than a base page, other systems, and
//! failed mappings use an ordinary `Vec`: the contents and every result are
//! the same either way (only the speed differs).

use std::ops::{Deref, DerefMut};
use std::ptr::NonNull;

/// A fixed-length array of `T`, on huge-page-advised memory where possible.
pub struct PageVec<T: Copy> {
    /// First element; valid for `len` initialised elements while `self`
    /// lives (points into `owner`).
    data: NonNull<T>,
    len: usize,
    owner: Owner<T>,
}

/// Who owns the memory `data` points into.
enum Owner<T> {
    /// An ordinary heap vector (its buffer does not move when it does).
    Heap(#[allow(dead_code)] Vec<T>),
    /// An anonymous private mapping: its start and length in bytes, as
    /// given to and returned by `mmap` (for `munmap`).
    #[cfg(target_os = "linux")]
    Mapped { base: NonNull<u8>, mapped: usize },
}

// SAFETY: a `PageVec` owns its memory exclusively (like a `Vec<T>`); the raw
// pointers are never shared with anything else, so it may move to another
// thread when `T` may, and be shared when `T` may.
unsafe impl<T: Copy + Send> Send for PageVec<T> {}
// SAFETY: as above; `&PageVec<T>` only gives `&[T]`.
unsafe impl<T: Copy + Sync> Sync for PageVec<T> {}

/// Huge page size on x86-64 and aarch64 Linux with 4 KiB base pages, bytes.
pub const HUGE_PAGE: usize = 2 << 20;

/// Base page size assumed for alignment, bytes (4 KiB on x86-64 Linux).
const PAGE: usize = 4 << 10;

impl<T: Copy> PageVec<T> {
    /// Arrays of at least this many bytes are mapped (and advised); smaller
    /// ones stay on the heap. The mapping is rounded up to whole huge pages
    /// (at most 2 MiB more address space per array, resident only where a
    /// huge page is granted); at 1 MiB the rounding can at most double an
    /// array, and the arrays that matter (≥ 4 MB at N = 10⁵) grow < 50%.
    pub const MAP_THRESHOLD: usize = 1 << 20;

    /// `len` elements, element `i` = `init(i)`, in index order.
    pub fn from_fn(len: usize, init: impl FnMut(usize) -> T) -> Self {
        #[cfg(target_os = "linux")]
        if let Some(mapping) = map::<T>(len) {
            return Self::fill_mapped(mapping, len, init);
        }
        Self::on_heap((0..len).map(init).collect())
    }

    /// The buffer of `len` elements `init(i)` in a fresh mapping from
    /// [`map`] (base, mapped bytes, aligned data). Owned from the start with
    /// only the written elements counted: if `init` panics, the drop unmaps
    /// the memory.
    #[cfg(target_os = "linux")]
    fn fill_mapped(
        (base, mapped, data): (NonNull<u8>, usize, NonNull<T>),
        len: usize,
        mut init: impl FnMut(usize) -> T,
    ) -> Self {
        let mut filled = PageVec {
            data,
            len: 0,
            owner: Owner::Mapped { base, mapped },
        };
        for i in 0..len {
            // SAFETY: `data` is aligned for T and has room for `len`
            // elements (see `map`); each slot is written exactly once,
            // before it is counted and read.
            unsafe { data.as_ptr().add(i).write(init(i)) };
            filled.len = i + 1;
        }
        filled
    }

    /// `len` copies of `value`.
    pub fn filled(len: usize, value: T) -> Self {
        Self::from_fn(len, |_| value)
    }

    /// A copy of `values`.
    pub fn from_slice(values: &[T]) -> Self {
        Self::from_fn(values.len(), |i| values[i])
    }

    /// `values` on the heap, never mapped (the fall-back; also for tests).
    pub fn on_heap(mut values: Vec<T>) -> Self {
        let data = NonNull::new(values.as_mut_ptr()).unwrap_or(NonNull::dangling());
        PageVec {
            data,
            len: values.len(),
            owner: Owner::Heap(values),
        }
    }

    /// Whether the elements sit in a huge-page-advised mapping (whether the
    /// kernel granted huge pages is its decision: see AnonHugePages in
    /// /proc/self/smaps).
    pub fn huge_page_advised(&self) -> bool {
        match self.owner {
            Owner::Heap(_) => false,
            #[cfg(target_os = "linux")]
            Owner::Mapped { .. } => true,
        }
    }

    /// Bytes of the elements (what the array needs; the mapping's rounding
    /// to whole huge pages is address space, see [`Self::MAP_THRESHOLD`]).
    pub fn bytes(&self) -> usize {
        std::mem::size_of::<T>() * self.len
    }
}

/// Map room for `len` elements of `T` at a 2 MiB boundary and advise huge
/// pages; `None` (use the heap) for small arrays, zero-sized or overaligned
/// types, and failures. Returns the mapping's base and length (for munmap)
/// and the first element. The memory is zeroed by the kernel but not yet
/// valid `T`s: the caller writes every element before reading it.
#[cfg(target_os = "linux")]
fn map<T: Copy>(len: usize) -> Option<(NonNull<u8>, usize, NonNull<T>)> {
    let size = std::mem::size_of::<T>();
    if size == 0 || std::mem::align_of::<T>() > PAGE {
        return None;
    }
    let bytes = size.checked_mul(len)?;
    if bytes < PageVec::<T>::MAP_THRESHOLD {
        return None;
    }
    let advised = bytes.div_ceil(HUGE_PAGE).checked_mul(HUGE_PAGE)?;
    // one huge page more, so that a 2 MiB boundary lies within the first
    let mapped = advised.checked_add(HUGE_PAGE)?;
    // SAFETY: an anonymous private mapping; no pointer is passed in.
    let base = unsafe {
        libc::mmap(
            std::ptr::null_mut(),
            mapped,
            libc::PROT_READ | libc::PROT_WRITE,
            libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
            -1,
            0,
        )
    };
    if base == libc::MAP_FAILED {
        return None;
    }
    let base = NonNull::new(base.cast::<u8>())?;
    let offset = (HUGE_PAGE - base.as_ptr() as usize % HUGE_PAGE) % HUGE_PAGE;
    // SAFETY: offset < HUGE_PAGE, so [aligned, aligned + advised) lies inside
    // the mapping of `mapped` = advised + HUGE_PAGE bytes.
    let aligned = unsafe { base.add(offset) };
    // The advice must precede the first touch (pages are then faulted in as
    // huge pages). Its failure only costs speed.
    // SAFETY: the advised range lies inside the mapping (above).
    unsafe {
        libc::madvise(aligned.as_ptr().cast(), advised, libc::MADV_HUGEPAGE);
    }
    // 2 MiB alignment implies T's alignment (≤ 4 KiB, checked above).
    Some((base, mapped, aligned.cast::<T>()))
}

impl<T: Copy> Drop for PageVec<T> {
    fn drop(&mut self) {
        // T: Copy has no destructor; only the memory goes.
        #[cfg(target_os = "linux")]
        if let Owner::Mapped { base, mapped } = self.owner {
            // SAFETY: base/mapped are exactly what mmap returned and was
            // asked for; nothing points into the mapping after self.
            unsafe {
                libc::munmap(base.as_ptr().cast(), mapped);
            }
        }
    }
}

impl<T: Copy> Deref for PageVec<T> {
    type Target = [T];

    #[inline(always)]
    fn deref(&self) -> &[T] {
        // SAFETY: `data` points to `len` initialised elements owned by self.
        unsafe { std::slice::from_raw_parts(self.data.as_ptr(), self.len) }
    }
}

impl<T: Copy> DerefMut for PageVec<T> {
    #[inline(always)]
    fn deref_mut(&mut self) -> &mut [T] {
        // SAFETY: as in `deref`, and `&mut self` is exclusive.
        unsafe { std::slice::from_raw_parts_mut(self.data.as_ptr(), self.len) }
    }
}

impl<T: Copy> Clone for PageVec<T> {
    fn clone(&self) -> Self {
        Self::from_slice(self)
    }
}

impl<T: Copy + std::fmt::Debug> std::fmt::Debug for PageVec<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PageVec")
            .field("len", &self.len)
            .field("huge_page_advised", &self.huge_page_advised())
            .finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 64-byte aligned record like the engine's particle records.
    #[derive(Clone, Copy, Debug, PartialEq)]
    #[repr(C, align(64))]
    struct Line {
        x: f64,
        k: u32,
    }

    #[test]
    fn contents_are_the_initialiser_values_mapped_or_not() {
        // Reference: the initialiser itself (storage must not alter a bit),
        // below the threshold (heap), just above it, and across several huge
        // pages with a partial last one (3.5 MiB of 64-byte records).
        let threshold = PageVec::<Line>::MAP_THRESHOLD / 64;
        for n in [
            0usize,
            1,
            1000,
            threshold,
            3 * HUGE_PAGE / 64 + HUGE_PAGE / 128,
        ] {
            let make = |i: usize| Line {
                x: i as f64 * 0.5 - 3.0,
                k: (i as u32).wrapping_mul(2_654_435_761),
            };
            let stored = PageVec::from_fn(n, make);
            let expected: Vec<Line> = (0..n).map(make).collect();
            assert_eq!(&*stored, &expected[..], "n = {n}");
            assert_eq!(stored.len(), n);
            assert_eq!(stored.bytes(), 64 * n);
            assert_eq!(stored.as_ptr() as usize % 64, 0, "alignment, n = {n}");
            #[cfg(target_os = "linux")]
            assert_eq!(stored.huge_page_advised(), n >= threshold, "n = {n}");
            let copy = stored.clone();
            assert_eq!(&*copy, &expected[..]);
            assert_eq!(copy.huge_page_advised(), stored.huge_page_advised());
        }
    }

    #[test]
    fn writes_read_back_and_the_heap_fall_back_is_identical() {
        // Reference: a Vec given the same writes.
        let n = 600_000; // 4.8 MB of u64: mapped
        let mut mapped = PageVec::filled(n, 7u64);
        let mut heap = PageVec::on_heap(vec![7u64; n]);
        let mut plain = vec![7u64; n];
        assert!(!heap.huge_page_advised());
        for i in (0..n).step_by(997) {
            let v = (i as u64) << 3 | 5;
            mapped[i] = v;
            heap[i] = v;
            plain[i] = v;
        }
        mapped.swap(0, n - 1);
        heap.swap(0, n - 1);
        plain.swap(0, n - 1);
        assert_eq!(&*mapped, &plain[..]);
        assert_eq!(&*heap, &plain[..]);
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_panicking_initialiser_unmaps_what_it_had_mapped() {
        // Reference: the kernel — msync(2) fails with ENOMEM on an address
        // range that is not mapped, and succeeds on a mapped one.
        let mapped_now = |base: NonNull<u8>, bytes: usize| {
            // SAFETY: msync only inspects the range; no memory is touched.
            unsafe { libc::msync(base.as_ptr().cast(), bytes, libc::MS_ASYNC) == 0 }
        };
        let n = 1 << 18; // 2 MiB of u64: mapped
        let mapping = map::<u64>(n).expect("an anonymous mapping of 4 MiB");
        let (base, bytes) = (mapping.0, mapping.1);
        assert!(mapped_now(base, bytes));
        let outcome = std::panic::catch_unwind(|| {
            PageVec::<u64>::fill_mapped(mapping, n, |i| if i == n / 2 { panic!("stop") } else { 1 })
        });
        assert!(outcome.is_err());
        assert!(!mapped_now(base, bytes), "the mapping outlived the panic");
    }

    #[test]
    fn buffers_move_between_threads() {
        // Reference: the engine is moved into rayon jobs, which needs Send
        // (compile time); the contents survive the move.
        fn sendable<T: Send + Sync>() {}
        sendable::<PageVec<Line>>();
        let values = PageVec::from_fn(300_000, |i| i as u32);
        let back = std::thread::spawn(move || values.iter().map(|&v| v as u64).sum::<u64>())
            .join()
            .unwrap();
        assert_eq!(back, 299_999 * 300_000 / 2);
    }
}
