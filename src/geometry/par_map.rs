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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_order_of_a_sequential_map() {
        for n in [0, 1, 4095, 10_001] {
            let got = par_map(n, |i| i * i);
            let want: Vec<usize> = (0..n).map(|i| i * i).collect();
            assert_eq!(got, want, "n = {n}");
        }
    }
}
