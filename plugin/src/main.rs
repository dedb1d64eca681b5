//! `easd`: the eASD command line.

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = easd::cli::Cli::parse();
    match easd::cli::run(&cli) {
        Ok(text) => {
            println!("{}", text.trim_end());
            ExitCode::SUCCESS
        }
        Err(error) => {
            eprintln!("easd: error: {error}");
            ExitCode::from(error.exit_code())
        }
    }
}
