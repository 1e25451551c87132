//! The complete search for the maximal achievable subsets of the
//! candidates, asking the memoized oracle of [`crate::achievability`].

use crate::achievability::{AchievabilityError, Oracle};
use crate::sets::CandidateSet;

/// The maximal achievable subsets of `universe`, each once, sorted by their
/// member indices (lexicographically). `tick` is called after each search
/// node and may stop the search.
///
/// Include/exclude branching in candidate order; a node whose included set
/// plus everything still undecided is achievable closes its branch with that
/// one set, which it reports if no excluded candidate can be added to it.
/// Complete: a maximal set `M` is reached by including exactly its members,
/// and every test on that branch is a subset of `M`.
///
/// # Complexity
/// Output-sensitive; at most 2^|universe| nodes, one achievability test each
/// plus |excluded| tests per leaf, every test memoized.
pub fn maximal_sets<E>(
    oracle: &mut Oracle,
    universe: CandidateSet,
    tick: &mut dyn FnMut() -> Result<(), E>,
) -> Result<Vec<CandidateSet>, E>
where
    E: From<AchievabilityError>,
{
    let members: Vec<usize> = universe.iter().collect();
    let mut found = Vec::new();
    let none = CandidateSet::EMPTY;
    search(oracle, &members, 0, none, none, &mut found, tick)?;
    found.sort_by_key(|&set| set.iter().collect::<Vec<_>>());
    Ok(found)
}

fn search<E: From<AchievabilityError>>(
    oracle: &mut Oracle,
    members: &[usize],
    depth: usize,
    included: CandidateSet,
    excluded: CandidateSet,
    found: &mut Vec<CandidateSet>,
    tick: &mut dyn FnMut() -> Result<(), E>,
) -> Result<(), E> {
    tick()?;
    if depth == members.len() {
        // Only reached with an achievable `included` that the parent could
        // not close: report it if nothing excluded fits.
        return close(oracle, included, excluded, found).map_err(E::from);
    }
    let undecided: CandidateSet = members[depth..].iter().copied().collect();
    let top = included.union(undecided);
    if oracle.achievable(top)? {
        return close(oracle, top, excluded, found).map_err(E::from);
    }
    let next = members[depth];
    if oracle.achievable(included.with(next))? {
        search(
            oracle,
            members,
            depth + 1,
            included.with(next),
            excluded,
            found,
            tick,
        )?;
    }
    search(
        oracle,
        members,
        depth + 1,
        included,
        excluded.with(next),
        found,
        tick,
    )
}

/// Reports `set` if no excluded candidate can join it.
fn close(
    oracle: &mut Oracle,
    set: CandidateSet,
    excluded: CandidateSet,
    found: &mut Vec<CandidateSet>,
) -> Result<(), AchievabilityError> {
    for e in excluded {
        if oracle.achievable(set.with(e))? {
            return Ok(());
        }
    }
    found.push(set);
    Ok(())
}
