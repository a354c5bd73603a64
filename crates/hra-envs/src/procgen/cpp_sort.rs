//! libstdc++'s `std::sort`, step for step, so that elements with equal keys end in the same
//! order as in the real procgen (built with GCC).
//!
//! `std::sort` is not stable: where a game sorts entities by a key that ties (starpilot's
//! spawners by `spawn_time`), the order of the tied entities is whatever libstdc++'s introsort
//! leaves, and the game then plays them in that order. This module reproduces
//! `bits/stl_algo.h` / `bits/stl_heap.h` (the median of `first + 1`, `mid`, `last - 1` is that
//! of GCC 4.9 and later; checked against GCC 12's `std::sort` on thousands of random inputs
//! with ties):
//! - `__sort`: `__introsort_loop` with the depth limit `2 * floor(log2 n)`, then
//!   `__final_insertion_sort`;
//! - `__introsort_loop`: while a range holds more than 16 elements, split it at the cut of
//!   `__unguarded_partition_pivot` (median of `first + 1`, `mid`, `last - 1` moved to `first`
//!   by `__move_median_to_first`, then Hoare's partition around it), recurse into the right
//!   part and loop on the left part; once the depth limit is spent, heap-sort the range
//!   (`__partial_sort` = `__make_heap` + `__sort_heap`);
//! - `__final_insertion_sort`: `__insertion_sort` of the first 16 elements, then
//!   `__unguarded_insertion_sort` of the rest (or one `__insertion_sort` of a range of ≤ 16).
//!
//! The algorithm runs on a permutation of indices (its element moves are plain copies then, as
//! in the C++), which is then applied to the elements; the order only depends on the
//! comparator's answers, so it is the order the C++ leaves. `less` must be a strict weak order
//! (like the C++ comparator); otherwise the unguarded loops may run off the slice (a panic here,
//! undefined behaviour in the C++).

/// `_S_threshold`: ranges of at most this many elements are left to the insertion sort.
const THRESHOLD: usize = 16;

/// Sorts `v` by `less` exactly as libstdc++'s `std::sort(v.begin(), v.end(), less)` does,
/// including the order of elements that compare equal.
pub(crate) fn sort_by<T>(v: &mut Vec<T>, mut less: impl FnMut(&T, &T) -> bool) {
    let mut order: Vec<usize> = (0..v.len()).collect();
    sort_indices(&mut order, &mut |a, b| less(&v[*a], &v[*b]));
    let mut slots: Vec<Option<T>> = v.drain(..).map(Some).collect();
    v.extend(
        order
            .iter()
            .map(|&i| slots[i].take().expect("a permutation")),
    );
}

/// `std::__sort` on a slice of copyable items (the indices of [`sort_by`]).
fn sort_indices<T: Copy>(s: &mut [T], less: &mut impl FnMut(&T, &T) -> bool) {
    let n = s.len();
    if n == 0 {
        return;
    }
    // `std::__lg(n) * 2`
    let depth_limit = 2 * n.ilog2();
    introsort_loop(s, 0, n, depth_limit, less);
    final_insertion_sort(s, 0, n, less);
}

/// `__introsort_loop`: quicksort down to ranges of [`THRESHOLD`], heap sort past the depth
/// limit.
fn introsort_loop<T: Copy>(
    s: &mut [T],
    first: usize,
    mut last: usize,
    mut depth_limit: u32,
    less: &mut impl FnMut(&T, &T) -> bool,
) {
    while last - first > THRESHOLD {
        if depth_limit == 0 {
            partial_sort(s, first, last, less);
            return;
        }
        depth_limit -= 1;
        let cut = unguarded_partition_pivot(s, first, last, less);
        introsort_loop(s, cut, last, depth_limit, less);
        last = cut;
    }
}

/// `__unguarded_partition_pivot`: the median of three to `first`, then the partition of
/// `first + 1 .. last` around it; returns the cut.
fn unguarded_partition_pivot<T: Copy>(
    s: &mut [T],
    first: usize,
    last: usize,
    less: &mut impl FnMut(&T, &T) -> bool,
) -> usize {
    let mid = first + (last - first) / 2;
    move_median_to_first(s, first, first + 1, mid, last - 1, less);
    unguarded_partition(s, first + 1, last, first, less)
}

/// `__move_median_to_first`: swaps the median of `s[a]`, `s[b]`, `s[c]` into `s[result]`.
fn move_median_to_first<T: Copy>(
    s: &mut [T],
    result: usize,
    a: usize,
    b: usize,
    c: usize,
    less: &mut impl FnMut(&T, &T) -> bool,
) {
    let median = if less(&s[a], &s[b]) {
        if less(&s[b], &s[c]) {
            b
        } else if less(&s[a], &s[c]) {
            c
        } else {
            a
        }
    } else if less(&s[a], &s[c]) {
        a
    } else if less(&s[b], &s[c]) {
        c
    } else {
        b
    };
    s.swap(result, median);
}

/// `__unguarded_partition`: Hoare's partition of `first .. last` around `s[pivot]` (which lies
/// before `first`); returns the first index of the right part.
fn unguarded_partition<T: Copy>(
    s: &mut [T],
    mut first: usize,
    mut last: usize,
    pivot: usize,
    less: &mut impl FnMut(&T, &T) -> bool,
) -> usize {
    loop {
        while less(&s[first], &s[pivot]) {
            first += 1;
        }
        last -= 1;
        while less(&s[pivot], &s[last]) {
            last -= 1;
        }
        if first >= last {
            return first;
        }
        s.swap(first, last);
        first += 1;
    }
}

/// `__final_insertion_sort`: guarded insertion sort of the first [`THRESHOLD`] elements,
/// unguarded of the rest (the quicksort left a smaller-or-equal element in front of each).
fn final_insertion_sort<T: Copy>(
    s: &mut [T],
    first: usize,
    last: usize,
    less: &mut impl FnMut(&T, &T) -> bool,
) {
    if last - first > THRESHOLD {
        insertion_sort(s, first, first + THRESHOLD, less);
        for i in first + THRESHOLD..last {
            unguarded_linear_insert(s, i, less);
        }
    } else {
        insertion_sort(s, first, last, less);
    }
}

/// `__insertion_sort`: an element smaller than the front moves to the front at once, any other
/// one is inserted from the right.
fn insertion_sort<T: Copy>(
    s: &mut [T],
    first: usize,
    last: usize,
    less: &mut impl FnMut(&T, &T) -> bool,
) {
    if first == last {
        return;
    }
    for i in first + 1..last {
        if less(&s[i], &s[first]) {
            let val = s[i];
            s.copy_within(first..i, first + 1);
            s[first] = val;
        } else {
            unguarded_linear_insert(s, i, less);
        }
    }
}

/// `__unguarded_linear_insert`: moves `s[last]` left past every element it is less than.
fn unguarded_linear_insert<T: Copy>(
    s: &mut [T],
    mut last: usize,
    less: &mut impl FnMut(&T, &T) -> bool,
) {
    let val = s[last];
    let mut next = last.wrapping_sub(1);
    while less(&val, &s[next]) {
        s[last] = s[next];
        last = next;
        next = next.wrapping_sub(1);
    }
    s[last] = val;
}

/// `__partial_sort(first, last, last)`: `__heap_select` (only its `__make_heap`, the middle
/// being the end) and `__sort_heap`.
fn partial_sort<T: Copy>(
    s: &mut [T],
    first: usize,
    last: usize,
    less: &mut impl FnMut(&T, &T) -> bool,
) {
    let heap = &mut s[first..last];
    make_heap(heap, less);
    // `__sort_heap`
    let mut end = heap.len();
    while end > 1 {
        end -= 1;
        // `__pop_heap(first, end, end)`
        let value = heap[end];
        heap[end] = heap[0];
        adjust_heap(heap, 0, end as isize, value, less);
    }
}

/// `__make_heap`: a max-heap (by `less`) of the whole slice.
fn make_heap<T: Copy>(s: &mut [T], less: &mut impl FnMut(&T, &T) -> bool) {
    let len = s.len() as isize;
    if len < 2 {
        return;
    }
    let mut parent = (len - 2) / 2;
    loop {
        let value = s[parent as usize];
        adjust_heap(s, parent, len, value, less);
        if parent == 0 {
            return;
        }
        parent -= 1;
    }
}

/// `__adjust_heap`: moves the hole at `hole` down to a leaf along the larger children, then
/// pushes `value` up from there (`__push_heap`). Signed distances, as in the C++.
fn adjust_heap<T: Copy>(
    s: &mut [T],
    mut hole: isize,
    len: isize,
    value: T,
    less: &mut impl FnMut(&T, &T) -> bool,
) {
    let top = hole;
    let mut second_child = hole;
    while second_child < (len - 1) / 2 {
        second_child = 2 * (second_child + 1);
        if less(&s[second_child as usize], &s[(second_child - 1) as usize]) {
            second_child -= 1;
        }
        s[hole as usize] = s[second_child as usize];
        hole = second_child;
    }
    if len & 1 == 0 && second_child == (len - 2) / 2 {
        second_child = 2 * (second_child + 1);
        s[hole as usize] = s[(second_child - 1) as usize];
        hole = second_child - 1;
    }
    // `__push_heap(first, hole, top, value)`
    let mut parent = (hole - 1) / 2;
    while hole > top && less(&s[parent as usize], &value) {
        s[hole as usize] = s[parent as usize];
        hole = parent;
        parent = (hole - 1) / 2;
    }
    s[hole as usize] = value;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sorts `(key, tag)` pairs by key with `less` and returns the tags in the final order.
    fn tags_after(keys: &[i32], mut less: impl FnMut(i32, i32) -> bool) -> Vec<usize> {
        let mut v: Vec<(i32, usize)> = keys.iter().copied().zip(0..).collect();
        sort_by(&mut v, |a, b| less(a.0, b.0));
        v.into_iter().map(|(_, tag)| tag).collect()
    }

    #[test]
    fn a_short_range_is_an_insertion_sort_and_keeps_ties_in_order() {
        // ≤ 16 elements: only `__insertion_sort`, which never moves an element past an equal one
        let keys = [3, 1, 3, 2, 1, 3];
        assert_eq!(tags_after(&keys, |a, b| a < b), vec![1, 4, 3, 0, 2, 5]);
        assert_eq!(tags_after(&keys, |a, b| a > b), vec![0, 2, 5, 3, 1, 4]);
    }

    #[test]
    fn the_median_of_three_reorders_ties_of_a_long_range() {
        // 17 equal keys: the median of (1, 8, 16) under a comparator that never says "less" is
        // the `else` branch's `b` = 8, swapped to the front; the partition then swaps every pair
        // from both ends ([1]↔[16], [2]↔[15], …, [8]↔[9]) and stops at 9 = the cut; both parts
        // are ≤ 16 long, and the final insertion sort moves no element past an equal one, so this
        // order stays (worked by hand, and what GCC 12's std::sort gives)
        let keys = [5; 17];
        assert_eq!(
            tags_after(&keys, |a, b| a < b),
            vec![8, 16, 15, 14, 13, 12, 11, 10, 9, 0, 7, 6, 5, 4, 3, 2, 1]
        );
    }

    #[test]
    fn equal_spawn_times_come_out_as_gcc_orders_them() {
        // starpilot's case: spawners sorted by `spawn_time`, descending (`spawn_cmp`); tags as
        // GCC 12's std::sort leaves them: the tied 45s (tags 4, 6) and 40s (3, 5) come out
        // reversed, the tied 65s and 60s in input order
        let keys = [
            12, 17, 22, 40, 45, 40, 45, 50, 55, 60, 65, 60, 65, 70, 75, 80, 85, 90, 95, 100,
        ];
        assert_eq!(
            tags_after(&keys, |a, b| a > b),
            GCC_DESCENDING_TAGS.to_vec()
        );
    }

    /// `std::sort` of the keys of [`equal_spawn_times_come_out_as_gcc_orders_them`] with
    /// `a > b`, compiled with GCC 12 (the tags of the sorted elements).
    const GCC_DESCENDING_TAGS: [usize; 20] = [
        19, 18, 17, 16, 15, 14, 13, 10, 12, 9, 11, 8, 7, 6, 4, 5, 3, 2, 1, 0,
    ];

    #[test]
    fn past_the_depth_limit_the_range_is_heap_sorted() {
        // 64 keys built from McIlroy's adversary against GCC's std::sort (its answers halved,
        // so pairs tie): the partitions peel off few elements at a time, the depth limit
        // 2 * 6 = 12 runs out on a range of 40, and `__partial_sort` heap-sorts it
        assert_eq!(
            tags_after(&ADVERSARY_KEYS, |a, b| a < b),
            GCC_ADVERSARY_TAGS.to_vec()
        );

        // `__partial_sort` alone on five ties: `__make_heap` moves nothing (no child is
        // "greater"), each `__pop_heap` swaps the root to the end and sifts the last leaf down
        let mut idx: Vec<usize> = (0..5).collect();
        partial_sort(&mut idx, 0, 5, &mut |_, _| false);
        assert_eq!(idx, GCC_HEAP_SORT_OF_TIES.to_vec());
    }

    /// The keys of [`past_the_depth_limit_the_range_is_heap_sorted`].
    const ADVERSARY_KEYS: [i32; 64] = [
        23, 0, 26, 1, 30, 2, 25, 3, 28, 4, 24, 5, 32, 6, 23, 7, 27, 8, 22, 9, 29, 10, 12, 11, 31,
        30, 29, 28, 27, 26, 25, 24, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 22, 20, 21, 19, 20, 18,
        19, 17, 18, 16, 17, 15, 16, 14, 15, 13, 14, 12, 13, 21,
    ];

    /// `std::sort` of [`ADVERSARY_KEYS`] with `a < b`, compiled with GCC 12 (the tags of the
    /// sorted elements).
    const GCC_ADVERSARY_TAGS: [usize; 64] = [
        1, 32, 3, 33, 5, 34, 7, 35, 9, 36, 11, 37, 13, 38, 15, 39, 17, 40, 19, 41, 21, 42, 23, 43,
        22, 61, 59, 62, 57, 60, 58, 55, 56, 53, 51, 54, 49, 52, 47, 50, 45, 48, 63, 46, 18, 44, 14,
        0, 31, 10, 6, 30, 2, 29, 16, 28, 27, 8, 20, 26, 25, 4, 24, 12,
    ];

    /// `std::__partial_sort(first, last, last)` of five equal elements, compiled with GCC 12.
    const GCC_HEAP_SORT_OF_TIES: [usize; 5] = [3, 4, 1, 0, 2];

    #[test]
    fn sorts_like_a_stable_sort_up_to_ties() {
        let mut state = 12345u32;
        for n in [0usize, 1, 2, 16, 17, 33, 100, 257] {
            let keys: Vec<i32> = (0..n)
                .map(|_| {
                    state = state.wrapping_mul(1_103_515_245).wrapping_add(12345);
                    ((state >> 16) % 7) as i32
                })
                .collect();
            let tags = tags_after(&keys, |a, b| a < b);
            let mut seen = tags.clone();
            seen.sort();
            assert_eq!(seen, (0..n).collect::<Vec<_>>(), "a permutation");
            assert!(tags.windows(2).all(|w| keys[w[0]] <= keys[w[1]]));
        }
    }
}
