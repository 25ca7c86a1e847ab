//! A study's identity: a hash of exactly what determines its dataset, so that an edit which
//! changes no row (a comment, the name, the description, `[optimize]`, the output folder or
//! part size) leaves the dataset usable, and one that changes a row locks it out.
//!
//! What counts, read from the parsed TOML (so comments, spacing, key order and number
//! spelling do not): `[study] seed`; `[base]`, every `[[axis]]`, `[sampling]`,
//! `[simulation]`, `[analysis]` and `[intervals]` (which `run` answers into the dataset
//! folder) whole; `[output]` but for `dir` and `chunk_size`; and the content of every file the
//! study reads. A value written out at its default still counts as a change: the text, not
//! the code's defaults, is what is hashed, so a later gearsweep with new defaults keeps
//! recognising old datasets.

use crate::util::hash::hash_words;

/// Floats below this magnitude with no fraction are exactly one integer (2^53).
const WHOLE_FLOATS: f64 = 9_007_199_254_740_992.0;

/// The sections that determine rows; `study` and `output` only in part.
const ROW_SECTIONS: [&str; 8] = [
    "study",
    "base",
    "axis",
    "sampling",
    "simulation",
    "analysis",
    "intervals",
    "output",
];
/// The only field of `[study]` that determines rows (name and description do not).
const STUDY_ROW_FIELDS: [&str; 1] = ["seed"];
/// Fields of `[output]` that change no row or column: where, and how many rows per part.
const OUTPUT_NON_ROW_FIELDS: [&str; 2] = ["dir", "chunk_size"];

/// The part of a study's TOML that determines its rows, or `None` when it does not parse
/// (the study's own parser has said why by then).
pub(crate) fn row_content(text: &str) -> Option<toml::Table> {
    Some(rows_of(&toml::from_str(text).ok()?))
}

/// [`row_content`] of a study already parsed as TOML.
pub(crate) fn rows_of(parsed: &toml::Table) -> toml::Table {
    let mut table = parsed.clone();
    table.retain(|k, _| ROW_SECTIONS.contains(&k));
    if let Some(toml::Value::Table(study)) = table.get_mut("study") {
        study.retain(|k, _| STUDY_ROW_FIELDS.contains(&k));
    }
    if let Some(toml::Value::Table(output)) = table.get_mut("output") {
        output.retain(|k, _| !OUTPUT_NON_ROW_FIELDS.contains(&k));
    }
    prune_empty(&mut table);
    table
}

/// Drops every empty table, at any depth: an empty section (`[base.set]` with nothing under
/// it) is all defaults, as an absent one is.
fn prune_empty(table: &mut toml::Table) {
    for (_, value) in table.iter_mut() {
        if let toml::Value::Table(t) = value {
            prune_empty(t);
        }
    }
    table.retain(|_, v| !matches!(v, toml::Value::Table(t) if t.is_empty()));
}

/// The part of a parsed study's `[optimize]` that steers its Kriging loop: all of it but
/// the budget and the quadratic surrogate's own fields (empty without the section).
pub(crate) fn loop_of(parsed: &toml::Table) -> toml::Table {
    let mut optimize = match parsed.get("optimize") {
        Some(toml::Value::Table(t)) => t.clone(),
        _ => toml::Table::new(),
    };
    optimize.retain(|k, _| {
        !OPTIMIZE_BUDGET_FIELDS.contains(&k) && !OPTIMIZE_QUADRATIC_FIELDS.contains(&k)
    });
    let mut content = toml::Table::new();
    content.insert("optimize".into(), toml::Value::Table(optimize));
    content
}

/// 16 hex digits over the row content and the contents of the files read (in reading
/// order; their names are in the content already, as the axes' `path`).
pub fn identity(content: &toml::Table, inputs: &[(String, String)]) -> String {
    let mut text = String::new();
    canonical_table(content, &mut text);
    let mut words: Vec<u64> = text.bytes().map(u64::from).collect();
    for (_, input) in inputs {
        // A separator no text byte can be, then the input's content.
        words.push(u64::MAX);
        words.extend(input.bytes().map(u64::from));
    }
    format!("{:016x}", hash_words(&words))
}

/// Fields of `[optimize]` that say how long the Kriging loop runs, not where it goes: a loop
/// goes on under a changed budget, batch or stopping tolerance, as Optuna's studies do.
const OPTIMIZE_BUDGET_FIELDS: [&str; 3] = ["batch", "max_evaluations", "ei_tolerance"];
/// Fields of `[optimize]` only the quadratic surrogate reads: a saved state is always a
/// Kriging loop's, which they do not steer.
const OPTIMIZE_QUADRATIC_FIELDS: [&str; 8] = [
    "shrink",
    "surrogate",
    "convexity",
    "folds",
    "candidates",
    "tolerance",
    "max_rounds",
    "refine_samples",
];

/// The identity of an optimization loop's saved state: the rows' identity `rows` and the
/// loop's settings `settings` ([`loop_of`]).
pub fn loop_identity(settings: &toml::Table, rows: &str) -> String {
    let mut content = settings.clone();
    content.insert("rows".into(), rows.into());
    identity(&content, &[])
}

/// The identity gearsweep 0.1 gave before this rule: the study's raw text and its inputs
/// (name and content). Still accepted, so datasets written then stay readable.
pub fn legacy_identity(text: &str, inputs: &[(String, String)]) -> String {
    let mut bytes: Vec<u64> = text.bytes().map(u64::from).collect();
    for (name, content) in inputs {
        bytes.push(u64::MAX);
        bytes.extend(name.bytes().map(u64::from));
        bytes.push(u64::MAX - 1);
        bytes.extend(content.bytes().map(u64::from));
    }
    format!("{:016x}", hash_words(&bytes))
}

/// One text per value, whatever its spelling or its keys' order: tables sorted by key,
/// floats in their shortest round-trip form, strings quoted.
fn canonical(value: &toml::Value, out: &mut String) {
    use std::fmt::Write;
    match value {
        toml::Value::String(s) => {
            let _ = write!(out, "{s:?}");
        }
        // A whole number is one number however it is spelt (`2`, `2.0`, `2e0`): integers and
        // integral floats share a text (beyond 2^53 a float is not one integer, and keeps its
        // own).
        toml::Value::Integer(i) => {
            let _ = write!(out, "n{i}");
        }
        toml::Value::Float(f) if f.fract() == 0.0 && f.abs() < WHOLE_FLOATS => {
            let _ = write!(out, "n{}", *f as i64);
        }
        toml::Value::Float(f) => {
            let _ = write!(out, "f{f:?}");
        }
        toml::Value::Boolean(b) => {
            let _ = write!(out, "{b}");
        }
        toml::Value::Datetime(d) => {
            let _ = write!(out, "d{d}");
        }
        toml::Value::Array(items) => {
            out.push('[');
            for item in items {
                canonical(item, out);
                out.push(',');
            }
            out.push(']');
        }
        toml::Value::Table(table) => canonical_table(table, out),
    }
}

/// [`canonical`] of a table: its keys sorted.
fn canonical_table(table: &toml::Table, out: &mut String) {
    use std::fmt::Write;
    let mut keys: Vec<&String> = table.keys().collect();
    keys.sort();
    out.push('{');
    for key in keys {
        let _ = write!(out, "{key:?}=");
        canonical(&table[key], out);
        out.push(',');
    }
    out.push('}');
}

/// The first place two row contents differ, as a user reads it (`simulation.t_end: 2.0 in
/// this study, 3.0 in the dataset's`), or `None` when they agree. `skip` names keys (dotted
/// paths such as `sampling`) left out of the comparison.
pub(crate) fn first_difference(
    here: &toml::Table,
    there: &toml::Table,
    skip: &[&str],
) -> Option<String> {
    first_difference_from(here, there, skip, "the dataset's")
}

/// [`first_difference`], the other side named `there_is` ("the saved loop's").
pub(crate) fn first_difference_from(
    here: &toml::Table,
    there: &toml::Table,
    skip: &[&str],
    there_is: &str,
) -> Option<String> {
    let (path, a, b) = differ(
        "",
        Some(&here.clone().into()),
        Some(&there.clone().into()),
        skip,
    )?;
    Some(format!("{path}: {a} in this study, {b} in {there_is}"))
}

/// The first path where `here` and `there` differ, with both values as shown. A table missing
/// on one side is compared as an empty one, so the first leaf set on the other is named.
fn differ(
    path: &str,
    here: Option<&toml::Value>,
    there: Option<&toml::Value>,
    skip: &[&str],
) -> Option<(String, String, String)> {
    let empty = toml::Value::Table(toml::Table::new());
    let (here, there) = match (here, there) {
        (Some(a @ toml::Value::Table(_)), None) => (Some(a), Some(&empty)),
        (None, Some(b @ toml::Value::Table(_))) => (Some(&empty), Some(b)),
        other => other,
    };
    let shown = |v: Option<&toml::Value>| match v {
        None => "not set".to_string(),
        Some(toml::Value::Table(_)) => "set".to_string(),
        Some(v) => short(v),
    };
    match (here, there) {
        // Axes and other arrays of tables of the same length: the first item that differs.
        (Some(toml::Value::Array(a)), Some(toml::Value::Array(b)))
            if a.len() == b.len() && a.iter().chain(b).all(toml::Value::is_table) =>
        {
            // Counted from 0, as the study's own error messages count them.
            (0..a.len()).find_map(|i| differ(&format!("{path}[{i}]"), a.get(i), b.get(i), skip))
        }
        (Some(toml::Value::Table(a)), Some(toml::Value::Table(b))) => {
            let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
            keys.sort();
            keys.dedup();
            keys.into_iter().find_map(|k| {
                // A key with a dot in it (`"mesh.kv_ratio"`) is quoted, as TOML writes it.
                let key = match k.contains('.') {
                    true => format!("{k:?}"),
                    false => k.to_string(),
                };
                let sub = match path {
                    "" => key,
                    _ => format!("{path}.{key}"),
                };
                if skip.contains(&sub.as_str()) {
                    return None;
                }
                differ(&sub, a.get(k), b.get(k), skip)
            })
        }
        (a, b) if same(a, b) => None,
        (a, b) => Some((path.to_string(), shown(a), shown(b))),
    }
}

fn same(a: Option<&toml::Value>, b: Option<&toml::Value>) -> bool {
    let text = |v: Option<&toml::Value>| {
        v.map(|v| {
            let mut s = String::new();
            canonical(v, &mut s);
            s
        })
    };
    text(a) == text(b)
}

/// A value in a line: TOML's own spelling, cut if long (an axis of many values).
fn short(value: &toml::Value) -> String {
    const MOST: usize = 80;
    let text = value.to_string();
    match text.char_indices().nth(MOST) {
        Some((cut, _)) => format!("{} ...", &text[..cut]),
        None => text,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const STUDY: &str = "[study]\nname = \"a\"\nseed = 3\n[[axis]]\nkey = \"shaft1.stiffness\"\nfrom = 4.1e3\nto = 16.4e3\n[sampling]\nmethod = \"lhs\"\nsamples = 30\n[simulation]\nt_end = 2.0\n[optimize]\nbatch = 4\n";

    fn id(text: &str) -> String {
        identity(&row_content(text).unwrap(), &[])
    }

    #[test]
    fn edits_that_change_no_row_keep_the_identity() {
        let base = id(STUDY);
        let edits = [
            STUDY.replace("[study]\n", "# a comment\n[study]\n"),
            STUDY.replace("name = \"a\"", "name = \"b\"\ndescription = \"new\""),
            STUDY.replace("batch = 4", "batch = 8\nmax_evaluations = 900"),
            STUDY.replace("from = 4.1e3", "from = 4100.0"),
            STUDY.replace("from = 4.1e3", "from = 4100"),
            STUDY.replace("t_end = 2.0", "t_end = 2"),
            STUDY.replace(
                "t_end = 2.0\n",
                "t_end = 2.0\n[output]\ndir = \"x\"\nchunk_size = 7\n",
            ),
            // Keys in another order.
            STUDY.replace(
                "method = \"lhs\"\nsamples = 30",
                "samples = 30\nmethod = \"lhs\"",
            ),
        ];
        for edit in edits {
            assert_eq!(id(&edit), base, "{edit}");
        }
    }

    #[test]
    fn edits_that_change_rows_change_the_identity() {
        let base = id(STUDY);
        let edits = [
            STUDY.replace("seed = 3", "seed = 4"),
            STUDY.replace("to = 16.4e3", "to = 16.5e3"),
            STUDY.replace("samples = 30", "samples = 31"),
            STUDY.replace("t_end = 2.0", "t_end = 2.5"),
            STUDY.replace("[optimize]", "[output]\nspectra = \"peaks\"\n[optimize]"),
            STUDY.replace(
                "[optimize]",
                "[intervals]\nvary = [\"mesh.stiffness\"]\n[optimize]",
            ),
        ];
        for edit in edits {
            assert_ne!(id(&edit), base, "{edit}");
        }
        let with_input = identity(
            &row_content(STUDY).unwrap(),
            &[("f.csv".into(), "1".into())],
        );
        let other_input = identity(
            &row_content(STUDY).unwrap(),
            &[("f.csv".into(), "2".into())],
        );
        assert_ne!(with_input, other_input);
        assert_ne!(with_input, base);
    }

    #[test]
    fn a_loop_survives_a_budget_change_but_not_a_metric_change() {
        let with = |text: &str| {
            let parsed: toml::Table = toml::from_str(text).unwrap();
            loop_identity(&loop_of(&parsed), &id(text))
        };
        let base = with(STUDY);
        assert_eq!(
            with(&STUDY.replace(
                "batch = 4",
                "batch = 2\nmax_evaluations = 900\nei_tolerance = 1e-6"
            )),
            base
        );
        assert_eq!(with(&STUDY.replace("name = \"a\"", "name = \"b\"")), base);
        assert_eq!(
            with(&STUDY.replace("batch = 4", "batch = 4\nmax_rounds = 6")),
            base
        );
        assert_ne!(
            with(&STUDY.replace("batch = 4", "batch = 4\nmetric = \"signal_rms\"")),
            base
        );
        assert_ne!(with(&STUDY.replace("t_end = 2.0", "t_end = 2.5")), base);
    }

    #[test]
    fn an_empty_table_is_no_table() {
        let plain = id(STUDY);
        assert_eq!(
            id(&STUDY.replace("[sampling]", "[base.set]\n[sampling]")),
            plain
        );
        assert_eq!(
            id(&STUDY.replace("[sampling]", "[base]\n[base.set]\n[sampling]")),
            plain
        );
        let a = row_content(STUDY).unwrap();
        let b = row_content(&STUDY.replace(
            "[sampling]",
            "[base.set]\n\"mesh.kv_ratio\" = 0.1\n[sampling]",
        ))
        .unwrap();
        assert_eq!(
            first_difference(&b, &a, &[]).as_deref(),
            Some("base.set.\"mesh.kv_ratio\": 0.1 in this study, not set in the dataset's")
        );
    }

    #[test]
    fn the_first_difference_is_named() {
        let a = row_content(STUDY).unwrap();
        let b = row_content(&STUDY.replace("t_end = 2.0", "t_end = 3.0")).unwrap();
        assert_eq!(
            first_difference(&a, &b, &[]).as_deref(),
            Some("simulation.t_end: 2.0 in this study, 3.0 in the dataset's")
        );
        assert_eq!(first_difference(&a, &a, &[]), None);
        let d = row_content(&STUDY.replace("to = 16.4e3", "to = 1.0")).unwrap();
        assert_eq!(
            first_difference(&a, &d, &[]).as_deref(),
            Some("axis[0].to: 16400.0 in this study, 1.0 in the dataset's")
        );
        assert_eq!(first_difference(&a, &b, &["simulation.t_end"]), None);
        let c = row_content(&STUDY.replace("[simulation]\nt_end = 2.0\n", "")).unwrap();
        assert_eq!(
            first_difference(&a, &c, &[]).as_deref(),
            Some("simulation.t_end: 2.0 in this study, not set in the dataset's")
        );
    }
}
