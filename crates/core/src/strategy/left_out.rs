//! The outcome of a query state with nothing left to ask where the
//! confirmed candidates and the "not sure" ones cannot all be honoured: the
//! achievable `X`, `K ⊆ X ⊆ K ∪ S`, with the best chance that nothing left
//! out (`S \ X`) is wanted.

use rustc_hash::FxHashSet;

use super::knowledge::Knowledge;
use super::queries::{QueryModel, TIE};
use crate::learning::Mixture;
use crate::sets::CandidateSet;

/// The most sets visited for the tie-breaks; past it the comparison keeps
/// the sets found so far (only "not sure" candidates whose prior is within
/// the tie of 0 can make so many tie).
const MOST_TIED: usize = 1 << 12;

/// What a left-out state keeps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kept {
    /// `X`.
    pub set: CandidateSet,
    /// `Π_{q ∈ S \ X} (1 − p(q))`: the chance that nothing left out is
    /// wanted.
    pub honour_probability: f64,
    /// The value of `X`'s policy.
    pub value: f64,
}

/// The `X` kept at `knowledge`: the highest honour probability, ties (within
/// [`TIE`]) to the higher value, then to the set whose list of members
/// comes first. `p(q)` is the belief's predictive at `(K, N)`.
pub(super) fn kept<E>(
    model: &QueryModel,
    belief: &Mixture,
    knowledge: Knowledge,
    value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, E>,
) -> Result<Kept, E> {
    let Knowledge {
        known,
        denied,
        unsure,
    } = knowledge;
    let weights = belief.class_weights(known, denied);
    let keep = |q| 1.0 - belief.predictive_with(&weights, q);
    let honour = |set: CandidateSet| unsure.difference(set).iter().map(keep).product::<f64>();
    // Every achievable X lies in the part of a compatible maximal set that
    // K and S make up; the largest such parts have the best chances.
    let largest: Vec<CandidateSet> = (model.maximal.iter())
        .filter(|&&m| known.is_subset(m))
        .map(|&m| known.union(m.intersection(unsure)))
        .collect();
    let best = largest.iter().map(|&x| honour(x)).fold(0.0, f64::max);
    let mut tied = FxHashSet::default();
    let mut visits = MOST_TIED;
    for &x in &largest {
        let within = Within { best, keep: &keep };
        within.add(x.difference(known), x, honour(x), &mut tied, &mut visits);
    }
    let mut tied: Vec<CandidateSet> = tied.into_iter().collect();
    tied.sort_by_key(|&x| x.iter().collect::<Vec<_>>());
    let mut values = Vec::with_capacity(tied.len());
    for &set in &tied {
        values.push(value_of(set)?);
    }
    let top = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let first = (values.iter())
        .position(|&v| v >= top - TIE)
        .expect("a compatible maximal set exists at a left-out state");
    Ok(Kept {
        set: tied[first],
        honour_probability: honour(tied[first]),
        value: values[first],
    })
}

/// The sets whose chance is within the tie of the best.
struct Within<'a> {
    best: f64,
    keep: &'a dyn Fn(usize) -> f64,
}

impl Within<'_> {
    /// Adds `set`, if its `chance` is within the tie, and every set made by
    /// dropping members of `droppable` from it that is too, each once per
    /// call from a largest set, at most `visits` in all.
    fn add(
        &self,
        droppable: CandidateSet,
        set: CandidateSet,
        chance: f64,
        tied: &mut FxHashSet<CandidateSet>,
        visits: &mut usize,
    ) {
        if chance < self.best - TIE || *visits == 0 {
            return;
        }
        *visits -= 1;
        tied.insert(set);
        for q in droppable {
            let later = droppable.difference(CandidateSet::full(q + 1));
            let chance = chance * (self.keep)(q);
            self.add(later, set.without(q), chance, tied, visits);
        }
    }
}
