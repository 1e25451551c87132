//! A map bounded by its number of entries, dropping the least recently
//! used first: the one cache the planners of sessions, the planners of
//! scenario versions and the kept rows share.
//! Every operation is O(1) but `retain`; the order is `hashlink`'s linked
//! map, least recently used at the front.

use std::borrow::Borrow;
use std::hash::Hash;

use hashlink::LinkedHashMap;

/// At most `entries` values.
pub struct Lru<K, V> {
    map: LinkedHashMap<K, V>,
    entries: usize,
}

impl<K: Hash + Eq, V> Lru<K, V> {
    /// At most `entries` values (at least one).
    pub fn new(entries: usize) -> Self {
        Lru {
            map: LinkedHashMap::new(),
            entries: entries.max(1),
        }
    }

    /// The value of `key`, now the most recently used.
    pub fn get<Q>(&mut self, key: &Q) -> Option<&mut V>
    where
        K: Borrow<Q>,
        Q: Hash + Eq + ?Sized,
    {
        self.map.to_back(key)
    }

    /// The value of `key`, its use not counted.
    pub fn peek<Q>(&self, key: &Q) -> Option<&V>
    where
        K: Borrow<Q>,
        Q: Hash + Eq + ?Sized,
    {
        self.map.get(key)
    }

    /// Keeps `value` as the most recently used, replacing the value of
    /// `key`; the values dropped to make room, least recently used first.
    pub fn insert(&mut self, key: K, value: V) -> Vec<(K, V)> {
        let mut dropped = Vec::new();
        self.map.remove(&key);
        while self.map.len() >= self.entries {
            match self.map.pop_front() {
                Some(oldest) => dropped.push(oldest),
                None => break,
            }
        }
        self.map.insert(key, value);
        dropped
    }

    /// Drops the value of `key`.
    pub fn remove<Q>(&mut self, key: &Q) -> Option<V>
    where
        K: Borrow<Q>,
        Q: Hash + Eq + ?Sized,
    {
        self.map.remove(key)
    }

    /// Keeps only the values `keep` says to, in their order of use.
    pub fn retain(&mut self, mut keep: impl FnMut(&K, &V) -> bool) {
        self.map.retain(|key, value| keep(key, value));
    }

    /// The number of values kept.
    pub fn len(&self) -> usize {
        self.map.len()
    }

    /// Whether none is kept.
    pub fn is_empty(&self) -> bool {
        self.map.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::Lru;
    use proptest::prelude::*;

    /// The same bounds kept the slow way: a list, most recent last.
    struct Slow {
        entries: Vec<(u8, usize)>,
        most: usize,
    }

    impl Slow {
        fn get(&mut self, key: u8) -> Option<usize> {
            let at = self.entries.iter().position(|&(k, _)| k == key)?;
            let entry = self.entries.remove(at);
            self.entries.push(entry);
            Some(entry.1)
        }

        fn insert(&mut self, key: u8, value: usize) -> Vec<u8> {
            self.entries.retain(|&(k, _)| k != key);
            let mut dropped = Vec::new();
            while self.entries.len() >= self.most {
                dropped.push(self.entries.remove(0).0);
            }
            self.entries.push((key, value));
            dropped
        }
    }

    proptest! {
        #[test]
        fn it_keeps_what_a_list_in_order_of_use_keeps(
            most in 1usize..6,
            steps in proptest::collection::vec((0u8..3, 0u8..8, 0usize..15), 0..60),
        ) {
            let mut fast: Lru<u8, usize> = Lru::new(most);
            let mut slow = Slow { entries: Vec::new(), most };
            for (kind, key, value) in steps {
                match kind {
                    0 => prop_assert_eq!(fast.get(&key).copied(), slow.get(key)),
                    1 => {
                        let dropped: Vec<u8> = fast.insert(key, value).into_iter().map(|(k, _)| k).collect();
                        prop_assert_eq!(dropped, slow.insert(key, value));
                    }
                    _ => {
                        let removed = fast.remove(&key);
                        let at = slow.entries.iter().position(|&(k, _)| k == key);
                        prop_assert_eq!(removed, at.map(|at| slow.entries.remove(at).1));
                    }
                }
                prop_assert_eq!(fast.len(), slow.entries.len());
                prop_assert!(fast.len() <= most);
            }
        }
    }
}
