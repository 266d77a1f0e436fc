//! TLS of both listeners: rustls on the ring provider, the PEM files of `[tls]`, and their
//! reload without a restart.
//!
//! Each listener reads the current [`ServerConfig`] for every new connection, so a reload
//! (the files changed, or SIGHUP) applies to the next handshake while open connections keep
//! theirs. A certificate, key or client CA that does not load (unreadable, not PEM, key and
//! certificate not a pair) is refused with the field named, and the previous set stays.

use std::path::Path;
use std::sync::{Arc, Mutex, RwLock};

use rustls::ServerConfig;
use rustls::pki_types::pem::PemObject;
use rustls::pki_types::{CertificateDer, PrivateKeyDer};
use rustls::server::WebPkiClientVerifier;

use super::config::Tls;

/// The ring provider: the only one this crate builds with (no aws-lc). rustls 0.23.48
/// deprecates it for lacking post-quantum key exchange; its TLS 1.3 and 1.2 suites with
/// X25519 and the NIST curves are what we offer.
#[allow(deprecated)]
pub fn provider() -> Arc<rustls::crypto::CryptoProvider> {
    Arc::new(rustls::crypto::ring::default_provider())
}

/// Reads a PEM file; the error names the field and the file.
fn read(field: &str, path: &Path) -> anyhow::Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| anyhow::anyhow!("{field} {}: {e}", path.display()))
}

/// Certificates of a PEM file (at least one).
fn certificates(field: &str, path: &Path, pem: &[u8]) -> anyhow::Result<Vec<CertificateDer<'static>>> {
    let certs = CertificateDer::pem_slice_iter(pem)
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| anyhow::anyhow!("{field} {}: not a PEM certificate file: {e}", path.display()))?;
    anyhow::ensure!(!certs.is_empty(), "{field} {}: no CERTIFICATE in the file", path.display());
    Ok(certs)
}

/// The two server configurations built from one set of files: the HTTP listener offers
/// HTTP/2 and HTTP/1.1 by ALPN, the gRPC listener HTTP/2 only.
#[derive(Debug, Clone)]
pub struct Configs {
    /// For the HTTP/JSON listener.
    pub http: Arc<ServerConfig>,
    /// For the gRPC listener.
    pub grpc: Arc<ServerConfig>,
}

/// The contents the configurations were built from (to see whether a file changed).
type Contents = Vec<Vec<u8>>;

/// Loads `[tls]`: the certificate chain and key (they must be a pair), and, when
/// `client_ca` is set, a client verifier that requires a certificate signed by it.
pub fn load(tls: &Tls) -> anyhow::Result<(Configs, Contents)> {
    let (Some(cert_path), Some(key_path)) = (&tls.cert, &tls.key) else {
        anyhow::bail!("tls: cert and key are both needed");
    };
    let cert_pem = read("tls.cert", cert_path)?;
    let key_pem = read("tls.key", key_path)?;
    let certs = certificates("tls.cert", cert_path, &cert_pem)?;
    let key = PrivateKeyDer::from_pem_slice(&key_pem).map_err(|e| {
        anyhow::anyhow!("tls.key {}: no PEM private key (PKCS#8, PKCS#1 or SEC1): {e}", key_path.display())
    })?;
    let mut contents = vec![cert_pem, key_pem];
    let provider = provider();
    let builder = ServerConfig::builder_with_provider(provider.clone())
        .with_safe_default_protocol_versions()
        .map_err(|e| anyhow::anyhow!("tls: {e}"))?;
    let builder = match &tls.client_ca {
        None => builder.with_no_client_auth(),
        Some(ca_path) => {
            let ca_pem = read("tls.client_ca", ca_path)?;
            let mut roots = rustls::RootCertStore::empty();
            for c in certificates("tls.client_ca", ca_path, &ca_pem)? {
                roots.add(c).map_err(|e| {
                    anyhow::anyhow!("tls.client_ca {}: not a usable CA certificate: {e}", ca_path.display())
                })?;
            }
            contents.push(ca_pem);
            let verifier = WebPkiClientVerifier::builder_with_provider(Arc::new(roots), provider)
                .build()
                .map_err(|e| anyhow::anyhow!("tls.client_ca {}: {e}", ca_path.display()))?;
            builder.with_client_cert_verifier(verifier)
        }
    };
    let mut http = builder.with_single_cert(certs, key).map_err(|e| {
        anyhow::anyhow!(
            "tls.key {} and tls.cert {}: not a usable pair: {e}",
            key_path.display(),
            cert_path.display()
        )
    })?;
    http.alpn_protocols = vec![b"h2".to_vec(), b"http/1.1".to_vec()];
    let mut grpc = http.clone();
    grpc.alpn_protocols = vec![b"h2".to_vec()];
    Ok((Configs { http: Arc::new(http), grpc: Arc::new(grpc) }, contents))
}

/// The current TLS configurations, swapped by [`Reloader::reload`].
#[derive(Debug)]
pub struct Reloader {
    tls: Tls,
    current: RwLock<Configs>,
    contents: Mutex<Contents>,
}

/// What a reload did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Reload {
    /// The files are as they were.
    Unchanged,
    /// New configurations are in use.
    Reloaded,
    /// The files changed but do not load; the previous configurations stay.
    Failed(String),
}

impl Reloader {
    /// Loads `[tls]` (an error names the field).
    pub fn new(tls: &Tls) -> anyhow::Result<Self> {
        let (configs, contents) = load(tls)?;
        Ok(Self { tls: tls.clone(), current: RwLock::new(configs), contents: Mutex::new(contents) })
    }

    /// The configurations for the next handshake.
    pub fn current(&self) -> Configs {
        self.current.read().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// Reads the files again; when they differ from the ones in use (or `force`), builds
    /// and swaps in new configurations.
    pub fn reload(&self, force: bool) -> Reload {
        let now: Result<Contents, String> = [&self.tls.cert, &self.tls.key, &self.tls.client_ca]
            .into_iter()
            .flatten()
            .map(|p| std::fs::read(p).map_err(|e| format!("{}: {e}", p.display())))
            .collect();
        let mut contents = self.contents.lock().unwrap_or_else(|e| e.into_inner());
        if let Ok(now) = &now
            && !force
            && *now == *contents
        {
            return Reload::Unchanged;
        }
        match load(&self.tls) {
            Ok((configs, new_contents)) => {
                *self.current.write().unwrap_or_else(|e| e.into_inner()) = configs;
                *contents = new_contents;
                Reload::Reloaded
            }
            Err(e) => {
                // Remember the broken contents so the same failure is reported once.
                if let Ok(now) = now {
                    *contents = now;
                }
                Reload::Failed(format!("{e:#}"))
            }
        }
    }
}
