//! Storage of the table's node values for the lookup: on Linux in memory
//! backed by 2 MiB transparent huge pages where the kernel grants them.
//!
//! A lookup at a random point reads six rows of the grid, each in another
//! 4 KiB page of a 2–5 MB table, so on 4 KiB pages most rows miss the
//! first-level TLB. With 2 MiB pages the whole table is 1–3 TLB entries.
//! The storage is a [`PageVec`] (src/pages.rs, shared with the engine):
//! tables of at least [`PageVec::MAP_THRESHOLD`] bytes sit in a mapping
//! advised for huge pages, smaller ones, and every table where the mapping
//! fails or on other systems, in an ordinary heap vector; the values and
//! the lookup are the same either way.

use std::ops::Deref;

use crate::pages::PageVec;

/// Node values (p, q, ε*, τ̂ per node), read-only after construction.
pub struct NodeValues {
    values: PageVec<[f64; 4]>,
}

impl NodeValues {
    /// Store `values`.
    pub fn new(values: Vec<[f64; 4]>) -> NodeValues {
        NodeValues {
            values: PageVec::from_slice(&values),
        }
    }

    /// Whether the values sit in a huge-page-advised mapping.
    pub fn huge_page_advised(&self) -> bool {
        self.values.huge_page_advised()
    }
}

impl Deref for NodeValues {
    type Target = [[f64; 4]];

    #[inline(always)]
    fn deref(&self) -> &[[f64; 4]] {
        &self.values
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
        // small table (heap) and one of 2.2 MB, above the mapping threshold
        // (1 MiB = 32 768 nodes of 32 bytes) and longer than one huge page.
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
            assert_eq!(
                stored.huge_page_advised(),
                32 * n >= PageVec::<[f64; 4]>::MAP_THRESHOLD
            );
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
