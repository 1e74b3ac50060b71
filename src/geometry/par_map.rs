//! A parallel `map` over an index range on scoped threads.

/// `(0..n).map(f).collect()` over the machine's cores: cloning's correspondence is one
/// independent BVH query and interpolant evaluation per vertex, the dominant cost on dense
/// heads.
pub fn par_map<T: Send>(n: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .min(16);
    // NOTE: below a few thousand items threads cost more than they save.
    if threads < 2 || n < 4096 {
        return (0..n).map(f).collect();
    }
    let chunk = n.div_ceil(threads);
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let f = &f;
                scope.spawn(move || {
                    (t * chunk..((t + 1) * chunk).min(n))
                        .map(f)
                        .collect::<Vec<T>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("a par_map worker panicked"))
            .collect()
    })
}

/// `(0..n).map(f).collect()` with every item a task of its own, handed to the next free core:
/// for a few dozen costly, uneven items (cloning's unfolding, one FAP's table each), where
/// [`par_map`]'s even chunks would leave cores idle.
pub fn par_map_tasks<T: Send>(n: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .min(16)
        .min(n);
    if threads < 2 {
        return (0..n).map(f).collect();
    }
    let next = AtomicUsize::new(0);
    let mut out: Vec<Option<T>> = (0..n).map(|_| None).collect();
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                let (f, next) = (&f, &next);
                scope.spawn(move || {
                    let mut done = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        if i >= n {
                            break done;
                        }
                        done.push((i, f(i)));
                    }
                })
            })
            .collect();
        for h in handles {
            // A worker's panic goes on as the caller's, with its own message.
            let done = h.join().unwrap_or_else(|e| std::panic::resume_unwind(e));
            for (i, v) in done {
                out[i] = Some(v);
            }
        }
    });
    out.into_iter()
        .map(|v| v.expect("every index is taken once"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tasks_keep_the_order_of_a_sequential_map() {
        for n in [0, 1, 2, 37] {
            let got = par_map_tasks(n, |i| (i * 7) % 5 + i);
            assert_eq!(got, (0..n).map(|i| (i * 7) % 5 + i).collect::<Vec<_>>());
        }
    }

    #[test]
    fn keeps_the_order_of_a_sequential_map() {
        for n in [0, 1, 4095, 10_001] {
            let got = par_map(n, |i| i * i);
            let want: Vec<usize> = (0..n).map(|i| i * i).collect();
            assert_eq!(got, want, "n = {n}");
        }
    }
}
