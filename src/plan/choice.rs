//! Skill choice: which skill of the library the planner takes for a goal
//! (the reference's `find_closest_skill`) and which it takes at random
//! (`random_skill`, and the default profile's `applicable_random_skill`).
//!
//! What it is for: the two choices Algorithm 1 and the executor make,
//! exactly as the reference makes them: its tie-breaks (key insertion
//! order, most recent first, then nearest condition) decide which skill a
//! run learns from, so they are part of the behaviour.
//!
//! What it must never do: look at the simulator's truth (conditions come
//! from the [`ConditionModel`], through the planner's memo), or draw from
//! anything but the caller's seeded generator.

use crate::ir::{Cube, State};
use crate::library::{ConditionMemo, ConditionModel, SkillLibrary, SkillRef};
use crate::sim::Rng64;
use rand::Rng;

/// The reference's `find_closest_skill`: the index keys most similar to
/// the intended effect "from `s` to `g`" (similarity = shared variables
/// with the same target value; for unit keys that is 1 for each literal of
/// `g` that `s` does not satisfy, so the best keys are exactly those
/// literals' keys, or every key when none exists); their skills
/// concatenated in key insertion order and reversed (prefer the most
/// recently added), then the first of minimal condition distance from `s`,
/// composite conditions through `memo` (valid for `s`). `None` only for an
/// empty library.
pub fn closest_skill(
    library: &SkillLibrary,
    s: &State,
    g: &Cube,
    model: &dyn ConditionModel,
    rng: &mut Rng64,
    memo: &mut ConditionMemo,
) -> Option<SkillRef> {
    let keys = library.keys();
    let mut positions: Vec<usize> = Vec::new();
    for (wi, m) in g.mask.nonzero_words() {
        let (gv, sv) = (g.values.word(wi), s.word(wi));
        let mut diff = (gv ^ sv) & m;
        while diff != 0 {
            let t = diff.trailing_zeros() as usize;
            diff &= diff - 1;
            let v = wi * 64 + t;
            let val = (gv >> t) & 1 == 1;
            if let Some(p) = library.key_position((v, val)) {
                if !library.list_at(p).is_empty() {
                    positions.push(p);
                }
            }
        }
    }
    let mut best: Option<(usize, SkillRef)> = None;
    let mut consider = |r: SkillRef, rng: &mut Rng64| -> bool {
        let d = memo.distance(library, r, s, model, rng);
        if best.map_or(true, |(bd, _)| d < bd) {
            best = Some((d, r));
        }
        d == 0
    };
    if positions.is_empty() {
        // No key shares anything with the intended effect: every skill is
        // equally (un)similar.
        'all: for k in keys.iter().rev() {
            for &r in library.skills_under(*k).iter().rev() {
                if consider(r, rng) {
                    break 'all;
                }
            }
        }
    } else {
        positions.sort_unstable();
        'best: for &p in positions.iter().rev() {
            for &r in library.list_at(p).iter().rev() {
                // The first minimum of the reversed list: a zero distance
                // cannot be beaten, so stop there.
                if consider(r, rng) {
                    break 'best;
                }
            }
        }
    }
    best.map(|(_, r)| r)
}

/// The reference's `random_skill`: a uniformly random index key, then a
/// uniformly random skill under it. A key emptied by refinement is skipped
/// by drawing among every skill instead. `None` for an empty library.
pub fn random_skill(library: &SkillLibrary, rng: &mut Rng64) -> Option<SkillRef> {
    let keys = library.keys();
    if keys.is_empty() {
        return None;
    }
    if library.keyed_choice {
        return keyed_random_skill(library, rng);
    }
    // The list of the key at a drawn position: `skills_under(keys[i])`,
    // read by position (at 100,000 keys each lookup is a cache miss, and
    // there is one draw per failed step: issue #21, eleventh session).
    let list = library.list_at(rng.gen_range(0..keys.len()));
    if !list.is_empty() {
        return Some(list[rng.gen_range(0..list.len())]);
    }
    // Every list one after the other, in key order, indexed at a draw:
    // the library keeps the lists' lengths so the skill is found without
    // collecting them (`random_skill_collected` is the plain computation).
    let total = library.indexed_count();
    if total == 0 {
        None
    } else {
        library.nth_indexed(rng.gen_range(0..total))
    }
}

/// [`random_skill`] as it was written before the library kept its lists'
/// lengths: the fallback collects every list. The plain computation the
/// tests compare the indexed one against.
#[cfg(test)]
pub(crate) fn random_skill_collected(library: &SkillLibrary, rng: &mut Rng64) -> Option<SkillRef> {
    let keys = library.keys();
    if keys.is_empty() {
        return None;
    }
    if library.keyed_choice {
        return keyed_random_skill(library, rng);
    }
    let k = keys[rng.gen_range(0..keys.len())];
    let list = library.skills_under(k);
    if !list.is_empty() {
        return Some(list[rng.gen_range(0..list.len())]);
    }
    let all: Vec<SkillRef> = keys
        .iter()
        .flat_map(|k| library.skills_under(*k).iter().copied())
        .collect();
    if all.is_empty() {
        None
    } else {
        Some(all[rng.gen_range(0..all.len())])
    }
}

/// Draws [`applicable_random_skill`] makes before it gives up and takes
/// the reference's draw. On the generated graphs about one skill in eight
/// has no condition, so 64 draws miss one with probability under 10⁻³
/// while a new episode's state has most of them still to set.
pub const APPLICABLE_DRAWS: usize = 64;

/// Not the reference's behaviour (the default profile's exploration with
/// conditions the agent knows, issue #21): [`random_skill`]'s draw, repeated
/// until it gives a skill whose effect does not hold in `s` yet and which
/// `believed_to_run` (its condition, a composite's computed one, believed
/// to hold in `s`), at most [`APPLICABLE_DRAWS`] times, then one more plain
/// draw. With known conditions a skill whose
/// condition fails in the observed state fails when executed, and its
/// failure is followed by another random skill: the reference's draw at
/// 10,000 variables ran chains of 2.8 failing steps on average (up to 41).
/// Among the skills it accepts the distribution is the reference's (a
/// rejection sampler). Composites are kept: a learned skill that runs is
/// most of what a random step after a failure achieves (primitives only
/// reached 11,040 curriculum goals at 100,000 variables in 60 CPU seconds
/// against the reference draw's 14,708).
pub fn applicable_random_skill(
    library: &SkillLibrary,
    s: &State,
    rng: &mut Rng64,
    mut believed_to_run: impl FnMut(SkillRef, &mut Rng64) -> bool,
) -> Option<SkillRef> {
    for _ in 0..APPLICABLE_DRAWS {
        let r = random_skill(library, rng)?;
        let undone = match r {
            SkillRef::Primitive(id) => !library.primitive_effect_words(id).holds(s),
            SkillRef::Composite(_) => !library.effect(r).holds(s),
        };
        if undone && believed_to_run(r, rng) {
            return Some(r);
        }
    }
    random_skill(library, rng)
}

/// `--choice keyed`: the same two-level draw as [`random_skill`] (a key,
/// then a skill under it; every skill when the key's list is empty), but
/// each level takes the candidate of lowest score `mix(draw, identity)`,
/// one draw per choice whatever the number of candidates. A candidate's
/// identity is its name ([`SkillLibrary::choice_key`]), not its position,
/// so a skill or variable added elsewhere changes no choice it does not
/// win itself, and leaves the generator's stream where it was.
fn keyed_random_skill(library: &SkillLibrary, rng: &mut Rng64) -> Option<SkillRef> {
    use crate::ir::hash::mix;
    let draw: u64 = rng.gen();
    let k = *library
        .keys()
        .iter()
        .min_by_key(|&&k| (mix(draw, library.key_choice_key(k)), k))?;
    let best = |list: &mut dyn Iterator<Item = SkillRef>| {
        list.min_by_key(|&r| (mix(draw ^ 1, library.choice_key(r)), r))
    };
    let list = library.skills_under(k);
    if !list.is_empty() {
        return best(&mut list.iter().copied());
    }
    best(
        &mut library
            .keys()
            .iter()
            .flat_map(|k| library.skills_under(*k).iter().copied()),
    )
}
