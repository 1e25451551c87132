//! What the maximal sets say about one knowledge state `(K, N)`, from one
//! pass over them: done or open, and which unknowns every (or some)
//! compatible maximal set holds.

use super::queries::QueryModel;
use crate::sets::CandidateSet;

/// Where a knowledge state stands before any search.
pub(super) enum Standing {
    /// Done: `K ∪ U`, this set, is achievable.
    Achievable(CandidateSet),
    /// Done: `K` is not achievable.
    Infeasible,
    /// Some question is still worth asking.
    Open,
}

/// What the maximal sets say about a knowledge state, from one pass.
pub(super) struct Frame {
    pub(super) standing: Standing,
    /// `∩F`: candidates in every maximal set compatible with `K`.
    pub(super) inside_all: CandidateSet,
    /// `∪F`.
    pub(super) inside_any: CandidateSet,
    /// `U`.
    pub(super) unknown: CandidateSet,
}

impl Frame {
    pub(super) fn of(model: &QueryModel, known: CandidateSet, denied: CandidateSet) -> Frame {
        let all = model.all();
        let rest = all.difference(denied);
        let (mut inside_all, mut inside_any, mut compatible) = (all, CandidateSet::EMPTY, false);
        let mut done = false;
        for &m in model.maximal.iter().filter(|&&m| known.is_subset(m)) {
            compatible = true;
            inside_all = inside_all.intersection(m);
            inside_any = inside_any.union(m);
            done |= rest.is_subset(m);
        }
        let standing = if done {
            Standing::Achievable(rest)
        } else if !compatible {
            Standing::Infeasible
        } else {
            Standing::Open
        };
        Frame {
            standing,
            inside_all,
            inside_any,
            unknown: all.difference(known.union(denied)),
        }
    }
}
