//! `soccerlab_std::fuzzing::metrica_csv` under libFuzzer.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| soccerlab_std::fuzzing::metrica_csv(data));
