//! The `wellbim` binary: parses arguments and calls the library (see `src/cli`).

mod cli;

fn main() {
    // A panic inside a third-party decoder is turned into a clear error by the reader
    // (wellbim::io::in_decoder); the default hook would print a crash report for it first.
    let report = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if !wellbim::io::in_decoder() {
            report(info)
        }
    }));
    std::process::exit(cli::run());
}
