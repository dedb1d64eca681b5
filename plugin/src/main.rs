//! `easd`: the eASD command line.

use clap::Parser;
use std::io::Write;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = easd::cli::Cli::parse();
    // The computation runs on a pool thread (`easd::workers`); without a pool, here.
    let outcome = match easd::workers::Workers::new("easd") {
        Ok(workers) => workers.run(|| easd::cli::run(&cli)),
        Err(_) => easd::cli::run(&cli),
    };
    match outcome {
        Ok(text) => {
            // A reader that stops early (`easd ... | head`) closes the pipe: that is not an
            // error of the command, so a failed write ends quietly.
            let _ = writeln!(std::io::stdout().lock(), "{}", text.trim_end());
            ExitCode::SUCCESS
        }
        Err(error) => {
            eprintln!("easd: error: {error}");
            ExitCode::from(error.exit_code())
        }
    }
}
