//! Build script: generates the parser from `src/parser.lalrpop`.
fn main() {
    // Generates `parser.rs` from `src/parser.lalrpop` into OUT_DIR.
    if let Err(e) = lalrpop::Configuration::new()
        .use_cargo_dir_conventions()
        .process()
    {
        eprintln!("lalrpop failed: {e}");
        std::process::exit(1);
    }
}
