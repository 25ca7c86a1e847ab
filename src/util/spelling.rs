//! Spelling suggestions for names a user typed.

/// The candidate closest to `word` by edit distance, if it is close enough to be a typo.
pub fn nearest<'a, S: AsRef<str>>(word: &str, candidates: &'a [S]) -> Option<&'a str> {
    let best = candidates
        .iter()
        .map(|c| (edit_distance(word, c.as_ref()), c.as_ref()))
        .min_by_key(|(d, _)| *d)?;
    // A suggestion further away than a third of the word is noise, not help.
    let limit = (word.chars().count() / 3).max(2);
    (best.0 <= limit).then_some(best.1)
}

/// ` (did you mean 'x'?)` when there is a suggestion, else nothing.
pub fn did_you_mean(suggestion: Option<&str>) -> String {
    suggestion.map_or(String::new(), |s| format!(" (did you mean '{s}'?)"))
}

/// Levenshtein distance between two strings (characters, not bytes).
pub(crate) fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (above + 1)
                .min(row[j] + 1)
                .min(diagonal + usize::from(ca != cb));
            diagonal = above;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn typos_are_suggested_and_strangers_are_not() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        let names = ["mesh_shape", "mesh_phase", "driver"];
        assert_eq!(nearest("mesh_shap", &names), Some("mesh_shape"));
        assert_eq!(nearest("completely_else", &names), None);
    }
}
