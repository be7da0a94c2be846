//! # soccerlab-embedded-check
//!
//! The proof, built in CI, that `soccerlab-core` is `no_std` and allocation-free: a bare-metal
//! `thumbv7em-none-eabihf` binary (`#![no_std]`, `#![no_main]`, a panic handler, a `_start`
//! entry symbol, **no global allocator**) that plays a 100-step Grid Soccer rollout through
//! the [`Env`] trait and keeps its digest. Were anything in the core's dependency graph to
//! need `std` or `alloc`, the link would fail (no `std` for the target, no
//! `#[global_allocator]` here). The inputs and the result pass through
//! [`core::hint::black_box`], so the optimizer can neither fold the rollout away nor drop the
//! core's code from the binary.
//!
//! ```sh
//! cargo build -p soccerlab-embedded-check --release --target thumbv7em-none-eabihf
//! ```
//!
//! rust-lld (the target's default linker) links it without a linker script: nothing runs
//! it on a board, only the link is the test. On a hosted target (`cargo test --workspace`,
//! `cargo clippy --workspace` on x86_64) the crate is an ordinary std program whose `main`
//! prints the same rollout's digest, so workspace-wide commands build it harmlessly.
#![cfg_attr(target_os = "none", no_std, no_main)]

use core::hint::black_box;

use soccerlab_core::Env;
use soccerlab_core::grid::{self, Config, Preset};

/// Steps of the rollout.
const STEPS: u32 = 100;

/// Plays `STEPS` steps of the `paper` preset from `seed`, every agent repeating its action
/// from `actions` (a new game starts after a goal or the step cap), and returns the state
/// digest, or 0 if the core rejects the configuration or a step.
fn rollout(seed: u64, actions: &[u32; 2]) -> u64 {
    let Ok(mut game) = grid::Env::new(Config::preset(Preset::Paper)) else {
        return 0;
    };
    Env::reset(&mut game, seed);
    let mut rewards = [0.0f32; 2];
    for _ in 0..STEPS {
        match Env::step(&mut game, actions, &mut rewards) {
            Ok(status) if status.done() => game.next_game(),
            Ok(_) => {}
            Err(_) => return 0,
        }
    }
    Env::digest(&game)
}

/// One rollout with opaque inputs (seed 1, actions `[1, 0]`); the digest goes to `black_box`.
fn check() -> u64 {
    black_box(rollout(black_box(1), black_box(&[1, 0])))
}

/// The entry symbol rust-lld looks for (its default `-e _start`). No runtime (cortex-m-rt)
/// calls it and no board runs it; it exists so that the linker has a root that keeps the
/// rollout and the core code it reaches.
///
/// `no_mangle` is an unsafe attribute (it can clash with another symbol); it is the one
/// use of unsafe in this crate and the crate is not the core, which forbids unsafe code.
#[cfg(target_os = "none")]
#[allow(unsafe_code)]
#[unsafe(no_mangle)]
pub extern "C" fn _start() -> ! {
    black_box(check());
    loop {
        core::hint::spin_loop();
    }
}

/// Bare metal has no unwinding and nowhere to report: park the core.
#[cfg(target_os = "none")]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    loop {
        core::hint::spin_loop();
    }
}

/// Hosted targets: run the same rollout and print its digest.
#[cfg(not(target_os = "none"))]
fn main() {
    println!("{:016x}", check());
}

#[cfg(all(test, not(target_os = "none")))]
mod tests {
    use super::*;

    #[test]
    fn rollout_is_accepted_by_the_core_and_repeatable() {
        let d = check();
        assert_ne!(d, 0, "the core rejected the configuration or a step");
        assert_eq!(d, check());
    }
}
