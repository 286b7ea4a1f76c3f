//! The bytes all connections hold in request heads not yet complete (`net.pending_head_bytes`).
//!
//! hyper buffers a request head until it is whole, up to `net.max_head_bytes` a connection; many
//! connections that each send most of a large head and stop hold that much memory each (issue 22:
//! 200 of them at 390 KB took the server from 15 to 93 MB). [`Counted`] wraps a connection's socket
//! and counts what it reads while a head is being received into one [`HeadBudget`]; the read
//! that would pass the budget fails, which closes that connection. A head's bytes are given back
//! when it is complete (the request is being served) or the connection ends. Body bytes and a
//! websocket's frames are not counted.

use std::io;
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering::Relaxed};
use std::sync::Arc;
use std::task::{Context, Poll};
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};

/// The server's budget of bytes in unfinished heads.
#[derive(Debug)]
pub struct HeadBudget {
    limit: usize,
    held: AtomicUsize,
    peak: AtomicUsize,
}

impl HeadBudget {
    /// At most `limit` bytes in all.
    pub fn new(limit: usize) -> Arc<HeadBudget> {
        Arc::new(HeadBudget {
            limit,
            held: AtomicUsize::new(0),
            peak: AtomicUsize::new(0),
        })
    }

    /// Bytes held now.
    pub fn held(&self) -> usize {
        self.held.load(Relaxed)
    }

    /// The most bytes held at once so far.
    pub fn peak(&self) -> usize {
        self.peak.load(Relaxed)
    }

    fn take(&self, n: usize) -> bool {
        let mut now = self.held.load(Relaxed);
        loop {
            if now + n > self.limit {
                return false;
            }
            match self
                .held
                .compare_exchange_weak(now, now + n, Relaxed, Relaxed)
            {
                Ok(_) => {
                    self.peak.fetch_max(now + n, Relaxed);
                    return true;
                }
                Err(actual) => now = actual,
            }
        }
    }

    fn give(&self, n: usize) {
        self.held.fetch_sub(n, Relaxed);
    }
}

/// One connection's share: whether it is receiving a head, and how many bytes of it it holds.
#[derive(Debug)]
pub struct HeadState {
    budget: Arc<HeadBudget>,
    in_head: AtomicBool,
    held: AtomicUsize,
}

impl HeadState {
    /// A new connection, waiting for its first head.
    pub fn new(budget: Arc<HeadBudget>) -> Arc<HeadState> {
        Arc::new(HeadState {
            budget,
            in_head: AtomicBool::new(true),
            held: AtomicUsize::new(0),
        })
    }

    /// A whole head arrived: its bytes are given back and the body's are not counted.
    pub fn headed(&self) {
        self.in_head.store(false, Relaxed);
        self.budget.give(self.held.swap(0, Relaxed));
    }

    /// The request was answered: what is read next is the next head.
    pub fn next_head(&self) {
        self.in_head.store(true, Relaxed);
    }
}

impl Drop for HeadState {
    fn drop(&mut self) {
        self.budget.give(*self.held.get_mut());
    }
}

/// A socket whose head bytes count against the budget.
pub struct Counted<S> {
    inner: S,
    state: Arc<HeadState>,
}

impl<S> Counted<S> {
    /// Wraps `inner`, counting into `state`.
    pub fn new(inner: S, state: Arc<HeadState>) -> Counted<S> {
        Counted { inner, state }
    }
}

impl<S: AsyncRead + Unpin> AsyncRead for Counted<S> {
    fn poll_read(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let this = self.get_mut();
        let before = buf.filled().len();
        let r = Pin::new(&mut this.inner).poll_read(cx, buf);
        let n = buf.filled().len() - before;
        if n > 0 && this.state.in_head.load(Relaxed) {
            if !this.state.budget.take(n) {
                return Poll::Ready(Err(io::Error::other(
                    "the server's budget of unfinished request heads is spent (net.pending_head_bytes)",
                )));
            }
            this.state.held.fetch_add(n, Relaxed);
        }
        r
    }
}

impl<S: AsyncWrite + Unpin> AsyncWrite for Counted<S> {
    fn poll_write(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        Pin::new(&mut self.get_mut().inner).poll_write(cx, buf)
    }

    fn poll_flush(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.get_mut().inner).poll_flush(cx)
    }

    fn poll_shutdown(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.get_mut().inner).poll_shutdown(cx)
    }

    fn poll_write_vectored(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        Pin::new(&mut self.get_mut().inner).poll_write_vectored(cx, bufs)
    }

    fn is_write_vectored(&self) -> bool {
        self.inner.is_write_vectored()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_budget_never_passes_its_limit_and_heads_give_back() {
        let b = HeadBudget::new(100);
        let s1 = HeadState::new(Arc::clone(&b));
        let s2 = HeadState::new(Arc::clone(&b));
        assert!(b.take(60));
        s1.held.fetch_add(60, Relaxed);
        assert!(!b.take(50), "past the limit");
        assert!(b.take(40));
        s2.held.fetch_add(40, Relaxed);
        assert_eq!(b.held(), 100);
        s1.headed();
        assert_eq!(b.held(), 40);
        drop(s2);
        assert_eq!(b.held(), 0);
        assert_eq!(b.peak(), 100);
    }
}
