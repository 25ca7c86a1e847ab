//! `gearsweep merge DIR`: the shard=I folders of a sharded run joined into one dataset
//! ([`gearsweep::dataset::merge_shards`]).

use gearsweep::dataset::{merge_shards, VARIANTS};

use super::{CliError, MergeArgs};

pub fn merge(args: &MergeArgs) -> Result<(), CliError> {
    let m = merge_shards(&args.dir)?;
    println!(
        "merged {} shards: {} variants into {}{}",
        m.shards,
        m.variants,
        args.dir.join(VARIANTS).display(),
        if m.replaced {
            " (replaced the previous merge)"
        } else {
            ""
        }
    );
    Ok(())
}
