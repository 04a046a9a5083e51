//! Thread pools: the one place where the library, the command line and the
//! studies build a rayon pool.

use std::sync::Arc;

use crate::error::{Error, Result};

/// A rayon pool of `threads` worker threads, named `swarmfind-K`; 0 means
/// rayon's default (one per core, or `RAYON_NUM_THREADS`).
pub fn pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|k| format!("swarmfind-{k}"))
        .build()
        .map_err(|source| Error::Threads { threads, source })
}

/// The pool of one run of `threads` threads (its backend, controller and
/// membership rule share it), or none for 1 (or 0): that run's work then stays
/// on the calling thread.
pub fn run_pool(threads: usize) -> Result<Option<Arc<rayon::ThreadPool>>> {
    if threads <= 1 {
        return Ok(None);
    }
    pool(threads).map(|p| Some(Arc::new(p)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_thread_is_no_pool_and_two_are_a_pool_of_two() {
        assert!(run_pool(0).unwrap().is_none());
        assert!(run_pool(1).unwrap().is_none());
        assert_eq!(run_pool(2).unwrap().unwrap().current_num_threads(), 2);
        assert_eq!(pool(1).unwrap().current_num_threads(), 1);
    }

    #[test]
    fn the_error_says_how_many_threads_failed_to_start() {
        // rayon starts one global pool; asking for a second one fails, and that
        // error stands in for any build error.
        let failure = || {
            let _ = rayon::ThreadPoolBuilder::new().build_global();
            rayon::ThreadPoolBuilder::new().build_global().unwrap_err()
        };
        let e = Error::Threads {
            threads: 3,
            source: failure(),
        };
        assert!(e.to_string().starts_with("cannot start 3 threads: "), "{e}");
        assert_eq!(e.exit_code(), 2);
        let e = Error::Threads {
            threads: 0,
            source: failure(),
        };
        assert!(e.to_string().starts_with("cannot start the worker threads: "), "{e}");
    }
}
