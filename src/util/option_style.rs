//! How a message names an option or a step the user takes: as the command line spells it
//! (`--resume`, `gearsweep run STUDY`) or as the Python package does (`resume=True`,
//! `Study.load(STUDY).run()`). Each frontend says once, when it starts, which it is
//! ([`set_frontend`]); every message of the library that names an option asks
//! [`frontend`], so no message shows a Python user a flag that does not exist for them.

use std::sync::atomic::{AtomicU8, Ordering};

/// How an option is named in a message: a command-line flag (`--speed-range`) or a keyword
/// argument (`speed_range=`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OptionStyle {
    Flag,
    Keyword,
}

/// The style of the process's frontend (0: flags, the command line and a Rust program; 1:
/// keywords, the Python package).
static FRONTEND: AtomicU8 = AtomicU8::new(0);

/// Says which frontend this process is; the Python package calls it when imported.
pub fn set_frontend(style: OptionStyle) {
    FRONTEND.store(style as u8, Ordering::Relaxed);
}

/// The style of this process's frontend (flags unless [`set_frontend`] said otherwise).
pub fn frontend() -> OptionStyle {
    match FRONTEND.load(Ordering::Relaxed) {
        0 => OptionStyle::Flag,
        _ => OptionStyle::Keyword,
    }
}

impl OptionStyle {
    /// `option` (a snake_case name) in this style.
    pub fn name(self, option: &str) -> String {
        match self {
            OptionStyle::Flag => format!("--{}", option.replace('_', "-")),
            OptionStyle::Keyword => format!("{option}="),
        }
    }

    /// The on switch of boolean option `option`: `--resume` or `resume=True`.
    pub fn switch(self, option: &str) -> String {
        match self {
            OptionStyle::Flag => self.name(option),
            OptionStyle::Keyword => format!("{option}=True"),
        }
    }

    /// Option `option` set to the named value `value`: `--surrogate kriging` or
    /// `surrogate="kriging"`.
    pub fn choice(self, option: &str, value: &str) -> String {
        match self {
            OptionStyle::Flag => format!("{} {value}", self.name(option)),
            OptionStyle::Keyword => format!("{option}={value:?}"),
        }
    }

    /// The range given for varied key `key` in this style: `--range KEY` or `ranges["KEY"]`.
    pub(crate) fn range_for(self, key: &str) -> String {
        match self {
            OptionStyle::Flag => format!("--range {key}"),
            OptionStyle::Keyword => format!("ranges[\"{key}\"]"),
        }
    }

    /// The override of parameter `key` in this style: `--set KEY` or `set["KEY"]`.
    pub fn assignment(self, key: &str) -> String {
        match self {
            OptionStyle::Flag => format!("--set {key}"),
            OptionStyle::Keyword => format!("set[\"{key}\"]"),
        }
    }

    /// Running a study into a folder: `gearsweep run STUDY [--resume] [--out DIR]` or
    /// `gearsweep.Study.load(STUDY).run([out=DIR, ][resume=True])`.
    pub fn run_study(self, resume: bool, out: Option<&str>) -> String {
        match self {
            OptionStyle::Flag => {
                let mut s = "gearsweep run STUDY".to_string();
                if resume {
                    s.push_str(" --resume");
                }
                if let Some(out) = out {
                    s.push_str(&format!(" --out {out}"));
                }
                s
            }
            OptionStyle::Keyword => {
                let mut args = Vec::new();
                if let Some(out) = out {
                    args.push(format!("out={out:?}"));
                }
                if resume {
                    args.push("resume=True".to_string());
                }
                format!("gearsweep.Study.load(STUDY).run({})", args.join(", "))
            }
        }
    }
}

/// A flag as the frontend spells it: `--out` stays itself on the command line and becomes
/// `out=` in Python; anything that is not a flag (`DIR`) is left as it is.
pub(crate) fn spelled(flag: &str) -> String {
    match (frontend(), flag.strip_prefix("--")) {
        (OptionStyle::Keyword, Some(name)) => OptionStyle::Keyword.name(&name.replace('-', "_")),
        _ => flag.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_style_spells_its_own_frontend() {
        let (f, k) = (OptionStyle::Flag, OptionStyle::Keyword);
        assert_eq!(f.name("speed_range"), "--speed-range");
        assert_eq!(k.name("speed_range"), "speed_range=");
        assert_eq!(f.switch("resume"), "--resume");
        assert_eq!(k.switch("resume"), "resume=True");
        assert_eq!(f.choice("surrogate", "kriging"), "--surrogate kriging");
        assert_eq!(k.choice("surrogate", "kriging"), "surrogate=\"kriging\"");
        assert_eq!(
            f.run_study(true, Some("d")),
            "gearsweep run STUDY --resume --out d"
        );
        assert_eq!(
            k.run_study(true, Some("d")),
            "gearsweep.Study.load(STUDY).run(out=\"d\", resume=True)"
        );
        assert_eq!(
            k.run_study(false, None),
            "gearsweep.Study.load(STUDY).run()"
        );
    }
}
