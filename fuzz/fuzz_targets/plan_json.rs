#![no_main]
//! `hexaslide::fuzzing::plan_json` (README "Fuzzing").
libfuzzer_sys::fuzz_target!(|data: &[u8]| hexaslide::fuzzing::plan_json(data));
