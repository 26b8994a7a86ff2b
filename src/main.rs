//! The `relievo` binary.

use clap::Parser;

fn main() {
    let cli = relievo::cli::Cli::parse();
    let registry = relievo::registry();
    std::process::exit(relievo::cli::main_with(cli, &registry));
}
