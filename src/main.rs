//! `bpm`: parse the command line, call the library, print errors. Nothing else lives here.

use clap::Parser;

fn main() {
    let cli = bpm_design::cli::Cli::parse();
    if let Err(e) = bpm_design::cli::run(cli) {
        let err = e.error();
        // Exit code 3 is an answer, not a failure: the verdict is on stdout already.
        let label = if e.exit_code() == 3 { "note" } else { "error" };
        eprintln!("{label}: {err}");
        for cause in err.chain().skip(1) {
            eprintln!("  caused by: {cause}");
        }
        std::process::exit(e.exit_code());
    }
}
