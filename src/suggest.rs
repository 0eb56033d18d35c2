//! "Did you mean": the one rule by which an unknown name gets the closest known one.
//!
//! Names are compared by Jaro-Winkler similarity, case-insensitively. It is relative to
//! the lengths of both names and weighs a common prefix, so a name cut short (`ps` for
//! `ps_mm`) or missing a letter (`cnd` for `cond`) is suggested, while an unrelated word
//! of the same length is not.

/// Similarity (0 to 1) from which a known name is suggested.
pub const SUGGEST_FROM: f64 = 0.8;

/// The known name closest to `word`, when close enough to suggest; the first of equally
/// close ones.
pub fn closest<'c>(word: &str, candidates: impl IntoIterator<Item = &'c str>) -> Option<&'c str> {
    let word = word.to_lowercase();
    let mut best: Option<(&str, f64)> = None;
    for candidate in candidates {
        let score = strsim::jaro_winkler(&word, &candidate.to_lowercase());
        if score >= SUGGEST_FROM && best.is_none_or(|b| score > b.1) {
            best = Some((candidate, score));
        }
    }
    best.map(|b| b.0)
}

/// serde's "unknown field `x`, expected one of `a`, `b`" (or "unknown variant ..."),
/// with " (did you mean `a`?)" when one of the expected names is close to `x`.
pub fn with_suggestion(message: &str) -> String {
    let Some(rest) = ["unknown field `", "unknown variant `"]
        .iter()
        .find_map(|start| message.split(start).nth(1))
    else {
        return message.to_string();
    };
    // `x`, expected one of `a`, `b`: the names sit between every other pair of backticks.
    let mut pieces = rest.split('`');
    let unknown = pieces.next().unwrap_or_default();
    let expected = pieces.skip(1).step_by(2);
    match closest(unknown, expected) {
        Some(best) => format!("{} (did you mean `{best}`?)", message.trim_end()),
        None => message.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_name_cut_short_or_missing_a_letter_is_suggested() {
        let hexa = ["rb_mm", "db_mm", "l_mm", "h_mm", "pairing"];
        assert_eq!(closest("l_m", hexa), Some("l_mm"));
        assert_eq!(closest("ps", ["ps_mm", "e", "r", "bp_mm"]), Some("ps_mm"));
        assert_eq!(closest("cnd", ["cond", "det_jx_n"]), Some("cond"));
        assert_eq!(closest("cnod", ["cond", "det_jx_n"]), Some("cond"));
        assert_eq!(closest("Limit", ["limits", "mass"]), Some("limits"));
    }

    #[test]
    fn an_unrelated_word_gets_no_suggestion() {
        assert_eq!(closest("zzzz", ["rb_mm", "db_mm", "l_mm", "h_mm"]), None);
        assert_eq!(closest("spiral", ["grid", "path", "random", "sobol"]), None);
        assert_eq!(closest("x", std::iter::empty()), None);
    }

    #[test]
    fn the_first_of_equally_close_names_wins() {
        assert_eq!(closest("ab", ["abx", "aby"]), Some("abx"));
    }

    #[test]
    fn serde_messages_get_the_closest_name() {
        let message = "unknown field `formts`, expected one of `folder`, `formats`, `csv`\n";
        assert!(with_suggestion(message).ends_with("(did you mean `formats`?)"));
        let message = "unknown variant `gird`, expected one of `grid`, `path`";
        assert!(with_suggestion(message).ends_with("(did you mean `grid`?)"));
        let message = "unknown field `zzzzzzzz`, expected `split` or `part_rows`";
        assert_eq!(with_suggestion(message), message);
        assert_eq!(with_suggestion("invalid type"), "invalid type");
    }
}
