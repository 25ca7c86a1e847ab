//! A study file's text, for turning byte spans into lines, and how the files it names are
//! read.

use std::ops::Range;

use super::error::StudyError;
use crate::util::spelling::nearest;

/// Reads a file named in a study (a csv torque profile), relative to the study file.
pub type FileReader<'a> = &'a dyn Fn(&str) -> Result<String, String>;

/// The study file's text, for turning byte spans into line numbers.
pub(super) struct Source<'a> {
    pub(super) text: &'a str,
}

impl Source<'_> {
    pub(super) fn line(&self, span: Range<usize>) -> usize {
        self.text[..span.start.min(self.text.len())]
            .matches('\n')
            .count()
            + 1
    }

    /// The 1-based line of `key = ...` inside table `[section]`, when it is there.
    pub(super) fn key_line(&self, section: &str, key: &str) -> Option<usize> {
        let header = format!("[{section}]");
        let mut inside = false;
        for (n, line) in self.text.lines().enumerate() {
            let line = line.trim();
            if line.starts_with('[') {
                inside = line == header;
            } else if inside {
                let name = line
                    .split('=')
                    .next()
                    .unwrap_or_default()
                    .trim()
                    .trim_matches('"');
                if name == key {
                    return Some(n + 1);
                }
            }
        }
        None
    }

    /// The 1-based line of the `[section]` header, when it is there.
    pub(super) fn table_line(&self, section: &str) -> Option<usize> {
        let header = format!("[{section}]");
        self.text
            .lines()
            .position(|l| l.trim() == header)
            .map(|n| n + 1)
    }

    /// The line of `key` itself when `line` is its table's header: a table's span starts at
    /// its header, but a user looks for the key (`optimize.tolerances.dynamic_factor`, found
    /// as `dynamic_factor = ...` below `[optimize.tolerances]`, or below the k-th
    /// `[[optimize.cost]]` when that header is the one `line` names).
    fn key_line_below(&self, line: usize, key: &str) -> usize {
        let lines: Vec<&str> = self.text.lines().collect();
        let is_header = |n: usize| lines.get(n - 1).is_some_and(|l| l.trim().starts_with('['));
        let field = key.rsplit('.').next().unwrap_or(key);
        if !is_header(line) || field.contains('[') || field == key {
            return line;
        }
        (line + 1..=lines.len())
            .take_while(|&n| !is_header(n))
            .find(|&n| {
                let name = lines[n - 1].split('=').next().unwrap_or_default();
                lines[n - 1].contains('=') && name.trim().trim_matches('"') == field
            })
            .unwrap_or(line)
    }

    /// An error at a known line.
    pub(super) fn err_at(
        &self,
        line: Option<usize>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> StudyError {
        let key = key.into();
        StudyError {
            line: line.map(|l| self.key_line_below(l, &key)),
            key,
            message: message.into(),
        }
    }

    pub(super) fn err(
        &self,
        span: Option<Range<usize>>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> StudyError {
        self.err_at(span.map(|s| self.line(s)), key, message)
    }
}

/// Turns a TOML or serde error into a located one, with a suggestion for an unknown field.
pub(super) fn syntax_error(src: &Source, e: toml::de::Error) -> StudyError {
    let message = e.message().to_string();
    let mut key = "study file".to_string();
    let mut text = message.clone();
    if let Some(rest) = message.strip_prefix("unknown field `") {
        let field = rest.split('`').next().unwrap_or_default().to_string();
        let expected: Vec<String> = rest
            .split("expected ")
            .nth(1)
            .unwrap_or_default()
            .split('`')
            .skip(1)
            .step_by(2)
            .map(str::to_string)
            .collect();
        key.clone_from(&field);
        text = match nearest(&field, &expected) {
            Some(s) => format!(
                "unknown field (did you mean '{s}'?); valid here: {}",
                expected.join(", ")
            ),
            None => format!("unknown field; valid here: {}", expected.join(", ")),
        };
    }
    if key == "study file" {
        // Name the key of the offending line, when it has one.
        if let Some(span) = e.span() {
            let line = src.text[..span.start.min(src.text.len())]
                .rsplit('\n')
                .next()
                .unwrap_or_default();
            let rest = &src.text[span.start.min(src.text.len())..];
            let full = format!("{line}{}", rest.split('\n').next().unwrap_or_default());
            if let Some((k, _)) = full.split_once('=') {
                key = k.trim().trim_matches('"').to_string();
            }
        }
    }
    src.err(e.span(), key, text)
}
