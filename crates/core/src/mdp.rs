//! The dense goal MDP every algorithm works on: `u32` state indices and a
//! compressed (CSR) table of actions and outcomes, so inner loops walk flat
//! slices and allocate nothing.

/// A goal MDP over the shared state space of a [`crate::Task`].
///
/// Goal states and dead ends have no actions: both are absorbing.
#[derive(Debug, Clone, PartialEq)]
pub struct Mdp {
    /// Number of states.
    pub num_states: usize,
    /// The start state.
    pub start: u32,
    /// `is_goal[s]`.
    pub is_goal: Vec<bool>,
    /// Actions of state `s` are `action_start[s]..action_start[s + 1]`.
    pub action_start: Vec<u32>,
    /// Name of each action (an index into `action_names`).
    pub action_name: Vec<u32>,
    /// Outcomes of action `a` are `outcome_start[a]..outcome_start[a + 1]`.
    pub outcome_start: Vec<u32>,
    /// Target state of each outcome.
    pub outcome_target: Vec<u32>,
    /// Probability of each outcome, in (0, 1].
    pub outcome_prob: Vec<f64>,
    /// Interned action names.
    pub action_names: Vec<String>,
}

impl Mdp {
    /// The action indices of state `s`. O(1).
    #[inline]
    pub fn actions(&self, s: u32) -> std::ops::Range<usize> {
        self.action_start[s as usize] as usize..self.action_start[s as usize + 1] as usize
    }

    /// The outcome indices of action `a`. O(1).
    #[inline]
    pub fn outcomes(&self, a: usize) -> std::ops::Range<usize> {
        self.outcome_start[a] as usize..self.outcome_start[a + 1] as usize
    }

    /// The name of action `a`.
    pub fn action_label(&self, a: usize) -> &str {
        &self.action_names[self.action_name[a] as usize]
    }

    /// Number of actions over all states.
    pub fn num_actions(&self) -> usize {
        self.action_name.len()
    }

    /// The sorted, deduplicated edge list of the support graph `D(M)`:
    /// `s -> s'` for every positive-probability outcome out of a non-goal
    /// `s`. Two models with the same list are one determinized model.
    /// O(E log E).
    pub fn support_edges(&self) -> Vec<(u32, u32)> {
        let mut edges = Vec::with_capacity(self.outcome_target.len());
        for s in 0..self.num_states as u32 {
            for a in self.actions(s) {
                for o in self.outcomes(a) {
                    edges.push((s, self.outcome_target[o]));
                }
            }
        }
        edges.sort_unstable();
        edges.dedup();
        edges
    }

    /// States reachable from `start` in the support graph, as a mask. O(V + E).
    pub fn reachable_from_start(&self) -> Vec<bool> {
        let mut seen = vec![false; self.num_states];
        let mut stack = vec![self.start];
        seen[self.start as usize] = true;
        while let Some(s) = stack.pop() {
            // A state's outcomes are one contiguous run of the table.
            let actions = self.actions(s);
            let first = self.outcome_start[actions.start] as usize;
            let last = self.outcome_start[actions.end] as usize;
            for &t in &self.outcome_target[first..last] {
                if !seen[t as usize] {
                    seen[t as usize] = true;
                    stack.push(t);
                }
            }
        }
        seen
    }

    /// Whether some goal is reachable from the start. O(V + E).
    pub fn goal_reachable(&self) -> bool {
        self.reachable_from_start()
            .iter()
            .zip(&self.is_goal)
            .any(|(&r, &g)| r && g)
    }
}

/// Builds an [`Mdp`] one state at a time, in state order.
#[derive(Debug)]
pub struct MdpBuilder {
    mdp: Mdp,
    names: rustc_hash::FxHashMap<String, u32>,
}

impl MdpBuilder {
    /// An empty model over `num_states` states.
    pub fn new(num_states: usize, start: u32, is_goal: Vec<bool>) -> Self {
        MdpBuilder {
            mdp: Mdp {
                num_states,
                start,
                is_goal,
                action_start: vec![0],
                action_name: Vec::new(),
                outcome_start: vec![0],
                outcome_target: Vec::new(),
                outcome_prob: Vec::new(),
                action_names: Vec::new(),
            },
            names: Default::default(),
        }
    }

    /// [`MdpBuilder::new`] with room for `actions` actions and `outcomes`
    /// outcomes, so a large model is not copied as it grows.
    pub fn with_capacity(
        num_states: usize,
        start: u32,
        is_goal: Vec<bool>,
        actions: usize,
        outcomes: usize,
    ) -> Self {
        let mut builder = MdpBuilder::new(num_states, start, is_goal);
        let mdp = &mut builder.mdp;
        mdp.action_start.reserve(num_states);
        mdp.action_name.reserve(actions);
        mdp.outcome_start.reserve(actions);
        mdp.outcome_target.reserve(outcomes);
        mdp.outcome_prob.reserve(outcomes);
        builder
    }

    /// The id of an action name, interned on first use.
    pub fn name_id(&mut self, name: &str) -> u32 {
        if let Some(&id) = self.names.get(name) {
            return id;
        }
        let id = self.mdp.action_names.len() as u32;
        self.mdp.action_names.push(name.to_owned());
        self.names.insert(name.to_owned(), id);
        id
    }

    /// Adds an action of the current state with its outcomes.
    pub fn action(&mut self, name: &str, outcomes: impl IntoIterator<Item = (u32, f64)>) {
        let id = self.name_id(name);
        self.named_action(id, outcomes);
    }

    /// Adds an action whose name has the id `id` ([`MdpBuilder::name_id`]).
    pub fn named_action(&mut self, id: u32, outcomes: impl IntoIterator<Item = (u32, f64)>) {
        self.mdp.action_name.push(id);
        for (target, prob) in outcomes {
            self.mdp.outcome_target.push(target);
            self.mdp.outcome_prob.push(prob);
        }
        self.mdp
            .outcome_start
            .push(self.mdp.outcome_target.len() as u32);
    }

    /// Closes the current state and moves to the next one.
    pub fn end_state(&mut self) {
        self.mdp
            .action_start
            .push(self.mdp.action_name.len() as u32);
    }

    /// The finished model. Every state must have been closed.
    pub fn finish(self) -> Mdp {
        debug_assert_eq!(self.mdp.action_start.len(), self.mdp.num_states + 1);
        self.mdp
    }
}
