//! Buffers shared by the rayon workers of one parallel loop.

use std::ops::{Deref, DerefMut};
use std::sync::Mutex;

/// Buffers as large as the graph, shared by the rayon workers: a job leases one and
/// gives it back when done, so at most one exists per thread however often rayon
/// splits the work (`map_init` makes one per job, and on 10⁷ nodes each costs tens of
/// milliseconds to fill).
pub(super) struct Pool<'a, T> {
    make: Box<dyn Fn() -> T + Send + Sync + 'a>,
    free: Mutex<Vec<T>>,
}

/// A buffer leased from a [`Pool`], given back when dropped.
pub(super) struct Lease<'p, 'a, T> {
    pool: &'p Pool<'a, T>,
    item: Option<T>,
}

impl<'a, T> Pool<'a, T> {
    /// An empty pool that makes its buffers with `make`.
    pub(super) fn new(make: impl Fn() -> T + Send + Sync + 'a) -> Pool<'a, T> {
        Pool {
            make: Box::new(make),
            free: Mutex::new(Vec::new()),
        }
    }

    /// A free buffer, or a new one.
    pub(super) fn lease(&self) -> Lease<'_, 'a, T> {
        let item = self
            .free
            .lock()
            .ok()
            .and_then(|mut f| f.pop())
            .unwrap_or_else(|| (self.make)());
        Lease {
            pool: self,
            item: Some(item),
        }
    }
}

impl<T> Deref for Lease<'_, '_, T> {
    type Target = T;
    fn deref(&self) -> &T {
        match &self.item {
            Some(x) => x,
            None => unreachable!("a lease holds its buffer until dropped"),
        }
    }
}

impl<T> DerefMut for Lease<'_, '_, T> {
    fn deref_mut(&mut self) -> &mut T {
        match &mut self.item {
            Some(x) => x,
            None => unreachable!("a lease holds its buffer until dropped"),
        }
    }
}

impl<T> Drop for Lease<'_, '_, T> {
    fn drop(&mut self) {
        if let (Some(x), Ok(mut f)) = (self.item.take(), self.pool.free.lock()) {
            f.push(x);
        }
    }
}
