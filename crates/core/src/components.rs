//! Strongly connected components of a graph in compressed form, for the
//! solvers that take a model one component at a time.

/// Strongly connected components of the graph whose node `v` has the
/// successors `targets[start[v]..start[v + 1]]`, in reverse topological
/// order (every component after those it leads to), by Tarjan's algorithm
/// with an explicit stack: long corridors are deep, and petgraph's Tarjan
/// recurses. The components come in one flat list: a long chain has
/// millions of them, mostly of a state or a few.
pub(crate) fn strongly_connected_components(start: &[u32], targets: &[u32]) -> Components {
    const UNSEEN: u32 = u32::MAX;
    let n = start.len() - 1;
    let mut index = vec![UNSEEN; n];
    let mut low = vec![0u32; n];
    let mut on_stack = vec![false; n];
    let mut stack: Vec<u32> = Vec::new();
    let mut calls: Vec<(u32, u32)> = Vec::new();
    let mut components = Components {
        members: Vec::with_capacity(n),
        ends: Vec::new(),
    };
    let mut counter = 0u32;
    for root in 0..n as u32 {
        if index[root as usize] != UNSEEN {
            continue;
        }
        index[root as usize] = counter;
        low[root as usize] = counter;
        counter += 1;
        stack.push(root);
        on_stack[root as usize] = true;
        calls.push((root, start[root as usize]));
        while let Some(&mut (v, ref mut next)) = calls.last_mut() {
            if *next < start[v as usize + 1] {
                let w = targets[*next as usize];
                *next += 1;
                if index[w as usize] == UNSEEN {
                    index[w as usize] = counter;
                    low[w as usize] = counter;
                    counter += 1;
                    stack.push(w);
                    on_stack[w as usize] = true;
                    calls.push((w, start[w as usize]));
                } else if on_stack[w as usize] {
                    low[v as usize] = low[v as usize].min(index[w as usize]);
                }
                continue;
            }
            calls.pop();
            if let Some(&(u, _)) = calls.last() {
                low[u as usize] = low[u as usize].min(low[v as usize]);
            }
            if low[v as usize] == index[v as usize] {
                loop {
                    let w = stack.pop().expect("v is on the stack");
                    on_stack[w as usize] = false;
                    components.members.push(w);
                    if w == v {
                        break;
                    }
                }
                components.ends.push(components.members.len() as u32);
            }
        }
    }
    components
}

/// Strongly connected components, each a run of `members`, the `i`-th
/// ending at `ends[i]`.
pub(crate) struct Components {
    members: Vec<u32>,
    ends: Vec<u32>,
}

impl Components {
    /// The components in order, each as its members.
    pub(crate) fn iter(&self) -> impl Iterator<Item = &[u32]> {
        let starts = std::iter::once(0).chain(self.ends.iter().copied());
        starts
            .zip(&self.ends)
            .map(|(from, &to)| &self.members[from as usize..to as usize])
    }
}
