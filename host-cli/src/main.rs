//! The `soccerlab` command. The command line, its handlers (one module per system) and the
//! exit-status and message rules are [`soccerlab_cli::cmd`].

fn main() -> std::process::ExitCode {
    soccerlab_cli::cmd::main()
}
