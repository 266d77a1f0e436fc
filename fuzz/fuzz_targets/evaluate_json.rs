#![no_main]
//! `hexaslide::fuzzing::evaluate_json` (README "Fuzzing").
libfuzzer_sys::fuzz_target!(|data: &[u8]| hexaslide::fuzzing::evaluate_json(data));
