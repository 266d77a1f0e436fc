//! The memory that encoded answers may hold while they wait for their clients
//! (`limits.answer_memory_bytes`), all requests together.
//!
//! An answer's bytes take room from the budget once encoded and give it back when the
//! transport is done with them: a whole answer when its body is dropped (sent, or its
//! connection closed), a streamed answer's chunk when that chunk is written. A producer that
//! finds no room waits for it (an unread answer stops its producer, and the producers behind
//! it); one that waits longer than its stall time gives up, so a client that reads nothing
//! holds at most what was encoded before it stopped reading, and only until
//! `limits.write_timeout_ms` closes its connection.

use std::sync::Arc;
use std::time::Duration;

use bytes::Bytes;
use tokio::sync::{OwnedSemaphorePermit, Semaphore};

use super::error::ServiceError;

/// The budget counts KiB (a semaphore's permits are u32-sized).
const UNIT: usize = 1024;

/// The shared budget of encoded answers.
#[derive(Debug)]
pub struct AnswerMemory {
    permits: Arc<Semaphore>,
    units: usize,
}

/// Room taken from the budget, given back on drop. Cloned, it is given back when the last
/// clone drops.
#[derive(Debug, Clone)]
pub struct Held(#[allow(dead_code)] Option<Arc<Room>>);

/// The permits of a [`Held`]; the gauge follows their release.
#[derive(Debug)]
pub struct Room {
    permit: Option<OwnedSemaphorePermit>,
    permits: Arc<Semaphore>,
    units: usize,
}

impl Drop for Room {
    fn drop(&mut self) {
        drop(self.permit.take());
        gauge(&self.permits, self.units);
    }
}

fn gauge(permits: &Semaphore, units: usize) {
    metrics::gauge!("hexaslide_answer_memory_bytes")
        .set(((units - permits.available_permits()) * UNIT) as f64);
}

impl Held {
    /// Room for nothing (a piece too small to count).
    pub fn none() -> Self {
        Self(None)
    }
}

impl AnswerMemory {
    /// A budget of `bytes`.
    pub fn new(bytes: usize) -> Self {
        let units = bytes.div_ceil(UNIT).clamp(1, Semaphore::MAX_PERMITS.min(u32::MAX as usize));
        Self { permits: Arc::new(Semaphore::new(units)), units }
    }

    /// Bytes held now.
    pub fn in_use(&self) -> usize {
        (self.units - self.permits.available_permits()) * UNIT
    }

    /// Room for `bytes`, waited for at most `wait`: 413 for an answer larger than the whole
    /// budget, 503 when no room was made in time.
    pub async fn hold(&self, bytes: usize, wait: Duration) -> Result<Held, ServiceError> {
        let units = bytes.div_ceil(UNIT);
        if units == 0 {
            return Ok(Held::none());
        }
        if units > self.units {
            return Err(ServiceError::TooLarge {
                field: String::new(),
                message: format!(
                    "the answer is {bytes} bytes, over the server's limit limits.answer_memory_bytes = {} for the \
                     answers waiting to be sent; ask for fewer samples, or for a streamed answer",
                    self.units * UNIT
                ),
            });
        }
        let permit = match self.permits.clone().try_acquire_many_owned(units as u32) {
            Ok(p) => p,
            Err(_) => {
                metrics::counter!("hexaslide_answer_memory_waits_total").increment(1);
                let acquire = self.permits.clone().acquire_many_owned(units as u32);
                match tokio::time::timeout(wait, acquire).await {
                    Ok(Ok(p)) => p,
                    Ok(Err(_)) => {
                        return Err(ServiceError::Internal("the answer memory semaphore is closed".into()));
                    }
                    Err(_) => {
                        tracing::warn!(
                            bytes,
                            in_use = self.in_use(),
                            "no room for an answer: answers not yet read by their clients hold limits.answer_memory_bytes"
                        );
                        return Err(ServiceError::Overloaded);
                    }
                }
            }
        };
        gauge(&self.permits, self.units);
        Ok(Held(Some(Arc::new(Room {
            permit: Some(permit),
            permits: self.permits.clone(),
            units: self.units,
        }))))
    }
}

/// `data` holding `held` until the last copy of the returned bytes is dropped (by the
/// transport, once written).
pub fn attach(data: Bytes, held: Held) -> Bytes {
    Bytes::from_owner(HeldBytes { data, _held: held })
}

struct HeldBytes {
    data: Bytes,
    _held: Held,
}

impl AsRef<[u8]> for HeldBytes {
    fn as_ref(&self) -> &[u8] {
        &self.data
    }
}
