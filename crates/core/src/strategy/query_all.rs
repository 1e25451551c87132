//! The `query_all` baseline: ask the unknown candidates in state order
//! until finished, and its exact expected cost.

use rustc_hash::FxHashMap;

use super::queries::QueryModel;
use crate::sets::CandidateSet;

/// `Q(K, N)` of `query_all`, which asks the unknown candidates in state
/// order. What decides when it stops is only which maximal sets are still
/// compatible with the confirmed candidates, so a forward pass over (place
/// in the order, compatible family) with the probability of each family
/// gives the exact expectation without walking the decision tree.
///
/// # Complexity
/// O(|U| · F · |maximal|) for the `F` distinct compatible families that
/// arise (at most |U| + 1 per step in practice).
pub fn query_all_cost(model: &QueryModel, known: CandidateSet, denied: CandidateSet) -> f64 {
    in_order_cost(model, known, denied, false)
}

/// The expected cost of asking in state order until finished; with
/// `skip_useless`, a question that no answer can make matter (its
/// candidate is in every maximal set compatible with the confirmed ones) is
/// skipped.
pub(super) fn in_order_cost(
    model: &QueryModel,
    known: CandidateSet,
    denied: CandidateSet,
    skip_useless: bool,
) -> f64 {
    let words = model.maximal.len().div_ceil(64).max(1);
    let contains = |family: &[u64], j: usize| family[j / 64] & (1 << (j % 64)) != 0;
    let mut compatible = vec![0u64; words];
    for (j, &m) in model.maximal.iter().enumerate() {
        if known.is_subset(m) {
            compatible[j / 64] |= 1 << (j % 64);
        }
    }
    let mut alive: FxHashMap<Vec<u64>, f64> = FxHashMap::default();
    alive.insert(compatible, 1.0);
    let mut rest = model.all().difference(known.union(denied));
    let mut expected = 0.0;
    while let Some(q) = rest.first() {
        // Drop the families that are finished before asking the next one.
        alive.retain(|family, _| {
            let feasible = family.iter().any(|&w| w != 0);
            let done = (0..model.maximal.len())
                .any(|j| contains(family, j) && rest.is_subset(model.maximal[j]));
            feasible && !done
        });
        if alive.is_empty() {
            break;
        }
        rest.remove(q);
        let p = model.prior[q];
        let mut next: FxHashMap<Vec<u64>, f64> = FxHashMap::default();
        for (family, mass) in alive {
            let useless = (0..model.maximal.len())
                .all(|j| !contains(&family, j) || model.maximal[j].contains(q));
            if skip_useless && useless {
                *next.entry(family).or_default() += mass;
                continue;
            }
            expected += mass * model.cost[q];
            let mut yes = family.clone();
            for (j, &m) in model.maximal.iter().enumerate() {
                if !m.contains(q) {
                    yes[j / 64] &= !(1 << (j % 64));
                }
            }
            *next.entry(yes).or_default() += p * mass;
            *next.entry(family).or_default() += (1.0 - p) * mass;
        }
        alive = next;
    }
    expected
}
