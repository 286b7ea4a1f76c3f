//! Request bodies with a deadline (`net.body_timeout_ms`, `net.body_min_bytes_per_s`).
//!
//! hyper's header-read timeout covers only the head; once a handler waits for the body, a client
//! can drip it a byte at a time and hold its connection for ever (issue 22: 256 connections each
//! POSTing `Content-Length: 2000` and dripping locked an address out). [`TimedBody`] wraps the body
//! the handler reads: it must end within `body_timeout` of the head, and after [`BODY_GRACE`] it
//! must keep up `min_bytes_per_s` (the deadline is `head + min(body_timeout, grace + bytes /
//! rate)`, moved on by every chunk). A late body ends in an error for the handler, and the accept
//! loop answers 408 and closes the connection, whatever the handler made of the error.
//!
//! [`BODY_GRACE`]: crate::serve::BODY_GRACE

use hyper::body::{Body, Bytes, Frame, Incoming, SizeHint};
use std::future::Future;
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, Ordering::Relaxed};
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::Duration;
use tokio::time::{Instant, Sleep};

/// What became of one request's body, read by the accept loop after the handler answered.
#[derive(Debug, Default)]
pub struct BodyWatch {
    done: AtomicBool,
    late: AtomicBool,
}

impl BodyWatch {
    /// The body was read to its end (or had none).
    pub fn done(&self) -> bool {
        self.done.load(Relaxed)
    }

    /// The body missed its deadline.
    pub fn late(&self) -> bool {
        self.late.load(Relaxed)
    }
}

/// A request body that fails once it is late (see the module doc).
pub struct TimedBody {
    inner: Incoming,
    start: Instant,
    bytes: u64,
    timeout: Duration,
    min_rate: u64,
    sleep: Pin<Box<Sleep>>,
    watch: Arc<BodyWatch>,
}

/// The error a late body ends with.
#[derive(Debug, thiserror::Error)]
#[error("the request body did not arrive in time (net.body_timeout_ms, net.body_min_bytes_per_s)")]
pub struct LateBody;

impl TimedBody {
    /// Wraps `inner`, whose head arrived now.
    pub fn new(inner: Incoming, timeout: Duration, min_rate: u64) -> (TimedBody, Arc<BodyWatch>) {
        let watch = Arc::new(BodyWatch::default());
        if inner.is_end_stream() {
            watch.done.store(true, Relaxed);
        }
        let start = Instant::now();
        let mut body = TimedBody {
            inner,
            start,
            bytes: 0,
            timeout,
            min_rate: min_rate.max(1),
            sleep: Box::pin(tokio::time::sleep_until(start)),
            watch: Arc::clone(&watch),
        };
        let at = body.deadline();
        body.sleep.as_mut().reset(at);
        (body, watch)
    }

    fn deadline(&self) -> Instant {
        let paced = crate::serve::BODY_GRACE
            + Duration::from_secs_f64(self.bytes as f64 / self.min_rate as f64);
        self.start + paced.min(self.timeout)
    }
}

impl Body for TimedBody {
    type Data = Bytes;
    type Error = Box<dyn std::error::Error + Send + Sync>;

    fn poll_frame(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Bytes>, Self::Error>>> {
        let this = self.get_mut();
        if this.watch.late() {
            return Poll::Ready(Some(Err(Box::new(LateBody))));
        }
        match Pin::new(&mut this.inner).poll_frame(cx) {
            Poll::Ready(Some(Ok(frame))) => {
                if let Some(data) = frame.data_ref() {
                    this.bytes += data.len() as u64;
                    let at = this.deadline();
                    this.sleep.as_mut().reset(at);
                }
                if this.inner.is_end_stream() {
                    this.watch.done.store(true, Relaxed);
                }
                Poll::Ready(Some(Ok(frame)))
            }
            Poll::Ready(None) => {
                this.watch.done.store(true, Relaxed);
                Poll::Ready(None)
            }
            Poll::Ready(Some(Err(e))) => Poll::Ready(Some(Err(Box::new(e)))),
            Poll::Pending => match this.sleep.as_mut().poll(cx) {
                Poll::Ready(()) => {
                    this.watch.late.store(true, Relaxed);
                    Poll::Ready(Some(Err(Box::new(LateBody))))
                }
                Poll::Pending => Poll::Pending,
            },
        }
    }

    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }

    fn size_hint(&self) -> SizeHint {
        self.inner.size_hint()
    }
}
