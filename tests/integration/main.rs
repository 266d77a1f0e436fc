//! The one integration-test binary (one link step on 2 cores). Each module is one concern.
mod profile;
