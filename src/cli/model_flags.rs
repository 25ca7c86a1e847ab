//! One flag per model policy (`--mesh-shape`, `--driver`, ...), derived from
//! [`Policy::ALL`]: adding a policy adds its flag, possible values, help and default.

use clap::{Arg, ArgMatches, Args, Command, FromArgMatches};

use gearsweep::model::{ModelChoice, Policy};
use gearsweep::util::named::Named;

use super::named_arg::possible_values;

/// The model choices given on the command line (every policy, at its default unless set).
#[derive(Debug, Clone, Default)]
pub struct ModelFlags(pub Vec<ModelChoice>);

fn flag(policy: Policy) -> String {
    policy.name().replace('_', "-")
}

impl FromArgMatches for ModelFlags {
    fn from_arg_matches(m: &ArgMatches) -> Result<Self, clap::Error> {
        let choices = Policy::ALL
            .iter()
            .filter_map(|p| {
                let text = m.get_one::<String>(p.name())?;
                Some(
                    p.parse_value(text)
                        .expect("clap admits only possible values"),
                )
            })
            .collect();
        Ok(ModelFlags(choices))
    }

    fn update_from_arg_matches(&mut self, m: &ArgMatches) -> Result<(), clap::Error> {
        *self = Self::from_arg_matches(m)?;
        Ok(())
    }
}

impl Args for ModelFlags {
    fn augment_args(mut cmd: Command) -> Command {
        for policy in Policy::ALL {
            let names = policy.value_names();
            let values = names.iter().copied().zip(policy.value_docs());
            cmd = cmd.arg(
                Arg::new(policy.name())
                    .long(flag(*policy))
                    .value_name("NAME")
                    .help(policy.doc())
                    .value_parser(possible_values(values))
                    .default_value(names[0]),
            );
        }
        cmd
    }

    fn augment_args_for_update(cmd: Command) -> Command {
        Self::augment_args(cmd)
    }
}
