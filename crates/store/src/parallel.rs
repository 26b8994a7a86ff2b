//! Blocking file I/O on many threads at once.
//!
//! Writing a stroke-set folder means a few hundred small files, each made durable with
//! `fsync` (and each kept in the store, another `fsync` or two). One thread waits for the disk
//! once per call; many threads waiting together let the file system commit their journal
//! entries in one go. Measured here (ext4, 264 files of 30 kB, each written and synced): 0.65 s
//! on one thread, 0.09 s on 16. rayon's pool has one thread per core, sized for computation,
//! so this uses its own short-lived threads.

use std::io;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Most threads [`par_io`] starts: enough for the disk to batch its commits.
const MAX_THREADS: usize = 16;

/// Runs `f` on every item, on up to 16 threads, and returns the results in the items' order.
/// The work is the same whatever the number of threads; only blocking I/O overlaps.
///
/// # Errors
/// When `f` fails on some items, the error of the first of them in the items' order (the
/// others still run to their end, so a caller sees the same error whatever the timing).
pub fn par_io<T, R, F>(items: &[T], f: F) -> io::Result<Vec<R>>
where
    T: Sync,
    R: Send,
    F: Fn(&T) -> io::Result<R> + Sync,
{
    let threads = items.len().min(MAX_THREADS);
    if threads <= 1 {
        return items.iter().map(&f).collect();
    }
    let next = AtomicUsize::new(0);
    let slots: Mutex<Vec<Option<io::Result<R>>>> =
        Mutex::new(std::iter::repeat_with(|| None).take(items.len()).collect());
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(item) = items.get(i) else { break };
                    let r = f(item);
                    slots
                        .lock()
                        .unwrap_or_else(std::sync::PoisonError::into_inner)[i] = Some(r);
                }
            });
        }
    });
    slots
        .into_inner()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .into_iter()
        .map(|r| r.expect("every item ran"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_the_items_order() {
        let items: Vec<u32> = (0..100).collect();
        let out = par_io(&items, |&x| Ok(x * 2)).unwrap();
        assert_eq!(out, items.iter().map(|x| x * 2).collect::<Vec<_>>());
    }

    #[test]
    fn the_first_failing_item_names_the_error() {
        let items: Vec<u32> = (0..50).collect();
        let err = par_io(&items, |&x| {
            if x % 7 == 3 {
                Err(io::Error::other(format!("item {x}")))
            } else {
                Ok(x)
            }
        })
        .unwrap_err();
        assert_eq!(err.to_string(), "item 3");
    }

    #[test]
    fn empty_and_single_inputs() {
        assert!(par_io(&[] as &[u8], |&x| Ok(x)).unwrap().is_empty());
        assert_eq!(par_io(&[5u8], |&x| Ok(x + 1)).unwrap(), vec![6]);
    }
}
