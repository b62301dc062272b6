//! "Did you mean ...?": the closest known word (a declared name, a
//! keyword) by edit distance.
//!
//! What it is for: the one typo finder of every stage — the parser for
//! misspelt keywords (`efect`), the checker for undefined names, `--goal`
//! parsing. The distance is `strsim`'s optimal string alignment (a swap of
//! two neighbours is one edit), which keeps three rows, not a matrix.
//!
//! What it must never do: cost more than a fixed amount per query. Names
//! longer than [`MAX_CHARS`] get no suggestion, candidates far off in
//! length are skipped unread, and one query compares at most
//! [`MAX_CELLS`] character pairs (the best found so far wins), so a
//! megabyte-long misspelt name or a list of 100,000 candidates costs
//! milliseconds, not gigabytes.

/// Names (and candidates) longer than this are not compared: a typo is a
/// slip in a word a person typed, and comparing long strings costs their
/// product.
pub const MAX_CHARS: usize = 64;

/// At most this many character pairs are compared per query.
pub const MAX_CELLS: usize = 1 << 20;

/// Edit distance counting a swap of two neighbours as one edit (optimal
/// string alignment), so `wodo` is one typo away from `wood`.
pub fn edit_distance(a: &str, b: &str) -> usize {
    strsim::osa_distance(a, b)
}

/// The candidate closest to `name`, if it is close enough to be a likely
/// typo: at most a third of the name's length (at least 1) edits away, or
/// equal ignoring case. Ties go to the earliest candidate.
pub fn closest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    // Count at most MAX_CHARS + 1 characters: a longer name is not read.
    let n = name.chars().take(MAX_CHARS + 1).count();
    if n > MAX_CHARS || n == 0 {
        return None;
    }
    let limit = (n / 3).max(1);
    let mut cells = 0usize;
    let mut best: Option<(usize, &'a str)> = None;
    for c in candidates {
        if c == name {
            continue;
        }
        // Byte length bounds the character count from above, and is at
        // most 4 times it: skip what cannot be within `limit`.
        if c.len() + limit < n || c.len() > 4 * (n + limit) {
            continue;
        }
        let m = c.chars().take(MAX_CHARS + 1).count();
        if m > MAX_CHARS || m.abs_diff(n) > limit {
            continue;
        }
        if c.chars()
            .flat_map(char::to_lowercase)
            .eq(name.chars().flat_map(char::to_lowercase))
        {
            return Some(c);
        }
        cells += n * m;
        if cells > MAX_CELLS {
            break;
        }
        let d = edit_distance(name, c);
        if d <= limit && best.map_or(true, |(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_typos_not_strangers() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("wodo", "wood"), 1);
        let names = ["stick", "diamond", "iron", "wood"];
        assert_eq!(closest("stik", names), Some("stick"));
        assert_eq!(closest("diamnd", names), Some("diamond"));
        assert_eq!(closest("Iron", names), Some("iron"));
        assert_eq!(closest("furnace", names), None);
        assert_eq!(closest("efect", crate::syntax::KEYWORDS), Some("effect"));
        assert_eq!(
            closest("curriculm", crate::syntax::KEYWORDS),
            Some("curriculum")
        );
    }

    #[test]
    fn huge_names_and_lists_cost_a_bounded_amount() {
        // A megabyte-long name: not compared at all (the matrix form
        // allocated terabytes).
        let long = "a".repeat(1 << 20);
        assert_eq!(closest(&long, [long[1..].to_string().as_str()]), None);
        // 200,000 candidates of the name's length: the cell budget stops
        // the scan, so a match near the start is found and one far down
        // the list is not looked at.
        let mut names: Vec<String> = (0..200_000).map(|i| format!("{i:07}")).collect();
        names[10] = "abcdefg".into();
        let got = closest("abcdefx", names.iter().map(String::as_str));
        assert_eq!(got, Some("abcdefg"));
        names[10] = "0000010".into();
        names[150_000] = "abcdefg".into();
        let got = closest("abcdefx", names.iter().map(String::as_str));
        assert_eq!(got, None, "the scan went past its budget");
    }
}
