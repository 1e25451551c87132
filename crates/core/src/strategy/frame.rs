//! What the maximal sets say about one query state `(K, N, S)`, from one
//! pass over them: done or open, and which unknowns every (or some)
//! compatible maximal set holds.

use super::knowledge::Knowledge;
use super::queries::QueryModel;
use crate::sets::CandidateSet;

/// Where a knowledge state stands before any search.
#[derive(Clone, Copy)]
pub(super) enum Standing {
    /// Done: `K ∪ U`, this set, is achievable.
    Achievable(CandidateSet),
    /// Done: `K` is not achievable.
    Infeasible,
    /// Done: nothing is unknown, and `K ∪ S` is not achievable, so some
    /// "not sure" candidates are left out.
    LeftOut,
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
        Frame::at(model, Knowledge::of(known, denied))
    }

    /// `K ∪ U ∪ S` is everything not denied, so "not sure" answers change
    /// when a state is done only through `U`: a state with nothing left to
    /// ask is done.
    pub(super) fn at(model: &QueryModel, knowledge: Knowledge) -> Frame {
        let Knowledge { known, denied, .. } = knowledge;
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
        let unknown = knowledge.unknown(all);
        let standing = if done {
            Standing::Achievable(rest)
        } else if !compatible {
            Standing::Infeasible
        } else if unknown.is_empty() {
            Standing::LeftOut
        } else {
            Standing::Open
        };
        Frame {
            standing,
            inside_all,
            inside_any,
            unknown,
        }
    }
}
