#![no_main]
//! `hexaslide::fuzzing::robot_file` (README "Fuzzing").
libfuzzer_sys::fuzz_target!(|data: &[u8]| hexaslide::fuzzing::robot_file(data));
