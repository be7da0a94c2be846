//! # soccerlab-web
//!
//! Pen Football in the browser on the core the agents were trained on: this crate is the
//! core built for `wasm32-unknown-unknown` behind plain `extern "C"` exports (no
//! wasm-bindgen, no imports, no allocator), which the page `web/page/` drives at 30 ticks
//! per second. Every rule is the core's: the page's physics is the fixtures' physics.
//!
//! | module | what it holds |
//! |---|---|
//! | [`session`] | one game: the two-player environment, a person or an agent per side |
//! | [`slpol`] | reading a `.slpol` policy file into caller storage, without an allocator |
//! | this file | the exports over fixed static storage |
//!
//! # Exports
//!
//! Integers are `u32`/`i32`, seeds and digests `u64` (JavaScript `BigInt`). Negative
//! returns are errors ([`ERR_NO_GAME`] …); [`sl_message_ptr`] / [`sl_message_len`] then hold
//! a message in UTF-8.
//!
//! | export | what it does |
//! |---|---|
//! | `sl_input_ptr`, `sl_input_capacity` | where the page writes a policy file's bytes |
//! | `sl_load_policy(len)` | reads them (an MLP or a feudal network, checked as the CLI checks them); network seats become human |
//! | `sl_policy_params` | the loaded policy's parameter count (0: none) |
//! | `sl_new(preset, rules, seed)` | a new game: preset 0 classic / 1 default, rules 0 match (first to 10, 1,800 ticks) / 1 first goal ends |
//! | `sl_reset(seed)` | a new episode of the same game |
//! | `sl_set_seat(seat, controller)` | 0 human, 1 dummy, 2 random, 3 atul, 4 network greedy, 5 network sampling |
//! | `sl_act(seat)` | the seat's agent's action in the current state (−1 for a person) |
//! | `sl_step(red, blue)` | one tick with own-frame actions (bits 1 left, 2 right, 4 jump) |
//! | `sl_tick(red, blue)` | `sl_act` for the agent seats, then `sl_step` with the people's actions for the others |
//! | `sl_observe(seat)` | the seat's 12-value observation, pointer to `f32`s |
//! | `sl_view()` | what the page draws, pointer to [`VIEW_LEN`] `f32`s ([`VIEW`] order) |
//! | `sl_digest()` | the environment's digest (the fixtures' digest) |
//! | `sl_bench(ticks)` | `ticks` ticks on a copy of the game (agents acting), for timing |
//! | `sl_message_ptr`, `sl_message_len` | the last error's (or load's) message, UTF-8 |
//!
//! `sl_step` and `sl_tick` return status bits: [`ST_TERMINATED`], [`ST_TRUNCATED`],
//! [`ST_RED_SCORED`], [`ST_BLUE_SCORED`], [`ST_RED_KICKED`], [`ST_BLUE_KICKED`];
//! `sl_tick` adds the actions played at bits 8–10 (red) and 11–13 (blue).
//!
//! # Storage
//!
//! Everything lives in fixed statics: the game, the policy's parameters (up to
//! [`MAX_PARAMS`] `f32`s), the file input buffer, the observation and view buffers, the
//! message. No export allocates; the crate has no allocator at all on wasm32.
#![no_std]

// Hosted builds (unit tests, clippy, the cdylib built by `cargo build --workspace`) link std
// for its panic handler; the wasm build has its own.
#[cfg(not(target_arch = "wasm32"))]
extern crate std;

pub mod session;
pub mod slpol;

use core::cell::UnsafeCell;
use core::fmt::Write as _;
use session::{Controller, Rules, Session};
use slpol::Network;
use soccerlab_core::env::{Env as _, StepError};
use soccerlab_core::pen::{self, Preset};

/// Parameters a policy may have (the reference's feudal network has 39,608, the shipped
/// MLP 5,447).
pub const MAX_PARAMS: usize = 1 << 17;
/// Bytes of the largest policy file the input buffer takes.
pub const MAX_INPUT: usize = 4 * MAX_PARAMS + 4096;
/// Length of the view buffer.
pub const VIEW_LEN: usize = 16;
/// What `sl_view` holds, in order.
pub const VIEW: [&str; VIEW_LEN] = [
    "red_x",
    "red_y",
    "blue_x",
    "blue_y",
    "ball_x",
    "ball_y",
    "score_red",
    "score_blue",
    "ticks",
    "max_ticks",
    "over",
    "result",
    "red_action",
    "blue_action",
    "ball_vx",
    "ball_vy",
];

/// Status bit: the episode terminated (10 goals, or the first goal under first-goal rules).
pub const ST_TERMINATED: i32 = 1;
/// Status bit: the episode was cut (1,800 ticks).
pub const ST_TRUNCATED: i32 = 2;
/// Status bit: red scored this tick.
pub const ST_RED_SCORED: i32 = 4;
/// Status bit: blue scored this tick.
pub const ST_BLUE_SCORED: i32 = 8;
/// Status bit: red kicked the ball this tick.
pub const ST_RED_KICKED: i32 = 16;
/// Status bit: blue kicked the ball this tick.
pub const ST_BLUE_KICKED: i32 = 32;

/// Error: no game yet (`sl_new` first).
pub const ERR_NO_GAME: i32 = -1;
/// Error: the episode is over (`sl_reset` first).
pub const ERR_OVER: i32 = -2;
/// Error: an action outside 0..8.
pub const ERR_ACTION: i32 = -3;
/// Error: an unknown preset, rules, seat or controller code.
pub const ERR_ARGUMENT: i32 = -4;
/// Error: a network controller with no policy loaded.
pub const ERR_NO_NETWORK: i32 = -5;
/// Error: the policy file was refused (the message says why).
pub const ERR_POLICY: i32 = -6;

/// A static the exports own. `UnsafeCell` because the exports mutate it.
struct Static<T>(UnsafeCell<T>);

// SAFETY: wasm32-unknown-unknown (without the atomics feature, as built here) runs one
// thread, and no export calls back into JavaScript, so an export's access is never
// interleaved with another's. On hosted targets only this crate's tests call the exports,
// and only one test does.
unsafe impl<T> Sync for Static<T> {}

impl<T> Static<T> {
    const fn new(v: T) -> Static<T> {
        Static(UnsafeCell::new(v))
    }

    /// The value, mutably.
    ///
    /// # Safety
    /// No other reference to the value may be live (see the `Sync` impl: exports run one at
    /// a time, and each takes each static once).
    #[allow(clippy::mut_from_ref)]
    unsafe fn get(&self) -> &mut T {
        // SAFETY: the caller's contract.
        unsafe { &mut *self.0.get() }
    }

    /// The value, shared.
    ///
    /// # Safety
    /// No mutable reference to the value may be live.
    unsafe fn peek(&self) -> &T {
        // SAFETY: the caller's contract.
        unsafe { &*self.0.get() }
    }
}

/// The game and the small buffers.
struct State {
    session: Option<Session<'static>>,
    obs: [f32; 12],
    view: [f32; VIEW_LEN],
    message: Message,
}

/// A fixed UTF-8 message buffer (truncated at a character boundary when full).
struct Message {
    bytes: [u8; 256],
    len: usize,
}

impl core::fmt::Write for Message {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        for c in s.chars() {
            let mut b = [0u8; 4];
            let e = c.encode_utf8(&mut b).as_bytes();
            if self.len + e.len() > self.bytes.len() {
                return Ok(());
            }
            self.bytes[self.len..self.len + e.len()].copy_from_slice(e);
            self.len += e.len();
        }
        Ok(())
    }
}

static STATE: Static<State> = Static::new(State {
    session: None,
    obs: [0.0; 12],
    view: [0.0; VIEW_LEN],
    message: Message {
        bytes: [0; 256],
        len: 0,
    },
});
static PARAMS: Static<[f32; MAX_PARAMS]> = Static::new([0.0; MAX_PARAMS]);
static INPUT: Static<[u8; MAX_INPUT]> = Static::new([0; MAX_INPUT]);
/// The loaded policy's shape and parameter count.
static LOADED: Static<Option<(Network, usize)>> = Static::new(None);

fn state() -> &'static mut State {
    // SAFETY: every export calls this at most once and drops the reference before it
    // returns (see `Static`).
    unsafe { STATE.get() }
}

fn say(st: &mut State, args: core::fmt::Arguments<'_>) {
    st.message.len = 0;
    let _ = st.message.write_fmt(args);
}

fn step_error(st: &mut State, e: StepError) -> i32 {
    say(st, format_args!("{e}"));
    match e {
        StepError::EpisodeOver => ERR_OVER,
        _ => ERR_ACTION,
    }
}

fn status_bits(env: &pen::Env, st: soccerlab_core::Status) -> i32 {
    let ev = env.last_tick();
    let mut b = 0;
    if st.terminated {
        b |= ST_TERMINATED;
    }
    if st.truncated {
        b |= ST_TRUNCATED;
    }
    match ev.scored {
        Some(pen::Side::Red) => b |= ST_RED_SCORED,
        Some(pen::Side::Blue) => b |= ST_BLUE_SCORED,
        None => {}
    }
    if ev.red.kicked {
        b |= ST_RED_KICKED;
    }
    if ev.blue.kicked {
        b |= ST_BLUE_KICKED;
    }
    b
}

/// Where the page writes a policy file's bytes (at most `sl_input_capacity`).
#[unsafe(no_mangle)]
pub extern "C" fn sl_input_ptr() -> *mut u8 {
    INPUT.0.get().cast()
}

/// Size of the input buffer in bytes.
#[unsafe(no_mangle)]
pub extern "C" fn sl_input_capacity() -> u32 {
    MAX_INPUT as u32
}

/// Reads the policy file of `len` bytes at `sl_input_ptr`: 0 on success (the parameter
/// count is then `sl_policy_params`), [`ERR_POLICY`] with a message otherwise. Seats that
/// played a network become human either way (the parameters are rewritten).
#[unsafe(no_mangle)]
pub extern "C" fn sl_load_policy(len: u32) -> i32 {
    let st = state();
    if let Some(s) = st.session.as_mut() {
        // Drops every borrow of the parameters before they are rewritten.
        s.set_network(None);
    }
    // SAFETY: no `Net` borrows the parameters now (the session's seats were cleared and
    // nothing else holds them), and each static is taken once here.
    let (params, input, loaded) = unsafe { (PARAMS.get(), INPUT.get(), LOADED.get()) };
    *loaded = None;
    if len as usize > MAX_INPUT {
        say(
            st,
            format_args!("policy file refused: {len} bytes, more than the page's {MAX_INPUT}"),
        );
        return ERR_POLICY;
    }
    match slpol::read(&input[..len as usize], params) {
        Ok(info) => {
            *loaded = Some((info.network, info.params));
            say(
                st,
                format_args!(
                    "{}, {} parameters, {} training steps, seed {}, {} preset, {} reward",
                    info.network, info.params, info.steps, info.seed, info.preset, info.reward
                ),
            );
            attach(st);
            0
        }
        Err(e) => {
            say(st, format_args!("policy file refused: {e}"));
            ERR_POLICY
        }
    }
}

/// Hands the loaded parameters to the session.
fn attach(st: &mut State) {
    // SAFETY: reads only; the parameters are written solely by `sl_load_policy`, which
    // detaches every borrow first.
    let (params, loaded) = unsafe { (PARAMS.peek(), *LOADED.peek()) };
    if let (Some(s), Some((net, n))) = (st.session.as_mut(), loaded) {
        s.set_network(Some((net, &params[..n])));
    }
}

/// Parameters of the loaded policy (0: none).
#[unsafe(no_mangle)]
pub extern "C" fn sl_policy_params() -> u32 {
    // SAFETY: a read of a small static, no other reference live.
    unsafe { LOADED.peek().map_or(0, |(_, n)| n as u32) }
}

/// A new game (both seats human): `preset` 0 classic, 1 default; `rules` 0 the match
/// (first to 10 goals, 1,800 ticks), 1 first goal ends; reset with `seed`.
#[unsafe(no_mangle)]
pub extern "C" fn sl_new(preset: u32, rules: u32, seed: u64) -> i32 {
    let st = state();
    let preset = match preset {
        0 => Preset::Classic,
        1 => Preset::Default,
        _ => {
            say(
                st,
                format_args!("unknown preset {preset} (0 classic, 1 default)"),
            );
            return ERR_ARGUMENT;
        }
    };
    let rules = match rules {
        0 => Rules::Match,
        1 => Rules::FirstGoal,
        _ => {
            say(
                st,
                format_args!("unknown rules {rules} (0 match, 1 first goal)"),
            );
            return ERR_ARGUMENT;
        }
    };
    st.session = Some(Session::new(preset, rules, seed));
    attach(st);
    0
}

/// A new episode of the current game from `seed`.
#[unsafe(no_mangle)]
pub extern "C" fn sl_reset(seed: u64) -> i32 {
    match state().session.as_mut() {
        Some(s) => {
            s.reset(seed);
            0
        }
        None => ERR_NO_GAME,
    }
}

/// Puts a controller in a seat (codes in the crate docs).
#[unsafe(no_mangle)]
pub extern "C" fn sl_set_seat(seat: u32, controller: u32) -> i32 {
    let st = state();
    let Some(s) = st.session.as_mut() else {
        return ERR_NO_GAME;
    };
    let Some(c) = Controller::from_code(controller) else {
        say(st, format_args!("unknown controller {controller}"));
        return ERR_ARGUMENT;
    };
    match s.set_seat(seat as usize, c) {
        Ok(()) => 0,
        Err(session::SeatError::NoSuchSeat) => {
            say(st, format_args!("no seat {seat} (0 red, 1 blue)"));
            ERR_ARGUMENT
        }
        Err(session::SeatError::NoNetwork) => {
            say(st, format_args!("no policy loaded"));
            ERR_NO_NETWORK
        }
        Err(e) => {
            say(st, format_args!("{e}"));
            ERR_POLICY
        }
    }
}

/// The action of the agent in `seat` in the current state (moves its stream); −1 for a
/// person's seat.
#[unsafe(no_mangle)]
pub extern "C" fn sl_act(seat: u32) -> i32 {
    match state().session.as_mut() {
        Some(s) => s.act(seat as usize).map_or(-1, |a| a as i32),
        None => ERR_NO_GAME,
    }
}

/// One tick with own-frame actions; status bits or an error.
#[unsafe(no_mangle)]
pub extern "C" fn sl_step(red: u32, blue: u32) -> i32 {
    let st = state();
    let Some(s) = st.session.as_mut() else {
        return ERR_NO_GAME;
    };
    match s.step(red, blue) {
        Ok(status) => status_bits(s.env(), status),
        Err(e) => step_error(st, e),
    }
}

/// One tick with the agents acting and the people's own-frame actions `red` and `blue`
/// (ignored for agent seats); status bits with the actions played at bits 8–13.
#[unsafe(no_mangle)]
pub extern "C" fn sl_tick(red: u32, blue: u32) -> i32 {
    let st = state();
    let Some(s) = st.session.as_mut() else {
        return ERR_NO_GAME;
    };
    match s.tick([red, blue]) {
        Ok((status, a)) => status_bits(s.env(), status) | (a[0] as i32) << 8 | (a[1] as i32) << 11,
        Err(e) => step_error(st, e),
    }
}

/// `seat`'s observation (its own frame) as 12 `f32`s; null on error.
#[unsafe(no_mangle)]
pub extern "C" fn sl_observe(seat: u32) -> *const f32 {
    let st = state();
    match st.session.as_ref() {
        Some(s) if s.env().observe(seat as usize, &mut st.obs).is_ok() => st.obs.as_ptr(),
        _ => core::ptr::null(),
    }
}

/// What the page draws ([`VIEW`]); null before `sl_new`.
#[unsafe(no_mangle)]
pub extern "C" fn sl_view() -> *const f32 {
    let st = state();
    let Some(s) = st.session.as_ref() else {
        return core::ptr::null();
    };
    let e = s.env();
    let g = e.game();
    let f = |v: soccerlab_core::math::Fx| v.to_num::<f32>();
    let result = match e.result() {
        None => 0.0,
        Some(pen::env::MatchResult::Red) => 1.0,
        Some(pen::env::MatchResult::Blue) => 2.0,
        Some(pen::env::MatchResult::Draw) => 3.0,
    };
    let a = s.last_actions();
    st.view = [
        f(g.red.x),
        f(g.red.y),
        f(g.blue.x),
        f(g.blue.y),
        f(g.ball.x),
        f(g.ball.y),
        g.score_red as f32,
        g.score_blue as f32,
        g.time_steps as f32,
        e.config().max_ticks as f32,
        e.is_over() as u8 as f32,
        result,
        a[0] as f32,
        a[1] as f32,
        f(g.ball.vx),
        f(g.ball.vy),
    ];
    st.view.as_ptr()
}

/// The environment's digest; 0 before `sl_new`.
#[unsafe(no_mangle)]
pub extern "C" fn sl_digest() -> u64 {
    state().session.as_ref().map_or(0, |s| s.digest())
}

/// Runs `ticks` ticks on a copy of the game (agents act, people's seats press random keys,
/// episodes restart when they end) and returns a digest of the end state, so the work
/// cannot be optimised away. The live game is untouched.
#[unsafe(no_mangle)]
pub extern "C" fn sl_bench(ticks: u32) -> u64 {
    let st = state();
    let Some(s) = st.session.as_ref() else {
        return 0;
    };
    let mut copy = s.clone();
    let mut rng = soccerlab_core::Rng::from_seed(ticks as u64);
    for t in 0..ticks {
        let keys = [rng.below(8), rng.below(8)];
        match copy.tick(keys) {
            Ok((status, _)) if status.done() => copy.reset(t as u64),
            Ok(_) => {}
            Err(_) => copy.reset(t as u64),
        }
    }
    copy.digest()
}

/// The message of the last error or load, UTF-8.
#[unsafe(no_mangle)]
pub extern "C" fn sl_message_ptr() -> *const u8 {
    state().message.bytes.as_ptr()
}

/// Length of the message in bytes.
#[unsafe(no_mangle)]
pub extern "C" fn sl_message_len() -> u32 {
    state().message.len as u32
}

#[cfg(all(target_arch = "wasm32", not(test)))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    core::arch::wasm32::unreachable()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message() -> std::string::String {
        let st = state();
        std::string::String::from_utf8(st.message.bytes[..st.message.len].to_vec()).unwrap()
    }

    /// The exports end to end, as the page calls them (the only test touching the statics).
    #[test]
    fn the_exports_play_a_game_against_the_shipped_agent() {
        assert_eq!(sl_step(0, 0), ERR_NO_GAME);
        assert_eq!(sl_new(7, 0, 1), ERR_ARGUMENT);
        assert_eq!(sl_new(1, 0, 1), 0);
        assert_eq!(sl_set_seat(1, 4), ERR_NO_NETWORK);
        let file = include_bytes!("../agents/pen-64x64.slpol");
        // SAFETY: the only test using the statics; nothing else holds the input buffer.
        unsafe { INPUT.get()[..file.len()].copy_from_slice(file) };
        assert_eq!(sl_load_policy(file.len() as u32), 0, "{}", message());
        assert!(
            message().starts_with("12-64-64-7 network, 5447 parameters"),
            "{}",
            message()
        );
        assert_eq!(sl_policy_params(), 5447);
        assert_eq!(sl_set_seat(1, 5), 0);
        assert_eq!(sl_set_seat(2, 5), ERR_ARGUMENT);
        assert_eq!(sl_act(0), -1);
        let a = sl_act(1);
        assert!((0..8).contains(&a));
        assert_eq!(sl_step(9, 0), ERR_ACTION);
        let mut goals = 0;
        let mut ticks = 0;
        loop {
            let s = sl_tick(2, 0);
            assert!(s >= 0, "{}", message());
            ticks += 1;
            if s & (ST_RED_SCORED | ST_BLUE_SCORED) != 0 {
                goals += 1;
            }
            if s & (ST_TERMINATED | ST_TRUNCATED) != 0 {
                break;
            }
        }
        // SAFETY: `sl_view` returned a pointer to the view static, live for the program.
        let view = unsafe { core::slice::from_raw_parts(sl_view(), VIEW_LEN) };
        assert_eq!(view[8], ticks as f32);
        assert_eq!(view[6] + view[7], goals as f32);
        assert_eq!(view[10], 1.0);
        assert_eq!(sl_tick(0, 0), ERR_OVER);
        assert!(!sl_observe(0).is_null());
        assert!(sl_observe(2).is_null());
        let d = sl_digest();
        assert_eq!(sl_bench(500), sl_bench(500));
        assert_eq!(sl_digest(), d, "the benchmark leaves the game alone");
        // A bad file is refused, and the network seats fall back to people.
        unsafe { INPUT.get()[0] = b'X' };
        assert_eq!(sl_load_policy(file.len() as u32), ERR_POLICY);
        assert!(message().contains("bad magic"), "{}", message());
        assert_eq!(sl_load_policy(MAX_INPUT as u32 + 1), ERR_POLICY);
        assert!(message().contains("more than the page's"), "{}", message());
        assert_eq!(sl_policy_params(), 0);
        assert_eq!(sl_reset(3), 0);
        assert_eq!(sl_act(1), -1);
    }
}
