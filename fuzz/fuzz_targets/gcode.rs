#![no_main]
//! `hexaslide::fuzzing::gcode` (README "Fuzzing").
libfuzzer_sys::fuzz_target!(|data: &[u8]| hexaslide::fuzzing::gcode(data));
