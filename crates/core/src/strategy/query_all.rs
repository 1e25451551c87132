//! The `query_all` baseline: ask the unknown candidates in state order
//! until finished, and its exact expected cost under a belief (an
//! independent prior, or a learned mixture's posterior predictive).

use rustc_hash::FxHashMap;

use super::knowledge::Knowledge;
use super::queries::QueryModel;
use crate::learning::Mixture;
use crate::sets::CandidateSet;

/// `Q(K, N)` of `query_all` under the independent prior of `model`.
pub fn query_all_cost(model: &QueryModel, known: CandidateSet, denied: CandidateSet) -> f64 {
    let belief = Mixture::independent(&model.prior);
    in_order_cost(model, &belief, Knowledge::of(known, denied), 0.0, false)
}

/// The expected cost of asking in state order until finished, under
/// `belief`, with "not sure" answered at `rate`; with `skip_useless`, a
/// question that no answer can make matter (its candidate is in every
/// maximal set compatible with the confirmed ones) is skipped.
///
/// What decides when it stops is only which maximal sets are still
/// compatible with the confirmed candidates and which are "not sure", so a
/// forward pass over (place in the order, compatible family, "not sure"
/// ones) gives the exact expectation without walking the decision tree.
/// Each family carries its probability per class (`π[c]` times its answers'
/// factors, rescaled by the class weights at the start), which is linear,
/// so paths that meet add. Families are kept in order of first appearance,
/// so the sums are deterministic.
///
/// # Complexity
/// O(|U| · F · (|maximal| + C)) for the `F` distinct families that arise
/// (at most |U| + 1 per step in practice without "not sure") and `C`
/// classes.
pub(super) fn in_order_cost(
    model: &QueryModel,
    belief: &Mixture,
    knowledge: Knowledge,
    rate: f64,
    skip_useless: bool,
) -> f64 {
    let Knowledge {
        known,
        denied,
        unsure,
    } = knowledge;
    let classes = belief.classes();
    let words = model.maximal.len().div_ceil(64).max(1);
    let contains = |family: &[u64], j: usize| family[j / 64] & (1 << (j % 64)) != 0;
    let mut compatible = vec![0u64; words];
    for (j, &m) in model.maximal.iter().enumerate() {
        if known.is_subset(m) {
            compatible[j / 64] |= 1 << (j % 64);
        }
    }
    let start = (compatible, unsure);
    let (mut families, mut masses) = (vec![start], belief.class_weights(known, denied));
    let mut rest = knowledge.unknown(model.all());
    let mut expected = 0.0;
    while let Some(q) = rest.first() {
        // The families that are not finished before asking the next one.
        let open: Vec<usize> = (0..families.len())
            .filter(|&at| {
                let (family, unsure) = &families[at];
                let feasible = family.iter().any(|&w| w != 0);
                let undecided = rest.union(*unsure);
                let done = (0..model.maximal.len())
                    .any(|j| contains(family, j) && undecided.is_subset(model.maximal[j]));
                feasible && !done
            })
            .collect();
        if open.is_empty() {
            break;
        }
        rest.remove(q);
        let mut next = Families::new(classes);
        let sure = 1.0 - rate;
        for at in open {
            let (family, unsure) = std::mem::take(&mut families[at]);
            let mass = &masses[at * classes..(at + 1) * classes];
            let useless = (0..model.maximal.len())
                .all(|j| !contains(&family, j) || model.maximal[j].contains(q));
            if skip_useless && useless {
                next.add((family, unsure), mass, |_| 1.0);
                continue;
            }
            expected += mass.iter().sum::<f64>() * model.cost[q];
            let mut yes = family.clone();
            for (j, &m) in model.maximal.iter().enumerate() {
                if !m.contains(q) {
                    yes[j / 64] &= !(1 << (j % 64));
                }
            }
            if rate > 0.0 {
                next.add((family.clone(), unsure.with(q)), mass, |_| rate);
            }
            next.add((yes, unsure), mass, |c| sure * belief.theta[c][q]);
            next.add((family, unsure), mass, |c| {
                sure * (1.0 - belief.theta[c][q])
            });
        }
        (families, masses) = next.in_order();
    }
    expected
}

/// A compatible family of maximal sets, as words, with the candidates
/// answered "not sure".
type Family = (Vec<u64>, CandidateSet);

/// Families with their probability per class, `classes` each in one flat
/// list, by the order in which they first appeared.
struct Families {
    classes: usize,
    slots: FxHashMap<Family, usize>,
    masses: Vec<f64>,
}

impl Families {
    fn new(classes: usize) -> Self {
        Families {
            classes,
            slots: FxHashMap::default(),
            masses: Vec::new(),
        }
    }

    /// Adds `mass`, each class's share scaled by `factor(class)`, to `family`.
    fn add(&mut self, family: Family, mass: &[f64], factor: impl Fn(usize) -> f64) {
        let fresh = self.slots.len();
        let at = *self.slots.entry(family).or_insert(fresh);
        if at == fresh {
            self.masses.extend(std::iter::repeat_n(0.0, self.classes));
        }
        let masses = &mut self.masses[at * self.classes..(at + 1) * self.classes];
        for (c, m) in masses.iter_mut().enumerate() {
            *m += mass[c] * factor(c);
        }
    }

    /// The families and their masses, in order of first appearance.
    fn in_order(self) -> (Vec<Family>, Vec<f64>) {
        let mut slots: Vec<(Family, usize)> = self.slots.into_iter().collect();
        slots.sort_unstable_by_key(|&(_, at)| at);
        (
            slots.into_iter().map(|(family, _)| family).collect(),
            self.masses,
        )
    }
}
