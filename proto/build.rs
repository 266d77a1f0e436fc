//! Compiles `hexaslide/v1/*.proto` with protox (pure Rust: no system protoc) and generates the
//! messages with prost and the stubs with tonic. The `client` and `server` features choose the
//! stubs; the encoded descriptor set is written for server reflection.

use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let protos = ["hexaslide/v1/hexaslide.proto"];
    // compile_fds emits no rerun lines of its own.
    println!("cargo:rerun-if-changed=hexaslide");
    let fds = protox::compile(protos, ["."])?;
    let out = PathBuf::from(std::env::var("OUT_DIR")?);
    std::fs::write(out.join("hexaslide_descriptor.bin"), prost::Message::encode_to_vec(&fds))?;
    tonic_prost_build::configure()
        .build_client(std::env::var_os("CARGO_FEATURE_CLIENT").is_some())
        .build_server(std::env::var_os("CARGO_FEATURE_SERVER").is_some())
        .compile_fds(fds)?;
    Ok(())
}
