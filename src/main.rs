//! The `langgrasp` binary: parse, run, and report any error as one line with its exit status.

mod cli;

use clap::Parser;

fn main() {
    let cli = cli::Cli::parse();
    if let Err(e) = cli.run() {
        eprintln!("error: {e:#}");
        // 2: two runs that cannot be compared; 1: everything else, a regression included.
        let unusable = e
            .downcast_ref::<langgrasp::bench::compare::Unusable>()
            .is_some();
        std::process::exit(if unusable { 2 } else { 1 });
    }
}
