//! The `paracord` command-line program: parses arguments and hands them to the library.

fn main() {
    std::process::exit(paracord::cli::main());
}
