//! The memo of the cost recursion, over families of maximal sets.
//!
//! `Q` depends on `(K, N)` only through the family `F` of maximal sets that
//! contain `K` and the unknown candidates `U'` outside `∩F` (those inside
//! `∩F` never change a status). Costs are memoized under `(F, U')`, with
//! `F` a set of maximal-set indices, so knowledge states that differ only
//! in what no longer matters share one entry, and a child state takes
//! O(|U'|) set operations instead of a pass over the maximal sets. Within a
//! family, interchangeable candidates (the same maximal sets, cost and
//! prior) are replaced by that class's first members: exchanging them maps
//! one search tree onto the other, so `Q` is the same.

use std::hash::Hash;

use rustc_hash::FxHashMap;

use super::queries::{QueryModel, StrategyTooLarge};
use crate::sets::{CandidateIndex, CandidateSet};

/// A set of maximal sets, by index.
pub(super) trait Family: Clone + Eq + Hash {
    /// No maximal set, among `width` of them.
    fn empty(width: usize) -> Self;
    /// Adds maximal set `j`.
    fn insert(&mut self, j: usize);
    /// The sets in both.
    fn and(&self, other: &Self) -> Self;
    /// Whether no set is in it.
    fn is_empty(&self) -> bool;
    /// Whether every set of `self` is in `other`.
    fn is_subset(&self, other: &Self) -> bool;
}

macro_rules! word_family {
    ($word:ty) => {
        impl Family for $word {
            fn empty(_: usize) -> Self {
                0
            }
            fn insert(&mut self, j: usize) {
                *self |= 1 << j;
            }
            fn and(&self, other: &Self) -> Self {
                self & other
            }
            fn is_empty(&self) -> bool {
                *self == 0
            }
            fn is_subset(&self, other: &Self) -> bool {
                self & !other == 0
            }
        }
    };
}

word_family!(u64);
word_family!(u128);

/// Any number of maximal sets, as words.
impl Family for Box<[u64]> {
    fn empty(width: usize) -> Self {
        vec![0; width.div_ceil(64)].into_boxed_slice()
    }
    fn insert(&mut self, j: usize) {
        self[j / 64] |= 1 << (j % 64);
    }
    fn and(&self, other: &Self) -> Self {
        self.iter().zip(other.iter()).map(|(a, b)| a & b).collect()
    }
    fn is_empty(&self) -> bool {
        self.iter().all(|&w| w == 0)
    }
    fn is_subset(&self, other: &Self) -> bool {
        self.iter().zip(other.iter()).all(|(a, b)| a & !b == 0)
    }
}

/// The cost memo, its family type chosen to fit the number of maximal sets.
#[derive(Default)]
pub(super) enum Memo {
    /// Not used yet.
    #[default]
    Unset,
    /// At most 64 maximal sets.
    Narrow(FamilyMemo<u64>),
    /// At most 128.
    Medium(FamilyMemo<u128>),
    /// More.
    Wide(FamilyMemo<Box<[u64]>>),
}

impl Memo {
    /// Memoized cost entries.
    pub(super) fn len(&self) -> usize {
        match self {
            Memo::Unset => 0,
            Memo::Narrow(memo) => memo.costs.len(),
            Memo::Medium(memo) => memo.costs.len(),
            Memo::Wide(memo) => memo.costs.len(),
        }
    }

    /// `Q(K, N)`; with `b0_first`, the first unknown candidate in no
    /// compatible maximal set is the only question considered.
    pub(super) fn cost(
        &mut self,
        model: &QueryModel,
        known: CandidateSet,
        denied: CandidateSet,
        limit: usize,
        b0_first: bool,
    ) -> Result<f64, StrategyTooLarge> {
        if matches!(self, Memo::Unset) {
            *self = match model.maximal.len() {
                n if n <= 64 => Memo::Narrow(FamilyMemo::new(model)),
                n if n <= 128 => Memo::Medium(FamilyMemo::new(model)),
                _ => Memo::Wide(FamilyMemo::new(model)),
            };
        }
        match self {
            Memo::Unset => unreachable!("set above"),
            Memo::Narrow(memo) => memo.cost(model, known, denied, limit, b0_first),
            Memo::Medium(memo) => memo.cost(model, known, denied, limit, b0_first),
            Memo::Wide(memo) => memo.cost(model, known, denied, limit, b0_first),
        }
    }
}

/// The memoized recursion over canonical states `(F, U')`.
pub(super) struct FamilyMemo<F> {
    /// Per candidate, the maximal sets that contain it.
    has: Vec<F>,
    /// Per candidate, the first candidate with the same cost and prior.
    twin: Vec<CandidateIndex>,
    costs: FxHashMap<(F, CandidateSet), f64>,
    /// Per family, the classes of interchangeable candidates with more
    /// than one member.
    classes: FxHashMap<F, Vec<CandidateSet>>,
}

impl<F: Family> FamilyMemo<F> {
    fn new(model: &QueryModel) -> Self {
        let width = model.maximal.len();
        let has = (0..model.num_candidates)
            .map(|c| {
                let mut sets = F::empty(width);
                for (j, m) in model.maximal.iter().enumerate() {
                    if m.contains(c) {
                        sets.insert(j);
                    }
                }
                sets
            })
            .collect();
        let twin = (0..model.num_candidates)
            .map(|c| (0..c).find(|&d| model.interchangeable(d, c)).unwrap_or(c))
            .collect();
        FamilyMemo {
            has,
            twin,
            costs: FxHashMap::default(),
            classes: FxHashMap::default(),
        }
    }

    fn cost(
        &mut self,
        model: &QueryModel,
        known: CandidateSet,
        denied: CandidateSet,
        limit: usize,
        b0_first: bool,
    ) -> Result<f64, StrategyTooLarge> {
        let mut family = F::empty(model.maximal.len());
        for (j, m) in model.maximal.iter().enumerate() {
            if known.is_subset(*m) {
                family.insert(j);
            }
        }
        if family.is_empty() {
            return Ok(0.0);
        }
        let mut search = Search {
            model,
            memo: self,
            limit,
            b0_first,
        };
        let open = search.relevant(&family, model.all().difference(known.union(denied)));
        search.cost(family, open)
    }
}

/// One run of the recursion over a [`FamilyMemo`].
struct Search<'a, F> {
    model: &'a QueryModel,
    memo: &'a mut FamilyMemo<F>,
    limit: usize,
    /// Ask the first candidate outside `∪F` alone (uniform costs, priors).
    b0_first: bool,
}

impl<F: Family> Search<'_, F> {
    /// The members of `unknown` outside `∩family`.
    fn relevant(&self, family: &F, unknown: CandidateSet) -> CandidateSet {
        unknown
            .iter()
            .filter(|&c| !family.is_subset(&self.memo.has[c]))
            .collect()
    }

    /// `open` with every class of interchangeable candidates within
    /// `family` replaced by as many of that class's first members.
    fn canonical(&mut self, family: &F, open: CandidateSet) -> CandidateSet {
        let FamilyMemo {
            has, twin, classes, ..
        } = &mut *self.memo;
        let classes = classes.entry(family.clone()).or_insert_with(|| {
            let mut classes: Vec<(F, CandidateIndex, CandidateSet)> = Vec::new();
            for c in 0..has.len() {
                let pattern = family.and(&has[c]);
                if pattern == *family {
                    continue;
                }
                match classes
                    .iter_mut()
                    .find(|e| e.0 == pattern && e.1 == twin[c])
                {
                    Some(entry) => entry.2.insert(c),
                    None => classes.push((pattern, twin[c], CandidateSet::single(c))),
                }
            }
            classes
                .into_iter()
                .map(|(_, _, members)| members)
                .filter(|members| members.len() > 1)
                .collect()
        });
        let mut canonical = open;
        for &members in classes.iter() {
            let first: CandidateSet = members
                .iter()
                .take(open.intersection(members).len())
                .collect();
            canonical = canonical.difference(members).union(first);
        }
        canonical
    }

    /// `Q` at a state with a nonempty family.
    fn cost(&mut self, family: F, open: CandidateSet) -> Result<f64, StrategyTooLarge> {
        let open = self.canonical(&family, open);
        // Finished with `K ∪ U`: some compatible maximal set holds all of `U'`.
        let mut holding = family.clone();
        for c in open {
            if holding.is_empty() {
                break;
            }
            holding = holding.and(&self.memo.has[c]);
        }
        if !holding.is_empty() {
            return Ok(0.0);
        }
        if let Some(&cost) = self.memo.costs.get(&(family.clone(), open)) {
            return Ok(cost);
        }
        if self.memo.costs.len() >= self.limit {
            return Err(StrategyTooLarge { limit: self.limit });
        }
        let mut options = open;
        if self.b0_first {
            if let Some(c) = open
                .iter()
                .find(|&c| family.and(&self.memo.has[c]).is_empty())
            {
                options = CandidateSet::single(c);
            }
        }
        let mut best = f64::INFINITY;
        for q in options {
            let without = open.without(q);
            let narrowed = family.and(&self.memo.has[q]);
            let yes = if narrowed.is_empty() {
                0.0
            } else {
                let open = self.relevant(&narrowed, without);
                self.cost(narrowed, open)?
            };
            let no = self.cost(family.clone(), without)?;
            let p = self.model.prior[q];
            best = best.min(self.model.cost[q] + p * yes + (1.0 - p) * no);
        }
        self.memo.costs.insert((family, open), best);
        Ok(best)
    }
}
