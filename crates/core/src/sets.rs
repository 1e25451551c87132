//! Sets of candidates: the knowledge states, maximal sets and policies'
//! subgoal sets are all subsets of at most [`MAX_CANDIDATES`] candidates,
//! kept as the bits of one word.

use std::fmt;

/// Most candidates one analysis takes on.
pub const MAX_CANDIDATES: usize = 64;

/// A candidate's place in the analysis's candidate list (state order).
pub type CandidateIndex = usize;

/// A set of candidate indices.
#[derive(Clone, Copy, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct CandidateSet(u64);

impl CandidateSet {
    /// No candidate.
    pub const EMPTY: CandidateSet = CandidateSet(0);

    /// The first `n` candidates (`n` ≤ [`MAX_CANDIDATES`]).
    pub fn full(n: usize) -> CandidateSet {
        debug_assert!(n <= MAX_CANDIDATES);
        CandidateSet(if n >= 64 { u64::MAX } else { (1u64 << n) - 1 })
    }

    /// Just `i`.
    pub fn single(i: CandidateIndex) -> CandidateSet {
        CandidateSet(1u64 << i)
    }

    /// The set with these bits (the stored form).
    pub fn from_bits(bits: u64) -> CandidateSet {
        CandidateSet(bits)
    }

    /// The bits (the stored form).
    pub fn bits(self) -> u64 {
        self.0
    }

    /// Whether `i` is in the set.
    pub fn contains(self, i: CandidateIndex) -> bool {
        self.0 >> i & 1 == 1
    }

    /// Adds `i`.
    pub fn insert(&mut self, i: CandidateIndex) {
        self.0 |= 1u64 << i;
    }

    /// Removes `i`.
    pub fn remove(&mut self, i: CandidateIndex) {
        self.0 &= !(1u64 << i);
    }

    /// The set with `i` added.
    pub fn with(self, i: CandidateIndex) -> CandidateSet {
        CandidateSet(self.0 | 1u64 << i)
    }

    /// The set with `i` removed.
    pub fn without(self, i: CandidateIndex) -> CandidateSet {
        CandidateSet(self.0 & !(1u64 << i))
    }

    /// Number of members.
    pub fn len(self) -> usize {
        self.0.count_ones() as usize
    }

    /// Whether the set has no member.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The least member.
    pub fn first(self) -> Option<CandidateIndex> {
        (self.0 != 0).then(|| self.0.trailing_zeros() as usize)
    }

    /// The set holding only the least member (empty when empty).
    pub fn lowest(self) -> CandidateSet {
        CandidateSet(self.0 & self.0.wrapping_neg())
    }

    /// Whether every member of `self` is in `other`.
    pub fn is_subset(self, other: CandidateSet) -> bool {
        self.0 & !other.0 == 0
    }

    /// Whether the two sets share no member.
    pub fn is_disjoint(self, other: CandidateSet) -> bool {
        self.0 & other.0 == 0
    }

    /// Members of either.
    pub fn union(self, other: CandidateSet) -> CandidateSet {
        CandidateSet(self.0 | other.0)
    }

    /// Members of both.
    pub fn intersection(self, other: CandidateSet) -> CandidateSet {
        CandidateSet(self.0 & other.0)
    }

    /// Members of `self` not in `other`.
    pub fn difference(self, other: CandidateSet) -> CandidateSet {
        CandidateSet(self.0 & !other.0)
    }

    /// Members in increasing order.
    pub fn iter(self) -> Members {
        Members(self.0)
    }
}

impl IntoIterator for CandidateSet {
    type Item = CandidateIndex;
    type IntoIter = Members;

    fn into_iter(self) -> Members {
        self.iter()
    }
}

impl FromIterator<CandidateIndex> for CandidateSet {
    fn from_iter<I: IntoIterator<Item = CandidateIndex>>(members: I) -> CandidateSet {
        let mut set = CandidateSet::EMPTY;
        for i in members {
            set.insert(i);
        }
        set
    }
}

impl fmt::Debug for CandidateSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_set().entries(self.iter()).finish()
    }
}

/// The members of a [`CandidateSet`], least first.
#[derive(Debug, Clone)]
pub struct Members(u64);

impl Iterator for Members {
    type Item = CandidateIndex;

    fn next(&mut self) -> Option<CandidateIndex> {
        if self.0 == 0 {
            return None;
        }
        let i = self.0.trailing_zeros() as usize;
        self.0 &= self.0 - 1;
        Some(i)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.0.count_ones() as usize;
        (n, Some(n))
    }
}

impl ExactSizeIterator for Members {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn members_come_in_order_and_round_trip() {
        let set: CandidateSet = [63, 0, 5].into_iter().collect();
        assert_eq!(set.iter().collect::<Vec<_>>(), vec![0, 5, 63]);
        assert_eq!(set.len(), 3);
        assert_eq!(set.first(), Some(0));
        assert!(set.contains(63) && !set.contains(1));
        assert_eq!(CandidateSet::full(64).len(), 64);
        assert_eq!(CandidateSet::full(0), CandidateSet::EMPTY);
        assert!(set.without(5).is_subset(set) && !set.is_subset(set.without(5)));
        assert_eq!(CandidateSet::from_bits(set.bits()), set);
    }
}
