//! `kilobot_fuzz::lut` under libFuzzer (benches/fuzz.sh).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| kilobot_fuzz::lut(data));
