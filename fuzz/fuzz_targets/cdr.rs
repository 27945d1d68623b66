//! `kilobot_fuzz::cdr` under libFuzzer (benches/fuzz.sh).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| kilobot_fuzz::cdr(data));
