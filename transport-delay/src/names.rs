//! Nearest names by edit distance, for "did you mean" lists in error messages.

/// Edit (Levenshtein) distance over characters (strsim's), for "did you mean" lists.
pub use strsim::levenshtein as edit_distance;

/// Up to `n` candidates nearest to `name` by edit distance (ties in the given order).
pub fn nearest_names<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
    n: usize,
) -> Vec<String> {
    let mut scored: Vec<(usize, usize, &str)> = candidates
        .into_iter()
        .enumerate()
        .map(|(i, c)| (edit_distance(&name.to_lowercase(), &c.to_lowercase()), i, c))
        .collect();
    scored.sort();
    scored
        .into_iter()
        .take(n)
        .map(|(_, _, c)| c.to_string())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distance_counts_insertions_deletions_substitutions() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("z_s", "z_s"), 0);
        assert_eq!(edit_distance("delta_dot", "delta"), 4);
        assert_eq!(edit_distance("Δ_s", "z_s"), 1);
    }

    #[test]
    fn nearest_names_puts_closest_first() {
        let names = ["z_s", "v_s", "a_s", "z_u", "delta", "delta_dot"];
        assert_eq!(nearest_names("detla", names, 1), vec!["delta"]);
        assert_eq!(
            nearest_names("delta_dt", names, 2),
            vec!["delta_dot", "delta"]
        );
        assert_eq!(nearest_names("Z_S", names, 1), vec!["z_s"]);
    }
}
