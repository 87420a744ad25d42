//! Nearest names by edit distance, for "did you mean" lists in error messages.

/// Edit (Levenshtein) distance over characters (strsim's), for "did you mean" lists.
pub use strsim::levenshtein as edit_distance;

/// Characters of a name the nearest-name ranking looks at. The edit distance costs the
/// product of the two lengths: a host that sends a 100 kB name (the FMI sequence fuzzer
/// does) would otherwise spend milliseconds per candidate on a list no one reads. Every
/// name of the tables searched (variables, FMUs, expression names) is far shorter.
pub const MAX_COMPARED_CHARS: usize = 256;

/// Up to `n` candidates nearest to `name` by edit distance, case-insensitive (ties in the
/// given order). A name longer than [`MAX_COMPARED_CHARS`] is ranked by that many of its
/// first characters.
pub fn nearest_names<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
    n: usize,
) -> Vec<String> {
    let name: String = name.chars().take(MAX_COMPARED_CHARS).collect();
    let name = name.to_lowercase();
    let mut scored: Vec<(usize, usize, &str)> = candidates
        .into_iter()
        .enumerate()
        .map(|(i, c)| (edit_distance(&name, &c.to_lowercase()), i, c))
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

    #[test]
    fn a_huge_name_is_ranked_by_its_first_characters() {
        let names = ["z_s", "v_s", "a_s", "z_u", "delta", "delta_dot"];
        // Up to the limit every character counts: a tail of "_dot" changes the order.
        let at_limit = format!("{}delta_dot", "x".repeat(MAX_COMPARED_CHARS - 9));
        let shorter = format!("{}delta", "x".repeat(MAX_COMPARED_CHARS - 9));
        assert_eq!(nearest_names(&at_limit, names, 1), vec!["delta_dot"]);
        assert_eq!(nearest_names(&shorter, names, 1), vec!["delta"]);
        // Beyond it the rest is not compared: the same ranking as the first characters.
        let huge = format!("{}{}", "z_s", "B".repeat(100_000));
        let head: String = huge.chars().take(MAX_COMPARED_CHARS).collect();
        assert_eq!(
            nearest_names(&huge, names, 3),
            nearest_names(&head, names, 3)
        );
        let tail_differs = format!("{}{}", head, "delta_dot".repeat(1000));
        assert_eq!(
            nearest_names(&tail_differs, names, 3),
            nearest_names(&head, names, 3)
        );
    }
}
