//! The HexaSlide service's wire contract: the `hexaslide.v1` protobuf package
//! (`proto/hexaslide/v1/hexaslide.proto`), generated at build time with protox, prost and tonic.
//!
//! - Messages are always generated (`v1::EvaluateRequest`, `v1::SampleOut`, ...).
//! - Feature `client`: `v1::hexaslide_client::HexaslideClient`.
//! - Feature `server`: `v1::hexaslide_server::{Hexaslide, HexaslideServer}`.
//! - [`v1::FILE_DESCRIPTOR_SET`]: the encoded descriptors, for gRPC server reflection.
//!
//! The proto file's header states the conventions (units, fixed-length repeated fields,
//! leg-major flattening of per-leg vectors, which error codes mean what).

/// Package `hexaslide.v1`.
#[allow(clippy::all, missing_docs)]
pub mod v1 {
    tonic::include_proto!("hexaslide.v1");

    /// The encoded `FileDescriptorSet` of `hexaslide.v1`, for server reflection.
    pub const FILE_DESCRIPTOR_SET: &[u8] = tonic::include_file_descriptor_set!("hexaslide_descriptor");
}
