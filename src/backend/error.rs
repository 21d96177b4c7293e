//! The device's error channel (docs/DESIGN.md §13.2), as wgpu-core has it: an error goes to the
//! innermost error scope of the calling thread whose filter matches, else to the uncaptured-error
//! handler; without one it panics with wgpu's message, as wgpu's own default handler does.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::thread::ThreadId;

/// A message as an error source (`wgpu::Error`'s `source`).
#[derive(Debug)]
pub(crate) struct Message(pub String);

impl std::fmt::Display for Message {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Message {}

/// A validation error naming the call: `"{call}: {what}"`.
#[must_use]
pub(crate) fn validation(call: &str, what: impl std::fmt::Display) -> wgpu::Error {
    let description = format!("skyrast: {call}: {what}");
    wgpu::Error::Validation { source: Box::new(Message(description.clone())), description }
}

/// An out-of-memory error naming the call.
#[must_use]
pub(crate) fn out_of_memory(call: &str, what: impl std::fmt::Display) -> wgpu::Error {
    wgpu::Error::OutOfMemory { source: Box::new(Message(format!("skyrast: {call}: {what}"))) }
}

struct Scope {
    filter: wgpu::ErrorFilter,
    error: Option<wgpu::Error>,
}

/// Error scopes per thread and the uncaptured-error handler.
#[derive(Default)]
pub(crate) struct ErrorSink {
    scopes: Mutex<HashMap<ThreadId, Vec<Scope>>>,
    handler: Mutex<Option<Arc<dyn wgpu::UncapturedErrorHandler>>>,
}

impl std::fmt::Debug for ErrorSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ErrorSink").finish_non_exhaustive()
    }
}

fn filter_of(e: &wgpu::Error) -> wgpu::ErrorFilter {
    match e {
        wgpu::Error::OutOfMemory { .. } => wgpu::ErrorFilter::OutOfMemory,
        wgpu::Error::Validation { .. } => wgpu::ErrorFilter::Validation,
        wgpu::Error::Internal { .. } => wgpu::ErrorFilter::Internal,
    }
}

impl ErrorSink {
    pub(crate) fn set_handler(&self, handler: Arc<dyn wgpu::UncapturedErrorHandler>) {
        *lock(&self.handler) = Some(handler);
    }

    pub(crate) fn push(&self, filter: wgpu::ErrorFilter) -> u32 {
        let mut scopes = lock(&self.scopes);
        let stack = scopes.entry(std::thread::current().id()).or_default();
        stack.push(Scope { filter, error: None });
        (stack.len() - 1) as u32
    }

    /// Pops scope `index` of this thread and returns what it caught. A pop out of order or with no
    /// scope is a usage error wgpu panics on; here it returns `None` rather than take the program
    /// down for it.
    pub(crate) fn pop(&self, index: u32) -> Option<wgpu::Error> {
        let mut scopes = lock(&self.scopes);
        let stack = scopes.get_mut(&std::thread::current().id())?;
        if stack.len() != index as usize + 1 {
            return None;
        }
        stack.pop()?.error
    }

    /// Reports an error: the innermost matching scope of this thread keeps the first one.
    pub(crate) fn report(&self, e: wgpu::Error) {
        let filter = filter_of(&e);
        {
            let mut scopes = lock(&self.scopes);
            if let Some(stack) = scopes.get_mut(&std::thread::current().id()) {
                if let Some(scope) = stack.iter_mut().rev().find(|s| s.filter == filter) {
                    if scope.error.is_none() {
                        scope.error = Some(e);
                    }
                    return;
                }
            }
        }
        let handler = lock(&self.handler).clone();
        match handler {
            Some(h) => h(e),
            // wgpu's default handler panics with the error; a program that installs no handler
            // gets the behaviour it gets on every other adapter.
            None => panic!("wgpu error: {e}\n"),
        }
    }
}

/// Locks a mutex, taking the data even if a thread panicked while holding it (the data here is
/// always consistent between statements).
pub(crate) fn lock<T: ?Sized>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}
