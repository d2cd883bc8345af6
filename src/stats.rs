//! Small statistics that the hot paths need without allocating: the upper median of a buffer,
//! in place. (Medians that may allocate come from statrs.)

use std::cmp::Ordering;

/// The upper median (the element at `len / 2` in sorted order) of `v`, found in place by
/// selection (`v` is reordered); None for an empty slice.
pub fn upper_median<T: Copy>(v: &mut [T], cmp: impl FnMut(&T, &T) -> Ordering) -> Option<T> {
    if v.is_empty() {
        return None;
    }
    let mid = v.len() / 2;
    Some(*v.select_nth_unstable_by(mid, cmp).1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_upper_median_is_the_middle_of_the_sorted_values() {
        assert_eq!(upper_median(&mut [5u8, 1, 9, 3], Ord::cmp), Some(5));
        assert_eq!(upper_median(&mut [2.0, -1.0, 7.0], f64::total_cmp), Some(2.0));
        assert_eq!(upper_median::<u8>(&mut [], Ord::cmp), None);
    }
}
