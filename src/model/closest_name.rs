//! The known name nearest to a misspelt one, and lists of names for error messages.
//!
//! Every "unknown name" error of the crate (links, joints, parameter keys) suggests the
//! closest known name and lists them all; this module is the one place that decides
//! what "closest" means and how a long list is laid out.

/// The Levenshtein distance between `a` and `b` (insertions, deletions and
/// substitutions of one character each cost 1), by `strsim`.
pub fn edit_distance(a: &str, b: &str) -> usize {
    strsim::levenshtein(a, b)
}

/// The candidate nearest to `name`, if one is near enough to be a likely meant one:
/// within an edit distance of 3 or a third of the name's length (the larger), or
/// containing `name` (or contained in it) ignoring case when `name` has 3 characters or
/// more, as `tool0` in `ur5_tool0`.
/// Ties go to the first candidate. `None` when `name` itself is a candidate.
pub fn closest_name<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let lower = name.to_lowercase();
    let limit = 3.max(name.chars().count() / 3);
    let mut best: Option<(usize, &'a str)> = None;
    for candidate in candidates {
        if candidate == name {
            return None;
        }
        let c = candidate.to_lowercase();
        let distance = edit_distance(&lower, &c);
        let contains = lower.chars().count() >= 3 && (c.contains(&lower) || lower.contains(&c));
        if distance > limit && !contains {
            continue;
        }
        if best.is_none_or(|(d, _)| distance < d) {
            best = Some((distance, candidate));
        }
    }
    best.map(|(_, c)| c)
}

/// `" (did you mean 'x'?)"` for the name [`closest_name`] finds, or an empty string:
/// to follow the unknown name in a message.
pub fn did_you_mean<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    closest_name(name, candidates)
        .map(|c| format!(" (did you mean '{c}'?)"))
        .unwrap_or_default()
}

/// Width (characters) at which [`name_list`] wraps its lines.
const LINE_WIDTH: usize = 96;

/// Every name, comma-separated, none left out, to follow a colon: `" a, b"` when short,
/// else on new lines wrapped at about 96 characters, each indented by two spaces.
pub fn name_list<'a>(names: impl IntoIterator<Item = &'a str>) -> String {
    let names: Vec<&str> = names.into_iter().collect();
    let one_line = names.join(", ");
    if one_line.chars().count() <= LINE_WIDTH {
        return format!(" {one_line}");
    }
    let mut out = String::new();
    let mut line = String::new();
    for (i, name) in names.iter().enumerate() {
        let piece = if i + 1 < names.len() {
            format!("{name},")
        } else {
            (*name).to_owned()
        };
        if !line.is_empty() && line.chars().count() + 1 + piece.chars().count() > LINE_WIDTH {
            out.push_str("\n  ");
            out.push_str(&line);
            line.clear();
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(&piece);
    }
    out.push_str("\n  ");
    out.push_str(&line);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distance_counts_single_character_edits() {
        assert_eq!(edit_distance("", ""), 0);
        assert_eq!(edit_distance("abc", ""), 3);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("joint_limit_lamda", "joint_limit_lambda"), 1);
    }

    #[test]
    fn the_closest_name_is_near_or_contains_the_name() {
        let links = ["base_link", "shoulder_link", "wrist_3_link", "ur5_tool0"];
        assert_eq!(closest_name("wrist3_link", links), Some("wrist_3_link"));
        assert_eq!(closest_name("tool0", links), Some("ur5_tool0"));
        assert_eq!(closest_name("Base_Link", links), Some("base_link"));
        assert_eq!(closest_name("gripper", links), None);
        assert_eq!(closest_name("base_link", links), None);
        assert_eq!(
            did_you_mean("shoulder", links),
            " (did you mean 'shoulder_link'?)"
        );
        assert_eq!(did_you_mean("zzz", links), "");
    }

    #[test]
    fn long_lists_are_wrapped_not_cut() {
        let names: Vec<String> = (0..60).map(|i| format!("link_number_{i}")).collect();
        let list = name_list(names.iter().map(String::as_str));
        for name in &names {
            assert!(list.contains(name.as_str()), "{name} missing");
        }
        assert!(list.starts_with("\n  "));
        assert!(
            list.lines().all(|l| l.chars().count() <= LINE_WIDTH + 2),
            "{list}"
        );
        assert_eq!(name_list(["a", "b"]), " a, b");
    }
}
