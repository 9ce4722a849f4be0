//! Storage of the table's node values for the lookup: on Linux in memory
//! backed by 2 MiB transparent huge pages where the kernel grants them.
//!
//! A lookup at a random point reads six rows of the grid, each in another
//! 4 KiB page of a 2–5 MB table, so on 4 KiB pages most rows miss the
//! first-level TLB. With 2 MiB pages the whole table is 1–3 TLB entries
//! (only whole huge pages are advised: tables below 2 MiB stay on the heap
//! and the tail beyond the last whole huge page uses base pages, so no
//! memory is spent on rounding up).
//! The kernel's setting `transparent_hugepage/enabled = madvise` (common)
//! grants huge pages only to mappings marked with `madvise(MADV_HUGEPAGE)`,
//! which a `Vec`'s allocation is not; hence this buffer. If the mapping or
//! the advice fails, or on other systems, it is an ordinary heap vector:
//! the values and the lookup are the same either way.

use std::ops::Deref;

/// Node values (p, q, ε*, τ̂ per node), read-only after construction.
pub struct NodeValues {
    storage: Storage,
}

enum Storage {
    Heap(Vec<[f64; 4]>),
    #[cfg(target_os = "linux")]
    Mapped(Mapping),
}

/// An anonymous private mapping holding `len` nodes from `data`.
#[cfg(target_os = "linux")]
struct Mapping {
    /// Start of the whole mapping and its length in bytes (for munmap).
    base: *mut libc::c_void,
    mapped: usize,
    /// First node (2 MiB aligned inside the mapping).
    data: *const [f64; 4],
    len: usize,
}

// SAFETY: the mapping is owned exclusively by its `Mapping` and is never
// written after construction; shared reads from several threads are sound.
#[cfg(target_os = "linux")]
unsafe impl Send for Mapping {}
// SAFETY: as above (read-only after construction).
#[cfg(target_os = "linux")]
unsafe impl Sync for Mapping {}

#[cfg(target_os = "linux")]
impl Drop for Mapping {
    fn drop(&mut self) {
        // SAFETY: base/mapped are exactly what mmap returned and was asked for.
        unsafe {
            libc::munmap(self.base, self.mapped);
        }
    }
}

/// Huge page size on x86-64 and aarch64 Linux with 4 KiB base pages.
#[cfg(target_os = "linux")]
const HUGE_PAGE: usize = 2 << 20;

/// Base page size (4 KiB on x86-64 Linux; a larger one only makes the
/// rounding below coarser than needed).
#[cfg(target_os = "linux")]
const PAGE: usize = 4 << 10;

impl NodeValues {
    /// Store `values`.
    pub fn new(values: Vec<[f64; 4]>) -> NodeValues {
        #[cfg(target_os = "linux")]
        if let Some(mapping) = Mapping::new(&values) {
            return NodeValues {
                storage: Storage::Mapped(mapping),
            };
        }
        NodeValues {
            storage: Storage::Heap(values),
        }
    }

    /// Whether the values sit in a huge-page-advised mapping.
    pub fn huge_page_advised(&self) -> bool {
        match self.storage {
            Storage::Heap(_) => false,
            #[cfg(target_os = "linux")]
            Storage::Mapped(_) => true,
        }
    }
}

#[cfg(target_os = "linux")]
impl Mapping {
    fn new(values: &[[f64; 4]]) -> Option<Mapping> {
        let bytes = std::mem::size_of_val(values);
        // Only whole huge pages are advised; the tail (and a table below
        // 2 MiB, which stays on the heap) uses base pages, so the resident
        // memory is the table's size, not its size rounded up to 2 MiB.
        let advised = bytes / HUGE_PAGE * HUGE_PAGE;
        if advised == 0 {
            return None;
        }
        let rounded = bytes.div_ceil(PAGE) * PAGE;
        let mapped = rounded + HUGE_PAGE;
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
        let offset = (HUGE_PAGE - base as usize % HUGE_PAGE) % HUGE_PAGE;
        // SAFETY: offset < HUGE_PAGE, so offset + rounded <= mapped.
        let aligned = unsafe { base.cast::<u8>().add(offset) };
        // The advice must precede the first touch: pages are then faulted
        // in as huge pages. Its failure only costs speed.
        // SAFETY: [aligned, aligned + advised) lies inside the mapping.
        unsafe {
            libc::madvise(aligned.cast(), advised, libc::MADV_HUGEPAGE);
        }
        let data = aligned.cast::<[f64; 4]>();
        // SAFETY: the destination holds rounded >= bytes writable bytes,
        // aligned to 2 MiB (hence to [f64; 4]); the regions do not overlap.
        unsafe {
            std::ptr::copy_nonoverlapping(values.as_ptr(), data, values.len());
        }
        Some(Mapping {
            base,
            mapped,
            data,
            len: values.len(),
        })
    }
}

impl Deref for NodeValues {
    type Target = [[f64; 4]];

    #[inline(always)]
    fn deref(&self) -> &[[f64; 4]] {
        match &self.storage {
            Storage::Heap(v) => v,
            #[cfg(target_os = "linux")]
            // SAFETY: data points to len initialised nodes that live as long
            // as the mapping, i.e. as long as self.
            Storage::Mapped(m) => unsafe { std::slice::from_raw_parts(m.data, m.len) },
        }
    }
}

impl Clone for NodeValues {
    fn clone(&self) -> NodeValues {
        NodeValues::new(self.to_vec())
    }
}

impl PartialEq for NodeValues {
    fn eq(&self, other: &NodeValues) -> bool {
        **self == **other
    }
}

impl std::fmt::Debug for NodeValues {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NodeValues")
            .field("len", &self.len())
            .field("huge_page_advised", &self.huge_page_advised())
            .finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stored_values_read_back_unchanged() {
        // Reference: the input itself (storage must not alter a bit), for a
        // small table (heap) and one above the mapping threshold (2 MiB =
        // 65 536 nodes), whose tail lies beyond the advised huge page.
        for n in [10usize, 70_000] {
            let values: Vec<[f64; 4]> = (0..n)
                .map(|i| {
                    let x = i as f64;
                    [x, -x * 0.5, 1.0 / (x + 1.0), x.sqrt()]
                })
                .collect();
            let stored = NodeValues::new(values.clone());
            assert_eq!(&*stored, &values[..]);
            assert_eq!(&*stored.clone(), &values[..]);
            assert_eq!(stored, stored.clone());
            #[cfg(target_os = "linux")]
            assert_eq!(stored.huge_page_advised(), n >= 65_536);
        }
    }

    #[test]
    fn tables_stay_shareable_between_threads() {
        // Reference: the engine and DSMC hold tables in `Arc`s across rayon
        // threads, which needs Send + Sync (checked at compile time).
        fn shareable<T: Send + Sync>() {}
        shareable::<NodeValues>();
        shareable::<crate::rule::RuleTable>();
    }
}
