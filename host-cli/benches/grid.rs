//! `cargo bench -p soccerlab-cli`: the same figures as `soccerlab bench`, from the same code.

fn main() {
    // `cargo bench` passes `--bench`; a filter argument is not supported, every figure runs.
    let figures = soccerlab_cli::bench::run_all(std::time::Duration::from_secs(1), 100_000)
        .expect("benchmarks run");
    soccerlab_cli::bench::print(&figures);
}
