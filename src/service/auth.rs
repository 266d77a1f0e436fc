//! Access tokens: the `[auth] tokens_file`, the check of a presented secret, scopes, and the
//! minting of new tokens (`hexaslide token`).
//!
//! A token file holds, per token, a `name` (what logs and metrics show), the SHA-256 of the
//! secret (never the secret) and its `scopes`:
//!
//! ```toml
//! [[tokens]]
//! name = "cell-3"
//! sha256 = "3f0c...64 hex digits"
//! scopes = ["robots", "compute"]
//! ```
//!
//! A presented secret is hashed and compared with every stored digest in constant time (no
//! early exit), so the time taken says nothing about which digest came close.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::{Arc, RwLock};

use serde::{Deserialize, Serialize};
use subtle::{ConditionallySelectable, ConstantTimeEq};

use crate::api::{self, ApiError};

/// What a token may do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scope {
    /// List robots and read robot files.
    Robots,
    /// Evaluate, forward kinematics, plan.
    Compute,
    /// `GET /metrics`, when `[auth] protect_metrics` is set.
    Metrics,
}

impl Scope {
    /// The scope's name in files and messages.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Robots => "robots",
            Self::Compute => "compute",
            Self::Metrics => "metrics",
        }
    }

    /// Parses a scope name.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "robots" => Some(Self::Robots),
            "compute" => Some(Self::Compute),
            "metrics" => Some(Self::Metrics),
            _ => None,
        }
    }
}

/// What a route or method needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// Nothing: health, readiness (and metrics unless protected).
    Open,
    /// Any valid token (the API description, reflection, unknown paths).
    Authenticated,
    /// A valid token with this scope.
    Scope(Scope),
}

/// One entry of the token file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TokenEntry {
    /// The token's name: shown in logs and metrics (never the secret).
    pub name: String,
    /// SHA-256 of the secret, 64 hex digits.
    pub sha256: String,
    /// What the token may do.
    pub scopes: BTreeSet<Scope>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TokenFile {
    #[serde(default)]
    tokens: Vec<TokenEntry>,
}

/// Who made a request: the name and scopes of its token.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Principal {
    /// The token's name.
    pub name: Arc<str>,
    /// Its scopes.
    pub scopes: BTreeSet<Scope>,
}

#[derive(Debug)]
struct Stored {
    digest: [u8; 32],
    principal: Principal,
}

/// The tokens of a file, ready to check secrets against.
#[derive(Debug, Default)]
pub struct Tokens {
    stored: Vec<Stored>,
}

/// SHA-256 of `bytes`.
pub fn sha256(bytes: &[u8]) -> [u8; 32] {
    let d = ring::digest::digest(&ring::digest::SHA256, bytes);
    let mut out = [0u8; 32];
    out.copy_from_slice(d.as_ref());
    out
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(s: &str) -> Option<[u8; 32]> {
    if s.len() != 64 || !s.is_ascii() {
        return None;
    }
    let mut out = [0u8; 32];
    for (i, o) in out.iter_mut().enumerate() {
        *o = u8::from_str_radix(&s[2 * i..2 * i + 2], 16).ok()?;
    }
    Some(out)
}

impl Tokens {
    /// Parses a token file; errors name the field (`tokens[1].sha256: ...`).
    pub fn from_toml_str(text: &str) -> Result<Self, ApiError> {
        let file: TokenFile = api::from_toml(text)?;
        let mut stored = Vec::with_capacity(file.tokens.len());
        let mut names = BTreeSet::new();
        for (i, t) in file.tokens.into_iter().enumerate() {
            let field = |f: &str| format!("tokens[{i}].{f}");
            let name = t.name.trim();
            if name.is_empty() || name.len() > 64 || !name.bytes().all(|b| b.is_ascii_graphic()) {
                return Err(ApiError::invalid(
                    field("name"),
                    "must be 1 to 64 visible ASCII characters (it is shown in logs and metrics)",
                ));
            }
            if !names.insert(name.to_string()) {
                return Err(ApiError::invalid(field("name"), format!("{name:?} is used by another token")));
            }
            let digest = unhex(&t.sha256.to_ascii_lowercase()).ok_or_else(|| {
                ApiError::invalid(
                    field("sha256"),
                    "must be the SHA-256 of the secret as 64 hex digits (`hexaslide token` prints it)",
                )
            })?;
            if stored.iter().any(|s: &Stored| s.digest == digest) {
                return Err(ApiError::invalid(field("sha256"), "the same secret as another token"));
            }
            if t.scopes.is_empty() {
                return Err(ApiError::invalid(
                    field("scopes"),
                    "must list at least one of \"robots\", \"compute\", \"metrics\"",
                ));
            }
            stored.push(Stored { digest, principal: Principal { name: name.into(), scopes: t.scopes } });
        }
        Ok(Self { stored })
    }

    /// Reads a token file; errors name the file and the field.
    pub fn from_file(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| anyhow::anyhow!("auth.tokens_file {}: {e}", path.display()))?;
        Self::from_toml_str(&text).map_err(|e| anyhow::anyhow!("auth.tokens_file {}: {e}", path.display()))
    }

    /// Number of tokens.
    pub fn len(&self) -> usize {
        self.stored.len()
    }

    /// Whether the file has no token (then every protected request is refused).
    pub fn is_empty(&self) -> bool {
        self.stored.is_empty()
    }

    /// The token whose secret this is: its digest is compared with every stored digest in
    /// constant time, without an early exit.
    pub fn verify(&self, secret: &str) -> Option<&Principal> {
        let digest = sha256(secret.as_bytes());
        let mut found = u32::MAX;
        for (i, s) in self.stored.iter().enumerate() {
            let hit = s.digest.ct_eq(&digest);
            found.conditional_assign(&(i as u32), hit);
        }
        self.stored.get(found as usize).map(|s| &s.principal)
    }
}

/// The token file in use, reloaded when it changes (see [`super::tls`] for the trigger).
#[derive(Debug)]
pub struct TokenStore {
    path: PathBuf,
    tokens: RwLock<Arc<Tokens>>,
    text: RwLock<Vec<u8>>,
}

impl TokenStore {
    /// Loads `path`.
    pub fn load(path: &Path) -> anyhow::Result<Self> {
        let text =
            std::fs::read(path).map_err(|e| anyhow::anyhow!("auth.tokens_file {}: {e}", path.display()))?;
        let tokens = Tokens::from_file(path)?;
        Ok(Self { path: path.to_path_buf(), tokens: RwLock::new(Arc::new(tokens)), text: RwLock::new(text) })
    }

    /// The tokens in use.
    pub fn tokens(&self) -> Arc<Tokens> {
        self.tokens.read().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// Reads the file again; Ok(true) when new tokens are in use, Ok(false) when it did not
    /// change, Err when it changed but does not load (the previous tokens stay).
    pub fn reload(&self, force: bool) -> Result<bool, String> {
        let mut text = self.text.write().unwrap_or_else(|e| e.into_inner());
        let now = match std::fs::read(&self.path) {
            Ok(t) => t,
            Err(e) => {
                // Reported once: the next failures look unchanged.
                let first = !text.is_empty();
                text.clear();
                return if first { Err(format!("{}: {e}", self.path.display())) } else { Ok(false) };
            }
        };
        if !force && now == *text {
            return Ok(false);
        }
        *text = now;
        let tokens = Tokens::from_file(&self.path).map_err(|e| format!("{e:#}"))?;
        *self.tokens.write().unwrap_or_else(|e| e.into_inner()) = Arc::new(tokens);
        Ok(true)
    }
}

/// A new token: the secret (`hxs_` and 43 base64url characters: 256 random bits from the
/// operating system) and its entry for the token file.
pub fn mint(name: &str, scopes: &[Scope]) -> anyhow::Result<(String, String)> {
    use ring::rand::SecureRandom;
    let mut bytes = [0u8; 32];
    ring::rand::SystemRandom::new()
        .fill(&mut bytes)
        .map_err(|_| anyhow::anyhow!("the operating system gave no random bytes"))?;
    let secret = format!("hxs_{}", base64url(&bytes));
    let entry = TokenEntry {
        name: name.to_string(),
        sha256: hex(&sha256(secret.as_bytes())),
        scopes: scopes.iter().copied().collect(),
    };
    // Checked like a file entry, so what is printed loads.
    let text = format!("[[tokens]]\n{}", toml::to_string(&entry)?);
    Tokens::from_toml_str(&text).map_err(|e| anyhow::anyhow!("{}", e.message))?;
    Ok((secret, text))
}

/// Base64url without padding (RFC 4648 §5).
fn base64url(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..=chunk.len() {
            out.push(A[((n >> (18 - 6 * k)) & 63) as usize] as char);
        }
    }
    out
}

/// The secret of an `Authorization: Bearer SECRET` header value; None when absent or another
/// scheme.
pub fn bearer(value: Option<&str>) -> Option<&str> {
    let v = value?.trim();
    let (scheme, rest) = v.split_once(' ')?;
    scheme.eq_ignore_ascii_case("bearer").then(|| rest.trim()).filter(|s| !s.is_empty())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minted_tokens_verify_and_others_do_not() {
        let (secret, entry) = mint("cell-3", &[Scope::Compute]).unwrap();
        assert!(secret.starts_with("hxs_") && secret.len() == 4 + 43, "{secret}");
        assert!(!entry.contains(&secret), "the entry never holds the secret");
        let (other, entry2) = mint("viewer", &[Scope::Robots]).unwrap();
        let tokens = Tokens::from_toml_str(&format!("{entry}\n{entry2}")).unwrap();
        assert_eq!(tokens.len(), 2);
        assert_eq!(&*tokens.verify(&secret).unwrap().name, "cell-3");
        assert_eq!(&*tokens.verify(&other).unwrap().name, "viewer");
        assert!(tokens.verify("hxs_wrong").is_none());
        assert!(tokens.verify("").is_none());
    }

    #[test]
    fn bad_token_files_name_the_field() {
        let d = hex(&sha256(b"x"));
        let e = Tokens::from_toml_str(&format!(
            "[[tokens]]\nname = \"a\"\nsha256 = \"{d}\"\nscopes = [\"plan\"]\n"
        ))
        .unwrap_err();
        assert!(e.field.starts_with("tokens[0].scopes"), "{e}");
        let e = Tokens::from_toml_str("[[tokens]]\nname = \"a\"\nsha256 = \"abc\"\nscopes = [\"robots\"]\n")
            .unwrap_err();
        assert_eq!(e.field, "tokens[0].sha256", "{e}");
        let e = Tokens::from_toml_str(&format!(
            "[[tokens]]\nname = \"a\"\nsha256 = \"{d}\"\nscopes = [\"robots\"]\n\
             [[tokens]]\nname = \"a\"\nsha256 = \"{}\"\nscopes = [\"robots\"]\n",
            hex(&sha256(b"y"))
        ))
        .unwrap_err();
        assert_eq!(e.field, "tokens[1].name", "{e}");
        let e = Tokens::from_toml_str(&format!("[[tokens]]\nname = \"a\"\nsha256 = \"{d}\"\nscopes = []\n"))
            .unwrap_err();
        assert_eq!(e.field, "tokens[0].scopes", "{e}");
    }

    #[test]
    fn bearer_header() {
        assert_eq!(bearer(Some("Bearer abc")), Some("abc"));
        assert_eq!(bearer(Some("bearer  abc ")), Some("abc"));
        assert_eq!(bearer(Some("Basic abc")), None);
        assert_eq!(bearer(Some("Bearer")), None);
        assert_eq!(bearer(None), None);
    }

    #[test]
    fn base64url_of_known_vectors() {
        assert_eq!(base64url(b"f"), "Zg");
        assert_eq!(base64url(b"fo"), "Zm8");
        assert_eq!(base64url(b"foo"), "Zm9v");
        assert_eq!(base64url(&[0xfb, 0xff]), "-_8");
    }
}
