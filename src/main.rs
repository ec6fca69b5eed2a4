//! The `missionc` binary.

use clap::Parser;

/// mimalloc: the checker and the searches make millions of small
/// allocations on map-sized missions, where it is markedly faster than the
/// system allocator (README, performance).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Stack for the pipeline thread. Trees are depth-limited, so this is a
/// margin, not a requirement.
const STACK_BYTES: usize = 64 * 1024 * 1024;

fn main() {
    let cli = match missionc::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() {
                missionc::EXIT_USAGE
            } else {
                missionc::EXIT_OK
            };
            let args: Vec<String> = std::env::args().collect();
            if e.use_stderr() && missionc::wants_json(&args) {
                eprint!("{}", missionc::usage_error_json(&e.render().to_string()));
            } else {
                let _ = e.print();
            }
            std::process::exit(code);
        }
    };
    let worker = std::thread::Builder::new()
        .stack_size(STACK_BYTES)
        .spawn(move || missionc::run(cli));
    let code = match worker.map(|h| h.join()) {
        Ok(Ok(code)) => code,
        _ => {
            eprintln!("error: internal error in missionc (please report it with the input file)");
            101
        }
    };
    std::process::exit(code);
}
