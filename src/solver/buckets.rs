//! Items grouped by a key, in their order within each group: the counting
//! sort behind every adjacency list the solver builds (a particle's bonds,
//! the particle graph's neighbours, an aggregate's members, the columns of
//! a block matrix).

/// `items` as (key, value) grouped by key, keys in `0..keys`: the values of
/// key k are `values[start[k]..start[k + 1]]`, in the order `items` gives
/// them (a stable counting sort). `items` is walked twice, to count and to
/// place.
pub fn buckets<T: Copy + Default>(
    keys: usize,
    items: impl Iterator<Item = (usize, T)> + Clone,
) -> (Vec<usize>, Vec<T>) {
    let mut start = vec![0usize; keys + 1];
    for (k, _) in items.clone() {
        start[k + 1] += 1;
    }
    for k in 0..keys {
        start[k + 1] += start[k];
    }
    let mut fill = start.clone();
    let mut values = vec![T::default(); start[keys]];
    for (k, v) in items {
        values[fill[k]] = v;
        fill[k] += 1;
    }
    (start, values)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buckets_are_a_stable_sort_by_key() {
        // Against a stable sort of the same pairs (the standard library's).
        let items: Vec<(usize, u32)> = (0..200u32).map(|v| ((v as usize * 37) % 11, v)).collect();
        let (start, values) = buckets(13, items.iter().copied());
        let mut sorted = items.clone();
        sorted.sort_by_key(|&(k, _)| k);
        assert_eq!(values, sorted.iter().map(|&(_, v)| v).collect::<Vec<_>>());
        for k in 0..13 {
            let n = items.iter().filter(|&&(key, _)| key == k).count();
            assert_eq!(start[k + 1] - start[k], n, "key {k}");
        }
        assert_eq!(start[13], 200);
    }
}
