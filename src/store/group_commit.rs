//! Group commit: writes that arrive while another commit runs wait in a
//! queue, and the next committer takes all of them in one transaction, so
//! that the rate of writes is not bounded by one flush to disk each. A
//! write is acknowledged only once the transaction that holds it has
//! committed, whoever committed it.

use super::error::StoreError;
use std::future::Future;
use std::sync::{Arc, Mutex};

use tokio::sync::oneshot;

/// Writes of one kind waiting for the next commit, each with the result
/// its caller waits for.
pub(super) struct Queue<W, R> {
    /// What a write is, in the error its caller gets when its commit was
    /// abandoned ("an answer").
    what: &'static str,
    waiting: Arc<Mutex<Vec<Waiting<W, R>>>>,
}

struct Waiting<W, R> {
    write: Arc<W>,
    done: oneshot::Sender<Result<R, StoreError>>,
}

impl<W, R> Clone for Queue<W, R> {
    fn clone(&self) -> Self {
        Queue {
            what: self.what,
            waiting: self.waiting.clone(),
        }
    }
}

impl<W, R> std::fmt::Debug for Queue<W, R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Queue of {} writes", self.what)
    }
}

impl<W, R> Queue<W, R>
where
    W: Send + Sync + 'static,
    R: Send + 'static,
{
    pub(super) fn new(what: &'static str) -> Self {
        Queue {
            what,
            waiting: Default::default(),
        }
    }

    /// Queues `write` and waits for the commit that holds it: under
    /// `lock`, `commit` writes every write queued by then in one
    /// transaction and answers one result for each, in order. If that
    /// transaction fails, each of them is committed alone, so that one bad
    /// write fails only itself.
    ///
    /// The commit runs in a task of its own: a caller dropped while it
    /// waits (its client gone) leaves the batch, and the others waiting on
    /// it, to finish. That task finds the queue empty when an earlier one
    /// took this write along.
    pub(super) async fn commit<C, F>(
        &self,
        write: W,
        lock: &Arc<tokio::sync::Mutex<()>>,
        commit: C,
    ) -> Result<R, StoreError>
    where
        C: Fn(Vec<Arc<W>>) -> F + Send + 'static,
        F: Future<Output = Result<Vec<R>, StoreError>> + Send,
    {
        let (done, committed) = oneshot::channel();
        self.waiting
            .lock()
            .expect("a commit queue's lock is never poisoned")
            .push(Waiting {
                write: Arc::new(write),
                done,
            });
        let (waiting, lock, what) = (self.waiting.clone(), lock.clone(), self.what);
        tokio::spawn(async move {
            let _committing = lock.lock().await;
            let batch = std::mem::take(
                &mut *waiting
                    .lock()
                    .expect("a commit queue's lock is never poisoned"),
            );
            if !batch.is_empty() {
                crate::measures::batch(what, batch.len());
                commit_batch(batch, commit).await;
            }
        });
        committed
            .await
            .map_err(|_| StoreError::Abandoned(self.what))?
    }
}

async fn commit_batch<W, R, C, F>(batch: Vec<Waiting<W, R>>, commit: C)
where
    C: Fn(Vec<Arc<W>>) -> F,
    F: Future<Output = Result<Vec<R>, StoreError>>,
{
    let writes = batch.iter().map(|w| w.write.clone()).collect();
    match commit(writes).await {
        Ok(results) if results.len() == batch.len() => {
            for (waiting, result) in batch.into_iter().zip(results) {
                let _ = waiting.done.send(Ok(result));
            }
        }
        Ok(_) => {
            for waiting in batch {
                let _ = waiting.done.send(Err(miscounted()));
            }
        }
        Err(_) if batch.len() > 1 => {
            for waiting in batch {
                let alone = commit(vec![waiting.write.clone()])
                    .await
                    .and_then(|results| results.into_iter().next().ok_or_else(miscounted));
                let _ = waiting.done.send(alone);
            }
        }
        Err(e) => {
            // A batch of one: its writer gets the error as it came.
            if let Some(waiting) = batch.into_iter().next() {
                let _ = waiting.done.send(Err(e));
            }
        }
    }
}

fn miscounted() -> StoreError {
    StoreError::Miscounted("a commit answered for another number of writes")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A commit of writes (numbers) that fails a batch holding 13 and
    /// answers each write doubled; the batches it was given.
    fn doubling(
        batches: Arc<Mutex<Vec<Vec<u32>>>>,
    ) -> impl Fn(Vec<Arc<u32>>) -> std::future::Ready<Result<Vec<u32>, StoreError>> + Send {
        move |writes: Vec<Arc<u32>>| {
            let writes: Vec<u32> = writes.iter().map(|w| **w).collect();
            batches.lock().unwrap().push(writes.clone());
            std::future::ready(if writes.contains(&13) {
                Err(StoreError::Miscounted("13 is refused"))
            } else {
                Ok(writes.iter().map(|w| 2 * w).collect())
            })
        }
    }

    #[tokio::test]
    async fn writes_queued_during_a_commit_share_the_next_one() {
        let queue = Queue::<u32, u32>::new("a number");
        let lock = Arc::new(tokio::sync::Mutex::new(()));
        let batches = Arc::new(Mutex::new(Vec::new()));
        // Holding the lock queues every write behind one commit.
        let held = lock.clone().lock_owned().await;
        let writes: Vec<_> = (1..=5)
            .map(|n| {
                let (queue, lock, commit) =
                    (queue.clone(), lock.clone(), doubling(batches.clone()));
                tokio::spawn(async move { queue.commit(n, &lock, commit).await })
            })
            .collect();
        while queue.waiting.lock().unwrap().len() < 5 {
            tokio::task::yield_now().await;
        }
        drop(held);
        for (n, write) in (1..=5).zip(writes) {
            assert_eq!(write.await.unwrap().unwrap(), 2 * n);
        }
        assert_eq!(*batches.lock().unwrap(), vec![vec![1, 2, 3, 4, 5]]);
    }

    #[tokio::test]
    async fn a_failed_batch_is_committed_one_write_at_a_time() {
        let queue = Queue::<u32, u32>::new("a number");
        let lock = Arc::new(tokio::sync::Mutex::new(()));
        let batches = Arc::new(Mutex::new(Vec::new()));
        let held = lock.clone().lock_owned().await;
        let writes: Vec<_> = [4, 13, 6]
            .into_iter()
            .map(|n| {
                let (queue, lock, commit) =
                    (queue.clone(), lock.clone(), doubling(batches.clone()));
                tokio::spawn(async move { queue.commit(n, &lock, commit).await })
            })
            .collect();
        while queue.waiting.lock().unwrap().len() < 3 {
            tokio::task::yield_now().await;
        }
        drop(held);
        let results: Vec<_> = results_of(writes).await;
        assert_eq!(results[0].as_ref().unwrap(), &8);
        assert!(results[1]
            .as_ref()
            .unwrap_err()
            .to_string()
            .contains("13 is refused"));
        assert_eq!(results[2].as_ref().unwrap(), &12);
        assert_eq!(
            *batches.lock().unwrap(),
            vec![vec![4, 13, 6], vec![4], vec![13], vec![6]]
        );
    }

    #[tokio::test]
    async fn a_dropped_caller_s_write_is_still_committed() {
        let queue = Queue::<u32, u32>::new("a number");
        let lock = Arc::new(tokio::sync::Mutex::new(()));
        let batches = Arc::new(Mutex::new(Vec::new()));
        let held = lock.clone().lock_owned().await;
        let dropped = {
            let (queue, lock, commit) = (queue.clone(), lock.clone(), doubling(batches.clone()));
            tokio::spawn(async move { queue.commit(7, &lock, commit).await })
        };
        while queue.waiting.lock().unwrap().is_empty() {
            tokio::task::yield_now().await;
        }
        dropped.abort();
        drop(held);
        let after = queue.commit(8, &lock, doubling(batches.clone())).await;
        assert_eq!(after.unwrap(), 16);
        assert!(batches.lock().unwrap()[0].contains(&7));
    }

    async fn results_of(
        writes: Vec<tokio::task::JoinHandle<Result<u32, StoreError>>>,
    ) -> Vec<Result<u32, StoreError>> {
        let mut results = Vec::new();
        for write in writes {
            results.push(write.await.unwrap());
        }
        results
    }
}
