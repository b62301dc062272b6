//! The names and the order of the skills export writes.
//!
//! What it is for: making the file a function of what was learned, not of
//! when: a learned skill is named after what it achieves
//! (`achieve_stone_pickaxe`); skills that would take the same name are
//! told apart by what they are (their flattened plan, then their effect),
//! not by which was learned first; the file lists skills dependencies
//! first, then by name. Two runs that learned the same skills in another
//! order, or with other ids, write the same text.
//!
//! What it must never do: depend on learning order where the content
//! decides (learning order is only the last tie-break, between skills
//! whose plans and effects are the same), or loop on a cycle (which
//! refinement never makes; the checker reports one).

use std::collections::{BTreeMap, BTreeSet};

/// Unique names for skills that want `base` names: in each group of equal
/// bases, by `content` (then by position in `wanted`), the first takes
/// the base, the next `base_2`, `base_3`, … skipping `taken` names.
/// Returns one name per entry of `wanted`, in order.
pub(super) fn unique_names(
    wanted: &[(String, String)],
    taken: &mut BTreeSet<String>,
) -> Vec<String> {
    let mut groups: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for (i, (base, _)) in wanted.iter().enumerate() {
        groups.entry(base.as_str()).or_default().push(i);
    }
    let mut names = vec![String::new(); wanted.len()];
    for (base, mut members) in groups {
        members.sort_by(|&a, &b| wanted[a].1.cmp(&wanted[b].1).then(a.cmp(&b)));
        let mut k = 1;
        for i in members {
            let mut name = base.to_string();
            while taken.contains(&name) {
                k += 1;
                name = format!("{base}_{k}");
            }
            taken.insert(name.clone());
            names[i] = name;
        }
    }
    names
}

/// The canonical order of `keep` (indices into `names`/`deps`): every
/// skill after the skills its plan uses, and among those that may come
/// next the smallest name first. On a cycle the smallest name left is
/// placed next.
pub(super) fn canonical_order(keep: &[usize], names: &[String], deps: &[Vec<usize>]) -> Vec<usize> {
    let kept: BTreeSet<usize> = keep.iter().copied().collect();
    let mut waiting: BTreeMap<usize, usize> = BTreeMap::new();
    let mut users: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for &e in keep {
        let mut n = 0;
        for &d in &deps[e] {
            if d != e && kept.contains(&d) {
                n += 1;
                users.entry(d).or_default().push(e);
            }
        }
        waiting.insert(e, n);
    }
    let mut ready: BTreeSet<(&str, usize)> = waiting
        .iter()
        .filter(|(_, &n)| n == 0)
        .map(|(&e, _)| (names[e].as_str(), e))
        .collect();
    let mut left: BTreeSet<(&str, usize)> = keep.iter().map(|&e| (names[e].as_str(), e)).collect();
    let mut order = Vec::with_capacity(keep.len());
    while let Some(next) = ready.pop_first().or_else(|| left.first().copied()) {
        if !left.remove(&next) {
            continue;
        }
        let e = next.1;
        order.push(e);
        for &u in users.get(&e).map(Vec::as_slice).unwrap_or(&[]) {
            if let Some(n) = waiting.get_mut(&u) {
                *n = n.saturating_sub(1);
                if *n == 0 && left.contains(&(names[u].as_str(), u)) {
                    ready.insert((names[u].as_str(), u));
                }
            }
        }
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_bases_are_told_apart_by_content_not_position() {
        let wanted = |a: &str, b: &str| {
            vec![
                ("achieve_x".to_string(), a.to_string()),
                ("achieve_x".to_string(), b.to_string()),
            ]
        };
        let mut t = BTreeSet::new();
        let one = unique_names(&wanted("p,q", "p"), &mut t);
        let mut t = BTreeSet::new();
        let two = unique_names(&wanted("p", "p,q"), &mut t);
        assert_eq!(one, ["achieve_x_2", "achieve_x"]);
        assert_eq!(two, ["achieve_x", "achieve_x_2"]);
    }

    #[test]
    fn dependencies_first_then_by_name() {
        let names: Vec<String> = ["c", "a", "b"].iter().map(|s| s.to_string()).collect();
        // `a` uses `c`.
        let deps = vec![vec![], vec![0], vec![]];
        assert_eq!(canonical_order(&[0, 1, 2], &names, &deps), [2, 0, 1]);
        // A cycle still places everything once.
        let deps = vec![vec![1], vec![0], vec![]];
        assert_eq!(canonical_order(&[0, 1, 2], &names, &deps), [2, 1, 0]);
    }
}
