//! `bpm`: parse the command line, call the library, print errors. Nothing else lives here.

use clap::Parser;

fn main() {
    let cli = bpm_design::cli::Cli::parse();
    if let Err(e) = bpm_design::cli::run(cli) {
        let err = e.error();
        // Exit code 3 is an answer, not a failure: the verdict is on stdout already.
        let label = if e.exit_code() == 3 { "note" } else { "error" };
        eprintln!("{label}: {err}");
        // Most messages already end with their cause's text; print a cause only when it adds
        // something, so the reader does not get the same sentence twice.
        let mut said = err.to_string();
        for cause in err.chain().skip(1) {
            let text = cause.to_string();
            if !said.contains(&text) {
                eprintln!("  caused by: {text}");
                said.push_str(&text);
            }
        }
        std::process::exit(e.exit_code());
    }
}
