//! `kilobot_fuzz::foxglove` under libFuzzer (benches/fuzz.sh).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| kilobot_fuzz::foxglove(data));
