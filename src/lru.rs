//! A map bounded by its number of entries and by their total weight,
//! dropping the least recently used first: the one cache the planners of
//! sessions, the planners of scenario versions and the kept rows share.
//! Every operation is O(1) but `retain`; the order is `hashlink`'s linked
//! map, least recently used at the front.

use std::borrow::Borrow;
use std::hash::Hash;

use hashlink::LinkedHashMap;

/// At most `entries` values, weighing at most `weight` together.
pub struct Lru<K, V> {
    map: LinkedHashMap<K, V>,
    entries: usize,
    most_weight: usize,
    weigh: fn(&V) -> usize,
    total: usize,
}

impl<K: Hash + Eq, V> Lru<K, V> {
    /// At most `entries` values (at least one), of any weight.
    pub fn new(entries: usize) -> Self {
        Lru::weighed(entries, usize::MAX, |_| 0)
    }

    /// At most `entries` values (at least one) whose `weigh` add up to at
    /// most `weight`.
    pub fn weighed(entries: usize, weight: usize, weigh: fn(&V) -> usize) -> Self {
        Lru {
            map: LinkedHashMap::new(),
            entries: entries.max(1),
            most_weight: weight,
            weigh,
            total: 0,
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
    /// A value heavier than the whole weight is not kept (and is returned).
    pub fn insert(&mut self, key: K, value: V) -> Vec<(K, V)> {
        let mut dropped = Vec::new();
        if let Some(old) = self.remove(&key) {
            drop(old);
        }
        let weight = (self.weigh)(&value);
        if weight > self.most_weight {
            dropped.push((key, value));
            return dropped;
        }
        while self.map.len() >= self.entries || self.total + weight > self.most_weight {
            match self.pop_oldest() {
                Some(oldest) => dropped.push(oldest),
                None => break,
            }
        }
        self.total += weight;
        self.map.insert(key, value);
        dropped
    }

    /// Drops the value of `key`.
    pub fn remove<Q>(&mut self, key: &Q) -> Option<V>
    where
        K: Borrow<Q>,
        Q: Hash + Eq + ?Sized,
    {
        let value = self.map.remove(key)?;
        self.total -= (self.weigh)(&value);
        Some(value)
    }

    /// Keeps only the values `keep` says to, in their order of use.
    pub fn retain(&mut self, mut keep: impl FnMut(&K, &V) -> bool) {
        let weigh = self.weigh;
        let mut total = 0;
        self.map.retain(|key, value| {
            let kept = keep(key, value);
            if kept {
                total += weigh(value);
            }
            kept
        });
        self.total = total;
    }

    fn pop_oldest(&mut self) -> Option<(K, V)> {
        let (key, value) = self.map.pop_front()?;
        self.total -= (self.weigh)(&value);
        Some((key, value))
    }

    /// The number of values kept.
    pub fn len(&self) -> usize {
        self.map.len()
    }

    /// Whether none is kept.
    pub fn is_empty(&self) -> bool {
        self.map.is_empty()
    }

    /// The weight of the values kept.
    pub fn weight(&self) -> usize {
        self.total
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
        weight: usize,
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
            if value > self.weight {
                return vec![key];
            }
            let mut dropped = Vec::new();
            while self.entries.len() >= self.most
                || self.entries.iter().map(|e| e.1).sum::<usize>() + value > self.weight
            {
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
            weight in 0usize..40,
            steps in proptest::collection::vec((0u8..3, 0u8..8, 0usize..15), 0..60),
        ) {
            let mut fast: Lru<u8, usize> = Lru::weighed(most, weight, |&w| w);
            let mut slow = Slow { entries: Vec::new(), most, weight };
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
                prop_assert_eq!(fast.weight(), slow.entries.iter().map(|e| e.1).sum::<usize>());
                prop_assert!(fast.len() <= most && fast.weight() <= weight);
            }
        }
    }
}
