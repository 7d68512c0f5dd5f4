//! A per-thread cache of the small heap blocks that GMP and MPFR allocate, installed as GMP's
//! memory functions by [`install`].
//!
//! Why: every [`Mp`](super::Mp) value owns a heap block for its significand, and the generic
//! code makes and drops short-lived values at every step (an interval product alone makes a
//! dozen). With the C library's `malloc`/`free`, `perf` on a Whitted render of
//! `scenes/slide19.toml` in `mp:53` spent about 40 % of its time in them. MPFR blocks of one
//! precision all have one size, so a freed block is kept on a per-thread stack of its size and
//! handed out again by the next allocation of that size: a push and a pop instead of a trip
//! through the allocator. (A general allocator, mimalloc, routed in the same way, made renders
//! faster but the BVH build of a million-triangle `mp:256` mesh 25 % slower.)
//!
//! Nothing numerical depends on this: MPFR rounds each result correctly whatever memory holds
//! it. Every block still comes from `malloc` and leaves through `free`, so blocks allocated
//! before [`install`], freed on another thread than the one that made them, or freed after a
//! thread's cache is gone are all handled by the same C library.

use std::cell::Cell;
use std::ffi::c_void;
use std::sync::Once;

/// Block sizes are cached in steps of this many bytes (a GMP limb; MPFR's blocks are a header
/// limb plus the significand limbs, so every block it allocates is a multiple).
const STEP: usize = 8;
/// Sizes `STEP, 2·STEP, …, CLASSES·STEP` are cached: up to 512 bytes, which covers the
/// significand of every width of the ladder and of its fallback (`Wider` of `Mp<1024>` is 2048
/// bits, 33 limbs with the header). Larger blocks go straight to `malloc`.
const CLASSES: usize = 64;
/// Blocks kept per size and thread. A thread that frees many more blocks than it allocates (the
/// one that drops a scene built by the others) returns the surplus to `free`, so a thread's cache
/// holds at most `DEPTH` blocks of each size: 0.5 MiB of the largest, about 16 MiB if every size
/// were full (a render uses one or two sizes).
const DEPTH: usize = 1024;

/// One stack of free blocks per cached size, threaded through the blocks themselves: a cached
/// block's first word holds the next cached block of its size (every block is at least one
/// 8-byte word), so a push or a pop is two pointer moves and needs no memory of its own.
struct Cache {
    /// The top block of each size's stack (null when empty).
    head: [Cell<*mut c_void>; CLASSES],
    /// The number of blocks on each stack.
    len: [Cell<u32>; CLASSES],
}

impl Drop for Cache {
    fn drop(&mut self) {
        for head in &self.head {
            let mut p = head.replace(std::ptr::null_mut());
            while !p.is_null() {
                // SAFETY: every cached block came from `malloc`, is owned by the cache, and holds
                // the next block of its stack in its first word.
                unsafe {
                    let next = p.cast::<*mut c_void>().read();
                    libc::free(p);
                    p = next;
                }
            }
        }
    }
}

thread_local! {
    static CACHE: Cache = const {
        Cache {
            head: [const { Cell::new(std::ptr::null_mut()) }; CLASSES],
            len: [const { Cell::new(0) }; CLASSES],
        }
    };
}

/// The cache class of a block of `size` bytes, if it is cached.
#[inline]
fn class(size: usize) -> Option<usize> {
    if size == 0 || size % STEP != 0 {
        return None;
    }
    let c = size / STEP - 1;
    (c < CLASSES).then_some(c)
}

/// GMP's allocate function: a cached block of the size if there is one, else `malloc`.
extern "C" fn allocate(size: usize) -> *mut c_void {
    if let Some(c) = class(size) {
        // `try_with` fails only while the thread is being torn down; then `malloc` serves.
        let cached = CACHE
            .try_with(|cache| {
                let p = cache.head[c].get();
                if !p.is_null() {
                    // SAFETY: a cached block holds the next block of its stack in its first word.
                    cache.head[c].set(unsafe { p.cast::<*mut c_void>().read() });
                    cache.len[c].set(cache.len[c].get() - 1);
                }
                p
            })
            .unwrap_or(std::ptr::null_mut());
        if !cached.is_null() {
            return cached;
        }
    }
    // SAFETY: plain `malloc`; a null result is handled below.
    let p = unsafe { libc::malloc(size.max(1)) };
    if p.is_null() {
        // GMP has no way to report a failed allocation (its default aborts as well).
        out_of_memory(size);
    }
    p
}

/// GMP's reallocate function: `realloc` (every block, cached or not, is a `malloc` block of at
/// least `old_size` bytes).
unsafe extern "C" fn reallocate(
    ptr: *mut c_void,
    _old_size: usize,
    new_size: usize,
) -> *mut c_void {
    // SAFETY: `ptr` came from `malloc` or `realloc` (this module's or the C library's default).
    let p = unsafe { libc::realloc(ptr, new_size.max(1)) };
    if p.is_null() {
        out_of_memory(new_size);
    }
    p
}

/// GMP's free function: the block goes on its size's stack unless that is full, else to `free`.
unsafe extern "C" fn free(ptr: *mut c_void, size: usize) {
    if let Some(c) = class(size) {
        let kept = CACHE
            .try_with(|cache| {
                let n = cache.len[c].get();
                if n as usize >= DEPTH {
                    return false;
                }
                // SAFETY: GMP no longer uses the block, which has room for one pointer.
                unsafe { ptr.cast::<*mut c_void>().write(cache.head[c].get()) };
                cache.head[c].set(ptr);
                cache.len[c].set(n + 1);
                true
            })
            .unwrap_or(false);
        if kept {
            return;
        }
    }
    // SAFETY: `ptr` is a `malloc` block that GMP no longer uses.
    unsafe { libc::free(ptr) };
}

/// Aborts with a message, as GMP's default allocator does when `malloc` fails.
fn out_of_memory(size: usize) -> ! {
    eprintln!("raycheck: out of memory allocating {size} bytes for an MPFR value");
    std::process::abort();
}

/// Makes GMP and MPFR allocate through the per-thread block cache (once per process; later calls
/// do nothing). Safe to call at any time, also after MPFR values exist: the cache's blocks and
/// the default allocator's are the same `malloc` blocks.
pub fn install() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // SAFETY: the three functions implement GMP's contract (sizes as given, never null), and
        // they are compatible with the default functions for blocks allocated before this call.
        unsafe {
            gmp_mpfr_sys::gmp::set_memory_functions(Some(allocate), Some(reallocate), Some(free));
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::real::{Mp, Real};

    #[test]
    fn classes_cover_multiples_of_a_limb_up_to_the_largest() {
        assert_eq!(class(0), None);
        assert_eq!(class(7), None);
        assert_eq!(class(8), Some(0));
        assert_eq!(class(16), Some(1));
        assert_eq!(class(12), None);
        assert_eq!(class(CLASSES * STEP), Some(CLASSES - 1));
        assert_eq!(class(CLASSES * STEP + STEP), None);
    }

    #[test]
    fn values_made_before_and_after_install_compute_and_drop_alike() {
        // Made with the default allocator, dropped and grown through the cache.
        let before: Vec<Mp<256>> = (1..50).map(|i| Mp::lit(f64::from(i))).collect();
        install();
        let after: Vec<Mp<256>> = (1..50).map(|i| Mp::lit(f64::from(i))).collect();
        for (a, b) in before.iter().zip(&after) {
            assert_eq!((a.clone() * b).to_f64(), a.to_f64() * b.to_f64());
        }
        // A big integer grows through `reallocate`; a rational's strings are odd sizes.
        let big = rug::Integer::from(rug::Integer::u_pow_u(3, 10_000));
        assert_eq!(big.significant_bits(), 15_850);
        let q = rug::Rational::from((big, rug::Integer::from(7)));
        assert!(q.to_string().ends_with("/7"));
        drop(before);
        // Blocks freed on another thread than the one that made them.
        let moved: Vec<Mp<53>> = (1..2000).map(|i| Mp::lit(f64::from(i))).collect();
        std::thread::spawn(move || drop(moved)).join().unwrap();
        let again: Vec<Mp<53>> = (1..2000).map(|i| Mp::lit(f64::from(i))).collect();
        assert_eq!(again[1998].to_f64(), 1999.0);
    }
}
