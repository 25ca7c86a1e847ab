//! The `gearsweep` command line; everything numerical lives in the library.

mod cli;

fn main() {
    std::process::exit(cli::main());
}
