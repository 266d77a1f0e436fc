#![no_main]
//! `hexaslide::fuzzing::grpc_request` (README "Fuzzing").
libfuzzer_sys::fuzz_target!(|data: &[u8]| hexaslide::fuzzing::grpc_request(data));
