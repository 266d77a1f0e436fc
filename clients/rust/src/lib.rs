pub use hexaslide_proto::v1 as pb;
