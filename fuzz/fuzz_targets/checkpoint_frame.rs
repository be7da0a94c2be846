//! `soccerlab_std::fuzzing::checkpoint_frame` under libFuzzer.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| soccerlab_std::fuzzing::checkpoint_frame(data));
