//! `kilobot_fuzz::rtps` under libFuzzer (benches/fuzz.sh).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| kilobot_fuzz::rtps(data));
