//! Where a primitive keeps values it derives once from its own ([`Real::Precomputed`]).
//!
//! A triangle's unit normal and its error-free normal are functions of its vertices alone, and
//! every hit needs them. A type with cheap arithmetic and small values keeps them, made at
//! construction ([`Option`]): a little memory per primitive against the work of every hit. A
//! type of software arithmetic keeps nothing ([`NotKept`], zero-sized): its values own heap
//! memory and its build time is a target of its own (an `mp:256` scene builds in at most twice
//! the `f64` time, in at most three times its memory), so it computes them where they are
//! needed. Either way the values are made by the same code from the same operands, so a hit
//! reports the same bits whether they were kept or not.

use std::fmt::Debug;

use super::Real;

/// A slot for one precomputed value (module documentation).
pub trait PrecomputedSlot<T>: Clone + Debug + Send + Sync + 'static {
    /// The slot holding `make()`, or an empty one for a type that keeps nothing (then `make`
    /// is not called).
    fn filled(make: impl FnOnce() -> T) -> Self;
    /// An empty slot (a primitive that is built, used once and dropped: keeping costs more than
    /// it saves).
    fn empty() -> Self;
    /// The value, when kept.
    fn get(&self) -> Option<&T>;
}

impl<T: Clone + Debug + Send + Sync + 'static> PrecomputedSlot<T> for Option<T> {
    #[inline]
    fn filled(make: impl FnOnce() -> T) -> Self {
        Some(make())
    }
    #[inline]
    fn empty() -> Self {
        None
    }
    #[inline(always)]
    fn get(&self) -> Option<&T> {
        self.as_ref()
    }
}

/// The slot of a type that keeps nothing: zero-sized, always empty.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NotKept;

impl<T> PrecomputedSlot<T> for NotKept {
    #[inline]
    fn filled(_make: impl FnOnce() -> T) -> Self {
        NotKept
    }
    #[inline]
    fn empty() -> Self {
        NotKept
    }
    #[inline(always)]
    fn get(&self) -> Option<&T> {
        None
    }
}

/// `R`'s slot for a value of type `T`.
pub type Slot<R, T> = <R as Real>::Precomputed<T>;
